"""`fowt validate RUN --params FILE`: the model driven by a run's inputs against the run
(fowt_control.validation)."""

from __future__ import annotations

import argparse
import json

from fowt_sim.commandline import Parser, command

from ..validation import validate
from .common import HEADING, output_arguments, write_summary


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
    output_arguments(p, "overlay and PSD PNGs")
    return p


@command("fowt validate")
def validate_main(argv=None, run=None) -> int:
    """`run`: the run already read (a Series of `args.run`; fowt experiment reads it once)."""
    args = _parser().parse_args(argv)
    res = validate(args.params, args.run if run is None else run, args.t_from, args.t_to,
                   heading=args.heading)
    plots = res.plot(args.plots) if args.plots else []
    if args.summary:
        write_summary(args.summary, res.to_dict())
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

