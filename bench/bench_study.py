"""Throughput of `fowt study` (issue 15): the same study in-process, on a local pool of 2
processes and on a 2-worker Dask LocalCluster, and the per-task overhead of each path.

The study is step-loop bound on purpose: sea state 9 drives blade pitch into its range and
rate limits, so most runs leave the exact LTI path for the step loop (~5 us a step).
Usage: bench_study.py [RUNS]  (default 200; a multiple of 8). The issue's 10,000-run study
scales linearly from the runs/s printed (tasks are independent).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq

from fowt_control.study import dask_cluster, in_process, local_cluster, process_pool, run_study
from fowt_control.study.run import run_chunk
from fowt_control.study.spec import validate

EMPTY_TASKS = 200


def bench_study(runs: int) -> dict:
    return validate({
        "name": "bench", "duration": 600.0, "dt": 0.01, "transient": 60.0, "sea_states": [9],
        "headings": [0, 30], "wind": [{"mean": 14}, {"mean": 18, "turbulence": "B"}],
        "controllers": [{"name": "paper", "law": "pd"}, {"name": "high", "law": "pd", "kp": 2.0, "kd": 2.0}],
        "seeds": runs // 8}, Path("."))


def timed(study, executor, folder) -> tuple[float, int, int]:
    start = time.perf_counter()
    outcome = run_study(study, folder, executor)
    wall = time.perf_counter() - start
    assert outcome.complete and not outcome.lost_chunks, outcome
    table = pq.read_table(folder / "runs.parquet")
    return wall, sum(table.column("step_loop").to_pylist()), outcome.failed_runs


def task_overhead(submit_many) -> float:
    """s per empty task (run_chunk of no runs), pipelined: what the path costs beyond the runs."""
    start = time.perf_counter()
    submit_many()
    return (time.perf_counter() - start) / EMPTY_TASKS


def main(argv) -> int:
    runs = int(argv[1]) if len(argv) > 1 else 200
    study = bench_study(runs)
    n = 8 * (runs // 8)
    tmp = Path(tempfile.mkdtemp(prefix="bench_study_"))
    rows = []
    wall, limited, failed = timed(study, in_process, tmp / "inproc")
    rows.append(("in-process", wall, limited, failed))
    wall, limited, failed = timed(study, process_pool(2), tmp / "pool")
    rows.append(("--workers 2", wall, limited, failed))
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2) as pool:
        list(pool.map(run_chunk, [study] * 2, [[]] * 2))        # start the workers first
        pool_overhead = task_overhead(lambda: list(pool.map(run_chunk, [study] * EMPTY_TASKS,
                                                            [[]] * EMPTY_TASKS)))
    with local_cluster(2) as address:
        wall, limited, failed = timed(study, dask_cluster(address), tmp / "dask")
        rows.append(("Dask LocalCluster 2", wall, limited, failed))
        from distributed import Client

        with Client(address) as client:
            def many():
                client.gather([client.submit(run_chunk, study, [], pure=False) for _ in range(EMPTY_TASKS)])
            dask_overhead = task_overhead(many)
    base = n / rows[0][1]
    print(f"study: {n} runs x 600 s, dt 0.01, sea state 9, PD controllers; "
          f"{rows[0][2]} runs through the step loop (a limit acted)")
    print(f"{'executor':<22}{'wall s':>9}{'runs/s':>9}{'scaling':>9}{'10,000 runs (extrapolated)':>30}")
    for name, wall, _, failed in rows:
        rate = n / wall
        print(f"{name:<22}{wall:>9.1f}{rate:>9.2f}{rate / base:>9.2f}{10_000 / rate / 60:>25.1f} min"
              + (f"  ({failed} failed)" if failed else ""))
    print(f"per-task overhead (empty task, {EMPTY_TASKS} pipelined): pool {pool_overhead * 1e3:.2f} ms, "
          f"Dask {dask_overhead * 1e3:.2f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
