"""`fowt simulate`: a headless batch run, written to CSV/NPZ, summarized as JSON."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fowt_msgs_py.checks import InputError
from fowt_sim.commandline import Parser, command, number
from fowt_sim.core.openfast import checkpoint
from fowt_sim.core.openfast.plant import OpenFastPlant
from fowt_sim.core.params import load_params
from fowt_sim.core.scenario import Scenario
from fowt_sim.core.simulate import CSV_COLUMNS, DOF_COLUMNS, run_plant, simulate
from fowt_sim.progress import Progress
from fowt_sim.recordings import read_recording
from fowt_sim.run_arguments import (
    add_plant_arguments,
    add_scenario_arguments,
    openfast_config,
    resolve_plant_arguments,
    scenario_config,
)

from ..laws import describe, hub_wind, laws_for, make_law
from .common import print_json


def build_parser() -> Parser:
    p = Parser(prog="fowt simulate", description="Simulate the FOWT model headless (no ROS).")
    p.add_argument("--params", help="parameter file (default: the bundled NREL 5-MW ITI barge)")
    p.add_argument("--duration", type=number(0, 1e6, low_open=True, unit="s"), default=600.0, help="[s]")
    p.add_argument("--dt", type=number(0, 1.0, low_open=True, unit="s"), default=None,
                   help="step [s] (default 0.01; with --plant openfast the deck's DT)")
    # (the chirp commands are --excitation chirp: the scenario's, open loop)
    p.add_argument("--controller", choices=laws_for("period"), default="off",
                   help=describe(laws_for("period")))
    p.add_argument("--discon-library", help="rosco: the library (default: the rosco wheel's libdiscon.so)")
    p.add_argument("--discon-infile", help="rosco: its input file (default: the bundled NREL-5MW DISCON.IN)")
    p.add_argument("--control-period", type=number(0, 10.0, low_open=True, unit="s"),
                   help="controller period [s] (default: every step)")
    p.add_argument("--no-limits", action="store_true",
                   help="do not apply the parameter file's actuator limits (--plant openfast applies none)")
    p.add_argument("--checkpoint-at", type=number(0, 1e6, low_open=True, unit="s"),
                   help="--plant openfast: write OpenFAST's checkpoint at this time [s] "
                        "(at --checkpoint-root; default the run folder's checkpoint.chkp)")
    p.add_argument("--checkpoint-root", help="where --checkpoint-at writes it (ROOT.chkp and ROOT.json)")
    p.add_argument("--restart", metavar="ROOT",
                   help="--plant openfast: branch from the checkpoint ROOT.chkp (of the same deck, sea, wind "
                        "and duration): the run and its time series start at its time, the controller "
                        "switched on there")
    p.add_argument("--out", help="write the time series (.csv or .npz)")
    p.add_argument("--json", action="store_true", help="print a summary (mean, std per DoF)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or lines (on stderr)")
    add_scenario_arguments(p)
    add_plant_arguments(p)
    return p


class Reporting:
    """A law that also moves `progress` on, to the simulated time of its ticks, every
    `step` seconds (a law run in the step loop; the lifted fast paths take well under a second)."""

    def __init__(self, law, progress: Progress, step: float):
        self._law, self._progress, self._step, self._next = law, progress, step, 0.0

    def __getattr__(self, name):
        return getattr(self._law, name)

    def update(self, t, y):
        if t >= self._next:
            self._progress.update(t)
            self._next = t + self._step
        return self._law.update(t, y)


def _run(args, params, scenario, inputs, law):
    """The linear model's batch simulator, or OpenFAST stepped through the same per-step API."""
    if args.plant == "linear":
        return simulate(params, inputs, controller=law, apply_limits=not args.no_limits)
    config = openfast_config(args, scenario, args.duration)
    restart = args.restart_record
    with OpenFastPlant(params, config, args.dt, args.duration, restart=restart) as plant:  # no design limits
        at = None
        if args.checkpoint_at is not None:
            root = Path(args.checkpoint_root or Path(config.run_dir) / "checkpoint")
            at = (int(round(args.checkpoint_at / args.dt)), lambda: _say_checkpoint(plant.checkpoint(root)))
        return run_plant(plant, inputs, law, start=restart.step if restart else 0, at=at)


def _say_checkpoint(record) -> None:
    print(f"fowt simulate: OpenFAST's checkpoint at {record.time:g} s: {record.root}.chkp", file=sys.stderr)


def _checkpoint_arguments(args):
    """Before anything runs: the flags' plant, the checkpoint's time within the run, and the
    checkpoint --restart names (its record: CheckpointError names what is wrong)."""
    asked = [f for f in ("checkpoint_at", "checkpoint_root", "restart") if getattr(args, f) is not None]
    if asked and args.plant != "openfast":
        raise InputError(f"--{asked[0].replace('_', '-')}: OpenFAST's checkpoints need --plant openfast")
    at, dt = args.checkpoint_at, args.dt
    if at is not None and not at < args.duration:
        raise InputError(f"--checkpoint-at: {at:g} s is not within the {args.duration:g} s run")
    if at is not None and abs(at / dt - round(at / dt)) > 1e-9:
        raise InputError(f"--checkpoint-at: {at:g} s is not a multiple of the step {dt:g} s")
    record = checkpoint.load(args.restart.removesuffix(".chkp")) if args.restart else None
    if record and at is not None and at <= record.time:
        raise InputError(f"--checkpoint-at: {at:g} s is not after the restart's {record.time:g} s")
    return record


@command("fowt simulate")
def main(argv):
    args = build_parser().parse_args(argv)
    resolve_plant_arguments(args)
    args.restart_record = _checkpoint_arguments(args)
    params = load_params(args.params)
    n_steps = int(round(args.duration / args.dt))
    if n_steps > 20_000_000:
        raise InputError(f"--duration/--dt: {n_steps} steps, more than the 20,000,000 allowed")
    scenario = Scenario(scenario_config(args, args.duration), params, read_recording)
    inputs = scenario.inputs(n_steps, args.dt)
    controller = make_law(args.controller, params, args.control_period, args.dt,
                          (args.discon_library, args.discon_infile), hub_wind(inputs.wind_speed, args.dt))
    start = time.perf_counter()
    with Progress("fowt simulate", args.duration, "s simulated", args.quiet) as progress:
        try:
            law = None if controller is None else Reporting(controller, progress, args.duration / 200)
            result = _run(args, params, scenario, inputs, law)
        finally:
            getattr(controller, "close", lambda: None)()
        progress.update(args.duration)
    wall = time.perf_counter() - start
    if args.out:
        result.save(args.out)
    if args.json:
        summary = result.summary(DOF_COLUMNS + CSV_COLUMNS[8:])
        print_json({
            "params": params.source, "plant": args.plant, "duration_s": args.duration, "dt_s": args.dt,
            "controller": args.controller, "seed": args.seed, "sea_state": scenario.sea()
            if scenario.config.wave != "none" else None,
            "wall_time_s": wall, "real_time_factor": args.duration / wall if wall > 0 else None,
            "summary": summary,
        })
    return 0
