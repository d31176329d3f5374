"""Effective waves, Eq. (25): the elevation each DoF feels, projected by the heading and
(optionally, beyond the paper) shaped per DoF by a wave lag and a wave window.

The window is the mean of the elevation over the last `window` seconds: a hull long
against short waves feels their average, not the elevation at one point (measured on
OpenFAST's ITI barge: heave's validation fit 80 % -> 87 % with a 5 s window). The lag then
delays that mean. Both are causal and run the same way in the batch simulator and in the
plant's step loop: a delay line with linear interpolation between samples, the window as
the difference of the delayed running integral (trapezoids) of the elevation.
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


def shaped(signal: np.ndarray, lag_s: float, window_s: float, dt: float) -> np.ndarray:
    """The mean of signal over [t - lag - window, t - lag] (window 0: signal(t - lag)).

    The running integral is of signal - signal[0], so holding the first value before the
    start (as delay() does) is an integral held at 0 there."""
    if window_s == 0.0:
        return delay(signal, lag_s, dt)
    x0 = signal[0]
    area = np.concatenate([[0.0], np.cumsum(0.5 * dt * ((signal[1:] - x0) + (signal[:-1] - x0)))])
    return x0 + (delay(area, lag_s, dt) - delay(area, lag_s + window_s, dt)) / window_s


def wave_transfer(s: np.ndarray, lag_s: float, window_s: float) -> np.ndarray:
    """shaped()'s transfer function at complex frequencies s: e^{-s lag} (1 - e^{-s w}) / (s w)."""
    s = np.asarray(s, dtype=complex)
    if window_s == 0.0:
        return np.exp(-s * lag_s)
    sw = s * window_s
    small = np.abs(sw) < 1e-8
    mean = np.where(small, 1.0, (1.0 - np.exp(-sw)) / np.where(small, 1.0, sw))
    return np.exp(-s * lag_s) * mean


def effective_waves(zeta: np.ndarray, heading_deg, lags: dict[str, float], dt: float,
                    windows: dict[str, float] | None = None) -> np.ndarray:
    """(N, 7) effective wave elevation of every DoF from the raw elevation series (m)."""
    proj = np.broadcast_to(projection_matrix(heading_deg), (len(zeta), len(DOFS)))
    out = np.empty((len(zeta), len(DOFS)))
    for i, dof in enumerate(DOFS):
        out[:, i] = shaped(zeta * proj[:, i], lags[dof], (windows or {}).get(dof, 0.0), dt)
    return out


class WaveDelayLine:
    """Streaming twin of effective_waves(): push one raw sample per step, get the 7 values."""

    def __init__(self, lags: dict[str, float], dt: float, windows: dict[str, float] | None = None):
        self.dt = dt
        self.lags = [lags[dof] for dof in DOFS]
        self.windows = [(windows or {}).get(dof, 0.0) for dof in DOFS]
        self.windowed = any(w > 0 for w in self.windows)     # (else no running integral)
        self.active = any(lag > 0 for lag in self.lags) or self.windowed
        reach = max(lag + w for lag, w in zip(self.lags, self.windows))
        depth = int(math.ceil(reach / dt)) + 2 if self.active else 1
        self._values: deque = deque(maxlen=depth)
        self._areas: deque = deque(maxlen=depth)
        self._heading = None

    def push(self, zeta: float, heading_deg: float) -> np.ndarray:
        if self._heading is None or abs(heading_deg - self._heading) > 1e-9:   # rare: keep the factors
            self._heading, self._factors = heading_deg, projection_matrix(heading_deg)
        projected = self._factors * zeta
        if not self.active:
            return projected
        if not self._values:
            self._first = projected
            self._values.extend([projected] * self._values.maxlen)
            self._areas.extend([np.zeros(len(DOFS))] * self._areas.maxlen)
        if self.windowed:
            previous = self._values[-1]
            self._areas.append(self._areas[-1]
                               + 0.5 * self.dt * ((projected - self._first) + (previous - self._first)))
        self._values.append(projected)
        out = np.empty(len(DOFS))
        for i, (lag, window) in enumerate(zip(self.lags, self.windows)):
            if window == 0.0:
                out[i] = self._at(self._values, i, lag)
            else:
                out[i] = self._first[i] + (self._at(self._areas, i, lag)
                                           - self._at(self._areas, i, lag + window)) / window
        return out

    def _at(self, history: deque, i: int, lag: float) -> float:
        """Component i of the history `lag` seconds ago, linear between samples."""
        steps = lag / self.dt
        k = int(math.floor(steps))
        frac = steps - k
        newest = len(history) - 1
        a = history[newest - k][i]
        b = history[newest - k - 1][i] if frac > 0 else a
        return a + frac * (b - a)
