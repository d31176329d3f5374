"""The DLC grid (`studies/dlc12_openfast.yaml`: 5 winds x 2 seeds x {ROSCO, ROSCO + PD}) on a
one-worker and then a two-worker Dask LocalCluster: the wall times, their ratio (issue 28's
target: at most 0.55) and whether the rows are equal bit for bit between the two.

Usage: bench_dlc_workers.py [--duration 600] [--transient 200]   (about 1.2x the duration per run)
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq
import yaml

import fowt_control
from fowt_control.study import dask_cluster, local_cluster, run_study
from fowt_control.study.spec import validate

GRID = Path(fowt_control.__file__).parent / "studies" / "dlc12_openfast.yaml"


def rows(folder: Path) -> list[dict]:
    table = sorted(pq.read_table(folder / "runs.parquet").to_pylist(), key=lambda r: r["run_id"])
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in table]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--transient", type=float, default=200.0)
    args = parser.parse_args(argv)
    data = yaml.safe_load(GRID.read_text())
    data.update(duration=args.duration, transient=args.transient)
    study = validate(data, GRID.parent)
    walls, tables = {}, {}
    with tempfile.TemporaryDirectory(prefix="bench-dlc-") as folder:
        for workers in (1, 2):
            with local_cluster(workers) as address:
                start = time.perf_counter()
                outcome = run_study(study, Path(folder) / str(workers), dask_cluster(address), quiet=False)
                walls[workers] = time.perf_counter() - start
            assert outcome.complete and not outcome.failed_runs, outcome
            tables[workers] = rows(Path(folder) / str(workers))
    print(f"\n| workers | wall s | ratio |\n|---|---|---|\n| 1 | {walls[1]:.0f} | 1 |\n"
          f"| 2 | {walls[2]:.0f} | {walls[2] / walls[1]:.3f} |\n")
    print(f"{len(tables[1])} runs of {args.duration:g} s; rows equal bit for bit: {tables[1] == tables[2]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
