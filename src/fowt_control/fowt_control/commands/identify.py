"""`fowt identify RUN --train 0:600 --validate 600:1200 --out identified.yaml ...`"""

from __future__ import annotations

import argparse
import json
import sys

from fowt_sim.commandline import Parser, command, number
from fowt_sim.core.schema import DOFS
from fowt_sim.progress import Progress

from ..identification.core import identify
from ..identification.data import parse_window
from .common import HEADING, output_arguments, write_summary


def _parser() -> argparse.ArgumentParser:
    p = Parser(
        prog="fowt identify",
        description="Identify Eqs. (26)-(32) from a run (ARX as in the paper, optionally refined by "
                    "output error with a wave window and lag) and write a parameter file the plant loads.")
    p.add_argument("run", help="run: .mcap (file or split directory), OpenFAST .out, .csv or .npz")
    p.add_argument("--train", default="0:600", help="training window START:END [s] (default 0:600)")
    p.add_argument("--validate", default="600:1200",
                   help="validation window START:END [s] (default 600:1200)")
    p.add_argument("--out", required=True, help="parameter file to write (YAML)")
    p.add_argument("--method", choices=("arx", "oe", "both"), default="arx",
                   help="arx: the paper's; oe/both: ARX then output-error refinement with a wave "
                        "window and lag, both reported, OE kept where it validates better (default arx)")
    p.add_argument("--prior", default=None,
                   help="parameter file for the values not identified (default: the bundled one)")
    p.add_argument("--dt-id", type=number(0, low_open=True, unit="s"), default=0.1,
                   help="ARX sample time after decimation [s] (default 0.1)")
    p.add_argument("--dofs", default=",".join(DOFS),
                   help=f"equations to identify, comma separated (default all: {','.join(DOFS)})")
    p.add_argument("--extra-terms", default="",
                   help="coefficients to identify although the prior has them at 0, e.g. Th_theta_ydot")
    p.add_argument("--allow-prior", default="", metavar="DOFS",
                   help="DoFs, comma separated, whose equation may be written unidentified (the "
                        "prior's) when ARX fails and no OE replaces it; otherwise that is an error")
    p.add_argument("--no-lag", action="store_true", help="OE without the wave's window and lag "
                   "(the paper's point elevation)")
    p.add_argument("--heading", type=HEADING, default=None,
                   help="wave heading [deg] if the run does not record it (default: the prior's)")
    output_arguments(p, "Figs. 6-8-style PNGs")
    p.add_argument("--quiet", action="store_true", help="no progress bar or lines (on stderr)")
    return p


@command("fowt identify")
def identify_main(argv=None, run=None, coupled_plots: bool = True) -> int:
    """`run`: the run already read (a Series of `args.run`; fowt experiment reads it once);
    `coupled_plots`: also draw the coupled re-simulation (fowt validate draws it otherwise)."""
    args = _parser().parse_args(argv)
    dofs = tuple(d for d in args.dofs.split(",") if d)
    # one step per equation, then the coupled validation; OE reports its stages within a step
    progress = Progress("fowt identify", len(dofs) + 1, "steps", args.quiet)
    with progress:
        res = identify(
            args.run if run is None else run, parse_window(args.train, "--train"),
            parse_window(args.validate, "--validate"),
            method=args.method, prior=args.prior, dt_id=args.dt_id, dofs=dofs,
            extra_terms=tuple(t for t in args.extra_terms.split(",") if t),
            fit_lag=not args.no_lag, heading=args.heading,
            allow_prior=tuple(d for d in args.allow_prior.split(",") if d),
            progress=progress.update)
    res.save(args.out)
    plots = res.plot(args.plots, coupled=coupled_plots) if args.plots else []
    for note in res.notes:
        print(f"fowt identify: note: {note}", file=sys.stderr)
    for dof, eqs in res.equations["arx"].items():
        for note in eqs.notes:
            if note not in res.notes:
                print(f"fowt identify: {dof}: {note}", file=sys.stderr)
    if args.summary:
        write_summary(args.summary, res.to_dict())
    if args.json:
        out = res.to_dict()
        out["out"], out["plots"] = args.out, plots
        print(json.dumps(out, indent=2))
    else:
        print(f"identified {len(res.chosen)} equations from {res.series.source} in "
              f"{res.timings['total']:.2f} s (ARX {res.timings['arx']:.2f} s, OE {res.timings['oe']:.2f} s)")
        print("\nCoefficients (Eqs. 26-35):")
        print(res.coefficient_table())
        print("\nValidation:")
        print(res.fit_table())
        print(f"\nwrote {args.out}")
        for path in plots:
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(identify_main())
