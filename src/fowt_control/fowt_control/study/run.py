"""One run of a study -> one row of statistics; a chunk of runs -> its rows.

The run itself is `fowt simulate`'s: Scenario inputs, the law of laws.make_law with the
study's gains, fowt_sim.core.simulate (the exact LTI path where no limit acts, the step loop
where one does); with the plant `openfast`, OpenFAST in a child process of its own stepped by
the same law (core.simulate.run_plant), its deck prepared in a temporary folder. A run that
raises, or whose outputs are not finite, is a row with its error text and no statistics:
the study goes on.
"""

from __future__ import annotations

import functools
import json
import math
import shutil
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fowt_sim.core.actuators import ActuatorLimits
from fowt_sim.core.openfast import options as openfast
from fowt_sim.core.openfast.checkpoint import Checkpoint
from fowt_sim.core.openfast.outfile import read_out
from fowt_sim.core.openfast.plant import OpenFastPlant
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario, ScenarioConfig
from fowt_sim.core.simulate import run_plant, simulate
from fowt_sim.run_recording import write_recording

from ..analysis.loads import LOAD_CHANNELS, mean_power, run_loads
from ..laws import hub_wind, make_law

ACTUATORS = ("blade_pitch", "generator_torque")
ACTUATOR_STATS = ("travel", "max_rate", "limit_hits")
# The run's inputs as they appear in a row (gains as JSON text: one column for every law).
INPUT_COLUMNS = ("run_id", "plant", "model", "sea_state", "hs", "tp", "gamma", "heading", "wind",
                 "turbulence", "controller", "law", "gains", "seed")


def stat_columns(study: dict) -> list[str]:
    """The statistics of a row; with OpenFAST among the plants its DELs and mean electrical
    power too (empty in the rows of the linear plant, which has no structural loads)."""
    cols = [f"{c}_{s}" for c in study["channels"] for s in study["statistics"]]
    cols += [f"{a}_{s}" for a in ACTUATORS for s in ACTUATOR_STATS]
    return cols + ([f"{name}_DEL" for name, _ in LOAD_CHANNELS.values()] + ["GenPwr_mean"]
                   if "openfast" in study.get("plants", ()) else [])


@functools.lru_cache(maxsize=8)
def _params(path: str):
    return load_params(path)


def _law(run: dict, params, inputs):
    """The run's law; a DISCON library's period is the step, its hub wind the run's."""
    discon = run.get("discon")
    if discon is None:
        return make_law(run["law"], params, None, **run["gains"])
    return make_law(run["law"], params, inputs.dt, inputs.dt, discon=tuple(discon),
                    wind=hub_wind(inputs.wind_speed, inputs.dt), say=lambda text: None, **run["gains"])


def _actuator_stats(name, applied, low, high, rate, dt) -> dict:
    """Travel (sum of |steps|), largest rate, and steps where a range or rate limit holds it."""
    steps = np.abs(np.diff(applied))
    tol = 1e-9 * max(1.0, abs(high))
    at_range = (applied <= low + tol) | (applied >= high - tol)
    at_rate = np.concatenate([[False], steps >= rate * dt * (1 - 1e-9)])
    return {f"{name}_travel": float(steps.sum()), f"{name}_max_rate": float(steps.max(initial=0.0) / dt),
            f"{name}_limit_hits": int(np.count_nonzero(at_range | at_rate))}


@dataclass
class Case:
    """The runs of one case (plant, model, sea, heading, wind, seed) on OpenFAST with
    `checkpoints`: the first controller's run (the trunk) writes a checkpoint at the branch
    time (at most the transient's end), every other controller's run restarts from it with
    its law switched on there, so a case pays OpenFAST's initialisation and the time before
    the branch once."""

    folder: Path
    trunk_only: bool = False        # the trunk's row is done (a resumed study): no row of it
    checkpoint: Checkpoint | None = None


