"""`fowt experiment`: the paper's identification experiment, end to end (`make run`).

1. Excite the plant through the ROS 2 graph as in Fig. 4 (chirps on blade pitch and
   generator torque, SSN 6 waves at 30 deg, wind around 14 m/s with steps), 1200 s of
   simulated time in lockstep, recorded to a rosbag2 MCAP.
2. Identify Eqs. (26)-(32) from the recording (ARX, train 0-600 s, validate 600-1200 s).
3. Validate the identified parameter file against the recording and write the report.

With `--plant openfast` the plant is OpenFAST itself (the reference model the paper
identified its Eqs. (33)-(35) from) behind the same topics, excited as its closed loops will
run (OPENFAST_EXCITATION, 2400 s), identified by ARX and OE after OpenFAST's start-up
transient (surge settles over the first TRANSIENT seconds; a quarter of a shorter run),
surge, sway and yaw from the prior where the run cannot identify them, the bundled parameter
file (the paper's coefficients) validated against the run as well, and OpenFAST's own .out
beside the recording. Then section 6.2 closed on OpenFAST: the pitch PD designed on the
identified model (`fowt design`), run on OpenFAST open loop, with that PD and with the
paper's PD in both signs at SSN 6, section 6.2's sea (`fowt verify`, `--verify-duration`
each; `--verify-only PARAMS` runs just that step), into the report.
"""

from __future__ import annotations

import time
from pathlib import Path

from fowt_msgs_py.checks import InputError, user_file
from fowt_sim.commandline import Parser, command, fail, number

from .common import DOMAIN_ID, graph_domain

WIND_STEPS = "150:1.0,450:-1.5,750:1.0,1050:-0.5"     # s:m/s, Fig. 4's small steps
TRANSIENT = 200.0      # s: OpenFAST's start-up (surge overshoots to ~36 m; reference README)
# --plant openfast excites OpenFAST as its closed loops will run (measured, docs/guides/
# openfast-in-the-loop.md): steady wind, as the verification's, since with torque held each
# wind step moves the rotor's operating point; blade-pitch chirps up to 3 deg, near the PDs'
# swings, against the waves' pitch; a broad sea (Hs 4.5 m, Tp 9 s, gamma 1) covering SSN 5's
# band and SSN 6's; 2400 s, so each half holds four sweeps.
OPENFAST_EXCITATION = ["--hs", "4.5", "--tp", "9", "--gamma", "1", "--chirp-pitch-amplitude", "3"]
DURATION = {"linear": 1200.0, "openfast": 2400.0}     # s


