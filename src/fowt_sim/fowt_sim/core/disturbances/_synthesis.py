"""Random-phase synthesis shared by the wave and wind generators.

A realization is x(t) = sum_k a_k cos(w_k t + phi_k) with w_k = b_k * dw on an
integer-bin grid, dw = 2 pi / period. Because every component completes a whole
number of cycles in `period`, the direct sum and an inverse FFT describe the same
signal, which is what lets `sample()` (FFT, O(n log n)) equal the per-call
evaluation (direct sum) to round-off.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from fowt_msgs_py.checks import InputError, check_number

# Independent random streams per generator kind, so that waves and wind built with the
# same user seed are not driven by the same phase sequence.
STREAM_WAVES = 0x57415645
STREAM_WIND = 0x57494E44

# Memory bound for temporaries of the batched paths (complex elements, ~16 MB each).
_CHUNK_ELEMENTS = 1 << 20
_CZT_BLOCK = 4096
_FFT_ROWS = 4
_MAX_THREADS = 8
# Checked before np.ndim, which costs microseconds on a plain float.
SCALAR_TYPES = (float, int, np.floating, np.integer)


def rng_for(seed, stream: int) -> np.random.Generator:
    return np.random.default_rng([check_number("seed", seed, 0, integer=True), stream])


def check_seeds(seeds) -> list[int]:
    seeds = list(np.atleast_1d(np.asarray(seeds)).tolist())
    if not seeds:
        raise InputError("seeds must hold at least one seed, got an empty sequence")
    return seeds


def check_grid(dt, n) -> tuple[float, int]:
    return check_number("dt", dt, 0.0, low_open=True), check_number("n", n, 0, integer=True)


def frequency_bins(period: float, w_max: float) -> tuple[np.ndarray, float]:
    """Integer bins 1..K with K dw <= w_max, and dw (rad/s)."""
    dw = 2.0 * math.pi / period
    count = int(math.floor(w_max / dw + 1e-9))
    if count < 1:
        raise InputError(
            f"the frequency cut-off {w_max:g} rad/s is below the grid spacing {dw:g} rad/s "
            "(2 pi / duration): raise the cut-off or the duration"
        )
    return np.arange(1, count + 1, dtype=np.int64), dw


class ComponentSum:
    """Evaluate and sample one realization given its complex coefficients c_k = a_k e^{i phi_k}.

    Per-call evaluation avoids one cos per component: with z = e^{i dw t} and bins written
    k = k0 + m B + r, sum c_k z^k = sum_m z^(k0 + m B) sum_r C[m, r] z^r, two small complex
    exponentials of ~sqrt(K) terms and a matrix-vector product ("baby-step giant-step").
    """

    def __init__(self, bins: np.ndarray, dw: float, coefficients: np.ndarray):
        self.bins = bins
        self.dw = dw
        self.period = 2.0 * math.pi / dw
        self.omega = bins * dw
        self.coefficients = coefficients
        self._k0 = int(bins.min())
        span = int(bins.max()) - self._k0 + 1
        self._b = max(1, math.isqrt(span - 1) + 1)
        rows = -(-span // self._b)
        table = np.zeros((2, rows * self._b), dtype=complex)
        table[0, bins - self._k0] = coefficients
        table[1, bins - self._k0] = 1j * self.omega * coefficients
        self._table = table.reshape(2, rows, self._b)
        self._baby = np.arange(self._b)
        self._giant = self._k0 + self._b * np.arange(rows)

    def value(self, t):
        return self._evaluate(t, 0)

    def rate(self, t):
        return self._evaluate(t, 1)

    def _evaluate(self, t, which: int):
        if isinstance(t, SCALAR_TYPES) or np.ndim(t) == 0:
            # Reducing t by the period is exact (fmod) and keeps the phase accurate at long times.
            i_theta = 1j * (self.dw * math.fmod(float(t), self.period))
            inner = self._table[which] @ np.exp(i_theta * self._baby)
            return float((inner @ np.exp(i_theta * self._giant)).real)
        t = np.asarray(t, dtype=float)
        theta = self.dw * np.fmod(t.ravel(), self.period)
        out = np.empty(theta.size)
        step = max(1, _CHUNK_ELEMENTS // self._table.shape[1])
        for i in range(0, theta.size, step):
            th = theta[i:i + step, None]
            inner = np.exp(1j * th * self._baby) @ self._table[which].T
            out[i:i + step] = np.einsum("nm,nm->n", inner, np.exp(1j * th * self._giant)).real
        return out.reshape(t.shape)

    # -- uniform grid t = j dt: FFT when dt divides the period, chirp-z otherwise --
    def sample(self, dt, n):
        value, rate = sample_grid(self.bins, self.dw, self.coefficients[None, :], dt, n)
        return value[0], rate[0]


def sample_grid(bins, dw, coefficients, dt, n, with_rate=True):
    """Re sum_k c_k e^{i w_k j dt} and (with_rate) its time derivative, for j < n; coefficients (S, K)."""
    dt, n = check_grid(dt, n)
    omega = bins * dw
    parts = [coefficients, coefficients * (1j * omega)] if with_rate else [coefficients]
    stacked = np.concatenate(parts, axis=0)
    period = 2.0 * math.pi / dw
    ratio = period / dt
    n_fft = int(round(ratio))
    # Integer test tolerance: T/dt carries only ~1e-16 relative round-off when it is integral.
    if n_fft >= 1 and abs(ratio - n_fft) <= 1e-9 and n_fft <= max(4 * n, 1 << 16):
        out = _sample_fft(bins, stacked, n_fft, n)
    else:
        out = _sample_czt(omega, bins, stacked, dw * dt, dt, n)
    count = coefficients.shape[0]
    return (out[:count], out[count:]) if with_rate else out


def _sample_fft(bins, coefficients, n_fft, n):
    # Fold every bin (aliased ones too) onto the rfft half-spectrum so irfft returns
    # exactly Re sum c_k e^{2 pi i k j / N}.
    folded = bins % n_fft
    mirrored = folded > n_fft // 2
    target = np.where(mirrored, n_fft - folded, folded)
    values = np.where(mirrored, np.conj(coefficients), coefficients)
    real_bin = (target == 0) | (2 * target == n_fft)
    values = np.where(real_bin, values.real * n_fft, values * (n_fft / 2.0))
    half = n_fft // 2 + 1
    # Few rows per transform keep its work arrays in cache; numpy's FFT releases the GIL,
    # so chunks run on several threads (each writes its own rows).
    rows = max(1, min(_FFT_ROWS, _CHUNK_ELEMENTS // half))
    unique = np.unique(target).size == target.size
    periodic = np.empty((coefficients.shape[0], min(n, n_fft)))

    def chunk(i):
        spectrum = np.zeros((min(rows, coefficients.shape[0] - i), half), dtype=complex)
        if unique:
            spectrum[:, target] = values[i:i + rows]
        else:
            np.add.at(spectrum, (slice(None), target), values[i:i + rows])
        periodic[i:i + rows] = np.fft.irfft(spectrum, n=n_fft, axis=-1)[:, :n]

    starts = range(0, coefficients.shape[0], rows)
    workers = min(len(starts), os.cpu_count() or 1, _MAX_THREADS)
    if workers > 1:
        with ThreadPoolExecutor(workers) as pool:
            list(pool.map(chunk, starts))
    else:
        for i in starts:
            chunk(i)
    if n <= n_fft:
        return periodic
    reps = -(-n // n_fft)
    return np.tile(periodic, (1, reps))[:, :n]


def _sample_czt(omega, bins, coefficients, step_phase, dt, n):
    from scipy.signal import czt  # (half a second of imports every node paid at its start)

    # Blocks keep the Bluestein chirp phases small (accuracy); each block starts from
    # coefficients rotated to its first sample time.
    span = int(bins.max()) + 1
    out = np.empty((coefficients.shape[0], n))
    w = np.exp(1j * step_phase)
    rows = max(1, _CHUNK_ELEMENTS // (span + _CZT_BLOCK))
    for j0 in range(0, n, _CZT_BLOCK):
        m = min(_CZT_BLOCK, n - j0)
        start = np.exp(1j * np.fmod(omega * (j0 * dt), 2.0 * math.pi))
        for i in range(0, coefficients.shape[0], rows):
            block = coefficients[i:i + rows]
            rotated = np.zeros((block.shape[0], span), dtype=complex)
            rotated[:, bins] = block * start
            out[i:i + rows, j0:j0 + m] = czt(rotated, m=m, w=w, a=1.0, axis=-1).real
    return out
