"""Fig. 14 on OpenFAST: platform pitch open loop against each PD (top), the blade pitch (bottom)."""

from __future__ import annotations

from ._figure import finish, pyplot


def plot_fig14(res, path=None):
    plt = pyplot()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True)
    t_from = res.window[0]
    for i, (name, (time, pitch, beta)) in enumerate(res.traces.items()):
        keep = time >= t_from
        m = res.measured[name]
        top.plot(time[keep], pitch[keep], color=f"C{i}", lw=1.2 if i else 0.9,
                 label=f"{name}: std {m['pitch_std']:.2f} deg, max |{m['pitch_max_abs']:.1f}| deg")
        bottom.plot(time[keep], beta[keep], color=f"C{i}", lw=0.9, label=name)
    top.axhline(10.0, color="grey", ls=":", lw=0.8)
    top.axhline(-10.0, color="grey", ls=":", lw=0.8)
    top.set_ylabel("platform pitch [deg]")
    top.legend(fontsize=8, loc="upper right")
    sea = res.sea
    top.set_title(f"OpenFAST, Hs {sea['hs_m']:g} m, Tp {sea['tp_s']:g} s, wind {sea['wind_m_s']:g} m/s "
                  f"(Fig. 14's comparison)", fontsize=9)
    bottom.set_ylabel("blade pitch, applied [deg]")
    bottom.set_xlabel("time [s]")
    bottom.legend(fontsize=8, loc="upper right")
    return finish(fig, path)
