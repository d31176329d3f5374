"""Wave elevation: JONSWAP spectrum (OpenFAST HydroDyn's formula), Douglas sea-state
presets, irregular (random-phase) and regular waves.

Units: elevation m, elevation rate m/s, time s, angular frequency rad/s, spectrum
m^2 s/rad, heights m, periods s, heading deg, positions m.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fowt_msgs_py.checks import InputError, check_number, check_numbers

from ._synthesis import (
    STREAM_WAVES,
    ComponentSum,
    check_grid,
    check_seeds,
    frequency_bins,
    rng_for,
    sample_grid,
)


def jonswap_spectrum(omega, hs, tp, gamma=3.3):
    """One-sided JONSWAP spectrum S(omega) in m^2 s/rad, as HydroDyn writes it.

    S = (1/2pi) C (5/16) Hs^2 fp^4 / f^5 exp(-1.25 (fp/f)^4) gamma^exp(-0.5 ((f Tp - 1)/sigma)^2),
    f = omega / 2pi, C = 1 - 0.287 ln(gamma), sigma 0.07 for f <= fp else 0.09. The 1/2pi turns the
    per-Hz density into per-rad/s, so the integral over omega is (Hs/4)^2.
    """
    hs = check_number("hs", hs, 0.0)
    tp = check_number("tp", tp, 0.0, low_open=True)
    gamma = check_number("gamma", gamma, 1.0, 7.0)
    omega = check_numbers("omega", np.asarray(omega, dtype=float), 0.0, unit="rad/s")
    f = omega / (2.0 * math.pi)
    fp = 1.0 / tp
    with np.errstate(divide="ignore", invalid="ignore"):
        sigma = np.where(f <= fp, 0.07, 0.09)
        shape = gamma ** np.exp(-0.5 * ((f * tp - 1.0) / sigma) ** 2)
        pm = (5.0 / 16.0) * hs**2 * fp**4 / f**5 * np.exp(-1.25 * (fp / f) ** 4)
        s = (1.0 - 0.287 * math.log(gamma)) * pm * shape / (2.0 * math.pi)
    s = np.where(f > 0, s, 0.0)
    return float(s) if s.ndim == 0 else s


def iec_peak_shape(hs, tp) -> float:
    """IEC 61400-3 peak-shape parameter gamma from Hs (m) and Tp (s)."""
    hs = check_number("hs", hs, 0.0)
    tp = check_number("tp", tp, 0.0, low_open=True)
    if hs == 0.0:
        return 1.0
    ratio = tp / math.sqrt(hs)
    if ratio <= 3.6:
        return 5.0
    if ratio >= 5.0:
        return 1.0
    return math.exp(5.75 - 1.15 * ratio)


# -- Douglas sea scale --------------------------------------------------------------
# Names and Hs ranges are the Douglas (WMO) sea scale. Default Hs is the middle of the
# range (SSN 9 is open-ended: 15 m). Tp is not part of the scale: we keep the paper's
# SSN 6 pair (Hs 5 m, Tp 10 s) and give every state the same steepness, Tp = sqrt(20 Hs)
# (Tp/sqrt(Hs) = 4.47, inside the 3.6-5 band where DNV-RP-C205 recommends JONSWAP),
# rounded to 0.1 s, at least 1 s. gamma is the standard JONSWAP 3.3 throughout (use
# iec_peak_shape() for the IEC rule instead).
@dataclass(frozen=True)
class SeaState:
    number: int
    name: str
    hs_range: tuple[float, float]  # m
    hs: float  # m
    tp: float  # s
    gamma: float = 3.3

    def waves(self, **kwargs) -> IrregularWaves:
        """Irregular waves of this sea state; keyword arguments go to IrregularWaves."""
        return IrregularWaves(self.hs, self.tp, self.gamma, **kwargs)


def _preset(number, name, low, high, hs):
    return SeaState(number, name, (low, high), hs, max(1.0, round(math.sqrt(20.0 * hs), 1)))


SEA_STATES = {
    s.number: s
    for s in (
        _preset(0, "calm (glassy)", 0.0, 0.0, 0.0),
        _preset(1, "calm (rippled)", 0.0, 0.1, 0.05),
        _preset(2, "smooth", 0.1, 0.5, 0.3),
        _preset(3, "slight", 0.5, 1.25, 0.875),
        _preset(4, "moderate", 1.25, 2.5, 1.875),
        _preset(5, "rough", 2.5, 4.0, 3.25),
        _preset(6, "very rough", 4.0, 6.0, 5.0),
        _preset(7, "high", 6.0, 9.0, 7.5),
        _preset(8, "very high", 9.0, 14.0, 11.5),
        _preset(9, "phenomenal", 14.0, math.inf, 15.0),
    )
}


def sea_state(n) -> SeaState:
    """Preset of Douglas sea state number n (0..9)."""
    return SEA_STATES[check_number("sea_state", n, min(SEA_STATES), max(SEA_STATES), integer=True)]


# -- generators -----------------------------------------------------------------------
class IrregularWaves:
    """Long-crested irregular waves: random-phase JONSWAP components, seeded.

    eta(t) = sum_k a_k cos(w_k t + phi_k), a_k = sqrt(2 S(w_k) dw), w_k = k dw,
    dw = 2 pi / duration: the realization repeats after `duration` s, so choose it at least
    as long as the run. phi_k are uniform on [0, 2 pi) from numpy's Generator seeded with
    `seed`; random_amplitudes=True also draws Rayleigh amplitudes (E[a_k^2] unchanged),
    like HydroDyn's WaveNDAmp. omega_max (rad/s) cuts the spectrum; default 5 w_p keeps
    about 99.8% of the variance. Components carrying less than 1e-12 of the peak
    variance are dropped (cost only). sample() and sample_many() cost one inverse FFT of
    duration/dt points: for Monte Carlo, a duration equal to the run length is fastest.

    hs m, tp s, gamma - (or "iec" for the IEC 61400-3 rule), heading_deg deg (the
    propagation direction, from the surge axis; stored for the model, which projects it).
    """

    def __init__(self, hs, tp, gamma=3.3, heading_deg=30.0, seed=0, duration=3600.0,
                 omega_max=None, random_amplitudes=False):
        self.hs = check_number("hs", hs, 0.0)
        self.tp = check_number("tp", tp, 0.0, low_open=True)
        if isinstance(gamma, str):
            if gamma.lower() != "iec":
                raise InputError(f'gamma must be a number in [1, 7] or "iec", got {gamma!r}')
            gamma = iec_peak_shape(self.hs, self.tp)
        self.gamma = check_number("gamma", gamma, 1.0, 7.0)
        self.heading_deg = check_number("heading_deg", heading_deg, -360.0, 360.0)
        self.duration = check_number("duration", duration, 1.0, 1e7)
        omega_p = 2.0 * math.pi / self.tp
        if omega_max is None:
            omega_max = 5.0 * omega_p
        self.omega_max = check_number("omega_max", omega_max, 0.0, 1e3, low_open=True)
        self.seed = seed
        self.random_amplitudes = bool(random_amplitudes)
        rng_for(seed, STREAM_WAVES)  # validate the seed now, not at first use

        bins, self._dw = frequency_bins(self.duration, self.omega_max)
        density = jonswap_spectrum(bins * self._dw, self.hs, self.tp, self.gamma)
        self._grid_size = bins.size
        keep = density > 1e-12 * density.max() if density.max() > 0 else np.zeros(bins.size, bool)
        if not keep.any():  # flat sea (Hs = 0): one silent component keeps the code paths uniform
            keep[0] = True
        self._keep = keep
        self._bins = bins[keep]
        self._mean_amplitude = np.sqrt(2.0 * density[keep] * self._dw)
        self._amplitude, self._phase = self._draw(seed)
        self._sum = ComponentSum(self._bins, self._dw, self._amplitude * np.exp(1j * self._phase))

    @property
    def omega(self) -> np.ndarray:
        """Component angular frequencies (rad/s)."""
        return self._sum.omega

    @property
    def amplitudes(self) -> np.ndarray:
        """Component amplitudes of this realization (m)."""
        return self._amplitude.copy()

    @property
    def phases(self) -> np.ndarray:
        """Component phases of this realization (rad, in [0, 2 pi))."""
        return self._phase.copy()

    @property
    def variance(self) -> float:
        """Variance of the realization, sum a_k^2 / 2 (m^2); equals the discretized integral of S."""
        return float(np.sum(self._amplitude**2) / 2.0)

    def spectrum(self, omega):
        """The target JONSWAP spectrum (m^2 s/rad)."""
        return jonswap_spectrum(omega, self.hs, self.tp, self.gamma)

    def _draw(self, seed) -> tuple[np.ndarray, np.ndarray]:
        rng = rng_for(seed, STREAM_WAVES)
        # Draw for the whole grid, then keep: the phases of a component do not depend on pruning.
        phase = rng.uniform(0.0, 2.0 * math.pi, self._grid_size)[self._keep]
        amplitude = self._mean_amplitude
        if self.random_amplitudes:
            amplitude = amplitude * rng.rayleigh(math.sqrt(0.5), self._grid_size)[self._keep]
        return amplitude, phase

    def _coefficients(self, seed) -> np.ndarray:
        amplitude, phase = self._draw(seed)
        return amplitude * np.exp(1j * phase)

    def elevation(self, t):
        """Elevation (m) at time t (s), scalar or array."""
        return self._sum.value(t)

    def rate(self, t):
        """Time derivative of the elevation (m/s), analytic."""
        return self._sum.rate(t)

    def sample(self, dt, n):
        """(elevation, rate) arrays at t = k dt, k = 0..n-1, by inverse FFT."""
        return self._sum.sample(dt, n)

    def sample_many(self, seeds, dt, n):
        """(elevation, rate), each (len(seeds), n): the realizations of IrregularWaves(seed=s)."""
        coefficients = np.stack([self._coefficients(s) for s in check_seeds(seeds)])
        return sample_grid(self._bins, self._dw, coefficients, dt, n, with_rate=True)


class RegularWaves:
    """Regular (Airy) waves eta = H/2 cos(2 pi t / T + phase).

    height m (crest to trough), period s, heading_deg deg, phase rad.
    """

    def __init__(self, height, period, heading_deg=30.0, phase=0.0):
        self.height = check_number("height", height, 0.0)
        self.period = check_number("period", period, 0.0, low_open=True)
        self.heading_deg = check_number("heading_deg", heading_deg, -360.0, 360.0)
        self.phase = check_number("phase", phase)
        self.omega = 2.0 * math.pi / self.period
        self._amp = 0.5 * self.height

    def elevation(self, t):
        """Elevation (m) at time t (s), scalar or array."""
        if np.ndim(t) == 0:
            return self._amp * math.cos(self.omega * float(t) + self.phase)
        return self._amp * np.cos(self.omega * np.asarray(t, dtype=float) + self.phase)

    def rate(self, t):
        """Time derivative of the elevation (m/s)."""
        if np.ndim(t) == 0:
            return -self._amp * self.omega * math.sin(self.omega * float(t) + self.phase)
        return -self._amp * self.omega * np.sin(self.omega * np.asarray(t, dtype=float) + self.phase)

    def sample(self, dt, n):
        """(elevation, rate) arrays at t = k dt, k = 0..n-1."""
        dt, n = check_grid(dt, n)
        t = np.arange(n) * dt
        return self.elevation(t), self.rate(t)

    def sample_many(self, seeds, dt, n):
        """Regular waves are deterministic: every row is the same sample (interface parity)."""
        count = len(check_seeds(seeds))
        value, rate = self.sample(dt, n)
        return np.tile(value, (count, 1)), np.tile(rate, (count, 1))

