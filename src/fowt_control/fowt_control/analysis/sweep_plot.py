"""Co-design sweep: actuator use against propagated energy with the Pareto front (left), the
energy ratio over (kp, kd) for the first model variant (right)."""

from __future__ import annotations

import numpy as np

from ._figure import finish, pyplot


def plot_sweep(res, path=None):
    plt = pyplot()
    d = res.designs
    fig, (ax, heat) = plt.subplots(1, 2, figsize=(12, 5))
    ok = d["stable"]
    sc = ax.scatter(d["beta_std_deg"][ok], d["energy_pitch"][ok], c=d["pitch_damping"][ok], s=6,
                    cmap="viridis", alpha=0.6)
    fig.colorbar(sc, ax=ax, label="closed-loop pitch damping ratio [-]")
    pf = res.pareto
    ax.plot(d["beta_std_deg"][pf], d["energy_pitch"][pf], "r.-", lw=1.5, label="Pareto front")
    if res.paper_index is not None:
        i = res.paper_index
        ax.plot(d["beta_std_deg"][i], d["energy_pitch"][i], "k*", ms=14, label="paper, Eq. (36)")
    ax.set_xlabel("blade-pitch std (wave response) [deg]")
    ax.set_ylabel("propagated wave energy, integral S|H| [m deg]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ng = len(res.kp_grid) * len(res.kd_grid)
    ratio = d["energy_ratio"][:ng].reshape(len(res.kp_grid), len(res.kd_grid)).copy()
    ratio[~d["stable"][:ng].reshape(ratio.shape)] = np.nan
    if ratio.shape[0] > 1 and ratio.shape[1] > 1:
        m = heat.pcolormesh(res.kd_grid, res.kp_grid, ratio, shading="auto", cmap="magma_r")
        fig.colorbar(m, ax=heat, label="energy closed/open [-]")
        cs = heat.contour(res.kd_grid, res.kp_grid, ratio, levels=[0.4, 0.5, 0.6, 0.8], colors="w",
                          linewidths=0.8)
        heat.clabel(cs, fontsize=7)
    else:
        heat.plot(res.kd_grid if len(res.kd_grid) > 1 else res.kp_grid, ratio.ravel(), "C0-")
    heat.plot([1.12], [1.12], "c*", ms=12)
    heat.set_xlabel("kd [deg/(deg/s)]")
    heat.set_ylabel("kp [deg/deg]")
    heat.set_title("first model variant: " + ", ".join(
        f"{k} = {d[k][0]:.4g}" for k in res.coefficient_names) if res.coefficient_names else
        "file's model", fontsize=9)
    return finish(fig, path)
