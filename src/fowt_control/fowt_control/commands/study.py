"""`fowt study STUDY.yaml`: a grid of runs into Parquet tables, resumable.

Exit status: 0 every run done and none failed; 1 a run failed (an error row) or a task
was lost (its runs stay undone: run again to resume); 2 a refused study file or option;
130 interrupted (what was done is kept).
"""

from __future__ import annotations

import sys
from pathlib import Path

from fowt_sim.commandline import INTERRUPTED, Parser, command, interrupt, number, stop_signals


def build_parser() -> Parser:
    p = Parser(prog="fowt study", description="Run a study (a grid of runs) into Parquet tables.")
    p.add_argument("study", help="study file (YAML); see share/fowt_control/studies/example.yaml")
    p.add_argument("--out", help="output folder (default: STUDY-results beside the file); "
                                 "a folder that holds part of this study is resumed")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=number(1, 1024, integer=True), metavar="N",
                       help="run on a local pool of N processes")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run on a Dask cluster, e.g. tcp://host:8786 (dask scheduler / dask worker)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    return p


def _executor(args):
    from ..study import dask_cluster, in_process, process_pool

    if args.workers is not None:
        return process_pool(args.workers)
    return dask_cluster(args.scheduler) if args.scheduler else in_process


@command("fowt study")
def main(argv):
    from ..study import load_study, run_study

    args = build_parser().parse_args(argv)
    study = load_study(args.study)
    out = Path(args.out) if args.out else Path(args.study).with_name(Path(args.study).stem + "-results")
    # SIGTERM (and a SIGINT a background start ignored) stop the study as Ctrl-C does: what is
    # done is kept, exit 130
    with stop_signals(interrupt):
        outcome = run_study(study, out, _executor(args), quiet=args.quiet)
    done = outcome.skipped + outcome.done
    if outcome.interrupted:
        print(f"fowt study: interrupted: {done}/{outcome.total} runs kept in {out}; "
              "run again to resume", file=sys.stderr)
        return INTERRUPTED
    lost = sum(n for n, _ in outcome.lost_chunks)
    print(f"study {study['name']}: {done}/{outcome.total} runs in {out} "
          f"({outcome.skipped} kept from before, {outcome.failed_runs} failed)", file=sys.stderr)
    for n, error in outcome.lost_chunks[:3]:
        print(f"fowt study: a task of {n} runs was lost ({error.splitlines()[0] if error else ''}); "
              "run again to resume", file=sys.stderr)
    if lost:
        print(f"fowt study: {lost} runs not done", file=sys.stderr)
    return 0 if outcome.complete and not outcome.failed_runs else 1
