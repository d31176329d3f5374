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

from fowt_control.bringup.graph import child_env
from fowt_sim.child_process import stop_groups

PYTHON = sys.executable
HERE = Path(__file__).resolve().parent
STARTED = re.compile(r"\[launch\] started ([\w+]+) \(pid (\d+)\)")
# A stand-in for pytest: starts a lockstep plant as the fixtures do (its output to the file
# argv[1]), prints its pid, waits.
PARENT = f"""
import sys, time
sys.path.insert(0, {str(HERE)!r})
import support
from fowt_control.bringup.graph import MODULES, ros_args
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
    stop_groups(left, (signal.SIGKILL,))        # do not leave them to the next test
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
        stop_groups(left.values(), (signal.SIGKILL,))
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
        stop_groups(left, (signal.SIGKILL,))
        assert not left, "an orphan stuck in its shutdown is still running"
    finally:
        if parent.poll() is None:
            parent.kill()
        parent.stdout.close()


# ----------------------------------------------------------------------- bursts of stop signals
# A node in each phase of its life gets a burst of SIGINT and SIGTERM (the kernel sends a dying
# launcher's death signal once per thread that hands its children on; a user presses Ctrl-C
# again): it must end with status 0 every time, without a traceback. A handler that takes a
# lock (threading.Event.set) deadlocked when re-entered inside that lock.
BURST_NODES = {
    "disturbance": ([PYTHON, "-m", "fowt_sim.nodes.disturbance_node", "--ros-args", "-p", "mode:=realtime"],
                    r"realtime mode"),
    "controller": ([PYTHON, "-m", "fowt_control.nodes.controller_node"], r"law pd"),
    "recorder": ([PYTHON, "-m", "fowt_sim.nodes.recorder_node", "-o", "run.mcap"], r"recording to"),
}
SIGTERM_CAUGHT = 1 << (signal.SIGTERM - 1)


def _burst(pid: int, n: int = 30) -> None:
    """SIGINT and SIGTERM in turn, some back to back, some while the last is being handled."""
    for i in range(n):
        try:
            os.kill(pid, signal.SIGINT if i % 2 else signal.SIGTERM)
        except ProcessLookupError:
            return
        time.sleep(0.002 * (i % 3))


def _catches_sigterm(pid: int) -> bool:
    """The process has a SIGTERM handler (Python installs none of its own: early_stop's is up)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return bool(int(re.search(r"^SigCgt:\s*(\w+)", status, re.M)[1], 16) & SIGTERM_CAUGHT)


def _start_node(name: str, tmp_path: Path, domain_id: int):
    argv, up = BURST_NODES[name]
    log = tmp_path / f"{name}.txt"
    with open(log, "wb") as fh:
        proc = spawn(argv, env=child_env(domain_id, "LOCALHOST"), stdout=fh, stderr=subprocess.STDOUT,
                     cwd=tmp_path)
    return proc, log, up


def _ended(proc, log: Path, timeout: float = 120) -> tuple[int, str]:
    try:
        rc = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        stop_groups([proc], (signal.SIGKILL,))
        rc = f"still running after {timeout:g} s"
    return rc, log.read_text(errors="replace")


@pytest.mark.parametrize("name", sorted(BURST_NODES))
def test_a_burst_of_stop_signals_while_a_node_starts_ends_it_cleanly(name, tmp_path, domain_id):
    proc, log, up = _start_node(name, tmp_path, domain_id)
    deadline = time.monotonic() + 60
    while not _catches_sigterm(proc.pid) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.001)
    assert not re.search(up, log.read_text()), "the node was up already: not the starting phase"
    _burst(proc.pid)
    rc, text = _ended(proc, log)
    assert rc == 0 and "Traceback" not in text, (rc, text[-3000:])


@pytest.mark.parametrize("name", sorted(BURST_NODES))
@pytest.mark.parametrize("phase", ["running", "stopping"])
def test_a_burst_of_stop_signals_while_a_node_runs_or_stops_ends_it_cleanly(name, phase, tmp_path,
                                                                            domain_id):
    proc, log, up = _start_node(name, tmp_path, domain_id)
    text = _wait_output(log, up, proc, 120)
    assert re.search(up, text), text[-3000:]
    if phase == "stopping":             # one stop, then signals all through its shutdown
        os.kill(proc.pid, signal.SIGINT)
        while proc.poll() is None:
            _burst(proc.pid, 6)
    else:
        _burst(proc.pid)
    rc, text = _ended(proc, log)
    assert rc == 0 and "Traceback" not in text, (rc, text[-3000:])


