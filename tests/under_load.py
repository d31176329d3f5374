"""`make test-under-load`: the test suite on a loaded host, as a shared machine is.

    python tests/under_load.py [--domain-id 42] [--cycle S] [PYTEST ARGS...]   (default: -q tests)

Beside pytest it runs two busy CPU loops and a second ROS graph, `fowt launch --mode
lockstep --record` on a domain no test claims (42; the tests use 43-101 and 110-129), started again
each time it has simulated --cycle seconds. Everything it started ends when the suite ends,
whatever its outcome (and, through fowt_sim.child_process, if this script is killed).
Exit status: pytest's; 1 if the suite passed but the load graph failed (the suite then
did not run under the load asked for; its log is named).
"""

from __future__ import annotations

import argparse
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fowt_sim.child_process import popen

# the domains tests/ros/conftest.py, tests/test_launch_supervision.py and tests/test_orphans.py claim
TEST_DOMAINS = range(43, 102)
BUSY_LOOP = "while True: pass"


def say(text: str) -> None:
    print(f"[under-load] {text}", file=sys.stderr, flush=True)


class Graph:
    """The second `fowt launch` graph, started again whenever it finishes a cycle."""

    def __init__(self, domain_id: int, cycle: float, work: Path):
        self.domain_id, self.cycle, self.work = domain_id, cycle, work
        self.log = open(work / "graph.log", "wb")
        self.proc, self.runs, self.failures = None, 0, []

    def start(self) -> None:
        self.runs += 1
        self.proc = popen([sys.executable, "-m", "fowt_control.cli", "launch", "--mode", "lockstep",
                           "--duration", f"{self.cycle:g}", "--domain-id", str(self.domain_id),
                           "--record", str(self.work / "graph.mcap"), "--overwrite"],
                          stdout=self.log, stderr=subprocess.STDOUT, cwd=self.work)

    def keep_running(self) -> None:
        rc = self.proc.poll()
        if rc is None:
            return
        if rc != 0:
            self.failures.append(f"run {self.runs} exited {rc}")
        self.start()

    def stop(self) -> None:
        """SIGINT (fowt launch stops its nodes, the recorder last), then SIGKILL."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                if self.proc.wait(timeout=30) not in (0, 128 + signal.SIGINT):
                    self.failures.append(f"run {self.runs} exited {self.proc.returncode} on SIGINT")
            except subprocess.TimeoutExpired:
                self.failures.append(f"run {self.runs} did not stop on SIGINT within 30 s: killed")
                self.proc.kill()
                self.proc.wait()
        self.log.close()
        (self.work / "graph.mcap").unlink(missing_ok=True)


def run(args) -> int:
    work = Path(tempfile.mkdtemp(prefix="fowt_under_load_"))
    loops = [popen([sys.executable, "-c", BUSY_LOOP]) for _ in range(2)]
    graph = Graph(args.domain_id, args.cycle, work)
    graph.start()
    say(f"2 busy CPU loops (pids {loops[0].pid} {loops[1].pid}), fowt launch --mode lockstep "
        f"--record on domain {args.domain_id} (log {work / 'graph.log'})")
    suite = popen([sys.executable, "-m", "pytest", *args.pytest])
    # a Ctrl-C reaches this script's process group only: pass it on, pytest ends its tests
    signal.signal(signal.SIGINT, lambda *_: suite.send_signal(signal.SIGINT))
    signal.signal(signal.SIGTERM, lambda *_: suite.send_signal(signal.SIGTERM))
    t0 = time.monotonic()
    try:
        while suite.poll() is None:
            graph.keep_running()
            time.sleep(0.5)
    finally:
        if suite.poll() is None:
            suite.kill()
            suite.wait()
        graph.stop()
        for loop in loops:
            loop.kill()
            loop.wait()
    say(f"suite exit {suite.returncode} after {time.monotonic() - t0:.0f} s; load graph: "
        f"{graph.runs} run(s) of {args.cycle:g} s, {len(graph.failures)} failed")
    if graph.failures:
        say("load graph failed: " + "; ".join(graph.failures) + f" (log {work / 'graph.log'})")
        return suite.returncode or 1
    shutil.rmtree(work, ignore_errors=True)
    return suite.returncode


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="tests/under_load.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--domain-id", type=int, default=42, help="the load graph's ROS_DOMAIN_ID (default 42)")
    p.add_argument("--cycle", type=float, default=600.0, metavar="S",
                   help="simulated seconds per run of the load graph (default 600)")
    # Everything else is pytest's (argparse's REMAINDER would not take a leading -q).
    args, args.pytest = p.parse_known_args(argv)
    if args.domain_id in TEST_DOMAINS:
        print(f"under_load.py: error: --domain-id {args.domain_id} is one the tests claim "
              f"({TEST_DOMAINS.start}-{TEST_DOMAINS.stop - 1})", file=sys.stderr)
        return 2
    args.pytest = args.pytest or ["-q", "tests"]     # (pytest arguments; default: -q tests)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
