"""identify(): from a run to a parameter file, equation by equation (section 5.3).

For each of Eqs. (26)-(32): the output is the DoF, the signals are those its TERMS name
(effective wave with the Eq. (25) projection, wind, actuators, the other DoFs' measured
positions/velocities); ARX (the paper's method) and optionally the output-error refinement
with a wave window and lag. Which terms are identified: the DoF's own D and K, every term
that is nonzero in the prior file (the paper's structure: a term the paper dropped stays 0) and any
`extra_terms`; a term whose signal is not excited in the training window (steady wind in
the OpenFAST reference run) keeps the prior value and is reported as kept.

Could not identify: an equation whose ARX fit failed (unstable, a pole with no continuous
image, too few samples at `dt_id`) keeps every term of the prior; unless an OE refinement
replaced it, nothing of it comes from the data, and that is an error (IdentificationError
naming the DoF and why) unless the DoF is listed in `allow_prior` (`--allow-prior`).

The equations are identified independently, driven by the measured coupling signals, then
assembled into one parameter file (the prior's values for everything not identified) and
the whole coupled model is re-simulated on the validation window with fowt_sim.core.simulate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from fowt_sim.core.params import ModelParams, load_params
from fowt_sim.core.schema import DOF_UNITS, DOFS, TERMS

from .arx import IdentificationError, arx
from .data import DataError, Series, load_series, resolve_heading
from .equations import (
    WAVE_DRIVEN,
    EquationModel,
    Signal,
    equation_signals,
    fit_percent,
    op_value,
    output_values,
    own_terms,
    rmse,
    signal_values,
    simulate_equation,
)
from .oe import oe
from .summary import coefficient_table, fit_table, plot_result, result_dict, save_identified

CONST = Signal("const", None, "c")
METHODS = ("arx", "oe", "both")


@dataclass
class EquationResult:
    """One equation identified by one method, with its fits (validation: simulation)."""

    dof: str
    method: str                       # "arx", "oe", or "prior" (could not be identified)
    model: EquationModel              # every coefficient of the equation (kept ones included)
    identified: list[str]
    kept: dict[str, str]              # term -> why it kept the prior value
    ts: float
    fit_train: float
    fit_validate: float
    rmse_validate: float
    time_s: float
    notes: list[str] = field(default_factory=list)
    y_validate: np.ndarray | None = None
    y_hat_validate: np.ndarray | None = None


@dataclass
class IdentificationResult:
    series: Series
    train: tuple[float, float]
    validate: tuple[float, float]
    prior: ModelParams
    heading: float
    methods: tuple[str, ...]
    equations: dict[str, dict[str, EquationResult]]   # method -> dof -> result
    chosen: dict[str, EquationResult]                  # per dof: the final equation
    params: dict[str, ModelParams]                     # method -> file content ("final" too)
    coupled: dict[str, dict]                           # method -> ValidationResult (coupled)
    timings: dict[str, float]
    notes: list[str] = field(default_factory=list)

    @property
    def final(self) -> ModelParams:
        return self.params["final"]

    def final_method_label(self) -> str:
        return "/".join(sorted({r.method.upper() for r in self.chosen.values()}))

    def coefficient_table(self) -> str:
        return coefficient_table(self)

    def fit_table(self) -> str:
        return fit_table(self)

    def to_dict(self) -> dict:
        return result_dict(self)

    def plot(self, directory, coupled: bool = True) -> list[str]:
        return plot_result(self, directory, coupled)

    def save(self, path, header: str = "") -> None:
        save_identified(self, path, header)


def _excited(u: np.ndarray) -> bool:
    scale = max(1.0, float(np.max(np.abs(u))))
    return float(np.std(u)) > 1e-9 * scale


def _structure(dof: str, prior: ModelParams, extra_terms, U_train, signals):
    """(free terms, known term values, kept reasons) for one equation."""
    coefs = prior.coefficients[dof]
    own = own_terms(dof)
    free = {n for n, v in coefs.items() if v != 0.0 and n not in own}
    free |= {t for t in extra_terms if t in coefs}
    kept: dict[str, str] = {}
    for j, sig in enumerate(signals):
        if sig.name == "const":
            continue
        if not _excited(U_train[:, j]):
            if sig.name == "wave" and dof in WAVE_DRIVEN:
                raise DataError(
                    f"{dof}: too little excitation: its effective wave (Eq. 25) does not vary in the "
                    "training window, and the wave drives this DoF (identify others with --dofs)")
            for t in sig.terms:
                if t in free:
                    free.discard(t)
                    kept[t] = f"{sig.name} not excited in the training window"
    return free, kept


def identify(source, train=(0.0, 600.0), validate=(600.0, 1200.0), method: str = "arx",
             prior=None, dt_id: float = 0.1, dofs=DOFS, extra_terms=(), fit_lag: bool = True,
             lag_max: float = 4.0, lag_tolerance: float = 0.1, window_max: float = 8.0,
             heading: float | None = None,
             coupled: bool = True, max_rel_stderr: float = 0.5,
             allow_prior=(), progress=None) -> IdentificationResult:
    """Identify Eqs. (26)-(32) from a run; see the module docstring. Windows in s.
    `progress(done, note)`: called after each equation (done = equations finished), during
    OE (done = those before it, note = its stage and residual evaluations) and after the
    coupled validation (done = len(dofs) + 1)."""
    if method not in METHODS:
        raise DataError(f"--method {method!r}: use arx, oe or both")
    _check_names(dofs, extra_terms, allow_prior)
    t_start = time.perf_counter()
    series = load_series(source)
    prior = prior if isinstance(prior, ModelParams) else load_params(prior)
    train = series.check_window(tuple(train), "--train")
    validate = series.check_window(tuple(validate), "--validate")
    run = _Run(series, prior, resolve_heading(heading, series, prior),
               slice(series.index(train[0]), series.index(train[1])),
               slice(series.index(validate[0]), series.index(validate[1])))
    methods = ("arx",) if method == "arx" else ("arx", "oe")
    equations: dict[str, dict[str, EquationResult]] = {m: {} for m in methods}
    timings = {"load": time.perf_counter() - t_start, "arx": 0.0, "oe": 0.0}

    for done, dof in enumerate(dofs):
        eq = _equation(run, dof, extra_terms)
        equations["arx"][dof] = _arx_equation(eq, dt_id, max_rel_stderr)
        if "oe" in methods:
            oe_progress = None if progress is None else (
                lambda evaluations, stage, done=done, dof=dof:
                progress(done, f"{dof} OE {stage}, {evaluations} evaluations"))
            equations["oe"][dof] = _oe_equation(eq, equations["arx"][dof], fit_lag,
                                                dict(lag_max=lag_max, lag_tolerance=lag_tolerance,
                                                     window_max=window_max), oe_progress)
        for m in methods:
            timings[m] += equations[m][dof].time_s
        if progress is not None:
            progress(done + 1, f"{dof} done")

    notes: list[str] = []
    chosen = _choose(equations, dofs, notes)
    _check_identified(chosen, allow_prior, notes)
    params = {m: assemble(prior, {d: equations[m][d] for d in dofs}) for m in methods}
    params["final"] = assemble(prior, chosen)
    coupled_results = {}
    if coupled:
        t0 = time.perf_counter()
        coupled_results = _coupled_validation(params, series, validate)
        timings["coupled"] = time.perf_counter() - t0
        if progress is not None:
            progress(len(dofs) + 1, "coupled validation done")
    timings["total"] = time.perf_counter() - t_start
    return IdentificationResult(series, train, validate, prior, run.heading, methods, equations, chosen,
                                params, coupled_results, timings, notes)


@dataclass
class _Run:
    """What every equation of one identify() call shares: the data, the prior, the windows."""

    series: Series
    prior: ModelParams
    heading: float
    train: slice
    validate: slice


@dataclass
class _Equation:
    """One equation's data: its signals (CONST last), output, and free and kept terms."""

    run: _Run
    dof: str
    signals: tuple[Signal, ...]
    U: np.ndarray                     # every signal, point wave (lag and window 0), whole run
    q: np.ndarray
    qdot: np.ndarray
    free: set[str]                    # with "c", the offset
    kept: dict[str, str]

    def inputs(self, lag: float, window: float) -> np.ndarray:
        return _signal_matrix(self.run, self.dof, self.signals, lag, window)

    def evaluate(self, model: EquationModel) -> tuple[float, np.ndarray]:
        """(training fit %, validation simulation) of an equation, from the measured states."""
        tr, va, dt = self.run.train, self.run.validate, self.run.series.dt
        Ul = self.inputs(model.wave_lag, model.wave_window)[:, :-1]
        yt = simulate_equation(model, Ul[tr], self.signals[:-1], dt, self.q[tr.start], self.qdot[tr.start])
        yv = simulate_equation(model, Ul[va], self.signals[:-1], dt, self.q[va.start], self.qdot[va.start])
        return fit_percent(self.q[tr], yt), yv

    def prior_model(self) -> EquationModel:
        """The prior's equation as it is, its wave's lag and window included (a DoF that falls
        back to it keeps them in the file written)."""
        prior, dof = self.run.prior, self.dof
        return EquationModel(dof, dict(prior.coefficients[dof]), const=0.0,
                             wave_lag=prior.wave_lag[dof], wave_window=prior.wave_window[dof])

    def result(self, method, model, identified, ts, t0, notes) -> EquationResult:
        fit_t, yv = self.evaluate(model)
        q, op = self.q[self.run.validate], op_value(self.run.prior, self.dof)
        return EquationResult(self.dof, method, model, identified, self.kept, ts, fit_t,
                              fit_percent(q, yv), rmse(q, yv), time.perf_counter() - t0, notes,
                              q + op, yv + op)


