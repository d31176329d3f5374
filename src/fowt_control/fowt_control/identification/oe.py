"""Output-error refinement of one equation, starting from ARX (beyond the paper).

ARX minimizes the one-step equation error, which weights high frequencies and is biased by
anything the structure does not explain; the quantity a user cares about is the
*simulation* error. Here the continuous coefficients (D, K, the free b1/b0 terms, the offset
c) and, optionally, a wave-excitation lag (s, >= 0) are the parameters of the exact
simulation of the equation (`simulate_equation`, ZOH at the data's step, measured coupling
signals and initial state), and scipy.optimize.least_squares minimizes its error over the
training window. The lag enters through the same causal linear-interpolation delay line the
plant uses, so the identified value runs unchanged there.

The simulation error is not convex in the lag (it ripples with the wave period), so the lag
starts from the best point of a coarse grid over 0..lag_max.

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
       make_inputs: Callable[[float], np.ndarray], y: np.ndarray, qdot0: float, dt: float,
       fit_lag: bool, lag_max: float = 4.0, lag_step: float = 0.25,
       lag_tolerance: float = 0.1, decimate: int = 1, progress=None) -> OeResult:
    """Refine `start` on one window.

    make_inputs(lag) -> U (N, m) deviation signals of the window for a wave lag (s);
    y (N,) the measured output deviation; free: term names to refine (D and K always are).
    decimate: residual on every n-th sample (the simulation still runs at dt).
    progress(evaluations, stage): see the module docstring.
    """
    problem = _Problem(start, signals, free, make_inputs, y, qdot0, dt, decimate, progress)
    if fit_lag:
        r, lag, grid_fits = _fit_with_lag(problem, lag_max, lag_step, lag_tolerance)
    else:
        problem.stage("fit")
        lag, grid_fits = start.wave_lag, {}
        r = problem.solve(lambda x: problem.residual(x, lag), problem.x0, 200)
    model = problem.model_of(r.x, lag)
    model.extra["lag_grid_train_fit"] = grid_fits
    return OeResult(model, float(r.cost), int(r.nfev), bool(r.success), str(r.message))


class _Problem:
    """The simulation error of one equation as a function of its parameters and wave lag:
    x = [own D, own K, free terms..., offset c]."""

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
        self.cache: dict[float, np.ndarray] = {}
        self.evaluations, self.stage_name = 0, ""

    def stage(self, name):
        self.stage_name = name
        if self.progress is not None:
            self.progress(self.evaluations, name)

    def inputs(self, lag):
        key = round(float(lag), 9)
        if key not in self.cache:
            if len(self.cache) > 64:
                self.cache.clear()
            self.cache[key] = self.make_inputs(key)
        return self.cache[key]

    def model_of(self, x, lag) -> EquationModel:
        coefs = dict(self.start.coefficients)
        coefs.update(zip(self.names, x[: len(self.names)]))
        return EquationModel(self.start.dof, coefs, const=float(x[len(self.names)]), wave_lag=float(lag))

    def residual(self, x, lag):
        self.evaluations += 1
        if self.progress is not None and self.evaluations % REPORT_EVERY == 0:
            self.progress(self.evaluations, self.stage_name)
        m = self.model_of(x, lag)
        with np.errstate(all="ignore"):
            y_hat = simulate_equation(m, self.inputs(lag), self.signals, self.dt, self.y[0], self.qdot0)
        err = (y_hat - self.y)[::self.decimate]
        # A trial step into a violently unstable/fast corner: a large finite error, not NaN.
        return err if np.all(np.isfinite(err)) else np.full(err.shape, 1e6)

    def solve(self, fun, x0, nfev_per_parameter: int):
        return least_squares(fun, x0, bounds=(self.lower, self.upper), x_scale="jac",
                             max_nfev=nfev_per_parameter * self.x0.size)


def _fit_with_lag(problem: _Problem, lag_max: float, lag_step: float, lag_tolerance: float):
    """(least_squares result, lag, training fit per grid lag).

    Coarse grid for the lag (residual on a coarser grid, cheap), the coefficients refined at
    every point. Waves are narrowband, so a delay and the b1/b0 ratio both move the phase at
    the wave peak and the cost is flat along that valley: take the shortest lag within
    lag_tolerance fit points (training) of the best, which keeps the wave term on the rate as
    in the paper and the plant's delay line short."""
    y, decimate = problem.y, problem.decimate
    coarse = max(decimate, int(round(0.5 / problem.dt)))
    norm = np.linalg.norm((y - y.mean())[::coarse])
    grid, xs = np.arange(0.0, lag_max + 1e-9, lag_step), None
    fits, sols = [], []
    for i, lag in enumerate(grid):
        problem.stage(f"lag {lag:g} s ({i + 1}/{grid.size})")
        r = problem.solve(lambda x, lag=lag: problem.residual(x, lag)[:: max(1, coarse // decimate)],
                          problem.x0 if xs is None else xs, 15)
        xs = r.x
        fits.append(100.0 * (1.0 - np.sqrt(2.0 * r.cost) / norm))
        sols.append(r.x)
    fits = np.array(fits)
    pick = int(np.flatnonzero(fits >= fits.max() - lag_tolerance)[0])
    lag = float(grid[pick])
    problem.stage(f"final fit at lag {lag:g} s")
    r = problem.solve(lambda x: problem.residual(x, lag), sols[pick], 100)
    return r, lag, dict(zip(np.round(grid, 3).tolist(), np.round(fits, 3).tolist()))
