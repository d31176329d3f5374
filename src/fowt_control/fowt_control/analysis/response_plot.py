"""Fig. 9: wave PSD (right axis) against the rotational gains and the gyroscopic gain."""

from __future__ import annotations

from ._figure import finish, pyplot


def plot_frequency(res, path=None):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.8))
    styles = {"roll": ("C3", "--"), "pitch": ("C1", "-."), "yaw": ("C4", ":")}
    for dof, (color, ls) in styles.items():
        wn = res.modes[dof]["natural_frequency_rad_s"]
        ax.plot(res.omega, res.gains[dof], color=color, ls=ls,
                label=f"wave -> {dof} (wn {wn:.2f} rad/s)")
    ax.plot(res.omega, res.gyro_gain, color="C2", ls=":", lw=2, label="gyroscopic pitch -> yaw")
    ax.set_xlabel("wave frequency [rad/s]")
    ax.set_ylabel("gain |H| [deg/m]")
    ax.set_xlim(0, 2.0)
    twin = ax.twinx()
    twin.plot(res.omega, res.wave_psd, color="C0", lw=1.5, label="wave PSD")
    twin.set_ylabel("wave PSD [m^2 s/rad]")
    twin.set_ylim(bottom=0)
    ax.set_yscale("log")  # the gyroscopic peaks are two decades below the direct gains
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=8)
    ss = res.sea_state
    ax.set_title(f"Wave disturbance and rotational response (Hs {ss['hs_m']} m, Tp {ss['tp_s']} s, "
                 f"heading {ss['heading_deg']} deg)", fontsize=10)
    return finish(fig, path)
