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
    own = list(own_terms(start.dof))
    names = own + [n for n in free if n not in own]
    x0 = np.array([start.coefficients[n] for n in names] + [start.const])
    lower = np.full(x0.size, -np.inf)
    upper = np.full(x0.size, np.inf)
    # Stability of a 2nd-order equation: both own coefficients negative.
    upper[:2] = -1e-6
    x0[:2] = np.minimum(x0[:2], -1e-5)
    cache: dict[float, np.ndarray] = {}
    count = {"evaluations": 0, "stage": ""}

    def stage(name):
        count["stage"] = name
        if progress is not None:
            progress(count["evaluations"], name)

    def inputs(lag):
        key = round(float(lag), 9)
        if key not in cache:
            if len(cache) > 64:
                cache.clear()
            cache[key] = make_inputs(key)
        return cache[key]

    def model_of(x, lag):
        coefs = dict(start.coefficients)
        coefs.update(zip(names, x[: len(names)]))
        return EquationModel(start.dof, coefs, const=float(x[len(names)]), wave_lag=float(lag))

    def residual(x, lag):
        count["evaluations"] += 1
        if progress is not None and count["evaluations"] % REPORT_EVERY == 0:
            progress(count["evaluations"], count["stage"])
        m = model_of(x, lag)
        with np.errstate(all="ignore"):
            y_hat = simulate_equation(m, inputs(lag), signals, dt, y[0], qdot0)
        err = (y_hat - y)[::decimate]
        # A trial step into a violently unstable/fast corner: a large finite error, not NaN.
        return err if np.all(np.isfinite(err)) else np.full(err.shape, 1e6)

    if fit_lag:
        # Coarse grid for the lag (residual on a coarser grid, cheap), the coefficients
        # refined at every point. Waves are narrowband, so a delay and the b1/b0 ratio both
        # move the phase at the wave peak and the cost is flat along that valley: take the
        # shortest lag within lag_tolerance fit points (training) of the best, which keeps
        # the wave term on the rate as in the paper and the plant's delay line short.
        coarse = max(decimate, int(round(0.5 / dt)))
        norm = np.linalg.norm((y - y.mean())[::coarse])
        grid, xs = np.arange(0.0, lag_max + 1e-9, lag_step), None
        fits, sols = [], []
        for i, lag in enumerate(grid):
            stage(f"lag {lag:g} s ({i + 1}/{grid.size})")
            r = least_squares(lambda x, lag=lag: residual(x, lag)[:: max(1, coarse // decimate)],
                              x0 if xs is None else xs, bounds=(lower, upper), x_scale="jac",
                              max_nfev=15 * x0.size)
            xs = r.x
            fits.append(100.0 * (1.0 - np.sqrt(2.0 * r.cost) / norm))
            sols.append(r.x)
        fits = np.array(fits)
        pick = int(np.flatnonzero(fits >= fits.max() - lag_tolerance)[0])
        lag = float(grid[pick])
        stage(f"final fit at lag {lag:g} s")
        r = least_squares(lambda x: residual(x, lag), sols[pick], bounds=(lower, upper),
                          x_scale="jac", max_nfev=100 * x0.size)
        model = model_of(r.x, lag)
        grid_fits = dict(zip(np.round(grid, 3).tolist(), np.round(fits, 3).tolist()))
    else:
        stage("fit")
        r = least_squares(lambda x: residual(x, start.wave_lag), x0, bounds=(lower, upper),
                          x_scale="jac", max_nfev=200 * x0.size)
        model = model_of(r.x, start.wave_lag)
        grid_fits = {}
    model.extra["lag_grid_train_fit"] = grid_fits
    return OeResult(model, float(r.cost), int(r.nfev), bool(r.success), str(r.message))