# The node's parent: pumps its stdout and stderr into a file from two threads (as fowt launch
# does; with six more idle threads, each exit of one hands the node on again: one more death
# signal), prints its pid, waits to be killed.
PUMPING_PARENT = """
import sys, threading, time
from fowt_sim import child_process
log = open(sys.argv[1], "ab", buffering=0)
node = child_process.popen(sys.argv[2:], stdout=-1, stderr=-1)
for pipe in (node.stdout, node.stderr):
    threading.Thread(target=lambda p=pipe: [log.write(line) for line in iter(p.readline, b"")],
                     daemon=True).start()
for _ in range(6):
    threading.Thread(target=time.sleep, args=(600,), daemon=True).start()
print(node.pid, flush=True)
time.sleep(600)
"""
# The test's stand-in for init: adopts the orphan (PR_SET_CHILD_SUBREAPER) so that its exit
# status can be read; kills the parent once the node is up; prints the node's status.
SUBREAPER = """
import ctypes, os, re, signal, subprocess, sys, time
ctypes.CDLL(None).prctl(36, 1, 0, 0, 0)           # PR_SET_CHILD_SUBREAPER
log, up = sys.argv[1], sys.argv[2]
parent = subprocess.Popen([sys.executable, "-c", sys.argv[3], log, *sys.argv[4:]], stdout=-1)
node = int(parent.stdout.readline())
deadline = time.monotonic() + 120
while not re.search(up, open(log, errors="replace").read()) and time.monotonic() < deadline:
    time.sleep(0.05)
parent.kill()
parent.wait()
deadline = time.monotonic() + 120
while time.monotonic() < deadline:
    pid, status = os.waitpid(node, os.WNOHANG)
    if pid:
        print(os.waitstatus_to_exitcode(status), flush=True)
        break
    time.sleep(0.05)
else:
    os.killpg(node, signal.SIGKILL)
    print("still running", flush=True)
"""


# A node process whose build takes long (a node's imports under load): its parent dies
# meanwhile, and nobody waits for it to come up: it ends there (runtime.process.StopWhileStarting),
# not after the build nor at its 15 s SIGALRM (status -14).
SLOW_BUILD = """
import time
from fowt_sim.nodes.runtime import process
def slow(stop):
    print("building", flush=True)
    time.sleep(600)
raise SystemExit(process.run_nodes({"slow": slow}, "slow"))
"""
# The same, its parent dead while it still imports (the death signal kept by early_stop): it
# does not start building.
SLOW_BUILD_ORPHANED = """
import os, time
from fowt_sim.nodes.runtime import early_stop, process
early_stop.install()
parent = os.getppid()
print("importing", flush=True)
while os.getppid() == parent:
    time.sleep(0.05)
def slow(stop):
    time.sleep(600)
raise SystemExit(process.run_nodes({"slow": slow}, "slow"))
"""
ORPHANS = {**BURST_NODES, "building": ([PYTHON, "-c", SLOW_BUILD], r"building"),
           "orphaned-importing": ([PYTHON, "-c", SLOW_BUILD_ORPHANED], r"importing")}


@pytest.mark.parametrize("name", sorted(ORPHANS))
def test_a_node_whose_parent_dies_ends_cleanly(name, tmp_path, domain_id):
    """SIGKILL of the parent: the death signals in a burst, the node's output pipes dead."""
    argv, up = ORPHANS[name]
    log = tmp_path / f"{name}.txt"
    done = subprocess.run([PYTHON, "-c", SUBREAPER, str(log), up, PUMPING_PARENT, *argv], cwd=tmp_path,
                          env=child_env(domain_id, "LOCALHOST"), capture_output=True, text=True,
                          timeout=400)
    text = log.read_text(errors="replace")
    assert re.search(up, text), text[-3000:]
    assert done.stdout.split() == ["0"], (done, text[-3000:])
