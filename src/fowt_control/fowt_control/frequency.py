"""Frequency-domain helpers of section 6.1: gains, closed-loop poles, propagated energy.

A linear law (the PD of Eq. 36, a roll loop) closes the continuous model exactly,
derivative feedthrough included (u appears in the true velocity it feeds back), so the
closed-loop poles are those of the paper's root loci. Saturation is ignored here;
the time domain (simulate) keeps it.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import trapezoid  # np.trapezoid needs NumPy >= 2; requirements allow 1.26
from scipy.special import erfc

from fowt_sim.core.disturbances import jonswap_spectrum
from fowt_sim.core.model import N_INPUTS, N_STATES, LinearModel, input_index, output_index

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
    return float(np.sqrt(trapezoid(S * np.abs(H) ** 2, omega)))


def energy_index(S: np.ndarray, H: np.ndarray, omega: np.ndarray = OMEGA) -> float:
    """The paper's propagated wave energy (Fig. 12): integral S |H| domega."""
    return float(trapezoid(S * np.abs(H), omega))


def sea_spectrum(hs: float, tp: float, gamma: float, omega: np.ndarray = OMEGA) -> np.ndarray:
    return jonswap_spectrum(omega, hs, tp, gamma)


def gaussian_exceedance(std, limit):
    """P(|x| > limit) for a zero-mean Gaussian of the given std (a linear response to waves);
    0 where std is 0. Elementwise on arrays."""
    with np.errstate(divide="ignore"):
        p = erfc(np.asarray(limit, dtype=float) / (np.sqrt(2.0) * np.asarray(std, dtype=float)))
    return float(p) if np.ndim(p) == 0 else p
