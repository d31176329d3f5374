"""Fig. 9 as numbers: wave PSD against the wave -> roll / pitch / yaw gains and the
pitch -> yaw gyroscopic gain, with the natural frequency and damping of every DoF.

The gyroscopic curve is what the paper describes: "the pitch gain applied to the
identified pitch-to-yaw transfer function", i.e. |H_wave->pitch| * |H_pitch->yaw| with
H_pitch->yaw(s) = G_psi_phidot s / (s^2 - D_psi s - K_psi) from Eq. (35).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.signal import find_peaks

from fowt_sim.core.model import LinearModel, build_model, gyro_sense_factor
from fowt_sim.core.params import ModelParams
from fowt_sim.core.schema import DOF_UNITS, DOFS

from ..frequency import OMEGA, dof_mode, sea_spectrum

ROTATIONAL = ("roll", "pitch", "yaw")


def pitch_to_yaw(params: ModelParams, omega: np.ndarray) -> np.ndarray:
    """Complex yaw/pitch gain [deg/deg] of the gyroscopic term of Eq. (35) alone."""
    c = params.coefficients["yaw"]
    g = c["G_psi_phidot"] * gyro_sense_factor(params.gyroscopic)
    s = 1j * np.asarray(omega, dtype=float)
    return g * s / (s ** 2 - c["D_psi"] * s - c["K_psi"])


def mode_table(model: LinearModel) -> dict:
    """Per DoF: its least-damped mode (natural frequency rad/s, damping ratio, period s)."""
    out = {}
    for dof in DOFS:
        m = dof_mode(model, dof)
        wn = m["natural_frequency"]
        out[dof] = {"natural_frequency_rad_s": wn, "damping_ratio": m["damping_ratio"],
                    "period_s": 2 * np.pi / wn if wn > 0 else None,
                    "pole": [m["pole"].real, m["pole"].imag]}
    return out


def local_peaks(omega: np.ndarray, gain: np.ndarray) -> list[float]:
    """Frequencies [rad/s] of the local maxima of a gain curve, strongest first."""
    idx, _ = find_peaks(gain)
    idx = idx[np.argsort(gain[idx])[::-1]]
    return [float(omega[i]) for i in idx]


@dataclass
class FrequencyAnalysis:
    """Fig. 9. omega rad/s; wave_psd m^2 s/rad; gains deg/m; pitch_to_yaw deg/deg."""

    sea_state: dict
    modes: dict
    all_modes: list
    omega: np.ndarray = field(repr=False)
    wave_psd: np.ndarray = field(repr=False)
    gains: dict = field(repr=False)               # dof -> |H_wave->dof| [deg/m]
    gyro_gain: np.ndarray = field(repr=False)     # |H_wave->pitch| |H_pitch->yaw| [deg/m]
    pitch_to_yaw: np.ndarray = field(repr=False)  # |H_pitch->yaw| [deg/deg]

    @property
    def spectral_peak(self) -> float:
        return float(self.omega[np.argmax(self.wave_psd)])

    def resonance(self, dof: str) -> float:
        """Frequency [rad/s] of the largest wave -> dof gain."""
        return float(self.omega[np.argmax(self.gains[dof])])

    def to_dict(self) -> dict:
        wp = self.spectral_peak
        res = {}
        for dof in ROTATIONAL:
            w = self.resonance(dof)
            res[dof] = {"resonance_rad_s": w, "peak_gain_deg_per_m": float(self.gains[dof].max()),
                        "ratio_to_spectral_peak": w / wp}
        return {
            "sea_state": self.sea_state,
            "spectral_peak_rad_s": wp,
            "wave_psd_peak_m2s_per_rad": float(self.wave_psd.max()),
            "resonances": res,
            "gyroscopic_pitch_to_yaw": {
                "peaks_rad_s": local_peaks(self.omega, self.gyro_gain)[:4],
                "peak_gain_deg_per_m": float(self.gyro_gain.max()),
                "pitch_to_yaw_peak_deg_per_deg": float(self.pitch_to_yaw.max()),
            },
            "modes": self.modes,
            "all_modes": self.all_modes,
            "units": {"frequency": "rad/s", "gain": "deg/m (wave elevation to rotation)",
                      "dof": DOF_UNITS},
        }

    def plot(self, path=None):
        from .response_plot import plot_frequency

        return plot_frequency(self, path)


def frequency_analysis(params: ModelParams, hs: float = 5.0, tp: float = 10.0, gamma: float = 3.3,
                       heading_deg: float | None = None, omega: np.ndarray = OMEGA) -> FrequencyAnalysis:
    model = build_model(params)
    S = sea_spectrum(hs, tp, gamma, omega)
    gains = {dof: np.abs(model.frequency_response(omega, dof, "wave", heading_deg)) for dof in ROTATIONAL}
    p2y = np.abs(pitch_to_yaw(params, omega))
    heading = params.operating_point["wave_heading"] if heading_deg is None else heading_deg
    all_modes = [{"dof": m["dof"], "natural_frequency_rad_s": m["natural_frequency"],
                  "damping_ratio": m["damping_ratio"], "pole": [m["pole"].real, m["pole"].imag]}
                 for m in model.modes()]
    return FrequencyAnalysis(
        sea_state={"hs_m": hs, "tp_s": tp, "gamma": gamma, "heading_deg": heading},
        modes=mode_table(model), all_modes=all_modes, omega=omega, wave_psd=S, gains=gains,
        gyro_gain=gains["pitch"] * p2y, pitch_to_yaw=p2y)