def build_parser() -> Parser:
    p = Parser(prog="fowt experiment", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/experiment", help="output directory")
    p.add_argument("--duration", type=number(60, 7200, unit="s"), default=None,
                   help="[s] (default 1200; 2400 with --plant openfast)")
    p.add_argument("--dt", type=number(0, 0.1, low_open=True, unit="s"), default=0.05,
                   help="plant step and control period [s] (default 0.05, the reference run's output step)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--method", choices=("arx", "oe", "both"), default=None,
                   help="identification (default arx; with --plant openfast both)")
    p.add_argument("--plant", choices=("linear", "openfast"), default="linear",
                   help="linear: the paper's model (default); openfast: OpenFAST itself "
                        "(`make openfast` first; tens of minutes of wall time for 1200 s)")
    p.add_argument("--deck", default=None, metavar="DIR",
                   help="--plant openfast: the deck (default: the bundled ITI barge deck)")
    p.add_argument("--verify-duration", type=number(0, 7200, unit="s"), default=600.0,
                   help="--plant openfast: each verification run on OpenFAST [s] (default 600; 0: no "
                        "verification)")
    p.add_argument("--verify-runs", default=None, metavar="RUNS",
                   help="--plant openfast: the verification's runs (fowt verify --runs)")
    p.add_argument("--no-step-test", dest="step_test", action="store_false",
                   help="--plant openfast: the verification without its blade-pitch step test")
    p.add_argument("--verify-only", metavar="PARAMS", default=None,
                   help="--plant openfast: only the verification of this parameter file (design, "
                        "OpenFAST open loop and with the PD, the report), into --out")
    p.add_argument("--domain-id", type=DOMAIN_ID, default=None,
                   help="ROS_DOMAIN_ID for the graphs (default: the first free one from $ROS_DOMAIN_ID on)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress of the run and the identification on stderr (a bar on a "
                        "terminal, a line every few seconds otherwise)")
    return p


def _step(title: str):
    print(f"\n=== {title}", flush=True)
    return time.perf_counter()


def _failed(step: str, code: int) -> int:
    """Errors go to stderr (progress stays on stdout); the step's own message came before."""
    return fail("fowt experiment", f"{step} failed (exit {code})", code)


def _steps(args, out: Path) -> list:
    """(timing key, what, title, command, argv) of each step in order."""
    from fowt_control.bringup.launcher import launch_main

    from ..identification.data import load_series
    from .identify import identify_main
    from .report import report_main
    from .validate import validate_main

    bag, quiet = out / "run.mcap", (["--quiet"] if args.quiet else [])
    openfast = args.plant == "openfast"
    method = args.method or ("both" if openfast else "arx")
    first = min(TRANSIENT, args.duration / 4) if openfast else 0.0      # OpenFAST's start left out
    # OpenFAST's surge, sway and yaw are beyond the linear model (a 24 m mean drift, yaw to 16
    # deg): where they cannot be identified the prior's equation is kept, and the report says so
    allow_prior = ["--allow-prior", "surge,sway,yaw"] if openfast else []
    half = first + (args.duration - first) / 2
    excitation = (OPENFAST_EXCITATION if openfast else ["--sea-state", "6", "--wind-steps", WIND_STEPS])
    launch = ["--mode", "lockstep", "--duration", str(args.duration), "--controller", "chirp",
              "--dt", str(args.dt), "--control-period", str(args.dt), *excitation,
              "--heading", "30", "--wind", "14",
              "--seed", str(args.seed), "--record", str(bag), "--overwrite", *quiet]
    launch += ["--domain-id", str(args.domain_id)] if args.domain_id is not None else []
    if openfast:
        launch += ["--plant", "openfast", "--openfast-run-dir", str(out / "openfast")]
        launch += ["--deck", args.deck] if args.deck else []
    recording = {}

    def read_once():      # the recording, read once (one pass, mcap_io.bulk) for the steps after it
        if "run" not in recording:
            recording["run"] = load_series(bag)
        return recording["run"]

    # (identify's coupled re-simulation is validate's figures: drawn there, not twice)
    steps = [
        ("record", "the ROS graph", f"excite and record {args.duration:.0f} s of the {args.plant} "
         f"plant through ROS 2 (lockstep) -> {bag}", launch_main, launch),
        ("identify", "identification", f"identify Eqs. (26)-(32) by {method.upper()} (train "
         f"{first:g}-{half:g} s, validate {half:g}-{args.duration:g} s)",
         lambda argv: identify_main(argv, run=read_once(), coupled_plots=False),
         [str(bag), "--train", f"{first:g}:{half:g}", "--validate", f"{half:g}:{args.duration:g}",
          "--method", method, "--dt-id", "0.1", "--out", str(out / "identified.yaml"), *allow_prior,
          "--plots", str(out / "plots"), "--summary", str(out / "identification.json"), *quiet]),
        ("validate", "validation", "re-simulate the identified model against the recording",
         lambda argv: validate_main(argv, run=read_once()),
         [str(bag), "--params", str(out / "identified.yaml"), "--from", f"{half:g}",
          "--plots", str(out / "plots"), "--summary", str(out / "validation.json")])]
    if openfast:      # the paper's own coefficients against the model they were identified from
        steps.append(("validate bundled", "validation of the bundled file", "re-simulate the bundled "
                      "parameter file (the paper's Eqs. (33)-(35)) against the OpenFAST run",
                      lambda argv: validate_main(argv, run=read_once()),
                      [str(bag), "--params", "nrel5mw_itibarge.yaml", "--from", f"{half:g}",
                       "--summary", str(out / "validation_bundled.json")]))
    if openfast and args.verify_duration:
        steps.append(_verify_step(args, out, str(out / "identified.yaml")))
    return steps + [("report", "the report", "report", report_main, [str(out)])]


def _verify_step(args, out: Path, params: str) -> tuple:
    """Design on `params` and run it on OpenFAST at SSN 6 (section 6.2's sea; seed + 1) in
    steady wind (fowt verify)."""
    from .verify import verify_main

    argv = [params, "--out", str(out / "verify"), "--duration", f"{args.verify_duration:g}",
            "--seed", str(args.seed + 1), "--dt", str(args.dt), "--sea-state", "6", "--heading", "30"]
    argv += ["--deck", args.deck] if args.deck else []
    argv += ["--runs", args.verify_runs] if args.verify_runs else []
    argv += [] if args.step_test else ["--no-step-test"]
    argv += ["--domain-id", str(args.domain_id)] if args.domain_id is not None else []
    argv += ["--quiet"] if args.quiet else []
    return ("verify", "the verification on OpenFAST", f"design the pitch PD on {Path(params).name} "
            f"and run it on OpenFAST ({args.verify_duration:g} s each: open loop, designed, the paper's PD "
            "in both signs)",
            verify_main, argv)


@command("fowt experiment")
def main(argv):
    args = build_parser().parse_args(argv)
    args.duration = args.duration or DURATION[args.plant]
    out = Path(args.out)
    with user_file(out, "create the directory"):
        out.mkdir(parents=True, exist_ok=True)
    args.domain_id = graph_domain(args)
    timings = {}
    from .report import report_main

    if args.verify_only and args.plant != "openfast":
        raise InputError("--verify-only runs on OpenFAST: add --plant openfast")
    steps = (_steps(args, out) if not args.verify_only else
             [_verify_step(args, out, args.verify_only),
              ("report", "the report", "report", report_main, [str(out), "--params", args.verify_only])])
    for i, (key, what, title, run, step_argv) in enumerate(steps, 1):
        start = _step(f"{i}/{len(steps)} {title}")
        code = run(step_argv)
        if code != 0:
            return _failed(what, code)
        timings[key] = time.perf_counter() - start
    print("\nwall time: " + ", ".join(f"{k} {v:.1f} s" for k, v in timings.items()))
    print(f"outputs in {out}/: run.mcap, identified.yaml, plots/, report.html"
          + (", openfast/ (OpenFAST's own files)" if args.plant == "openfast" else ""))
    return 0