def _signal_matrix(run: _Run, dof: str, signals, lag: float, window: float) -> np.ndarray:
    return np.column_stack([signal_values(run.series, dof, s.name, run.prior, run.heading, lag,
                                          window) for s in signals])


def _equation(run: _Run, dof: str, extra_terms) -> _Equation:
    signals = equation_signals(dof) + (CONST,)
    U = _signal_matrix(run, dof, signals, 0.0, 0.0)
    q, qdot = output_values(run.series, dof, run.prior)
    if not _excited(q[run.train]):
        raise DataError(f"{dof}: too little excitation: the output does not vary in the training "
                        "window")
    free, kept = _structure(dof, run.prior, extra_terms, U[run.train], signals)
    return _Equation(run, dof, signals, U, q, qdot, free | {"c"}, kept)


def _arx_equation(eq: _Equation, dt_id: float, max_rel_stderr: float) -> EquationResult:
    """ARX, the paper's method; the prior's equation (method "prior") where it fails."""
    t0 = time.perf_counter()
    dof, tr, own = eq.dof, eq.run.train, own_terms(eq.dof)
    known = {t: eq.run.prior.coefficients[dof][t] for t in eq.kept}
    try:
        res = arx(eq.q[tr], eq.U[tr], eq.signals, eq.free, known, eq.run.series.dt, dt_id, dof)
        worst = {k: v for k, v in res.rel_stderr.items() if k in ("D", "K")}
        if max(worst.values()) > max_rel_stderr:
            name = own[0] if worst["D"] >= worst["K"] else own[1]
            raise DataError(
                f"{dof}: too little excitation to identify {name} (relative standard error "
                f"{max(worst.values()):.0%} > {max_rel_stderr:.0%}); use a longer or richer "
                "training window")
    except (IdentificationError, DataError) as exc:     # (too little excitation in this window)
        # a prior equation has no offset
        return eq.result("prior", eq.prior_model(), [], dt_id, t0,
                         [f"ARX failed ({str(exc).removeprefix(f'{dof}: ')})"])
    coefs = dict(eq.run.prior.coefficients[dof])
    coefs.update({k: v for k, v in res.values.items() if k != "c"})
    coefs[own[0]], coefs[own[1]] = res.D, res.K
    model = EquationModel(dof, coefs, const=res.values.get("c", 0.0))
    return eq.result("arx", model, sorted((eq.free - {"c"}) | set(own)), res.ts, t0, [])


