"""What checkpoints save on an OpenFAST grid (issue 28 item 3): the DLC grid of
`studies/dlc12_openfast.yaml` (winds, their seas, ROSCO and ROSCO+PD) run twice in-process on
one core, without and with `checkpoints: true`, in the same session; per case the wall time
of each, the ideal (the transient once, then each controller's branch: OpenFAST's simulated
seconds in that ratio) and how far the branched case is from it.

Usage: bench_checkpoints.py [--winds 14 18] [--seeds 1] [--duration 300] [--transient 150]
                            [--branch-at S] [--repeat 2]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

import pyarrow.parquet as pq
import yaml

import fowt_control
from fowt_control.study import run_study
from fowt_control.study.spec import validate

CHANGES = ("pitch_std", "TwrBsMyt_DEL", "GenPwr_mean")
GRID = Path(fowt_control.__file__).parent / "studies" / "dlc12_openfast.yaml"


def grid(args, checkpoints: bool) -> dict:
    data = yaml.safe_load(GRID.read_text())
    data.update(wind=args.winds, seeds=args.seeds, duration=args.duration, transient=args.transient,
                checkpoints=(args.branch_at or True) if checkpoints else False)
    data["sea_by_wind"] = {w: data["sea_by_wind"][w] for w in args.winds}
    return validate(data, GRID.parent)


def rows(folder: Path) -> list[dict]:
    table = pq.read_table(folder / "runs.parquet").to_pylist()
    assert all(r["error"] is None for r in table), [r["error"] for r in table]
    return table


def by_case(table: list[dict]) -> dict:
    cases: dict = {}
    for r in sorted(table, key=lambda r: r["run_id"]):
        cases.setdefault((r["wind"], r["seed"]), []).append(r)
    return cases


def once(args, folder: Path) -> tuple[dict, dict]:
    """The grid without and with checkpoints, one after the other (the same machine state)."""
    plain, branched = folder / "plain", folder / "branched"
    assert run_study(grid(args, False), plain, quiet=True).complete
    assert run_study(grid(args, True), branched, quiet=True).complete
    return by_case(rows(plain)), by_case(rows(branched))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--winds", type=float, nargs="+", default=[14.0, 18.0])
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--duration", type=float, default=300.0)
    parser.add_argument("--transient", type=float, default=150.0)
    parser.add_argument("--branch-at", type=float, default=None, help="[s] (default: the transient's end)")
    parser.add_argument("--repeat", type=int, default=2, help="pairs of grids, interleaved (medians)")
    args = parser.parse_args(argv)
    pairs = []
    for rep in range(args.repeat):
        with tempfile.TemporaryDirectory(prefix="bench-checkpoints-") as folder:
            pairs.append(once(args, Path(folder)))
        print(f"pair {rep + 1}/{args.repeat} done", file=sys.stderr, flush=True)
    plain_cases, branched_cases = pairs[0]
    n = len(next(iter(plain_cases.values())))
    branch = args.branch_at or args.transient
    ideal = (args.duration + (n - 1) * (args.duration - branch)) / (n * args.duration)
    print(f"\n{n} controllers a case, {args.duration:g} s runs branched at {branch:g} s "
          f"(rows from {args.transient:g} s), "
          f"{args.repeat} interleaved pairs: ideal ratio {ideal:.3f} of the unbranched wall time")
    print("| case (wind, seed) | unbranched s | branched s | ratio (median) | vs ideal | first row equal "
          "| the branch's change: pitch std, tower FA DEL, power |\n|---|---|---|---|---|---|---|")
    ratios = []
    for key in plain_cases:
        walls = [(sum(r["wall_s"] for r in p[key]), sum(r["wall_s"] for r in b[key])) for p, b in pairs]
        ratio = statistics.median(b / u for u, b in walls)
        ratios.append(ratio)
        runs, branch = plain_cases[key], branched_cases[key]
        equal = all({k: v for k, v in p[key][0].items() if k != "wall_s"}
                    == {k: v for k, v in b[key][0].items() if k != "wall_s"} for p, b in pairs)
        change = "; ".join(", ".join(f"{br[c] / pl[c] - 1:+.2%}" for c in CHANGES)
                           for pl, br in zip(runs[1:], branch[1:]))
        u, b = (statistics.median(w[i] for w in walls) for i in (0, 1))
        print(f"| {key} | {u:.1f} | {b:.1f} | {ratio:.3f} | {ratio / ideal - 1:+.1%} | {equal} | {change} |")
    median = statistics.median(ratios)
    print(f"| median | | | {median:.3f} | {median / ideal - 1:+.1%} | | |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
