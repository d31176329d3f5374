"""`fowt report RUN_DIR`: the experiment's report page (experiment_report), or a study's page
(study/page.py) for a folder `fowt study` wrote (it holds runs.parquet)."""

from __future__ import annotations

from pathlib import Path

from fowt_sim.commandline import Parser, command

from .analyze import range_arguments
from .common import print_json


@command("fowt report")
def report_main(argv):
    p = Parser(prog="fowt report", description="One HTML page (and its _files folder) of what was run, "
               "the paper's numbers against this run's, the identification and validation figures, "
               "the coefficients and the section 6 analyses.")
    p.add_argument("run_dir", metavar="RUN_DIR", help="directory written by fowt experiment, or by "
                   "fowt study (it holds runs.parquet): the study's page")
    p.add_argument("--out", help="HTML file (default RUN_DIR/report.html; figures in <name>_files/)")
    p.add_argument("--params", help="model for the analyses (default RUN_DIR/identified.yaml, else bundled)")
    p.add_argument("--compare", nargs=2, metavar=("RUN_OPEN", "RUN_CLOSED"),
                   help="open and closed runs for Figs. 13-14 (.csv, .npz, .mcap)")
    p.add_argument("--sweep-grid", default="0:2.24:21",
                   help="kp and kd grid of the sweep (start:stop:count; '' for no sweep)")
    range_arguments(p)
    p.add_argument("--json", action="store_true", help="print what was written as JSON")
    args = p.parse_args(argv)
    if (Path(args.run_dir) / "runs.parquet").is_file():      # a `fowt study` folder
        from ..study.page import build_study_report

        info = build_study_report(Path(args.run_dir), args.out)
    else:
        from ..experiment_report import build_report

        info = build_report(args.run_dir, args.out, args.params, args.compare, args.sweep_grid,
                             args.roll_range, args.pitch_range)
    if args.json:
        print_json(info)
    else:
        print(f"{info['report']}: {len(info['figures'])} figures, {len(info['tables'])} tables, "
              f"{info['size_bytes'] / 1e6:.1f} MB, built in {info['build_s']:.1f} s")
    return 0
