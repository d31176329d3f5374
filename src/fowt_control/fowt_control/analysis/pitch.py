"""Section 6.2 and Fig. 12: the pitch loop of Eq. (36) on a sea state, in one place.

`pitch_loop` gives the poles, the pitch std ratio and the paper's energy ratio (on the
helpers of `fowt_control.frequency`); `pitch_loop_analysis` adds what Fig. 12 shows and the
sweep ranks: the propagated energy density spectra S|H| (open, closed), their integrals
(the paper's index) and where they peak, the gain peaks, and the blade-pitch activity
the loop asks for (spectral std of beta - beta_nom, and the Gaussian estimate of the
time fraction outside the actuator range).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fowt_sim.core.model import LinearModel, model_of
from fowt_sim.core.params import ModelParams

from ..frequency import (
    OMEGA,
    closed_loop,
    dof_mode,
    energy_index,
    gaussian_exceedance,
    sea_spectrum,
    spectral_std,
)
from ..laws import PitchPD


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


def pitch_loop(params: ModelParams | LinearModel, hs: float = 5.0, tp: float = 10.0,
               gamma: float = 3.3, heading_deg: float | None = None, law: PitchPD | None = None,
               omega: np.ndarray = OMEGA) -> PitchLoopResult:
    """Section 6.2 in the frequency domain: poles, pitch std ratio and energy ratio
    (`params`: a parameter set or its built model)."""
    law = law or PitchPD()
    model = model_of(params)
    params = model.params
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


@dataclass
class PitchLoopAnalysis:
    base: PitchLoopResult
    beta_std: float              # deg, std of beta - beta_nom
    beta_range: float            # deg, +/- actuator range
    omega: np.ndarray = field(repr=False)
    density_open: np.ndarray = field(repr=False)     # S |H| [m deg s/rad]
    density_closed: np.ndarray = field(repr=False)
    beta_gain: np.ndarray = field(repr=False)        # |H_wave->beta| [deg/m]

    def to_dict(self) -> dict:
        b, w = self.base, self.omega
        out = b.to_dict()
        out.update({
            "wave_spectral_peak_rad_s": float(w[np.argmax(b.wave_psd)]),
            "gain_peak_open": {"frequency_rad_s": float(w[np.argmax(b.gain_open)]),
                               "gain_deg_per_m": float(b.gain_open.max())},
            "gain_peak_closed": {"frequency_rad_s": float(w[np.argmax(b.gain_closed)]),
                                 "gain_deg_per_m": float(b.gain_closed.max())},
            "energy_density_open": {"integral_m_deg": b.energy_open,
                                    "peak_rad_s": float(w[np.argmax(self.density_open)]),
                                    "peak_m_deg_s_per_rad": float(self.density_open.max())},
            "energy_density_closed": {"integral_m_deg": b.energy_closed,
                                      "peak_rad_s": float(w[np.argmax(self.density_closed)]),
                                      "peak_m_deg_s_per_rad": float(self.density_closed.max())},
            "blade_pitch_std_deg": self.beta_std,
            "blade_pitch_range_deg": self.beta_range,
            "blade_pitch_saturation_fraction_gaussian": gaussian_exceedance(self.beta_std,
                                                                            self.beta_range),
            "paper": {"closed_loop_damping": 0.27, "closed_loop_natural_frequency_rad_s": 0.45,
                      "open_loop_damping": 0.10, "open_loop_natural_frequency_rad_s": 0.52,
                      "std_ratio": 0.43, "energy_ratio": 0.5},
        })
        return out

    def spectra(self) -> dict[str, np.ndarray]:
        """Columns for a CSV: the curves of Fig. 12."""
        b = self.base
        return {"omega_rad_s": self.omega, "wave_psd_m2s_per_rad": b.wave_psd,
                "gain_open_deg_per_m": b.gain_open, "gain_closed_deg_per_m": b.gain_closed,
                "density_open_m_deg_s_per_rad": self.density_open,
                "density_closed_m_deg_s_per_rad": self.density_closed,
                "blade_pitch_gain_deg_per_m": self.beta_gain}

    def plot(self, path=None):
        from .pitch_plot import plot_pitch_loop

        return plot_pitch_loop(self, path)


def pitch_loop_analysis(params: ModelParams | LinearModel, hs: float = 5.0, tp: float = 10.0,
                        gamma: float = 3.3, heading_deg: float | None = None, law: PitchPD | None = None,
                        omega: np.ndarray = OMEGA) -> PitchLoopAnalysis:
    law = law or PitchPD()
    model = model_of(params)
    base = pitch_loop(model, hs, tp, gamma, heading_deg, law, omega)
    closed = closed_loop(model, law)
    # beta - beta_nom = the law's gains on the closed-loop responses of what it measures.
    gains = law.linear().K[0]
    H_beta = sum(k * closed.frequency_response(omega, name, "wave", heading_deg)
                 for k, name in zip(gains, law.measured))
    return PitchLoopAnalysis(
        base=base, beta_std=spectral_std(base.wave_psd, H_beta, omega),
        beta_range=model.params.actuators["blade_pitch_range"], omega=omega,
        density_open=base.wave_psd * base.gain_open, density_closed=base.wave_psd * base.gain_closed,
        beta_gain=np.abs(H_beta))
