"""Effective waves, Eq. (25): the elevation each DoF feels, projected by the heading
and (optionally, beyond the paper) delayed by a per-DoF wave lag.

The lag is a causal delay line with linear interpolation between samples, so it
runs the same way in the batch simulator and in the plant's step loop.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from .schema import DOFS, WAVE_PROJECTION


def projection_factors(heading_deg: float) -> dict[str, float]:
    g = math.radians(heading_deg)
    value = {"cos": math.cos(g), "sin": math.sin(g), "one": 1.0}
    return {dof: value[WAVE_PROJECTION[dof]] for dof in DOFS}


def projection_matrix(heading_deg) -> np.ndarray:
    """(N, 7) factors for an array of headings (or a scalar -> shape (7,))."""
    g = np.radians(np.asarray(heading_deg, dtype=float))
    cols = {"cos": np.cos(g), "sin": np.sin(g), "one": np.ones_like(g)}
    return np.stack([cols[WAVE_PROJECTION[dof]] for dof in DOFS], axis=-1)


def delay(signal: np.ndarray, lag_s: float, dt: float) -> np.ndarray:
    """signal(t - lag) on the same grid; before the first sample the first value is held."""
    if lag_s == 0.0:
        return signal
    n = len(signal)
    t = np.arange(n) * dt - lag_s
    return np.interp(t, np.arange(n) * dt, signal, left=signal[0])


def effective_waves(zeta: np.ndarray, heading_deg, lags: dict[str, float], dt: float) -> np.ndarray:
    """(N, 7) effective wave elevation of every DoF from the raw elevation series (m)."""
    proj = np.broadcast_to(projection_matrix(heading_deg), (len(zeta), len(DOFS)))
    out = np.empty((len(zeta), len(DOFS)))
    for i, dof in enumerate(DOFS):
        out[:, i] = delay(zeta * proj[:, i], lags[dof], dt)
    return out


class WaveDelayLine:
    """Streaming twin of effective_waves(): push one raw sample per step, get the 7 values."""

    def __init__(self, lags: dict[str, float], dt: float):
        self.dt = dt
        self.lags = [lags[dof] for dof in DOFS]
        self.active = any(lag > 0 for lag in self.lags)
        depth = int(math.ceil(max(self.lags) / dt)) + 2 if self.active else 1
        self._history: deque = deque(maxlen=depth)
        self._heading = None

    def push(self, zeta: float, heading_deg: float) -> np.ndarray:
        if self._heading is None or abs(heading_deg - self._heading) > 1e-9:   # rare: keep the factors
            self._heading, self._factors = heading_deg, projection_matrix(heading_deg)
        projected = self._factors * zeta
        if not self.active:
            return projected
        if not self._history:
            self._history.extend([projected] * self._history.maxlen)
        self._history.append(projected)
        newest = len(self._history) - 1
        out = np.empty(len(DOFS))
        for i, lag in enumerate(self.lags):
            steps = lag / self.dt
            k = int(math.floor(steps))
            frac = steps - k
            a = self._history[newest - k][i]
            b = self._history[newest - k - 1][i] if frac > 0 else a
            out[i] = a + frac * (b - a)
        return out
