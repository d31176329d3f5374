"""`fowt validate RUN --params FILE`: the model driven by a run's inputs against the run
(fowt_control.validation)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from fowt_msgs_py.checks import user_file
from fowt_sim.commandline import Parser, command

from ..validation import validate
from .common import HEADING


def _parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="fowt validate",
        description="Drive the model with a run's inputs (waves, wind, blade pitch, generator torque; "
                    "limits off) and compare every DoF and the rotor speed with the run.")
    p.add_argument("run", help="run: OpenFAST .out, .csv (fowt simulate --out), .npz or .mcap")
    p.add_argument("--params", required=True, help="parameter file (path or bundled name)")
    p.add_argument("--from", dest="t_from", type=float, default=200.0,
                   help="start of the comparison [s] (default 200: skips OpenFAST's start-up)")
    p.add_argument("--to", dest="t_to", type=float, default=None, help="end of the comparison [s]")
    p.add_argument("--heading", type=HEADING, default=None,
                   help="wave heading [deg] if the run does not record it (default: the file's)")
    p.add_argument("--plots", metavar="DIR", help="write overlay and PSD PNGs here")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--summary", metavar="FILE", help="also write the result as JSON here")
    return p


@command("fowt validate")
def validate_main(argv=None) -> int:
    args = _parser().parse_args(argv)
    res = validate(args.params, args.run, args.t_from, args.t_to, heading=args.heading)
    plots = res.plot(args.plots) if args.plots else []
    if args.summary:
        with user_file(args.summary):
            Path(args.summary).write_text(json.dumps(res.to_dict(), indent=2, default=float))
    if args.json:
        out = res.to_dict()
        out["plots"] = plots
        print(json.dumps(out, indent=2))
    else:
        print(f"{res.params_name} vs {res.source}, {res.t_from:g}-{res.t_to:g} s "
              f"(model simulation {res.sim_time_s * 1e3:.0f} ms)")
        print(res.table())
        for path in plots:
            print(f"wrote {path}")
    return 0

