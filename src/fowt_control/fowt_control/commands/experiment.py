"""`fowt experiment`: the paper's identification experiment, end to end (`make run`).

1. Excite the plant through the ROS 2 graph as in Fig. 4 (chirps on blade pitch and
   generator torque, SSN 6 waves at 30 deg, wind around 14 m/s with steps), 1200 s of
   simulated time in lockstep, recorded to a rosbag2 MCAP.
2. Identify Eqs. (26)-(32) from the recording (ARX, train 0-600 s, validate 600-1200 s).
3. Validate the identified parameter file against the recording and write the report.
"""

from __future__ import annotations

import time
from pathlib import Path

from fowt_msgs_py.checks import user_file
from fowt_sim.commandline import Parser, command, fail, number

WIND_STEPS = "150:1.0,450:-1.5,750:1.0,1050:-0.5"     # s:m/s, Fig. 4's small steps


def build_parser() -> Parser:
    p = Parser(prog="fowt experiment", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/experiment", help="output directory")
    p.add_argument("--duration", type=number(60, 7200, unit="s"), default=1200.0, help="[s]")
    p.add_argument("--dt", type=number(0, 0.1, low_open=True, unit="s"), default=0.05,
                   help="plant step and control period [s] (default 0.05, the reference run's output step)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--method", choices=("arx", "oe", "both"), default="arx")
    p.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID for the graph")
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


@command("fowt experiment")
def main(argv):
    from fowt_control.bringup.launcher import launch_main

    from .identify import identify_main
    from .report import report_main
    from .validate import validate_main

    args = build_parser().parse_args(argv)
    out = Path(args.out)
    with user_file(out, "create the directory"):
        out.mkdir(parents=True, exist_ok=True)
    bag = out / "run.mcap"
    half = args.duration / 2
    timings = {}

    start = _step(f"1/4 excite and record {args.duration:.0f} s through ROS 2 (lockstep) -> {bag}")
    launch = ["--mode", "lockstep", "--duration", str(args.duration), "--controller", "chirp",
              "--dt", str(args.dt), "--control-period", str(args.dt),
              "--sea-state", "6", "--heading", "30", "--wind", "14", "--wind-steps", WIND_STEPS,
              "--seed", str(args.seed), "--record", str(bag), "--overwrite"]
    if args.domain_id is not None:
        launch += ["--domain-id", str(args.domain_id)]
    quiet = ["--quiet"] if args.quiet else []
    launch += quiet
    code = launch_main(launch)
    if code != 0:
        return _failed("the ROS graph", code)
    timings["record_s"] = time.perf_counter() - start

    start = _step("2/4 identify Eqs. (26)-(32) by ARX (train first half, validate second half)")
    code = identify_main([str(bag), "--train", f"0:{half:g}", "--validate", f"{half:g}:{args.duration:g}",
                          "--method", args.method, "--dt-id", "0.1", "--out", str(out / "identified.yaml"),
                          "--plots", str(out / "plots"), "--summary", str(out / "identification.json"),
                          *quiet])
    if code != 0:
        return _failed("identification", code)
    timings["identify_s"] = time.perf_counter() - start

    start = _step("3/4 re-simulate the identified model against the recording")
    code = validate_main([str(bag), "--params", str(out / "identified.yaml"), "--from", f"{half:g}",
                          "--plots", str(out / "plots"), "--summary", str(out / "validation.json")])
    if code != 0:
        return _failed("validation", code)
    timings["validate_s"] = time.perf_counter() - start

    start = _step("4/4 report")
    code = report_main([str(out)])
    if code != 0:
        return _failed("the report", code)
    timings["report_s"] = time.perf_counter() - start
    print("\nwall time: " + ", ".join(f"{k[:-2]} {v:.1f} s" for k, v in timings.items()))
    print(f"outputs in {out}/: run.mcap, identified.yaml, plots/, report.html")
    return 0
