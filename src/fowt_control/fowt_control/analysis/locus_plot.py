"""Figs. 10, 11: locus branches, open-loop poles (x), zeros (o), closed-loop poles at the
Table 3 gain (squares for P, triangles for PD)."""

from __future__ import annotations

import numpy as np

from ._figure import finish, pyplot


def plot_root_locus(res, path=None):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    for b in range(res.loci.shape[1]):
        ax.plot(res.loci[:, b].real, res.loci[:, b].imag, "C0-", lw=1.2,
                label="locus, K 0.." + f"{res.gains[-1]:.2g} {res.unit}" if b == 0 else None)
    ax.plot(res.open_poles.real, res.open_poles.imag, "kx", ms=9, mew=2, label="open-loop poles")
    if len(res.zeros):
        ax.plot(res.zeros.real, res.zeros.imag, "ko", mfc="none", ms=8, label="zeros")
    cl = res.locus_at(res.max_gain)
    marker = "^" if res.law == "pd" else "s"
    ax.plot(cl.real, cl.imag, marker, color="C3", ms=8,
            label=f"{res.law.upper()} closed loop, K = {res.max_gain:.3g} {res.unit}")
    if res.compare_p is not None:
        p = np.concatenate([res.compare_p, res.compare_p.conj()])
        ax.plot(p.real, p.imag, "s", color="C2", ms=8, mfc="none", label="P closed loop, same K")
    pts = np.concatenate([res.open_poles, cl, res.zeros[abs(res.zeros) < 5 * max(abs(res.open_poles))]])
    span = max(0.2, 1.3 * np.max(abs(pts)))
    ax.set_xlim(-span, 0.3 * span)
    ax.set_ylim(-span, span)
    ax.axvline(0, color="0.6", lw=0.8)
    ax.axhline(0, color="0.6", lw=0.8)
    zeta = res.closed_mode["damping_ratio"]
    ax.set_title(f"{res.dof} via {res.actuator.replace('_', ' ')}, {res.law.upper()}: "
                 f"closed-loop damping {zeta:.2f}, wn {res.closed_mode['natural_frequency_rad_s']:.2f} rad/s",
                 fontsize=9)
    ax.set_xlabel("real part [1/s]")
    ax.set_ylabel("imaginary part [rad/s]")
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(alpha=0.3)
    return finish(fig, path)
