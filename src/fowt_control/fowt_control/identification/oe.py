"""Output-error refinement of one equation, starting from ARX (beyond the paper).

ARX minimizes the one-step equation error, which weights high frequencies and is biased by
anything the structure does not explain; the quantity a user cares about is the
*simulation* error. Here the continuous coefficients (D, K, the free b1/b0 terms, the offset
c) and, optionally, the wave's window and lag (s, >= 0: fowt_sim.core.effective_wave) are
the parameters of the exact simulation of the equation (`simulate_equation`, ZOH at the
data's step, measured coupling signals and initial state), and scipy.optimize.least_squares
minimizes its error over the training window. The window and lag enter through the same
causal functions the plant uses, so the identified values run unchanged there.

The simulation error is not convex in the window or the lag (it ripples with the wave
period), so each comes from a coarse grid (0..window_max, then 0..lag_max).

Progress: least_squares has no callback in every scipy this runs on, so `progress` is told
the count of residual evaluations (finite-difference Jacobians included) at each stage and
every REPORT_EVERY evaluations; it only watches, the fit is the same without it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .equations import EquationModel, Signal, own_terms, simulate_equation

REPORT_EVERY = 20      # residual evaluations between progress calls


@dataclass
class OeResult:
    model: EquationModel
    cost: float
    nfev: int
    success: bool
    message: str


def oe(start: EquationModel, signals: tuple[Signal, ...], free: list[str],
       make_inputs: Callable[[float, float], np.ndarray], y: np.ndarray, qdot0: float, dt: float,
       fit_lag: bool, lag_max: float = 4.0, lag_step: float = 0.25,
       lag_tolerance: float = 0.1, window_max: float = 8.0, window_step: float = 0.5,
       decimate: int = 1, progress=None) -> OeResult:
    """Refine `start` on one window.

    make_inputs(lag, window) -> U (N, m) deviation signals of the window for a wave lag and
    window (s); y (N,) the measured output deviation; free: term names to refine (D and K
    always are). fit_lag: also choose the wave's window and lag (else the start's).
    decimate: residual on every n-th sample (the simulation still runs at dt).
    progress(evaluations, stage): see the module docstring.
    """
    problem = _Problem(start, signals, free, make_inputs, y, qdot0, dt, decimate, progress)
    if fit_lag:
        r, (lag, window) = _fit_wave_shape(problem, lag_max, lag_step, window_max, window_step,
                                           lag_tolerance)
    else:
        problem.stage("fit")
        lag, window = start.wave_lag, start.wave_window
        r = problem.solve(lambda x: problem.residual(x, (lag, window)), problem.x0, 200)
    model = problem.model_of(r.x, (lag, window))
    return OeResult(model, float(r.cost), int(r.nfev), bool(r.success), str(r.message))


class _Problem:
    """The simulation error of one equation as a function of its parameters and wave shape
    (lag, window): x = [own D, own K, free terms..., offset c]."""

    def __init__(self, start, signals, free, make_inputs, y, qdot0, dt, decimate, progress):
        self.start, self.signals, self.make_inputs = start, signals, make_inputs
        self.y, self.qdot0, self.dt, self.decimate, self.progress = y, qdot0, dt, decimate, progress
        own = list(own_terms(start.dof))
        self.names = own + [n for n in free if n not in own]
        self.x0 = np.array([start.coefficients[n] for n in self.names] + [start.const])
        self.lower = np.full(self.x0.size, -np.inf)
        self.upper = np.full(self.x0.size, np.inf)
        # Stability of a 2nd-order equation: both own coefficients negative.
        self.upper[:2] = -1e-6
        self.x0[:2] = np.minimum(self.x0[:2], -1e-5)
        self.cache: dict[tuple[float, float], np.ndarray] = {}
        self.evaluations, self.stage_name = 0, ""

    def stage(self, name):
        self.stage_name = name
        if self.progress is not None:
            self.progress(self.evaluations, name)

    def inputs(self, shape):
        key = tuple(round(float(v), 9) for v in shape)
        if key not in self.cache:
            if len(self.cache) > 64:
                self.cache.clear()
            self.cache[key] = self.make_inputs(*key)
        return self.cache[key]

    def model_of(self, x, shape) -> EquationModel:
        coefs = dict(self.start.coefficients)
        coefs.update(zip(self.names, x[: len(self.names)]))
        return EquationModel(self.start.dof, coefs, const=float(x[len(self.names)]),
                             wave_lag=float(shape[0]), wave_window=float(shape[1]))

    def residual(self, x, shape):
        self.evaluations += 1
        if self.progress is not None and self.evaluations % REPORT_EVERY == 0:
            self.progress(self.evaluations, self.stage_name)
        m = self.model_of(x, shape)
        with np.errstate(all="ignore"):
            y_hat = simulate_equation(m, self.inputs(shape), self.signals, self.dt, self.y[0], self.qdot0)
        err = (y_hat - self.y)[::self.decimate]
        # A trial step into a violently unstable/fast corner: a large finite error, not NaN.
        return err if np.all(np.isfinite(err)) else np.full(err.shape, 1e6)

    def solve(self, fun, x0, nfev_per_parameter: int):
        return least_squares(fun, x0, bounds=(self.lower, self.upper), x_scale="jac",
                             max_nfev=nfev_per_parameter * self.x0.size)

    def grid(self, shapes, label, tolerance):
        """(shape, solution) of the coarse fits over `shapes`: the first within `tolerance`
        training-fit points of the best (label(shape) names a point in the progress stages).
        Residual on a grid of 0.5 s (cheap), the coefficients carried from one point to the
        next."""
        coarse = max(self.decimate, int(round(0.5 / self.dt)))
        every = max(1, coarse // self.decimate)
        norm = np.linalg.norm((self.y - self.y.mean())[::coarse])
        xs, fits, sols = None, [], []
        for i, shape in enumerate(shapes):
            self.stage(f"{label(shape)} ({i + 1}/{len(shapes)})")
            r = self.solve(lambda x, shape=shape: self.residual(x, shape)[::every],
                           self.x0 if xs is None else xs, 15)
            xs = r.x
            fits.append(100.0 * (1.0 - np.sqrt(2.0 * r.cost) / norm))
            sols.append(r.x)
        fits = np.array(fits)
        pick = int(np.flatnonzero(fits >= fits.max() - tolerance)[0])
        return shapes[pick], sols[pick]


def _fit_wave_shape(problem: _Problem, lag_max, lag_step, window_max, window_step, tolerance):
    """(least_squares result, (lag, window)).

    The window first, at lag 0 (a window delays the wave by half its length; measured on
    OpenFAST's barge, a fitted window leaves the lag at 0), then the lag at that window,
    each on a coarse grid with the coefficients refined at every point. The cost ripples
    with the wave period and is flat along the valley where a delay and the b1/b0 ratio
    trade phase at the wave peak: each grid takes the shortest value within `tolerance`
    fit points (training) of its best, which keeps the wave term on the rate as in the
    paper and the plant's delay line short."""
    window = 0.0
    if window_max > 0:                  # (0: the paper's point wave, the lag alone as before)
        windows = [(0.0, float(w)) for w in np.arange(0.0, window_max + 1e-9, window_step)]
        (_, window), _ = problem.grid(windows, lambda s: f"window {s[1]:g} s", tolerance)
    lags = [(float(lag), window) for lag in np.arange(0.0, lag_max + 1e-9, lag_step)]
    shape, x = problem.grid(lags, lambda s: f"lag {s[0]:g} s", tolerance)
    problem.stage(f"final fit at lag {shape[0]:g} s, window {shape[1]:g} s")
    r = problem.solve(lambda x: problem.residual(x, shape), x, 100)
    return r, shape
