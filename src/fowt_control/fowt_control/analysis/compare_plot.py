"""Figs. 13, 14: pitch open (blue) vs closed (black); blade-pitch command with its limits."""

from __future__ import annotations

from ._figure import finish, pyplot


def plot_compare(res, path=None):
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    top.plot(res.time_open, res.pitch_open, color="C0", lw=0.9,
             label=f"uncontrolled, std {res.std_open:.2f} deg")
    top.plot(res.time_closed, res.pitch_closed, color="k", lw=0.9,
             label=f"PD controlled, std {res.std_closed:.2f} deg (ratio {res.std_ratio:.2f})")
    top.set_ylabel("platform pitch [deg]")
    top.legend(fontsize=8, loc="upper right")
    top.grid(alpha=0.3)
    bottom.plot(res.time_closed, res.beta_closed, color="k", lw=0.9, label="blade pitch, PD")
    bottom.plot(res.time_open, res.beta_open, color="C0", lw=0.9, alpha=0.6, label="blade pitch, open")
    low, high = res.beta_limits
    for y in (low, high):
        bottom.axhline(y, color="C3", ls="--", lw=1)
    bottom.text(0.01, 0.03, f"limits {low:g} .. {high:g} deg, saturated "
                f"{100 * res.saturated_fraction:.2f}% of the time", transform=bottom.transAxes, fontsize=8)
    bottom.set_ylabel("blade pitch [deg]")
    bottom.set_xlabel("time [s]")
    bottom.legend(fontsize=8, loc="upper right")
    bottom.grid(alpha=0.3)
    return finish(fig, path)