def _oe_equation(eq: _Equation, arx_result: EquationResult, fit_lag: bool, grids: dict,
                 progress) -> EquationResult:
    """The output-error refinement, from ARX or from the prior where ARX simulates worse on
    the training window (equation-error ARX is biased by measurement noise)."""
    t0 = time.perf_counter()
    prior_model = eq.prior_model()
    start = arx_result.model if arx_result.fit_train >= eq.evaluate(prior_model)[0] else prior_model
    do_lag = fit_lag and any(s.name == "wave" and (set(s.terms) & eq.free) for s in eq.signals)
    # OE simulates at no finer than 0.05 s: inputs block-averaged (the ZOH-consistent
    # decimation, as for ARX), output sampled; 20 Hz resolves every pole here.
    dt, it0 = eq.run.series.dt, eq.run.train.start
    k = max(1, int(round(0.05 / dt)))
    n_oe = (eq.run.train.stop - it0) // k

    def oe_inputs(lag, window):
        Ul = eq.inputs(lag, window)[it0:it0 + n_oe * k, :-1]
        return Ul.reshape(n_oe, k, -1).mean(axis=1)

    r = oe(start, eq.signals[:-1], sorted(eq.free - {"c"}), oe_inputs, eq.q[it0:it0 + n_oe * k:k],
           eq.qdot[it0], dt * k, do_lag, **grids, decimate=max(1, int(round(0.1 / (dt * k)))),
           progress=progress)
    notes = [] if r.success else [f"least_squares: {r.message}"]
    return eq.result("oe", r.model, sorted((eq.free - {"c"}) | set(own_terms(eq.dof))), dt, t0, notes)


