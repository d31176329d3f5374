"""Orphans benchmark (issue 20 item 3): every node gone within 2 s of its launcher's SIGKILL.

A trial, on one ROS domain: `recorder` started and killed with SIGKILL once it records (its
Fast DDS shared-memory files stay behind until the trial ends), then `fowt launch --mode
lockstep --record` (recorder, disturbance, controller, plant) and, once its plant runs,
SIGKILL of the launcher only: each node gets the kernel's death signal (a burst of them, one
per launcher thread that hands it on) and must stop by itself. Measured: the time from the
SIGKILL until the last node is gone, and each node's exit status (this process adopts the
orphans, PR_SET_CHILD_SUBREAPER, to read it): 0 a clean stop, -14 its SIGALRM grace
(runtime.process.ORPHAN_GRACE_S) ended a hung shutdown. Trials follow each other at once
("right after other launches" on the same domain).

Two conditions, in one run: a baseline (no busy loops of its own, no recorder killed before)
and the loaded one (two busy CPU loops beside it, the recorder SIGKILL before each launch).

    .venv/bin/python bench/bench_orphans.py [--trials 50] [--baseline 10] [--domains 60-99]
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import os
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_reliability import PYTHON, ROOT, Launch, Processes, busy_loops, exited, free_domains  # noqa: E402

from fowt_sim.child_process import group_pids, owned_shm_segments  # noqa: E402

TARGET_S = 2.0          # every node gone within this of the launcher's SIGKILL
GIVE_UP_S = 25.0        # past the orphans' 15 s alarm: a node still there then is killed, "hung"
NODES = ("recorder", "disturbance", "controller", "plant")


def _adopt_orphans() -> None:
    ctypes.CDLL(None, use_errno=True).prctl(36, 1, 0, 0, 0)     # PR_SET_CHILD_SUBREAPER


def _reaped(pid: int) -> int | str | None:
    """The adopted orphan's exit status once it is dead, every thread of it (reaped here); None
    while it runs. "?" for one that is not ours, gone when /proc says so."""
    try:
        done, status = os.waitpid(pid, os.WNOHANG)
    except ChildProcessError:
        return "?" if exited(pid) else None
    return os.waitstatus_to_exitcode(status) if done else None


def _killed_recorder(procs: Processes, domain: int, i: int) -> set[Path]:
    """A recorder on `domain` killed with SIGKILL while it records; its shared-memory files."""
    log = procs.tmp / f"recorder{i}.log"
    out = procs.tmp / f"killed{i}.mcap"
    proc = procs.spawn([PYTHON, "-m", "fowt_sim.nodes.recorder_node", "-o", str(out), "--overwrite"],
                       domain=domain, log=log)
    deadline = time.monotonic() + 60
    while "recording to" not in log.read_text(errors="replace") and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)                              # its discovery under way
    segments = owned_shm_segments(group_pids(proc.pid))
    proc.kill()
    proc.wait()
    return segments


def trial(procs: Processes, domain: int, i: int, kill_recorder: bool, verbose: bool = False) -> dict:
    leftovers = _killed_recorder(procs, domain, i) if kill_recorder else set()
    run = Launch(procs, f"launch{i}", domain, "lockstep", 600.0, record=procs.tmp / f"run{i}.mcap")
    deadline = time.monotonic() + 120
    while not re.search(r"^\[plant\] ", run.text(), re.M) and time.monotonic() < deadline:
        time.sleep(0.05)
    pids = {name: run.pid_of(name) for name in NODES}
    run.proc.send_signal(signal.SIGKILL)         # the launcher only: its nodes are on their own
    t0 = time.monotonic()
    run.proc.wait()
    gone: dict[str, float] = {}
    statuses: dict[str, int | str] = {}
    while len(gone) < len(pids) and time.monotonic() - t0 < GIVE_UP_S:
        for name, pid in pids.items():
            status = None if name in gone else "never started" if pid is None else _reaped(pid)
            if status is not None:
                gone[name], statuses[name] = time.monotonic() - t0, status
        time.sleep(0.005)
    hung = [name for name in pids if name not in gone]
    for name in hung:
        with contextlib.suppress(ProcessLookupError, ChildProcessError):
            os.killpg(pids[name], signal.SIGKILL)
            os.waitpid(pids[name], 0)
        statuses[name] = "hung"
    for path in leftovers:
        path.unlink(missing_ok=True)
    last = max(gone, key=gone.get) if gone else "?"
    if verbose:
        print(f"trial {i}: " + ", ".join(f"{n} {gone.get(n, -1):.2f} s exit {statuses.get(n)}" for n in pids),
              file=sys.stderr, flush=True)
    return {"last_s": max(gone.values(), default=GIVE_UP_S) if not hung else GIVE_UP_S, "last": last,
            "hung": hung, "statuses": statuses, "gone": gone}


def row(condition: str, results: list[dict]) -> str:
    times = sorted(r["last_s"] for r in results)
    within = sum(r["last_s"] <= TARGET_S and not r["hung"] for r in results)
    clean = sum(all(s == 0 for s in r["statuses"].values()) for r in results)
    statuses = Counter(s for r in results for s in r["statuses"].values())
    alarms = sum(any(s == -signal.SIGALRM for s in r["statuses"].values()) for r in results)
    last = Counter(r["last"] for r in results)
    p90 = times[min(len(times) - 1, round(0.9 * (len(times) - 1)))]
    return (f"| {condition} | {len(results)} | {within}/{len(results)} | {statistics.median(times):.2f} | "
            f"{p90:.2f} | {times[-1]:.2f} | {clean}/{len(results)} | {alarms} | "
            f"{sum(bool(r['hung']) for r in results)} | "
            f"{', '.join(f'{k} {v}' for k, v in sorted(statuses.items(), key=str))} | "
            f"{', '.join(f'{k} {v}' for k, v in last.most_common())} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=50, help="loaded trials (default 50)")
    ap.add_argument("--baseline", type=int, default=10, help="idle trials first (default 10)")
    ap.add_argument("--domains", default="60-99", metavar="A-B", help="ROS domains to pick a free one from")
    ap.add_argument("--verbose", action="store_true", help="a line per trial: each node's time and status")
    a = ap.parse_args(argv)
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1",
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH") or sys.prefix)
    env.pop("ROS_LOCALHOST_ONLY", None)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))     # run the finally below
    _adopt_orphans()
    claims = contextlib.ExitStack()
    domain = free_domains(a.domains, 1, claims)[0]
    tmp = Path(tempfile.mkdtemp(prefix="bench_orphans_"))
    procs = Processes(env, tmp)
    commit = subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%h %cs"], capture_output=True,
                            text=True).stdout.strip()
    print(f"FOWT orphans benchmark ({commit}; {os.cpu_count()} cores; domain {domain}; "
          f"load avg {os.getloadavg()[0]:.1f} at start)", flush=True)
    print("\n| condition | trials | every node gone <= 2 s | last gone median [s] | p90 [s] | max [s] | "
          "every node exit 0 | SIGALRM ends | hung (> 25 s) | node exit statuses | last to go |")
    print("|" + "---|" * 11, flush=True)
    try:
        if a.baseline:
            print(row("no busy loops of its own, launches only", [trial(procs, domain, i, False, a.verbose)
                                                   for i in range(a.baseline)]),
                  flush=True)
        busy_loops(procs)
        results = [trial(procs, domain, a.baseline + i, True, a.verbose) for i in range(a.trials)]
        print(row("two busy loops, a recorder SIGKILL before each launch", results), flush=True)
    finally:
        procs.close()
        claims.close()
        import shutil

        shutil.rmtree(tmp, ignore_errors=True)
    print(f"\n(load avg {os.getloadavg()[0]:.1f} at the end)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
