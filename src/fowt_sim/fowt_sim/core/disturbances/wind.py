"""Hub-height wind speed: mean, steps (the paper's Fig. 4) and Kaimal turbulence (IEC 61400-1 ed. 3).

Units: wind speed m/s, time s, frequency Hz, spectrum (m/s)^2/Hz, length m.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

from fowt_msgs_py.checks import InputError, check_number, check_numbers

from ._synthesis import (
    SCALAR_TYPES,
    STREAM_WIND,
    ComponentSum,
    check_grid,
    check_seeds,
    frequency_bins,
    rng_for,
    sample_grid,
)

_TURBULENCE_CHOICES = 'None, "A", "B", "C" or an Iref in (0, 1)'
# IEC 61400-1 ed. 3 turbulence categories: reference turbulence intensity at 15 m/s.
TURBULENCE_CLASSES = {"A": 0.16, "B": 0.14, "C": 0.12}
# Longitudinal integral scale L = 8.1 Lambda, Lambda = 42 m for hub heights above 60 m.
KAIMAL_LENGTH_SCALE = 8.1 * 42.0


def reference_intensity(turbulence) -> float:
    """Iref from a class letter "A"/"B"/"C" or a number in (0, 1)."""
    if isinstance(turbulence, str):
        key = turbulence.strip().upper()
        if key not in TURBULENCE_CLASSES:
            raise InputError(f"turbulence must be {_TURBULENCE_CHOICES}, got {turbulence!r}")
        return TURBULENCE_CLASSES[key]
    if isinstance(turbulence, bool) or not isinstance(turbulence, Real):
        raise InputError(f"turbulence must be {_TURBULENCE_CHOICES}, got {turbulence!r}")
    return check_number("turbulence", turbulence, 0.0, 1.0, low_open=True, high_open=True)


def iec_turbulence_sigma(mean_speed, turbulence) -> float:
    """Longitudinal standard deviation sigma = Iref (0.75 V + 5.6) (m/s), IEC normal turbulence model."""
    mean_speed = check_number("mean_speed", mean_speed, 0.0)
    return reference_intensity(turbulence) * (0.75 * mean_speed + 5.6)


def kaimal_spectrum(f, mean_speed, sigma, length_scale=KAIMAL_LENGTH_SCALE):
    """One-sided Kaimal spectrum S(f) = 4 sigma^2 (L/V) / (1 + 6 f L/V)^(5/3) in (m/s)^2/Hz.

    Its integral over f is sigma^2."""
    mean_speed = check_number("mean_speed", mean_speed, 0.0, low_open=True)
    sigma = check_number("sigma", sigma, 0.0)
    length_scale = check_number("length_scale", length_scale, 0.0, low_open=True)
    f = check_numbers("f", np.asarray(f, dtype=float), 0.0, unit="Hz")
    tau = length_scale / mean_speed
    s = 4.0 * sigma**2 * tau / (1.0 + 6.0 * f * tau) ** (5.0 / 3.0)
    return float(s) if s.ndim == 0 else s


class HubWind:
    """Wind speed at hub height (m/s): mean + steps + optional Kaimal turbulence.

    steps: ((t_i, delta_i), ...) adds delta_i m/s from t_i s on (included at t = t_i);
    ramp_time > 0 s spreads each step linearly over that time instead of a plain step.
    turbulence: None, an IEC class "A"/"B"/"C", or Iref; sigma from the mean speed.
    The turbulence is a sum of random-phase Kaimal components (seeded, own random stream,
    so waves and wind with the same seed are independent) on f_k = k / duration up to
    f_max Hz; it repeats after `duration` s. The cut-off and the lowest bin leave out a
    few percent of sigma^2 (about 5% with the defaults at 14 m/s); scale_to_sigma=True
    rescales the components so the realization's variance is exactly sigma^2.
    """

    def __init__(self, mean=14.0, steps=(), turbulence=None, seed=0, duration=3600.0, ramp_time=0.0,
                 f_max=1.0, length_scale=KAIMAL_LENGTH_SCALE, scale_to_sigma=False):
        self.mean = check_number("mean", mean, 0.0, 100.0)
        self.steps = _check_steps(steps)
        self.ramp_time = check_number("ramp_time", ramp_time, 0.0)
        self.duration = check_number("duration", duration, 1.0, 1e7)
        self.f_max = check_number("f_max", f_max, 0.0, 1e3, low_open=True)
        self.length_scale = check_number("length_scale", length_scale, 0.0, low_open=True)
        self.seed = seed
        rng_for(seed, STREAM_WIND)
        self.turbulence = turbulence
        self.sigma = 0.0 if turbulence is None else iec_turbulence_sigma(self.mean, turbulence)
        self._turb = None
        if self.sigma > 0.0:
            if self.mean == 0.0:
                raise InputError("mean must be > 0 m/s when turbulence is set (Kaimal scales with L/V)")
            bins, dw = frequency_bins(self.duration, 2.0 * math.pi * self.f_max)
            df = dw / (2.0 * math.pi)
            density = kaimal_spectrum(bins * df, self.mean, self.sigma, self.length_scale)
            amplitude = np.sqrt(2.0 * density * df)
            if scale_to_sigma:
                amplitude *= self.sigma / math.sqrt(np.sum(amplitude**2) / 2.0)
            self._bins, self._dw, self._amplitude = bins, dw, amplitude
            self._turb = ComponentSum(bins, dw, self._coefficients(seed))

    def _coefficients(self, seed):
        phase = rng_for(seed, STREAM_WIND).uniform(0.0, 2.0 * math.pi, self._amplitude.size)
        return self._amplitude * np.exp(1j * phase)

    def spectrum(self, f):
        """The target Kaimal spectrum ((m/s)^2/Hz); zero without turbulence."""
        if self._turb is None:
            return np.zeros_like(np.asarray(f, dtype=float))
        return kaimal_spectrum(f, self.mean, self.sigma, self.length_scale)

    def steps_at(self, t):
        """Sum of the steps active at t (m/s)."""
        if isinstance(t, SCALAR_TYPES) or np.ndim(t) == 0:
            t = float(t)
            if self.ramp_time > 0.0:
                return sum(d * min(1.0, max(0.0, (t - ts) / self.ramp_time)) for ts, d in self.steps)
            return sum(d for ts, d in self.steps if t >= ts)
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape)
        for ts, d in self.steps:
            if self.ramp_time > 0.0:
                out += d * np.clip((t - ts) / self.ramp_time, 0.0, 1.0)
            else:
                out += np.where(t >= ts, d, 0.0)
        return out

    def turbulence_at(self, t):
        """Turbulent fluctuation (m/s) at t."""
        if self._turb is None:
            return 0.0 if isinstance(t, SCALAR_TYPES) or np.ndim(t) == 0 else np.zeros(np.shape(t))
        return self._turb.value(t)

    def speed(self, t):
        """Hub-height wind speed (m/s) at time t (s), scalar or array."""
        return self.mean + self.steps_at(t) + self.turbulence_at(t)

    def sample(self, dt, n):
        """Wind speed at t = k dt, k = 0..n-1 (turbulence by inverse FFT)."""
        return self.sample_many([self.seed], dt, n)[0]

    def sample_many(self, seeds, dt, n):
        """(len(seeds), n) wind speeds: the realizations of HubWind(seed=s), same mean and steps."""
        seeds = check_seeds(seeds)
        if self._turb is None:
            dt, n = check_grid(dt, n)
            t = np.arange(n) * dt
            return np.tile(self.mean + self.steps_at(t), (len(seeds), 1))
        coefficients = np.stack([self._coefficients(s) for s in seeds])
        value = sample_grid(self._bins, self._dw, coefficients, dt, n, with_rate=False)
        t = np.arange(value.shape[1]) * float(dt)
        return value + (self.mean + self.steps_at(t))


def _check_steps(steps) -> tuple[tuple[float, float], ...]:
    out = []
    for i, step in enumerate(steps):
        try:
            ts, delta = step
        except (TypeError, ValueError):
            raise InputError(f"steps[{i}] must be a (time s, delta m/s) pair, got {step!r}") from None
        out.append((check_number(f"steps[{i}] time", ts, 0.0), check_number(f"steps[{i}] delta", delta)))
    return tuple(out)