def _choose(equations: dict[str, dict[str, EquationResult]], dofs, notes: list[str]) -> dict:
    """Per DoF the OE equation, unless ARX validates better (then a note says so)."""
    chosen = {}
    for dof in dofs:
        a = equations["arx"][dof]
        o = equations.get("oe", {}).get(dof)
        if o is None or o.fit_validate >= a.fit_validate or not np.isfinite(a.fit_validate):
            chosen[dof] = o or a
            continue
        note = (f"{dof}: OE validation fit {o.fit_validate:.1f}% is below ARX's "
                f"{a.fit_validate:.1f}%: the ARX equation is kept")
        a.notes.append(note)
        notes.append(note)
        chosen[dof] = a
    return chosen


def _coupled_validation(params: dict[str, ModelParams], series: Series, validate) -> dict:
    """Every method's file, and the final one, re-simulated as one coupled model."""
    from ..validation import validate as validate_model

    return {m: validate_model(p, series, validate[0], validate[1]) for m, p in params.items()}


def _check_names(dofs, extra_terms, allow_prior) -> None:
    """Refuse a DoF or term name the equations do not have, naming the allowed ones."""
    for label, names in (("--dofs", dofs), ("--allow-prior", allow_prior)):
        unknown = [d for d in names if d not in DOFS]
        if unknown:
            raise DataError(f"{label}: unknown DoF {unknown[0]!r} (allowed: {', '.join(DOFS)})")
    terms = [t.name for d in dofs for t in TERMS[d]]
    unknown = [t for t in extra_terms if t not in terms]
    if unknown:
        raise DataError(f"--extra-terms: {unknown[0]!r} is no term of {', '.join(dofs)} "
                        f"(allowed: {', '.join(terms)})")


def _check_identified(chosen: dict[str, EquationResult], allow_prior, notes: list[str]) -> None:
    """The could-not-identify rule (module docstring): an equation nothing of which comes
    from the data is an error unless its DoF is in allow_prior, then a note."""
    failed = [d for d, r in chosen.items() if not r.identified]
    refused = [d for d in failed if d not in allow_prior]
    if refused:
        dof = refused[0]
        why = chosen[dof].notes[0] if chosen[dof].notes else "nothing identified"
        raise IdentificationError(
            f"{dof}: could not identify its equation: {why}; "
            f"to write the prior's equation for it, list it in --allow-prior {','.join(refused)}")
    notes.extend(f"{d}: not identified, the prior's equation is written (--allow-prior)" for d in failed)


def assemble(prior: ModelParams, results: dict[str, EquationResult]) -> ModelParams:
    """A parameter file: the prior with the identified equations, wave lags and windows and
    the equilibrium.

    Each equation's offset c moves its rest point: K q + c + (pos couplings) = 0 at the
    operating-point inputs. The rest points of all DoFs are solved together (the pos:
    couplings link them) and written as the file's operating_point offsets, so the plant,
    which works in deviations from that point, starts at the data's equilibrium.
    """
    new = prior.copy()
    for dof, r in results.items():
        new.coefficients[dof] = {k: float(v) for k, v in r.model.coefficients.items()}
        new.wave_lag[dof] = float(r.model.wave_lag)
        new.wave_window[dof] = float(r.model.wave_window)
    # Rest point: for each DoF i, K_i q_i + sum_j P_ij q_j + c_i = 0 (P: pos couplings).
    n = len(DOFS)
    M = np.zeros((n, n))
    c = np.zeros(n)
    for i, dof in enumerate(DOFS):
        for term in TERMS[dof]:
            kind, _, other = term.source.partition(":")
            if kind == "pos":
                M[i, DOFS.index(other)] += new.coefficients[dof][term.name]
        if dof in results:
            c[i] = results[dof].model.const
    if np.any(c):
        shift = np.linalg.solve(M, -c)
        for i, dof in enumerate(DOFS):
            key = "rotor_speed" if dof == "rotor" else dof
            new.operating_point[key] = float(prior.operating_point[key] + shift[i])
    return new


__all__ = ["identify", "IdentificationResult", "EquationResult", "assemble", "DOF_UNITS"]
