"""Co-design sweep (beyond the paper): the pitch PD gains (kp, kd) crossed with chosen model
coefficients (e.g. the gyroscopic coupling G_psi_phidot, a stiffness K_phi) and the generator
rotation sense, ranked by the propagated wave energy index of Fig. 12 and by actuator use.

Why it is fast and still exact. The loop closes one input (blade pitch) on two outputs
(pitch, pitch rate), beta = -(kp pitch + kd pitch_rate). For every model variant the four
open-loop responses H_pw, H_rw (pitch, pitch rate <- wave) and H_pb, H_rb (<- blade pitch)
are taken once from `LinearModel.frequency_response` on the same grid as `pitch_loop`
(the full 14-state model, Eq. 25 projection, wave lag and window included). The closed loop is then

    H_cl = (Y0 + kp Y1 + kd Y2) / (1 + kp H_pb + kd H_rb)

(pitch: Y0 = H_pw, Y1 = 0, Y2 = H_pw H_rb - H_pb H_rw; the same form holds for the blade
pitch signal and for yaw), so |numerator|^2 and |denominator|^2 are quadratic forms in
(kp, kd): a (designs x 6) @ (6 x frequencies) product per quantity. The integrals are the
trapezoid rule of `frequency.energy_index` written as a weight vector. Stability is checked
on the closed-loop state matrix of every design (batched eigen-decomposition), which also
gives the closed-loop pitch mode.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import trapezoid  # np.trapezoid needs NumPy >= 2

from fowt_msgs_py.checks import InputError, check_numbers
from fowt_sim.core.model import build_model, input_index, output_index
from fowt_sim.core.params import ModelParams, ParameterError
from fowt_sim.core.schema import DOFS

from ..frequency import OMEGA, gaussian_exceedance, sea_spectrum
from ..laws import PAPER_GAIN

SENSE_KEY = "generator_counter_rotating"


def parse_grid(text: str) -> np.ndarray:
    """'a:b:n' -> n values from a to b (inclusive); 'a,b,c' -> those values; 'a' -> [a]."""
    try:
        if ":" in text:
            a, b, n = text.split(":")
            n = int(n)
            if n < 1:
                raise ValueError
            return np.linspace(float(a), float(b), n)
        values = np.array([float(v) for v in text.split(",")])
    except ValueError:
        raise InputError(f"grid {text!r}: use start:stop:count or a comma list of numbers") from None
    return check_numbers(f"grid {text!r}", values)


def trapezoid_weights(x: np.ndarray) -> np.ndarray:
    """w with w @ y == trapezoid(y, x)."""
    dx = np.diff(x)
    w = np.zeros_like(x)
    w[:-1] += dx / 2
    w[1:] += dx / 2
    return w


def _quad_basis(y0, y1, y2) -> np.ndarray:
    """Rows of |y0 + a y1 + b y2|^2 = c(a, b) @ basis (see _quad_coef)."""
    return np.stack([np.abs(y0) ** 2, np.abs(y1) ** 2, np.abs(y2) ** 2, (y0 * y1.conj()).real,
                     (y0 * y2.conj()).real, (y1 * y2.conj()).real])


def _quad_coef(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.stack([np.ones_like(a), a * a, b * b, 2 * a, 2 * b, 2 * a * b], axis=1)


@dataclass
class _Variant:
    values: dict          # coefficient name -> value, plus SENSE_KEY
    A: np.ndarray
    b: np.ndarray         # blade-pitch column of B
    c_p: np.ndarray       # C rows of pitch, pitch rate
    c_r: np.ndarray
    d_p: float            # D entries pitch, pitch rate <- blade pitch
    d_r: float
    basis: dict           # name -> (6, n_omega)
    moments: np.ndarray   # (n_omega, 18): basis rows of pitch, beta, yaw times S dw
    num_pitch0: np.ndarray  # pitch numerator = num_pitch0 + kd * num_pitch2
    num_pitch2: np.ndarray
    open_energy: float
    open_std: float
    open_std_yaw: float


def _variant(params: ModelParams, values: dict, omega, S, Sw, heading) -> _Variant:
    p = params.with_coefficients(**{k: v for k, v in values.items() if k != SENSE_KEY})
    if values.get(SENSE_KEY) is not None:
        p.gyroscopic[SENSE_KEY] = bool(values[SENSE_KEY])
    m = build_model(p)

    def H(out, inp):
        return m.frequency_response(omega, out, inp, heading)

    Hpw, Hrw, Hyw = H("pitch", "wave"), H("pitch_rate", "wave"), H("yaw", "wave")
    Hpb, Hrb, Hyb = H("pitch", "blade_pitch"), H("pitch_rate", "blade_pitch"), H("yaw", "blade_pitch")
    zero = np.zeros_like(Hpw)
    basis = {
        "den": _quad_basis(np.ones_like(Hpw), Hpb, Hrb),
        "pitch": _quad_basis(Hpw, Hpw * Hpb - Hpb * Hpw, Hpw * Hrb - Hpb * Hrw),
        "beta": _quad_basis(zero, -Hpw, -Hrw),
        "yaw": _quad_basis(Hyw, Hyw * Hpb - Hyb * Hpw, Hyw * Hrb - Hyb * Hrw),
    }
    ib, ip, ir = input_index("blade_pitch"), output_index("pitch"), output_index("pitch_rate")
    moments = np.ascontiguousarray(np.vstack([basis["pitch"], basis["beta"], basis["yaw"]]).T * Sw[:, None])
    return _Variant(values, m.A, m.B[:, ib], m.C[ip], m.C[ir], m.D[ip, ib], m.D[ir, ib], basis,
                    moments, Hpw, Hpw * Hrb - Hpb * Hrw,
                    open_energy=float(trapezoid(S * np.abs(Hpw), omega)),
                    open_std=float(np.sqrt(trapezoid(S * np.abs(Hpw) ** 2, omega))),
                    open_std_yaw=float(np.sqrt(trapezoid(S * np.abs(Hyw) ** 2, omega))))


def _closed_pitch_modes(v: _Variant, kp, kd):
    """Batched closed-loop eigenvalues: (max real part, pitch damping, pitch wn) per design."""
    c = -(kp[:, None] * v.c_p + kd[:, None] * v.c_r)             # f @ C
    fd = -(kp * v.d_p + kd * v.d_r)                              # f @ d
    A = v.A[None] + v.b[None, :, None] * (c / (1.0 - fd)[:, None])[:, None, :]
    vals, vecs = np.linalg.eig(A)
    weight = np.abs(vecs[:, 0::2, :]) + np.abs(vecs[:, 1::2, :])  # (n, dof, mode)
    is_pitch = np.argmax(weight, axis=1) == DOFS.index("pitch")
    osc = is_pitch & (vals.imag > 1e-9)
    # dof_mode's choice: the oscillatory pitch mode with the smallest zeta*wn = -real part.
    pool = np.where(osc.any(axis=1)[:, None], osc, is_pitch & (vals.imag > -1e-12))
    key = np.where(pool, vals.real, -np.inf)
    pick = vals[np.arange(len(kp)), np.argmax(key, axis=1)]
    wn = np.abs(pick)
    return vals.real.max(axis=1), np.where(wn > 0, -pick.real / np.where(wn > 0, wn, 1), 1.0), wn


def _batches(n_kp: int, n_kd: int, chunk: int):
    """Groups of (i_kd, kp_lo, kp_hi) segments of about `chunk` designs, kd constant per segment."""
    batch, rows = [], 0
    for i_kd in range(n_kd):
        for lo in range(0, n_kp, chunk):
            hi = min(n_kp, lo + chunk)
            batch.append((i_kd, lo, hi))
            rows += hi - lo
            if rows >= chunk:
                yield batch
                batch, rows = [], 0
    if batch:
        yield batch


def _evaluate(v: _Variant, kp, kd, segments, Sw, cols: dict, idx: np.ndarray) -> None:
    """Figures of merit of one batch of designs of one variant, written to cols[idx].

    The cost is a few passes over designs x frequencies, so the work is arranged for memory
    traffic: |den|^2 by one matrix product and one reciprocal; every variance (pitch, blade
    pitch, yaw) is a quadratic form in (kp, kd) of integrals of inv = 1/|den|^2, so one
    product inv @ M gives them all; the energy index needs |H| itself: sqrt(inv) times
    |numerator| * S dw, and the pitch numerator depends on kd only (Y1 = 0), hence one
    matrix-vector product per kd segment.
    """
    a = np.concatenate([kp[lo:hi] for _, lo, hi in segments])
    b = np.concatenate([np.full(hi - lo, kd[i]) for i, lo, hi in segments])
    q = _quad_coef(a, b)
    inv = q @ v.basis["den"]
    np.reciprocal(inv, out=inv)
    V = inv @ v.moments                                    # (n, 18): integrals of inv * basis * S
    var_pitch = np.einsum("ij,ij->i", q, V[:, 0:6])
    var_beta = np.einsum("ij,ij->i", q, V[:, 6:12])
    var_yaw = np.einsum("ij,ij->i", q, V[:, 12:18])
    np.sqrt(inv, out=inv)                                  # 1 / |den|
    energy = np.empty(len(a))
    r = 0
    for i, lo, hi in segments:
        n = hi - lo
        weight = np.abs(v.num_pitch0 + kd[i] * v.num_pitch2) * Sw
        energy[r:r + n] = inv[r:r + n] @ weight
        r += n
    std, beta_std, yaw_std = np.sqrt(var_pitch), np.sqrt(var_beta), np.sqrt(var_yaw)
    cols["kp"][idx], cols["kd"][idx] = a, b
    cols["energy_pitch"][idx], cols["energy_open"][idx] = energy, v.open_energy
    cols["energy_ratio"][idx] = energy / v.open_energy
    cols["pitch_std_deg"][idx], cols["pitch_std_ratio"][idx] = std, std / v.open_std
    cols["beta_std_deg"][idx] = beta_std
    cols["saturation_fraction"][idx] = gaussian_exceedance(beta_std, cols["_beta_range"])
    cols["yaw_std_deg"][idx], cols["yaw_std_ratio"][idx] = yaw_std, yaw_std / v.open_std_yaw
    max_re, zeta, wn = _closed_pitch_modes(v, a, b)
    cols["pitch_damping"][idx], cols["pitch_wn_rad_s"][idx] = zeta, wn
    cols["max_real_pole"][idx], cols["stable"][idx] = max_re, max_re < 0


@dataclass
class SweepResult:
    designs: dict = field(repr=False)       # column -> (n,) array
    coefficient_names: tuple
    kp_grid: np.ndarray
    kd_grid: np.ndarray
    sea_state: dict
    beta_range: float
    elapsed_s: float
    n_variants: int
    pareto: np.ndarray = field(repr=False)  # indices, sorted by energy
    paper_index: int | None
    energy_target: float = 0.6

    @property
    def n(self) -> int:
        return len(self.designs["kp"])

    def record(self, i: int) -> dict:
        out = {}
        for k, v in self.designs.items():
            x = v[i]
            out[k] = bool(x) if isinstance(x, np.bool_) else (None if x is None else float(x))
        out["index"] = int(i)
        return out

    def ranking_energy(self, top: int = 10) -> list[int]:
        d = self.designs
        idx = np.flatnonzero(d["stable"])
        return list(idx[np.argsort(d["energy_pitch"][idx], kind="stable")][:top])

    def ranking_actuator(self, top: int = 10) -> list[int]:
        """Least blade-pitch activity among stable designs reaching the energy-ratio target."""
        d = self.designs
        idx = np.flatnonzero(d["stable"] & (d["energy_ratio"] <= self.energy_target))
        return list(idx[np.argsort(d["beta_std_deg"][idx], kind="stable")][:top])

    def to_dict(self, top: int = 10) -> dict:
        d = self.designs
        return {
            "n_designs": self.n, "n_variants": self.n_variants, "n_stable": int(d["stable"].sum()),
            "elapsed_s": self.elapsed_s, "designs_per_s": self.n / self.elapsed_s if self.elapsed_s else None,
            "kp_grid": self.kp_grid.tolist(), "kd_grid": self.kd_grid.tolist(),
            "coefficients": list(self.coefficient_names), "sea_state": self.sea_state,
            "objective": "energy_pitch = integral S |H_wave->pitch| domega [m deg] (Fig. 12)",
            "actuator_use": "beta_std_deg = spectral std of beta - beta_nom [deg]",
            "energy_target_ratio": self.energy_target,
            "paper_design": None if self.paper_index is None else self.record(self.paper_index),
            "ranking_energy": [self.record(i) for i in self.ranking_energy(top)],
            "ranking_actuator": [self.record(i) for i in self.ranking_actuator(top)],
            "pareto": [self.record(i) for i in self.pareto],
        }

    def columns(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.designs.items()}

    def plot(self, path=None):
        from .sweep_plot import plot_sweep

        return plot_sweep(self, path)


def pareto_front(cost1: np.ndarray, cost2: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """Indices of the non-dominated designs (minimize both), sorted by cost1."""
    idx = np.flatnonzero(keep)
    idx = idx[np.lexsort((cost2[idx], cost1[idx]))]
    best = np.minimum.accumulate(cost2[idx])
    new = np.concatenate([[True], cost2[idx][1:] < best[:-1]]) if len(idx) else np.zeros(0, bool)
    return idx[new]


def sweep(params: ModelParams, kp=None, kd=None, coefficients: dict | None = None,
          senses=(None,), hs: float = 5.0, tp: float = 10.0, gamma: float = 3.3,
          heading_deg: float | None = None, omega: np.ndarray = OMEGA, chunk: int = 256,
          progress=None, energy_target: float = 0.6) -> SweepResult:
    """Evaluate every (variant, kp, kd). kp, kd in deg/deg and deg/(deg/s); senses: None (the
    file's), False (generator turns with the rotor), True (counter-rotating)."""
    start = time.perf_counter()
    kp = np.asarray(np.linspace(0, 2 * PAPER_GAIN, 21) if kp is None else kp, dtype=float)
    kd = np.asarray(np.linspace(0, 2 * PAPER_GAIN, 21) if kd is None else kd, dtype=float)
    coefficients = dict(coefficients or {})
    for name in coefficients:
        try:
            params.coefficient(name)
        except KeyError:
            raise ParameterError(f"--coef {name}: no such coefficient") from None
    S = sea_spectrum(hs, tp, gamma, omega)
    Sw = S * trapezoid_weights(omega)
    names = tuple(coefficients)
    combos = list(itertools.product(*[np.asarray(v, float) for v in coefficients.values()], senses))
    KP, KD = (a.ravel() for a in np.meshgrid(kp, kd, indexing="ij"))   # kp-major design order
    n_g = len(KP)
    total = n_g * len(combos)
    cols = {k: np.empty(total) for k in ("kp", "kd", *names, SENSE_KEY, "energy_pitch", "energy_open",
                                          "energy_ratio", "pitch_std_deg", "pitch_std_ratio",
                                          "beta_std_deg", "saturation_fraction", "yaw_std_deg",
                                          "yaw_std_ratio", "pitch_damping", "pitch_wn_rad_s",
                                          "max_real_pole")}
    cols["stable"] = np.empty(total, dtype=bool)
    beta_range = params.actuators["blade_pitch_range"]
    cols["_beta_range"] = beta_range
    file_sense = bool(params.gyroscopic[SENSE_KEY])
    paper_index = None
    done = 0
    for n_v, combo in enumerate(combos):
        values = dict(zip(names, combo[:-1]))
        values[SENSE_KEY] = combo[-1]
        v = _variant(params, values, omega, S, Sw, heading_deg)
        offset = n_v * n_g
        for segments in _batches(len(kp), len(kd), chunk):
            idx = offset + np.concatenate([np.arange(lo, hi) * len(kd) + i for i, lo, hi in segments])
            _evaluate(v, kp, kd, segments, Sw, cols, idx)
            done += len(idx)
            if progress:
                progress(done, total)
        for k in names:
            cols[k][offset:offset + n_g] = values[k]
        cols[SENSE_KEY][offset:offset + n_g] = file_sense if combo[-1] is None else bool(combo[-1])
        base = all(np.isclose(values[k], params.coefficient(k), rtol=1e-12, atol=0) for k in names)
        if base and combo[-1] in (None, file_sense) and paper_index is None:
            on_paper = np.isclose(KP, PAPER_GAIN, rtol=1e-9) & np.isclose(KD, PAPER_GAIN, rtol=1e-9)
            hit = np.flatnonzero(on_paper)
            if len(hit):
                paper_index = offset + int(hit[0])
    del cols["_beta_range"]
    stable = cols["stable"]
    pareto = pareto_front(cols["energy_pitch"], cols["beta_std_deg"], stable)
    heading = params.operating_point["wave_heading"] if heading_deg is None else heading_deg
    return SweepResult(cols, names, kp, kd, {"hs_m": hs, "tp_s": tp, "gamma": gamma, "heading_deg": heading},
                       beta_range, time.perf_counter() - start, len(combos), pareto, paper_index,
                       energy_target)
