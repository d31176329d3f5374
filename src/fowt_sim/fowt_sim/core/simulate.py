"""Batch simulation: the same sampled-data loop as the plant (see plant.py), fast.

Open loop the model is LTI, so the whole run is one lifted (block-Toeplitz) product:
exact, and free of a Python loop over steps. A linear control law run every step makes
the closed loop LTI too: it is solved the same way (linear_loop.py) on only the states the
measured and requested outputs need, and the step loop runs just for the runs where a
limit acts. Other laws run the step loop over the observable part of the measured outputs
(closed_loop.py), with the disturbance's contribution precomputed; the response then
follows from the applied commands by the lifted product again. Outputs are computed on
the observable part of the requested ones. A leading batch axis of runs (seeds) is
carried through every stage.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from threadpoolctl import ThreadpoolController

from fowt_msgs_py.checks import InputError

from .actuators import ActuatorLimits
from .closed_loop import ReducedLoop
from .effective_wave import effective_waves, projection_matrix
from .io_tables import write_table
from .lifted import Lifted
from .linear_loop import loop_system, solve
from .model import N_INPUTS, N_STATES, DiscreteModel, LinearModel, model_of
from .params import ModelParams
from .plant import N_WAVE, Plant
from .schema import COLUMN_UNITS, DOF_COLUMNS, DOFS, RESULT_NAMES, STATE_NAMES

CSV_COLUMNS = ("time", *DOF_COLUMNS, "wave_elevation", "wave_elevation_rate", "wind_speed",
               "blade_pitch", "generator_torque")


class Controller(Protocol):
    """What the batch simulator and the controller node need of a control law."""

    measured: tuple[str, ...]    # output names it reads (STATE_NAMES), in paper units
    period: float | None         # control period in s; None = every plant step

    def reset(self) -> None: ...

    def update(self, t: float, y) -> tuple:
        """(blade_pitch deg, generator_torque kN*m) from the measured outputs y (absolute)."""


@dataclass
class RunInputs:
    """Exogenous inputs on the grid t_k = k*dt (absolute, paper units).

    wave_elevation and wind_speed may carry a leading batch axis (runs x steps).
    blade_pitch and generator_torque are the open-loop commands (ignored by the
    simulator when a controller runs).
    """

    dt: float
    wave_elevation: np.ndarray
    wind_speed: np.ndarray
    blade_pitch: np.ndarray
    generator_torque: np.ndarray
    wave_heading: float | np.ndarray = 30.0
    wave_elevation_rate: np.ndarray | None = None

    @property
    def n_steps(self) -> int:
        return np.shape(self.wave_elevation)[-1]

    @property
    def time(self) -> np.ndarray:
        return np.arange(self.n_steps) * self.dt

    def head(self, n: int) -> RunInputs:
        """The first n steps (of a single run)."""
        rate = self.wave_elevation_rate
        return dataclasses.replace(
            self, wave_elevation=self.wave_elevation[:n], wind_speed=self.wind_speed[:n],
            blade_pitch=self.blade_pitch[:n], generator_torque=self.generator_torque[:n],
            wave_elevation_rate=None if rate is None else rate[:n])

    @property
    def n_runs(self) -> int | None:
        shapes = [np.shape(a) for a in (self.wave_elevation, self.wind_speed)]
        batch = [s[0] for s in shapes if len(s) == 2]
        return max(batch) if batch else None


@dataclass
class SimResult:
    time: np.ndarray
    outputs: np.ndarray             # (N, 14) or (runs, N, 14), absolute, RESULT_NAMES order
    blade_pitch: np.ndarray          # applied, deg
    generator_torque: np.ndarray     # applied, kN*m
    inputs: RunInputs
    output_names: tuple = RESULT_NAMES
    limit_steps: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.output_names:
            return self.outputs[..., self.output_names.index(name)]
        if name == "time":
            return self.time
        if name == "blade_pitch":
            return self.blade_pitch
        if name == "generator_torque":
            return self.generator_torque
        if name == "wave_elevation":
            return np.asarray(self.inputs.wave_elevation)
        if name == "wave_elevation_rate":
            rate = self.inputs.wave_elevation_rate
            return np.full(np.shape(self.inputs.wave_elevation), np.nan) if rate is None else rate
        if name == "wind_speed":
            return np.broadcast_to(self.inputs.wind_speed, np.shape(self.blade_pitch))
        if name == "wave_heading":
            return np.broadcast_to(self.inputs.wave_heading, self.time.shape)
        raise KeyError(name)

    def columns(self, names=CSV_COLUMNS) -> dict[str, np.ndarray]:
        return {n: np.asarray(self[n]) for n in names}

    def summary(self, names=CSV_COLUMNS[1:], t_from: float = 0.0) -> dict:
        keep = self.time >= t_from
        return {n: {"mean": float(np.mean(self[n][..., keep])), "std": float(np.std(self[n][..., keep])),
                    "unit": COLUMN_UNITS[n]} for n in names}

    def save(self, path) -> None:
        """CSV (units in the header) or NPZ, chosen by the suffix."""
        write_table(path, self.columns(), COLUMN_UNITS)


def lsim_lifted(disc: DiscreteModel, V: np.ndarray, x0: np.ndarray | None = None,
                rows: np.ndarray | None = None) -> np.ndarray:
    """Outputs y_k = C x_k + D v_{k-1} (v_{-1} = 0) for every step, exactly.

    V: (N, m) or (S, N, m) deviation inputs. rows: which outputs. Returns (…, N, p).
    The feedthrough of the previous input is a state of its own, s = [x; v_{k-1}], so the
    lifted operators of lifted.py (no feedthrough) apply as they are.
    """
    single = V.ndim == 2
    V = V[None] if single else V
    S, N, m = V.shape
    n = disc.Ad.shape[0]
    rows = np.arange(disc.C.shape[0]) if rows is None else np.asarray(rows)
    A = np.zeros((n + m, n + m))
    A[:n, :n] = disc.Ad
    B = np.vstack([disc.Bd, np.eye(m)])
    C = np.hstack([disc.C[rows], disc.D[rows]])
    s0 = np.zeros((S, n + m))
    if x0 is not None:
        s0[:, :n] = np.broadcast_to(x0, (S, n))
    Y = Lifted(A, B, C).run(V, s0).transpose(0, 2, 1)
    return Y[0] if single else Y


def folded_model(disc: DiscreteModel, params: ModelParams, heading) -> tuple[DiscreteModel, bool]:
    """With one heading and point waves (no lag, no window) the seven effective waves are multiples of the raw
    elevation: they fold into one input column (the lifted product costs O(m)). Returns the
    model and whether it folded."""
    if np.ndim(heading) or not params.point_waves:
        return disc, False
    factors = projection_matrix(heading)
    keep = list(range(N_WAVE, N_INPUTS))

    def fold(M):
        return np.column_stack([M[:, :N_WAVE] @ factors, M[:, keep]])

    return DiscreteModel(disc.Ad, fold(disc.Bd), disc.C, fold(disc.D), disc.dt, disc.continuous,
                         disc.Bd_accel), True


def input_model(disc: DiscreteModel, params: ModelParams, inputs: RunInputs):
    """The run's deviation inputs (S, N, m) and the model whose input columns they fill:
    disturbance_columns() in one array, then blade pitch and generator torque (open-loop
    commands)."""
    op = params.operating_point
    disc, cols = disturbance_columns(disc, params, inputs)
    V = np.empty((inputs.n_runs or 1, inputs.n_steps, len(cols) + 2))
    for i, col in enumerate(cols):
        V[:, :, i] = col
    V[:, :, -2] = np.atleast_2d(inputs.blade_pitch) - op["blade_pitch"]
    V[:, :, -1] = np.atleast_2d(inputs.generator_torque) - op["generator_torque"]
    return disc, V


def _limit_open_loop(limits: ActuatorLimits, beta, tau, op, dt):
    """Range and rate limits on an open-loop command series."""
    if limits.within(beta, tau, op["blade_pitch"], op["generator_torque"], dt):
        return beta, tau    # the common case: nothing to limit, skip the sequential pass
    b_prev, t_prev = op["blade_pitch"], op["generator_torque"]
    b_out, t_out = np.empty_like(beta), np.empty_like(tau)
    for k in range(len(beta)):
        b_prev, t_prev, _ = limits.apply(beta[k], tau[k], b_prev, t_prev, dt)
        b_out[k], t_out[k] = b_prev, t_prev
    return b_out, t_out


def observable_part(disc: DiscreteModel, rows) -> tuple:
    """The states the outputs `rows` depend on (the DoFs their equations reach through the
    couplings), and the model on them: z = Vb^T x with Vb a selection of identity columns.
    Exact: no state outside the set drives one inside it, so Ad keeps that block structure."""
    A = disc.continuous.A
    needed = set(np.flatnonzero(np.any(disc.C[rows] != 0, axis=0)))
    frontier = list(needed)
    while frontier:
        reached = set(np.flatnonzero(A[frontier].any(axis=0))) - needed
        needed |= reached
        frontier = list(reached)
    keep = sorted(needed)
    Vb = np.eye(N_STATES)[:, keep]
    return Vb, disc.Ad[np.ix_(keep, keep)], disc.Bd[keep], disc.C[rows][:, keep]


def _step_loop(disc: DiscreteModel, params: ModelParams, V: np.ndarray, controller: Controller,
               apply_limits: bool, x0) -> tuple[np.ndarray, np.ndarray, dict]:
    """Commands applied in closed loop, (S, N) blade pitch and torque (absolute), by the step
    loop over the observable part of the measured outputs."""
    op = params.operating_point
    dt = disc.dt
    rows = [STATE_NAMES.index(name) for name in controller.measured]
    limits = ActuatorLimits.from_params(params) if apply_limits else None
    every = steps_per_tick(controller, dt)
    S = V.shape[0]
    x0 = np.zeros((S, N_STATES)) if x0 is None else np.broadcast_to(x0, (S, N_STATES))
    Vb, Ar, Br, Cr = observable_part(disc, rows)
    Dm = disc.D[rows]
    Vd = V[:, :, :-2]                        # the disturbance columns
    reduced = ReducedLoop(Ar=Ar, Bu=Br[:, -2:], Cr=Cr, Du=Dm[:, -2:], W=Vd @ Br[:, :-2].T,
                          Md=Vd @ Dm[:, :-2].T, offsets=disc.continuous.offsets[rows], z0=x0 @ Vb)
    controller.reset()
    run = reduced.run_scalar if S == 1 else reduced.run_batch
    return run(controller, limits, every, dt, op)


def steps_per_tick(controller: Controller, dt: float) -> int:
    """Plant steps per control tick (the law's period on the step grid; at least 1)."""
    return 1 if controller.period is None else max(1, int(round(controller.period / dt)))


def _linear_law(controller: Controller | None, dt: float):
    """The law's LTI form when it offers one and runs every step (else None)."""
    if controller is None or steps_per_tick(controller, dt) > 1:
        return None
    return getattr(controller, "linear", lambda: None)()


def _shared(a: np.ndarray) -> np.ndarray | None:
    """The one row of an input that every run shares (no batch axis, or a broadcast one)."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return a
    return a[0] if a.shape[0] == 1 or a.strides[0] == 0 else None


def disturbance_columns(disc: DiscreteModel, params: ModelParams, inputs: RunInputs):
    """input_model() without the (S, N, m) array: the model and its disturbance columns
    (deviations), each (N,) when every run shares it, else (S, N)."""
    op = params.operating_point
    zeta = np.asarray(inputs.wave_elevation, dtype=float)
    disc, merged = folded_model(disc, params, inputs.wave_heading)
    row = _shared(zeta)
    if merged:
        waves = [zeta if row is None else row]
    elif row is not None:
        waves = list(effective_waves(row, inputs.wave_heading, params.wave_lag, inputs.dt,
                                     params.wave_window).T)
    else:
        eff = np.stack([effective_waves(z, inputs.wave_heading, params.wave_lag, inputs.dt,
                                        params.wave_window) for z in zeta])
        waves = [eff[:, :, i] for i in range(N_WAVE)]
    wind = _shared(inputs.wind_speed)
    wind = (np.asarray(inputs.wind_speed, dtype=float) if wind is None else wind) - op["wind_speed"]
    return disc, waves + [wind]


def _linear_closed_loop(disc, params, inputs, controller, law, rows, apply_limits, x0):
    """(beta, tau, Y, info) of a linear law run every step: one LTI closed loop for all runs,
    exact where no limit acts; the runs where one would act go through the step loop."""
    op = params.operating_point
    dt = inputs.dt
    u_op = np.array([op["blade_pitch"], op["generator_torque"]])
    offsets = disc.continuous.offsets
    measured = [STATE_NAMES.index(name) for name in controller.measured]
    folded, cols = disturbance_columns(disc, params, inputs)
    S, N = inputs.n_runs or 1, inputs.n_steps
    run_cols = [i for i, c in enumerate(cols) if c.ndim == 2]
    shared_cols = [i for i, c in enumerate(cols) if c.ndim == 1]
    if len(run_cols) == 1:
        per_run = cols[run_cols[0]][:, :, None]        # a view: no copy of the batch
    else:
        per_run = np.stack([cols[i] for i in run_cols], axis=-1) if run_cols else np.zeros((S, N, 0))
    shared = np.stack([cols[i] for i in shared_cols], axis=-1) if shared_cols else np.zeros((N, 0))
    Vb, Ar, Br, Cr = observable_part(folded, measured + rows)
    x0_full = np.zeros((1, N_STATES)) if x0 is None else np.atleast_2d(np.asarray(x0, dtype=float))
    if x0_full.shape[0] > 1 and _shared(x0_full) is not None:
        x0_full = x0_full[:1]
    system = loop_system(Ar, Br, Cr, folded.D[measured + rows], len(measured), law,
                         offsets[measured], u_op, x0_full @ Vb)
    beta, tau, Y = np.empty((S, N)), np.empty((S, N)), np.empty((S, N, len(rows)))
    results = [(beta, u_op[0]), (tau, u_op[1])] + [(Y[:, :, j], offsets[r]) for j, r in enumerate(rows)]
    limits = ActuatorLimits.from_params(params) if apply_limits else None

    def unlimited(b, t, *_):
        ok = law.within(b, t, dt)
        return ok & limits.within_each(b, t, u_op[0], u_op[1], dt) if limits else ok

    ok = solve(system, per_run, run_cols, shared, shared_cols, results, unlimited)
    todo = np.flatnonzero(~ok)
    info = {"linear_fast_path": True, "limited_runs": int(len(todo))}
    if len(todo):
        sub = _take_runs(inputs, todo)
        x0_sub = None if x0 is None else x0_full[todo] if x0_full.shape[0] > 1 else x0_full[0]
        disc_sub, V = input_model(disc, params, sub)
        b, t, more = _step_loop(disc_sub, params, V, controller, apply_limits, x0_sub)
        info.update(more)
        V[:, :, -2], V[:, :, -1] = b - u_op[0], t - u_op[1]
        beta[todo], tau[todo] = b, t
        Y[todo] = _outputs(disc_sub, V, x0_sub, rows) + offsets[rows]
    return beta, tau, Y, info


def _take_runs(inputs: RunInputs, runs) -> RunInputs:
    def take(a):
        return a[runs] if np.ndim(a) == 2 else a

    return RunInputs(inputs.dt, take(inputs.wave_elevation), take(inputs.wind_speed),
                     inputs.blade_pitch, inputs.generator_torque, inputs.wave_heading)


@dataclass
class _Reduced:
    Ad: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    D: np.ndarray


def _outputs(disc: DiscreteModel, V: np.ndarray, x0, rows) -> np.ndarray:
    """Deviation outputs `rows` (S, N, len(rows)) on the observable part of those rows only."""
    Vb, Ar, Br, Cr = observable_part(disc, rows)
    z0 = None if x0 is None else np.asarray(x0, dtype=float) @ Vb
    return lsim_lifted(_Reduced(Ar, Br, Cr, disc.D[rows]), V, z0)


@functools.cache
def _blas() -> ThreadpoolController:
    """The BLAS libraries loaded (numpy's, scipy's), found once: 0.14 ms a limit, not 5 ms."""
    return ThreadpoolController()


def simulate(params: ModelParams | LinearModel, inputs: RunInputs, controller: Controller | None = None,
             apply_limits: bool = True, x0: np.ndarray | None = None, outputs=None) -> SimResult:
    """Run the model of `params` (a parameter set or its built model) on `inputs`; `outputs`
    selects result names (default all).

    BLAS runs on one thread here: a multi-threaded BLAS splits its sums by its thread count,
    so a result would differ in the last bits between hosts and executors (Dask's nanny starts
    workers with one thread, a process here has every core). Studies run in parallel across
    runs, not inside one."""
    with _blas().limit(limits=1):
        return _simulate(params, inputs, controller, apply_limits, x0, outputs)


def _simulate(params, inputs, controller, apply_limits, x0, outputs) -> SimResult:
    model = model_of(params)
    params = model.params
    if not model.is_linear:
        return _simulate_stepwise(model, inputs, controller, apply_limits, x0)
    disc = model.discretize(inputs.dt)
    op = params.operating_point
    info = {}
    names = RESULT_NAMES if outputs is None else tuple(outputs)
    rows = [RESULT_NAMES.index(n) for n in names]
    law = _linear_law(controller, inputs.dt)
    if law is not None:
        beta, tau, Y, info = _linear_closed_loop(disc, params, inputs, controller, law, rows,
                                                 apply_limits, x0)
    else:
        disc, V = input_model(disc, params, inputs)
        if controller is not None:
            beta, tau, info = _step_loop(disc, params, V, controller, apply_limits, x0)
            info = {"linear_fast_path": False, **info}
        else:
            beta = np.broadcast_to(np.atleast_2d(inputs.blade_pitch), V.shape[:2]).copy()
            tau = np.broadcast_to(np.atleast_2d(inputs.generator_torque), V.shape[:2]).copy()
            if apply_limits:
                limits = ActuatorLimits.from_params(params)
                for s in range(V.shape[0]):
                    beta[s], tau[s] = _limit_open_loop(limits, beta[s], tau[s], op, inputs.dt)
        V[:, :, -2] = beta - op["blade_pitch"]
        V[:, :, -1] = tau - op["generator_torque"]
        Y = _outputs(disc, V, x0, rows) + model.offsets[rows]
    single = inputs.n_runs is None
    if single:
        Y, beta, tau = Y[0], beta[0], tau[0]
    return SimResult(inputs.time, Y, beta, tau, inputs, names, info)


def _simulate_stepwise(model, inputs, controller, apply_limits, x0) -> SimResult:
    """Step loop through Plant (the nonlinear rotor-speed-scaled gyroscopic variant)."""
    if inputs.n_runs is not None:
        raise InputError("gyroscopic.mode rotor_speed_scaled: batches of runs are not supported")
    plant = Plant(model, inputs.dt, apply_limits)
    plant.reset(x0)
    return run_plant(plant, inputs, controller)


def run_plant(plant, inputs: RunInputs, controller: Controller | None = None, start: int = 0,
              reset: bool = True, at: tuple[int, Callable[[], None]] | None = None) -> SimResult:
    """Any plant with the per-step API (core.plant.Plant, core.openfast.plant.OpenFastPlant)
    stepped over `inputs`: the law at its ticks, else the open-loop commands. A plant with a
    sea and wind of its own (`own_disturbance`) is given none; the result holds the ones it had.
    From step `start` on (a branch of a checkpoint at start*dt: the result covers the steps
    from there), the law reset there unless `reset` is false (it goes on from its state).
    `at` = (k, fn): fn() before step k (a checkpoint's time)."""
    N = inputs.n_steps
    Y = np.empty((N - start, N_STATES))
    beta, tau = np.empty(N - start), np.empty(N - start)
    heading = np.broadcast_to(inputs.wave_heading, (N,))
    own = getattr(plant, "own_disturbance", False)
    seen = np.empty((N - start, 4)) if own else None
    if controller is not None:
        if reset:
            controller.reset()
        rows = [STATE_NAMES.index(n) for n in controller.measured]
        every = steps_per_tick(controller, inputs.dt)
    cmd = None
    for j, k in enumerate(range(start, N)):
        if at is not None and k == at[0]:
            at[1]()
        Y[j] = plant.outputs()
        if own:
            seen[j] = plant.disturbance()
        if controller is None:
            cmd = (inputs.blade_pitch[k], inputs.generator_torque[k])
        elif k % every == 0 or cmd is None:
            cmd = controller.update(k * inputs.dt, [Y[j, i] for i in rows])
        plant.step(inputs.wave_elevation[k], heading[k], inputs.wind_speed[k], *cmd)
        beta[j], tau[j] = plant.beta, plant.tau
    if own:
        tail = RunInputs(inputs.dt, seen[:, 0], seen[:, 3], inputs.blade_pitch[start:],
                         inputs.generator_torque[start:], float(seen[0, 2]) if N > start else 0.0, seen[:, 1])
    elif start == 0:
        tail = inputs
    else:
        tail = RunInputs(inputs.dt, inputs.wave_elevation[start:], inputs.wind_speed[start:],
                         inputs.blade_pitch[start:], inputs.generator_torque[start:], heading[start:],
                         None if inputs.wave_elevation_rate is None else inputs.wave_elevation_rate[start:])
    return SimResult(inputs.time[start:], Y, beta, tau, tail)


__all__ = ["RunInputs", "SimResult", "simulate", "run_plant", "lsim_lifted", "Controller", "DOFS"]
