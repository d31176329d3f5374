"""Shared matplotlib set-up of the *_plot modules: Agg backend, save and close."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def finish(fig, path):
    """Save to `path` (PNG) if given and close; return the figure either way."""
    fig.tight_layout()
    if path:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=110)
        pyplot().close(fig)
    return fig
