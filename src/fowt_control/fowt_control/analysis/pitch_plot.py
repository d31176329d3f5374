"""Fig. 12: gains against the wave PSD (top); propagated energy density and integrals (bottom)."""

from __future__ import annotations

from ._figure import finish, pyplot


def plot_pitch_loop(res, path=None):
    plt = pyplot()
    b = res.base
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    top.plot(res.omega, b.gain_open, color="C1", label="open loop")
    top.plot(res.omega, b.gain_closed, color="C8", lw=2, label="PD closed loop (Eq. 36)")
    top.set_ylabel("wave -> pitch gain |H| [deg/m]")
    twin = top.twinx()
    twin.fill_between(res.omega, b.wave_psd, color="C0", alpha=0.15)
    twin.plot(res.omega, b.wave_psd, color="C0", lw=1, label="wave PSD")
    twin.set_ylabel("wave PSD [m^2 s/rad]")
    twin.set_ylim(bottom=0)
    lines = top.get_lines() + twin.get_lines()
    top.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=8)
    top.set_title(f"damping {b.open_loop['damping_ratio']:.2f} -> {b.closed_loop['damping_ratio']:.2f}, "
                  f"wn {b.open_loop['natural_frequency_rad_s']:.2f} -> "
                  f"{b.closed_loop['natural_frequency_rad_s']:.2f} rad/s", fontsize=9)
    bottom.fill_between(res.omega, res.density_open, color="C0", alpha=0.3)
    bottom.plot(res.omega, res.density_open, color="C0",
                label=f"open loop, integral {b.energy_open:.3f} m deg")
    bottom.fill_between(res.omega, res.density_closed, color="C1", alpha=0.3)
    bottom.plot(res.omega, res.density_closed, color="C1",
                label=f"closed loop, integral {b.energy_closed:.3f} m deg (ratio {b.energy_ratio:.2f})")
    bottom.set_xlabel("wave frequency [rad/s]")
    bottom.set_ylabel("energy density S |H| [m deg s/rad]")
    bottom.set_xlim(0, 2.0)
    bottom.set_ylim(bottom=0)
    bottom.legend(fontsize=8)
    return finish(fig, path)
