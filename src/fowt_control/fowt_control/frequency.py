"""Frequency-domain helpers of section 6.1: gains, closed-loop poles, propagated energy.

A linear law (the PD of Eq. 36, a roll loop) closes the continuous model exactly,
derivative feedthrough included (u appears in the true velocity it feeds back), so the
closed-loop poles are those of the paper's root loci. Saturation is ignored here;
the time domain (simulate) keeps it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fowt_sim.core.model import N_INPUTS, N_STATES, LinearModel, build_model, input_index, output_index
from fowt_sim.core.params import ModelParams

from .laws import PitchPD

# Wave frequencies that carry the energy of sea states 3-9 (rad/s).
OMEGA = np.linspace(0.005, 6.0, 12000)


COMMANDS = ("blade_pitch", "generator_torque")   # the rows of a law's LinearLaw.K


def feedback_matrix(K, measured) -> np.ndarray:
    """F (model inputs x outputs) with u_dev = F y_dev for the commands u = K y (rows
    COMMANDS) on the `measured` outputs: the one place gains become the model's feedback."""
    F = np.zeros((N_INPUTS, N_STATES))
    F[np.ix_([input_index(c) for c in COMMANDS], [output_index(n) for n in measured])] = K
    return F


def law_feedback(law) -> np.ndarray:
    """F of the unsaturated linear part of a law (its `linear()`)."""
    if not hasattr(law, "linear"):
        raise TypeError(f"{type(law).__name__}: not a linear law")
    return feedback_matrix(law.linear().K, law.measured)


def closed_loop(model: LinearModel, law) -> LinearModel:
    return model if law is None else model.with_feedback(law_feedback(law))


def dof_mode(model: LinearModel, dof: str) -> dict:
    """The least-damped oscillatory mode (or slowest pole) that belongs to `dof`."""
    modes = [m for m in model.modes() if m["dof"] == dof]
    if not modes:
        raise ValueError(f"{dof}: no mode found")
    oscillatory = [m for m in modes if abs(m["pole"].imag) > 1e-9]
    pool = oscillatory or modes
    return min(pool, key=lambda m: m["damping_ratio"] * m["natural_frequency"])


def spectral_std(S: np.ndarray, H: np.ndarray, omega: np.ndarray = OMEGA) -> float:
    """Standard deviation of the response: sqrt(integral S |H|^2 domega)."""
    return float(np.sqrt(np.trapezoid(S * np.abs(H) ** 2, omega)))


def energy_index(S: np.ndarray, H: np.ndarray, omega: np.ndarray = OMEGA) -> float:
    """The paper's propagated wave energy (Fig. 12): integral S |H| domega."""
    return float(np.trapezoid(S * np.abs(H), omega))


@dataclass
class PitchLoopResult:
    """Open vs closed pitch loop on a sea state; frequencies rad/s, spectra m^2 s/rad."""

    open_loop: dict
    closed_loop: dict
    std_ratio: float
    energy_ratio: float
    energy_open: float
    energy_closed: float
    std_open: float          # deg
    std_closed: float        # deg
    sea_state: dict
    omega: np.ndarray = field(repr=False)
    wave_psd: np.ndarray = field(repr=False)
    gain_open: np.ndarray = field(repr=False)     # |H| deg/m
    gain_closed: np.ndarray = field(repr=False)

    def to_dict(self) -> dict:
        return {
            "open_loop": self.open_loop, "closed_loop": self.closed_loop,
            "std_ratio": self.std_ratio, "energy_ratio": self.energy_ratio,
            "energy_open": self.energy_open, "energy_closed": self.energy_closed,
            "pitch_std_open_deg": self.std_open, "pitch_std_closed_deg": self.std_closed,
            "sea_state": self.sea_state,
        }

    def plot(self, path=None):
        """Fig. 12: gains against the wave PSD (top), propagated energy density (bottom)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
        top.plot(self.omega, self.gain_open, label="open loop |H| [deg/m]")
        top.plot(self.omega, self.gain_closed, label="PD closed loop |H| [deg/m]")
        top.set_ylabel("wave -> pitch gain [deg/m]")
        twin = top.twinx()
        twin.plot(self.omega, self.wave_psd, "C0--", alpha=0.5, label="wave PSD")
        twin.set_ylabel("wave PSD [m^2 s/rad]")
        top.legend(loc="upper right")
        bottom.plot(self.omega, self.wave_psd * self.gain_open,
                    label=f"open loop, integral {self.energy_open:.3f}")
        bottom.plot(self.omega, self.wave_psd * self.gain_closed,
                    label=f"closed loop, integral {self.energy_closed:.3f}")
        bottom.set_xlabel("wave frequency [rad/s]")
        bottom.set_ylabel("S |H| [m deg s/rad]")
        bottom.set_xlim(0, 2.5)
        bottom.legend()
        fig.tight_layout()
        if path:
            fig.savefig(path, dpi=110)
            plt.close(fig)
        return fig


def sea_spectrum(hs: float, tp: float, gamma: float, omega: np.ndarray = OMEGA) -> np.ndarray:
    from fowt_sim.core.disturbances import jonswap_spectrum

    return jonswap_spectrum(omega, hs, tp, gamma)


def pitch_loop(params: ModelParams, hs: float = 5.0, tp: float = 10.0, gamma: float = 3.3,
               heading_deg: float | None = None, law: PitchPD | None = None,
               omega: np.ndarray = OMEGA) -> PitchLoopResult:
    """Section 6.2 in the frequency domain: poles, pitch std ratio and energy ratio."""
    law = law or PitchPD()
    model = build_model(params)
    closed = closed_loop(model, law)
    S = sea_spectrum(hs, tp, gamma, omega)
    H_open = model.frequency_response(omega, "pitch", "wave", heading_deg)
    H_closed = closed.frequency_response(omega, "pitch", "wave", heading_deg)
    e_open, e_closed = energy_index(S, H_open, omega), energy_index(S, H_closed, omega)
    s_open, s_closed = spectral_std(S, H_open, omega), spectral_std(S, H_closed, omega)

    def mode(m):
        d = dof_mode(m, "pitch")
        return {"damping_ratio": d["damping_ratio"], "natural_frequency_rad_s": d["natural_frequency"]}

    heading = params.operating_point["wave_heading"] if heading_deg is None else heading_deg
    return PitchLoopResult(
        open_loop=mode(model), closed_loop=mode(closed), std_ratio=s_closed / s_open,
        energy_ratio=e_closed / e_open, energy_open=e_open, energy_closed=e_closed,
        std_open=s_open, std_closed=s_closed,
        sea_state={"hs_m": hs, "tp_s": tp, "gamma": gamma, "heading_deg": heading,
                   "kp": law.kp, "kd": law.kd},
        omega=omega, wave_psd=S, gain_open=np.abs(H_open), gain_closed=np.abs(H_closed))
