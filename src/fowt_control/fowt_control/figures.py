"""Figures drawn side by side: each job draws and saves one figure, in a forked process of its
own, as many at a time as there are CPUs.

matplotlib draws one figure on one core (a 1200 s overlay takes about 1 s, most of it text
layout and PNG encoding), and a report or `fowt experiment` draws fifteen: side by side they
take the time of half as many on two cores. Forked, a job needs nothing pickled (it may be
a closure over the results); where the platform has no fork, or with one CPU, the jobs run
here one after another.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import traceback
from collections.abc import Callable
from multiprocessing.connection import wait

Job = Callable[[], object]


def _run(job: Job) -> None:
    try:
        job()
    except BaseException:             # noqa: BLE001 - said on stderr, the parent fails the job
        traceback.print_exc()
        sys.stderr.flush()
        os._exit(1)


def draw(jobs: list[Job], workers: int | None = None) -> None:
    """Run every job; the first that fails raises RuntimeError naming it, once all ended."""
    workers = workers or os.cpu_count() or 1
    if workers < 2 or len(jobs) < 2 or "fork" not in multiprocessing.get_all_start_methods():
        for job in jobs:
            job()
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401 - imported once here, not in every child
    from matplotlib import font_manager

    font_manager.get_font(font_manager.findfont(font_manager.FontProperties()))   # fonts loaded once

    ctx = multiprocessing.get_context("fork")
    running: list = []
    failed: list[str] = []
    for job in jobs:
        while len(running) >= workers:
            _reap(running, failed)
        proc = ctx.Process(target=_run, args=(job,), daemon=True)
        proc.start()
        running.append((proc, getattr(job, "__qualname__", repr(job))))
    while running:
        _reap(running, failed)
    if failed:
        raise RuntimeError(f"drawing a figure failed ({', '.join(failed)}): see the traceback above")


def _reap(running: list, failed: list[str]) -> None:
    """Wait for the first of `running` to end; note it if it failed."""
    wait([p.sentinel for p, _ in running])
    for item in [r for r in running if not r[0].is_alive()]:
        proc, name = item
        proc.join()
        if proc.exitcode != 0:
            failed.append(name)
        running.remove(item)


class Figures:
    """Jobs collected while a page or result is built, drawn together (`draw_all`)."""

    def __init__(self):
        self.jobs: list[Job] = []

    def add(self, job: Job) -> None:
        self.jobs.append(job)

    def draw_all(self) -> None:
        jobs, self.jobs = self.jobs, []
        draw(jobs)
