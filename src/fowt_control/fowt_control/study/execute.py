"""Executors of a study: in-process, a local process pool, a Dask cluster.

All three map the same function (run.run_chunk) over the same chunks of runs; only where
a chunk runs differs. The driver writes each finished chunk as a part file at once, so a
stop (Ctrl-C, a killed worker) keeps what is done and a restart skips it. A chunk whose
task fails as a whole (a worker died) leaves its runs undone and is counted: the
restart runs them.
"""

from __future__ import annotations

import signal
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from fowt_sim.child_process import die_with_parent
from fowt_sim.progress import Progress

from .run import run_chunk, tasks
from .spec import expand
from .table import ResultFolder


def in_process(study, chunks):
    for chunk in chunks:
        yield chunk, run_chunk(study, chunk)


def _worker_start() -> None:
    """A pool worker: SIGTERM ends it (the driver's own handler, inherited through fork, is
    the driver's), and it gets SIGTERM when the study's process ends, however it ends: the
    worker and the OpenFAST it steps (which dies with it) leave nothing running."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(signal.SIGTERM)


def process_pool(workers: int):
    def run(study, chunks):
        with ProcessPoolExecutor(max_workers=workers, initializer=_worker_start) as pool:
            futures = {pool.submit(run_chunk, study, c): c for c in chunks}
            try:
                for future in as_completed(futures):
                    yield futures[future], _result(future)
            finally:
                pool.shutdown(wait=False, cancel_futures=True)
    return run


def dask_cluster(address):
    """On a dask.distributed scheduler at `address` (or a Client-compatible object)."""

    def run(study, chunks):
        from distributed import Client
        from distributed import as_completed as completed

        with Client(address, timeout="30s") as client:
            # The study goes to the workers once, not with every task.
            shared = client.scatter(study, broadcast=True)
            futures = {client.submit(run_chunk, shared, c, pure=False): i for i, c in enumerate(chunks)}
            try:
                for future in completed(futures):
                    yield chunks[futures[future]], _result(future)
            finally:
                client.cancel(list(futures))
    return run


def _result(future):
    """A task's rows, or the exception that ended the task (a dead worker, a lost pickle)."""
    try:
        return future.result()
    except Exception as exc:  # noqa: BLE001 - counted, the runs stay undone for the restart
        return exc


@dataclass
class Outcome:
    total: int
    skipped: int = 0                 # already in the output (resume)
    done: int = 0                    # finished this time
    failed_runs: int = 0             # rows with an error
    lost_chunks: list = field(default_factory=list)   # (runs, error text) of failed tasks
    interrupted: bool = False

    @property
    def complete(self) -> bool:
        return self.skipped + self.done == self.total


def run_study(study: dict, out: Path, executor=in_process, quiet: bool = True) -> Outcome:
    """Run the study's missing runs into `out` and combine the tables; on Ctrl-C keep what
    is done and return (outcome.interrupted)."""
    folder = ResultFolder(out, study)
    folder.open()
    if "recordings" in study.get("keep", []):     # (written by the workers: a shared folder)
        study = {**study, "recordings_dir": str(folder.recordings())}
    runs = expand(study)
    done = folder.done_ids()
    todo = [r for r in runs if r["run_id"] not in done]
    outcome = Outcome(total=len(runs), skipped=len(runs) - len(todo))
    progress = Progress("fowt study", len(runs), "runs", quiet)
    progress.update(outcome.skipped)       # a resume: the rate counts this session's runs only
    try:
        for chunk, rows in executor(study, tasks(study, runs, todo)):
            if isinstance(rows, Exception):
                outcome.lost_chunks.append((len(chunk), f"{type(rows).__name__}: {rows}"))
                continue
            folder.write_part(rows)
            outcome.done += len(rows)
            progress.update(outcome.skipped + outcome.done)
    except KeyboardInterrupt:        # Ctrl-C: what is done is kept (combined below)
        outcome.interrupted = True
    finally:
        progress.close()
        table = folder.combine()
        outcome.failed_runs = sum(e is not None for e in table.column("error").to_pylist())
    return outcome


@contextmanager
def local_cluster(n_workers: int = 2):
    """A dask.distributed LocalCluster of processes on this machine (tests, bench); yields
    its scheduler address."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        yield cluster.scheduler_address