def _statistics(study: dict, run: dict, case: Case | None = None) -> dict:
    params = _params(run["model_path"])
    n_steps = int(round(study["duration"] / study["dt"]))
    config = ScenarioConfig(sea_state=run["sea_state"], hs=run["hs"], tp=run["tp"], gamma=run["gamma"],
                            heading=run["heading"], wind=run["wind"], turbulence=run["turbulence"],
                            seed=run["seed"], duration=study["duration"])
    scenario = Scenario(config, params)
    inputs = scenario.inputs(n_steps, study["dt"])
    branched_at = case.checkpoint.time if case and case.checkpoint else None    # None: the trunk
    kept = _kept_as(study, run)
    result, row = _result(study, run, case, params, scenario, inputs, kept)
    if result is None:
        return {}
    keep = result.time >= study["transient"]
    for channel in study["channels"]:
        y = result[channel][keep]
        if not np.all(np.isfinite(y)):
            raise FloatingPointError(f"{channel}: non-finite output (the run diverged)")
        values = {"mean": y.mean(), "std": y.std(), "min": y.min(), "max": y.max()}
        row.update({f"{channel}_{s}": float(values[s]) for s in study["statistics"]})
    lim = ActuatorLimits.from_params(params)
    row.update(_actuator_stats("blade_pitch", result.blade_pitch[keep], lim.beta_min, lim.beta_max,
                               lim.beta_rate, study["dt"]))
    row.update(_actuator_stats("generator_torque", result.generator_torque[keep], lim.tau_min,
                               lim.tau_max, lim.tau_rate, study["dt"]))
    info = result.limit_steps      # which path ran: the exact LTI one, or the step loop
    if run["plant"] == "openfast":
        row["step_loop"] = True
        row["branched_at"] = branched_at
    elif info.get("linear_fast_path"):
        row["step_loop"] = bool(info.get("limited_runs", 0))
    else:
        row["step_loop"] = "linear_fast_path" in info
    if kept:
        _record(study, run, params, inputs, result, kept)
    return row


@contextmanager
def _law_of(run: dict, params, inputs):
    """The run's law, closed after (a DISCON library is unloaded)."""
    law = _law(run, params, inputs)
    try:
        yield law
    finally:
        getattr(law, "close", lambda: None)()


def _result(study: dict, run: dict, case, params, scenario, inputs, kept):
    """(the run's result, its row so far: OpenFAST's loads); (None, {}) for a trunk that only
    runs to the branch time."""
    with _law_of(run, params, inputs) as law:
        if run["plant"] == "openfast":
            return _openfast(study, scenario, inputs, law, params, case, kept)
        return simulate(params, inputs, controller=law, apply_limits=study["limits"],
                        outputs=study["channels"]), {}


def _record(study: dict, run: dict, params, inputs, result, kept: Path) -> None:
    """The run's recording (keep: recordings). The linear plant's run is made again with every
    output: the row's run computes the study's channels only, and keeps its bits with or
    without the key. A branch's recording begins at the branch time."""
    if run["plant"] != "openfast":
        with _law_of(run, params, inputs) as law:
            result = simulate(params, inputs, controller=law, apply_limits=study["limits"])
    op = params.operating_point
    write_recording(result, kept.with_suffix(".mcap"), params.gyroscopic["gearbox_ratio"],
                    (op["blade_pitch"], op["generator_torque"]))


def _kept_as(study: dict, run: dict) -> Path | None:
    """recordings/run-NNNNN (no suffix) of a study that keeps recordings, else None."""
    folder = study.get("recordings_dir")
    return Path(folder) / f"run-{run['run_id']:05d}" if folder else None


def _openfast(study: dict, scenario, inputs, law, params, case: Case | None, kept: Path | None):
    """OpenFAST stepped by the law, and the DELs of its .out's load channels and its mean power
    after the transient (analysis.loads); its deck and output files in a folder removed after
    (`_run_folder`), its .out copied to `kept`.out first when kept. None for a trunk that runs
    only to the branch time (`Case.trunk_only`)."""
    settings = study["openfast"]
    with _run_folder(case) as folder:
        sea, wind = openfast.sea_and_wind(scenario, study["duration"], settings["sea"])
        config = openfast.OpenFastConfig(settings["deck"], folder, None, sea, wind)
        restart = case and case.checkpoint
        with OpenFastPlant(params, config, study["dt"], study["duration"], restart=restart) as plant:
            if case is None:
                result = run_plant(plant, inputs, law)
            elif restart is None:
                result = _trunk(plant, inputs, law, study["checkpoints"], case)
            else:
                result = run_plant(plant, inputs, law, start=restart.step)
        if result is None:
            return None, {}
        if kept:
            shutil.copyfile(plant.out_path, kept.with_suffix(".out"))
        channels = read_out(plant.out_path).channels
        return result, {**run_loads(channels, study["transient"]), **mean_power(channels, study["transient"])}


@contextmanager
def _run_folder(case: Case | None):
    """A run's folder, removed after; a trunk's is the case's, whose .out its branches begin with."""
    if case is not None and case.checkpoint is None:
        yield case.folder / "trunk"
        return
    with tempfile.TemporaryDirectory(prefix="fowt-study-openfast-", dir=case and case.folder) as folder:
        yield folder


