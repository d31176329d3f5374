"""ARX identification of one equation, the paper's method (section 5.3).

Model at the identification step Ts (two poles; two numerator taps per signal = one zero):

    y[k] + a1 y[k-1] + a2 y[k-2] = sum_j (beta1_j u_j[k-1] + beta2_j u_j[k-2])

solved by linear least squares. Decimation: the output is sampled every r-th step and the
inputs are averaged over each Ts interval (the block mean is the value a zero-order hold
over that interval must carry to leave the same state behind, to first order; plain
sampling would put the hold half a step late), after one zero-phase Butterworth low-pass at
0.8 of the new Nyquist frequency applied to output and inputs alike. Discrete -> continuous is
the ZOH inverse: the matrix logarithm of the augmented [[Ad, Bd], [0, I]].

The equations' structure is imposed, not just read off: a signal that has only a b0 term
(wind, say) must enter through the ZOH image of b0/(s^2 - D s - K), which fixes the ratio of
its two taps given the poles, and a b1-only signal (another DoF's velocity) through that of
b1 s/(...). The taps of such signals are therefore regressed as one coefficient times the
ZOH numerator computed from the poles of the previous pass; three to six passes converge.
Signals with both terms keep two free taps, as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import logm
from scipy.signal import butter, sosfiltfilt

from fowt_msgs_py.checks import InputError

from .equations import Signal, discrete_pair


class IdentificationError(InputError):
    """Data or model that cannot give a trustworthy equation; the message names the DoF and why."""


@dataclass
class ArxResult:
    D: float
    K: float
    values: dict[str, float]          # identified continuous coefficients (term name -> value)
    ts: float
    a: tuple[float, float]
    passes: int
    rel_stderr: dict[str, float]      # relative standard error of D, K and each free term
    structure_residual: float         # largest continuous coefficient the structure forbids


def zoh_numerators(D: float, K: float, ts: float) -> tuple[np.ndarray, np.ndarray]:
    """Discrete taps (z^-1, z^-2) of the ZOH images of s/(s^2 - D s - K) and 1/(s^2 - D s - K)."""
    Phi, Psi = discrete_pair(D, K, ts)
    # Input enters s (first state): [1, 0]; outputs q_dot = s (for b1 s/den) and q (for b0/den).
    g = Psi @ np.array([1.0, 0.0])
    # Numerator taps of C adj(zI - Phi) g: z^-1 coefficient C g, z^-2 coefficient C M g.
    M = np.array([[-Phi[1, 1], Phi[0, 1]], [Phi[1, 0], -Phi[0, 0]]])
    c_rate, c_pos = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    n1 = np.array([c_rate @ g, c_rate @ M @ g])
    n0 = np.array([c_pos @ g, c_pos @ M @ g])
    return n1, n0


def continuous_poles(a1: float, a2: float, ts: float, dof: str) -> tuple[float, float]:
    """(D, K) of s^2 - D s - K from the discrete denominator 1 + a1 z^-1 + a2 z^-2."""
    z = np.roots([1.0, a1, a2])
    if np.any(np.abs(z) >= 1.0):
        raise IdentificationError(
            f"{dof}: the ARX model is unstable (discrete poles {np.round(z, 5)}); too little "
            "excitation or a wrong structure")
    if np.any((np.abs(z.imag) < 1e-12) & (z.real <= 0)):
        raise IdentificationError(
            f"{dof}: a discrete pole on the negative real axis ({np.round(z, 5)}) has no continuous "
            f"ZOH image at Ts {ts:g} s; use a smaller --dt-id")
    s = np.log(z.astype(complex)) / ts
    return float((s[0] + s[1]).real), float(-(s[0] * s[1]).real)


def decimate_blocks(y: np.ndarray, U: np.ndarray, r: int) -> tuple[np.ndarray, np.ndarray]:
    """Output sampled every r-th sample, inputs averaged over each r-sample block."""
    nb = len(y) // r
    return y[: nb * r: r], U[: nb * r].reshape(nb, r, U.shape[1]).mean(axis=1)


def arx(y: np.ndarray, U: np.ndarray, signals: tuple[Signal, ...], free: set[str],
        known: dict[str, float], dt: float, ts: float, dof: str, max_passes: int = 12) -> ArxResult:
    """Identify one equation from y (N,) and U (N, m) on the data grid dt (deviations).

    free: term names to identify; known: term name -> fixed value (moved to the left side);
    terms in neither are zero (dropped). Returns continuous coefficients via the ZOH inverse.
    """
    yd, Ud, ts = _decimated(y, U, dt, ts, dof)
    y0, y1, y2 = yd[2:], yd[1:-1], yd[:-2]
    U1, U2 = Ud[1:-1], Ud[:-2]

    a = None
    D = K = None
    for npass in range(max_passes + 1):  # noqa: B007 (reported after the loop)
        extra, labels, lhs = _regressors(signals, free, known, y0, U1, U2,
                                         None if a is None else zoh_numerators(D, K, ts))
        Phi = np.column_stack([-y1, -y2] + extra)
        theta, *_ = np.linalg.lstsq(Phi, lhs, rcond=None)
        a_new = (theta[0], theta[1])
        D_new, K_new = continuous_poles(*a_new, ts, dof)
        converged = a is not None and abs(D_new - D) < 1e-9 * (1 + abs(D)) and \
            abs(K_new - K) < 1e-9 * (1 + abs(K))
        a, D, K = a_new, D_new, K_new
        if converged:
            break

    resid = lhs - Phi @ theta
    sigma2 = resid @ resid / max(1, len(resid) - len(theta))
    try:
        cov = sigma2 * np.linalg.inv(Phi.T @ Phi)
    except np.linalg.LinAlgError:
        raise IdentificationError(f"{dof}: the regressors are linearly dependent (a signal repeats "
                                  "another, or is not excited)") from None

    taps = _taps(signals, free, known, labels, theta[2:], zoh_numerators(D, K, ts))
    Dc, Kc, c1, c0 = _zoh_inverse(a, taps, ts, dof)
    values, structure = {}, 0.0
    for j, sig in enumerate(signals):
        if sig.b1 in free:
            values[sig.b1] = float(c1[j])
        if sig.b0 in free:
            values[sig.b0] = float(c0[j])
        if any(t in free for t in sig.terms):
            if sig.b1 is None:
                structure = max(structure, abs(c1[j]))
            if sig.b0 is None:
                structure = max(structure, abs(c0[j]))

    rel = _relative_errors(theta, cov, labels, signals, values, ts, D, K, dof)
    return ArxResult(Dc, Kc, values, ts, (float(a[0]), float(a[1])), npass, rel, float(structure))


def _decimated(y, U, dt: float, ts: float, dof: str):
    """(output, inputs, Ts) on the identification grid: Ts a whole number of data steps."""
    r = max(1, int(round(ts / dt)))
    ts = r * dt
    if r > 1:
        # Anti-alias: one zero-phase low-pass on output and inputs alike (an LTI filter on
        # both sides leaves the equation's relation intact) before decimating.
        sos = butter(4, 0.8 / r, output="sos")
        y = sosfiltfilt(sos, y)
        U = sosfiltfilt(sos, U, axis=0)
    yd, Ud = decimate_blocks(y, U, r)
    if len(yd) < 30:
        raise IdentificationError(f"{dof}: only {len(yd)} samples at Ts {ts:g} s in the training window")
    return yd, Ud, ts


def _regressors(signals, free, known, y0, U1, U2, numerators):
    """The input columns of one least-squares pass, their labels, and the left side.

    numerators None: the first pass, the paper's plain ARX with two free taps for every
    free signal (known terms ride along as free taps, only to get the first poles). Then the
    ZOH numerators of the previous poles impose the structure (module docstring)."""
    cols, labels, lhs = [], [], y0.copy()
    for j, sig in enumerate(signals):
        if numerators is None:
            if any(t in free or known.get(t, 0.0) != 0.0 for t in sig.terms):
                cols += [U1[:, j], U2[:, j]]
                labels += [(j, "tap1"), (j, "tap2")]
            continue
        both_free = sig.b1 in free and sig.b0 in free
        if both_free:
            cols += [U1[:, j], U2[:, j]]
            labels += [(j, "tap1"), (j, "tap2")]
            continue
        for term, num in zip((sig.b1, sig.b0), numerators):
            if not term:
                continue
            reg = num[0] * U1[:, j] + num[1] * U2[:, j]
            if term in free:
                cols.append(reg)
                labels.append((j, term))
            elif term in known:
                lhs -= known[term] * reg
    return cols, labels, lhs


def _taps(signals, free, known, labels, theta, numerators) -> np.ndarray:
    """Discrete taps (z^-1, z^-2) of every signal from the regression and the known terms."""
    n1, n0 = numerators
    taps = np.zeros((len(signals), 2))
    for (j, label), value in zip(labels, theta):
        if label == "tap1":
            taps[j, 0] += value
        elif label == "tap2":
            taps[j, 1] += value
        else:
            taps[j] += value * (n1 if label == signals[j].b1 else n0)
    for j, sig in enumerate(signals):
        for term, num in ((sig.b1, n1), (sig.b0, n0)):
            if term in known and term not in free:
                taps[j] += known[term] * num
    return taps


def _zoh_inverse(a, taps: np.ndarray, ts: float, dof: str):
    """(D, K, c1, c0): the continuous equation s^2 - D s - K with numerators c1 s + c0 per
    signal, by the matrix logarithm of the augmented discrete system."""
    Ad = np.array([[-a[0], 1.0], [-a[1], 0.0]])
    m = len(taps)
    aug = np.eye(2 + m)
    aug[:2, :2], aug[:2, 2:] = Ad, taps.T
    L = logm(aug)
    if np.max(np.abs(L.imag)) > 1e-8 * max(1.0, np.max(np.abs(L.real))):
        raise IdentificationError(f"{dof}: the ZOH inverse has no real logarithm at Ts {ts:g} s")
    L = L.real / ts
    Ac, Bc = L[:2, :2], L[:2, 2:]
    # Transfer function [1 0](sI - Ac)^-1 Bc: numerator c1 s + c0.
    c1 = Bc[0]
    c0 = -Ac[1, 1] * Bc[0] + Ac[0, 1] * Bc[1]
    return float(np.trace(Ac)), float(-np.linalg.det(Ac)), c1, c0


def _relative_errors(theta, cov, labels, signals, values, ts, D, K, dof) -> dict[str, float]:
    """Relative standard errors of D and K (delta method on a1, a2) and of the free terms."""
    out = {}
    eps = 1e-7
    base = np.array([D, K])
    J = np.zeros((2, 2))
    for i in range(2):
        a = np.array(theta[:2], dtype=float)
        a[i] += eps
        try:
            J[:, i] = (np.array(continuous_poles(a[0], a[1], ts, dof)) - base) / eps
        except IdentificationError:
            J[:, i] = np.inf
    cov_dk = J @ cov[:2, :2] @ J.T
    for k, name in enumerate(("D", "K")):
        out[name] = float(np.sqrt(max(cov_dk[k, k], 0.0)) / max(abs(base[k]), 1e-12))
    for i, (_, label) in enumerate(labels):
        if label in values:
            out[label] = float(np.sqrt(max(cov[2 + i, 2 + i], 0.0)) / max(abs(theta[2 + i]), 1e-12))
    return out
