"""Identification excitation (the paper's Fig. 4): chirp segments on an actuator set point.

value(t) = nominal + A_k env_k(tau) sin(2 pi phase_k(tau)) in segment k, tau the time since
the segment began, phase_k the linear or logarithmic sweep of scipy.signal.chirp, env_k a
linear ramp-in and ramp-out of ramp_time s (smooth start, and no jumps between segments of
different amplitude). Before start_time and after the last segment the value is nominal.

The defaults of the factories reproduce the OpenFAST reference run
(reference/openfast_itibarge): one 1200 s linear sweep 0.01 -> 0.25 Hz, 20 s ramp-in,
pitch 8 deg +/- 1 deg from t = 60 s, torque 43.09 kN*m +/- 2 kN*m from t = 23 s.
"""

from __future__ import annotations

import math

import numpy as np

from fowt_msgs_py.checks import InputError, check_number

from ._synthesis import SCALAR_TYPES, check_grid, rng_for

SWEEPS = {"linear": "linear", "log": "logarithmic"}
_STREAM_CHIRP = 0x43484952


class ChirpSegments:
    """Chirp segments around `nominal`, in the actuator's unit (deg for blade pitch, kN*m for torque).

    amplitudes: one amplitude per segment (>= 0); f_start, f_end: sweep band (Hz, > 0,
    f_start < f_end gives up-sweeps); segment_duration s; sweep "linear" or "log";
    start_time s; ramp_time s (<= half a segment). seed=None keeps the segments as given;
    an integer seed varies them reproducibly: each segment's amplitude becomes
    U(0.25, 1) x its given amplitude and its sweep direction is drawn (up or down).
    """

    def __init__(self, nominal, amplitudes=(1.0,), f_start=0.01, f_end=0.25, segment_duration=1200.0,
                 sweep="linear", start_time=0.0, ramp_time=20.0, seed=None):
        self.nominal = check_number("nominal", nominal)
        amplitudes = tuple(np.atleast_1d(np.asarray(amplitudes, dtype=float)).tolist())
        if not amplitudes:
            raise InputError("amplitudes must hold at least one segment amplitude")
        for i, a in enumerate(amplitudes):
            check_number(f"amplitudes[{i}]", a, 0.0)
        self.f_start = check_number("f_start", f_start, 0.0, 1e3, low_open=True)
        self.f_end = check_number("f_end", f_end, 0.0, 1e3, low_open=True)
        if self.f_start == self.f_end:
            raise InputError(f"f_end must differ from f_start ({self.f_start:g} Hz) for a sweep")
        if sweep not in SWEEPS:
            raise InputError(f"sweep must be one of {sorted(SWEEPS)}, got {sweep!r}")
        self.sweep = sweep
        self.segment_duration = check_number("segment_duration", segment_duration, 0.0, low_open=True)
        self.start_time = check_number("start_time", start_time, 0.0)
        self.ramp_time = check_number("ramp_time", ramp_time, 0.0, self.segment_duration / 2.0)
        self.seed = seed

        bands = [(self.f_start, self.f_end)] * len(amplitudes)
        if seed is not None:
            rng = rng_for(seed, _STREAM_CHIRP)
            amplitudes = tuple(a * rng.uniform(0.25, 1.0) for a in amplitudes)
            bands = [b if rng.random() < 0.5 else b[::-1] for b in bands]
        self.amplitudes = amplitudes
        self.bands = tuple(bands)
        self.end_time = self.start_time + len(amplitudes) * self.segment_duration

    def _segment(self, k, tau):
        f0, f1 = self.bands[k]
        from scipy.signal import chirp  # (0.4 s of imports that every node would pay, for a chirp)

        carrier = chirp(tau, f0, self.segment_duration, f1, method=SWEEPS[self.sweep], phi=-90.0)
        if self.ramp_time > 0.0:
            envelope = np.minimum(1.0, np.minimum(tau, self.segment_duration - tau) / self.ramp_time)
            carrier = carrier * envelope
        return self.amplitudes[k] * carrier

    def value(self, t):
        """Set point at time t (s), scalar or array."""
        if isinstance(t, SCALAR_TYPES) or np.ndim(t) == 0:
            t = float(t)
            k = math.floor((t - self.start_time) / self.segment_duration)
            if t < self.start_time or k >= len(self.amplitudes):
                return self.nominal
            return self.nominal + float(self._segment(k, t - self.start_time - k * self.segment_duration))
        t = np.asarray(t, dtype=float)
        out = np.full(t.shape, self.nominal)
        index = np.floor((t - self.start_time) / self.segment_duration)
        for k in range(len(self.amplitudes)):
            inside = index == k
            if inside.any():
                out[inside] += self._segment(k, t[inside] - self.start_time - k * self.segment_duration)
        return out

    def sample(self, dt, n):
        """Set point at t = k dt, k = 0..n-1."""
        dt, n = check_grid(dt, n)
        return self.value(np.arange(n) * dt)


def blade_pitch_chirp(nominal=8.0, amplitudes=(1.0,), f_start=0.01, f_end=0.25, segment_duration=1200.0,
                      start_time=60.0, ramp_time=20.0, **kwargs) -> ChirpSegments:
    """Collective blade-pitch excitation (deg); defaults as in the OpenFAST reference run."""
    return ChirpSegments(nominal, amplitudes, f_start, f_end, segment_duration,
                         start_time=start_time, ramp_time=ramp_time, **kwargs)


def generator_torque_chirp(nominal=43.09355, amplitudes=(2.0,), f_start=0.01, f_end=0.25,
                           segment_duration=1200.0, start_time=23.0, ramp_time=20.0,
                           **kwargs) -> ChirpSegments:
    """Generator torque excitation (kN*m); defaults as in the OpenFAST reference run
    (43093.55 N*m in its ServoDyn file)."""
    return ChirpSegments(nominal, amplitudes, f_start, f_end, segment_duration,
                         start_time=start_time, ramp_time=ramp_time, **kwargs)
