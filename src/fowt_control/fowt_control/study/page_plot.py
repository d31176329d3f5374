"""One statistic of a study: mean over seeds against the x axis, error bars one std over
seeds, a line per controller (nudged sideways so the bars do not hide each other), a panel
per value of the other varying axes."""

from __future__ import annotations

import math

import numpy as np

from ..analysis._figure import finish, pyplot

COLUMNS = 3      # panels per row


def plot_statistic(fig_data: dict, x_axis: str, x_values: list[str], path=None):
    plt = pyplot()
    panels = fig_data["panels"]
    ncols = min(COLUMNS, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols + 1, 3.2 * nrows + 0.4), squeeze=False,
                             sharey=True)
    x = np.arange(len(x_values))
    n = len(panels[0]["lines"])
    width = 0.5 / max(n, 1)
    for ax, panel in zip(axes.flat, panels):
        for i, line in enumerate(panel["lines"]):
            ax.errorbar(x + (i - (n - 1) / 2) * width, line["mean"], yerr=line["std"], marker="o", ms=4,
                        capsize=3, lw=1.2, label=line["controller"])
        ax.set_xticks(x, x_values, fontsize=8, rotation=20 if len(x_values) > 4 else 0)
        ax.set_xlim(-0.5, len(x_values) - 0.5)
        ax.set_xlabel(x_axis)
        ax.set_title(panel["title"], fontsize=9)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel(fig_data["label"])
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize=8, title="controller", title_fontsize=8)
    return finish(fig, path)
