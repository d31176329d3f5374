"""No orphans: every node ends when the process that started it ends, however it ends.

`fowt launch` killed with SIGKILL, and a stand-in for pytest (it starts a node the way the
fixtures do, support.spawn) killed with SIGKILL or SIGTERM: the nodes they started must be
gone, checked by pid in /proc (a zombie counts as gone: it runs nothing). And a node whose
shutdown hangs after its parent died still exits, after its grace (runtime.process).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from support import claim_domain_id, spawn

from fowt_control.bringup.launcher import child_env

PYTHON = sys.executable
HERE = Path(__file__).resolve().parent
STARTED = re.compile(r"\[launch\] started ([\w+]+) \(pid (\d+)\)")
# A stand-in for pytest: starts a lockstep plant as the fixtures do (its output to the file
# argv[1]), prints its pid, waits.
PARENT = f"""
import sys, time
sys.path.insert(0, {str(HERE)!r})
import support
from fowt_control.bringup.launcher import MODULES, ros_args
support.end_spawned_at_exit()
proc = support.spawn([sys.executable, "-m", MODULES["plant"],
                      *ros_args({{"mode": "lockstep", "duration": 600.0}})],
                     stdout=open(sys.argv[1], "wb"), stderr=-2)
print(proc.pid, flush=True)
time.sleep(600)
"""


@pytest.fixture
def domain_id():
    with claim_domain_id(range(90, 102)) as did:
        yield did


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


def _wait_gone(pids, timeout: float) -> set[int]:
    """The pids still running after `timeout` (empty: all ended)."""
    deadline = time.monotonic() + timeout
    left = set(pids)
    while left and time.monotonic() < deadline:
        time.sleep(0.1)
        left = {p for p in left if _running(p)}
    return left


def _wait_output(path: Path, pattern: str, proc, timeout: float) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        text = path.read_text(errors="replace")
        if re.search(pattern, text, re.M):
            return text
        time.sleep(0.1)
    return path.read_text(errors="replace")


def test_sigkill_of_fowt_launch_leaves_no_node(tmp_path, domain_id):
    out = tmp_path / "launch.txt"
    with open(out, "wb") as fh:
        launch = spawn([PYTHON, "-m", "fowt_control.bringup.launcher", "--domain-id", str(domain_id),
                        "--mode", "lockstep", "--duration", "600", "--record", "run.mcap"],
                       env=child_env(domain_id, "LOCALHOST"), stdout=fh, stderr=subprocess.STDOUT,
                       cwd=tmp_path)
    text = _wait_output(out, r"^\[plant\] ", launch, 60)
    nodes = {name: int(pid) for name, pid in STARTED.findall(text)}
    assert set(nodes) == {"recorder", "disturbance", "controller", "plant"}, text[-3000:]
    assert all(_running(pid) for pid in nodes.values()), text[-3000:]
    launch.send_signal(signal.SIGKILL)
    launch.wait(timeout=10)
    left = _wait_gone(nodes.values(), 60)
    for pid in left:                    # do not leave them to the next test
        os.killpg(pid, signal.SIGKILL)
    assert not left, f"left behind by a killed fowt launch: {left}"


def test_a_killed_test_process_leaves_no_node(tmp_path, domain_id):
    """Two stand-ins at once (the nodes start in parallel): one killed with SIGKILL (the
    kernel's death signal ends its node), one with SIGTERM (its handler ends the group)."""
    env = child_env(domain_id, "LOCALHOST")
    parents = {sig: subprocess.Popen([PYTHON, "-c", PARENT, str(tmp_path / f"plant{int(sig)}.txt")],
                                     stdout=subprocess.PIPE, env=env, start_new_session=True)
               for sig in (signal.SIGKILL, signal.SIGTERM)}
    try:
        nodes = {sig: int(p.stdout.readline()) for sig, p in parents.items()}
        for sig, parent in parents.items():
            text = _wait_output(tmp_path / f"plant{int(sig)}.txt", r"lockstep", parent, 60)
            assert _running(nodes[sig]) and "lockstep" in text, text
        for sig, parent in parents.items():
            parent.send_signal(sig)
            assert parent.wait(timeout=30) == -sig
        left = {sig.name: pid for sig, pid in nodes.items() if _wait_gone([pid], 60)}
        for pid in left.values():
            os.killpg(pid, signal.SIGKILL)
        assert not left, f"left behind by a test process ended by: {left}"
    finally:
        for parent in parents.values():
            if parent.poll() is None:
                parent.kill()
            parent.stdout.close()


# A node process stuck in its shutdown (its main thread blocked on a lock nobody releases),
# started the way fowt launch starts nodes; the stand-in parent prints its pid and waits.
STUCK_NODE = """
import threading, time
from fowt_sim.nodes.runtime import process
process.ORPHAN_GRACE_S = 1.0
stop = process.StopFlag()
print("ready", flush=True)
while not stop:
    time.sleep(0.05)
lock = threading.Lock()
lock.acquire()
lock.acquire()                       # a shutdown that never ends
"""
STUCK_PARENT = """
import sys, time
from fowt_sim import child_process
proc = child_process.popen([sys.executable, "-c", sys.argv[1]], stdout=sys.stdout)
print(proc.pid, flush=True)
time.sleep(600)
"""


# A node whose parent dies while it is still importing (the death signal is kept by the early
# stop handler) and whose shutdown then hangs: its stop flag must still know it is an orphan
# (its parent is the one it started with, not the one that adopted it).
IMPORTING_NODE = """
import os, threading, time
from fowt_sim.nodes.runtime import early_stop
early_stop.install()                 # what a node package does before the heavy imports
parent = os.getppid()
print("ready", flush=True)
while os.getppid() == parent:        # still importing when the parent dies
    time.sleep(0.05)
from fowt_sim.nodes.runtime import process
process.ORPHAN_GRACE_S = 1.0
stop = process.StopFlag()
lock = threading.Lock()
lock.acquire()
lock.acquire()                       # a shutdown that never ends
"""


@pytest.mark.parametrize("script", [STUCK_NODE, IMPORTING_NODE], ids=["running", "importing"])
def test_an_orphan_whose_shutdown_hangs_exits_after_its_grace(script):
    parent = subprocess.Popen([PYTHON, "-c", STUCK_PARENT, script], stdout=subprocess.PIPE, text=True,
                              start_new_session=True)
    try:
        node = int(parent.stdout.readline())
        assert parent.stdout.readline().strip() == "ready"
        parent.kill()
        assert parent.wait(timeout=30) == -signal.SIGKILL
        left = _wait_gone([node], 60)
        for pid in left:
            os.killpg(pid, signal.SIGKILL)
        assert not left, "an orphan stuck in its shutdown is still running"
    finally:
        if parent.poll() is None:
            parent.kill()
        parent.stdout.close()