def _trunk(plant, inputs, law, branch_time: float, case: Case):
    """The trunk: the law from 0, the case's checkpoint at the branch time on the way (only up
    to there when the trunk's row is done: `case.trunk_only`)."""
    branch = int(np.searchsorted(inputs.time, branch_time))

    def write():
        case.checkpoint = plant.checkpoint(case.folder / "branch")

    if case.trunk_only:
        run_plant(plant, inputs.head(branch), law)
        return write()
    return run_plant(plant, inputs, law, at=(branch, write))


def run_case(study: dict, runs: list[dict]) -> list[dict]:
    """The rows of one case's runs, the first the trunk (`Case`); a trunk whose row is done
    already (`trunk_only`, a resumed study) runs to the branch time and gives no row. A trunk
    that fails fails its branches: each row says why."""
    with tempfile.TemporaryDirectory(prefix="fowt-study-case-") as folder:
        case = Case(Path(folder), trunk_only=bool(runs[0].get("trunk_only")))
        rows = [run_row(study, runs[0], case)]
        failed = f"CheckpointError: the trunk ({runs[0]['controller']}) failed: {rows[0]['error']}"
        rows += [run_row(study, run, case) if case.checkpoint else _failed(run, failed) for run in runs[1:]]
        return rows[1:] if case.trunk_only else rows


def _inputs(run: dict) -> dict:
    row = {k: run[k] for k in INPUT_COLUMNS if k != "gains"}
    row["gains"] = json.dumps(run["gains"], sort_keys=True)
    return row


def _failed(run: dict, error: str) -> dict:
    return {**_inputs(run), "error": error, "wall_s": 0.0}


def run_row(study: dict, run: dict, case: Case | None = None) -> dict:
    """The row of one run: its inputs, then its statistics or its error."""
    row = _inputs(run)
    start = time.perf_counter()
    try:
        row.update(_statistics(study, run, case))
        row["error"] = None
    except Exception as exc:  # noqa: BLE001 - a failed run is a row, not the end of the study
        row["error"] = f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else ''}"
    row["wall_s"] = time.perf_counter() - start
    return row


def run_chunk(study: dict, runs: list[dict]) -> list[dict]:
    """The unit of work of every executor (in-process, process pool, Dask task); the same
    rows on each, whatever its BLAS threads (core.simulate pins them)."""
    if study.get("checkpoints") and runs and runs[0]["plant"] == "openfast":
        return run_case(study, runs)
    return [run_row(study, run) for run in runs]


def runs_per_task(study: dict, target_steps: float = 600_000) -> int:
    """Runs batched into one task: about target_steps plant steps (a few s in the step loop
    at ~5 us a step), so the per-task overhead of a pool or a scheduler stays small; one run a
    task where OpenFAST runs (minutes each)."""
    if study.get("runs_per_task"):
        return study["runs_per_task"]
    if "openfast" in study.get("plants", ()):
        return 1
    return max(1, int(target_steps // math.ceil(study["duration"] / study["dt"])))


CONTROLLER_KEYS = ("controller", "law", "gains", "discon")


def tasks(study: dict, runs: list[dict], todo: list[dict]) -> list[list[dict]]:
    """The chunks of the runs to do, `runs_per_task` runs each; with `checkpoints`, each
    OpenFAST case (every input but the controller) one chunk led by its trunk, the case's
    first controller in the study's order, whatever was done before (a done one runs to the
    branch time as `trunk_only`): the branches' start does not depend on a resume."""
    size = runs_per_task(study)
    if not study.get("checkpoints"):
        return [todo[i:i + size] for i in range(0, len(todo), size)]
    wanted = {run["run_id"] for run in todo}
    cases: dict[str, list[dict]] = {}
    for run in runs:
        case = {k: v for k, v in run.items() if k not in CONTROLLER_KEYS + ("run_id",)}
        key = json.dumps(case, sort_keys=True)
        cases.setdefault(key, []).append(run)
    chunks = []
    for first, *others in cases.values():
        left = [run for run in others if run["run_id"] in wanted]
        if first["plant"] != "openfast":
            chunks += [[run] for run in [first, *others] if run["run_id"] in wanted]
        elif left or first["run_id"] in wanted:
            chunks.append([first if first["run_id"] in wanted else {**first, "trunk_only": True}, *left])
    return chunks
