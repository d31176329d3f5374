"""`fowt launch`'s supervisor: the node processes started (each in its own process group,
ended with this one however it ends), their lines prefixed and passed on, the plant's progress
drawn as a bar, the run watched until the plant is done, and every node stopped in order (the
recorder last) with `child_process.stop_groups`. No state outside a run's `Console`."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field

from fowt_sim import child_process
from fowt_sim.commandline import stop_signals
from fowt_sim.progress import Progress

SIGINT_GRACE = 5.0             # s a node gets to stop on SIGINT (the recorder drains, closes)
SIGTERM_GRACE = 3.0            # s after SIGTERM, before SIGKILL
KILL_WAIT = 5.0                # s for a group to be gone after SIGKILL
# s a node that has not printed its first line gets: it keeps a stop that comes while it
# imports (nodes/runtime/early_stop) and ends once it is up, which takes seconds under load
STARTING_GRACE = 30.0
# the recorder closes its file within 2 s of SIGINT (recorder_node.STOP_BUDGET), then ends
# its ROS side, which takes seconds on a loaded machine: killing it then would call a
# complete recording a failure
RECORDER_SIGINT_GRACE = 15.0
RECORDER_READY_TIMEOUT = 10.0  # s to wait for the recorder's first line before starting the rest
# exit statuses of a node stopped by us that count as a clean stop
CLEAN_STOP = {0, 130, 143, -signal.SIGINT, -signal.SIGTERM}


@dataclass
class Child:
    name: str
    argv: list[str]
    proc: subprocess.Popen | None = None
    threads: list[threading.Thread] = field(default_factory=list)
    first_line: threading.Event = field(default_factory=threading.Event)
    stopping: bool = False          # we asked it to stop: its exit status is not its own failure
    killed: bool = False
    failure: str = ""
    verdict: str = ""               # why the node says it failed (its closing line), if it did


class Console:
    """Where a supervised run writes: its own and its nodes' lines, one at a time, the plant's
    progress bar stepping aside for each."""

    def __init__(self, progress: Progress | None = None):
        self.lock = threading.Lock()
        self.progress = progress or Progress("", quiet=True)

    def say(self, text: str, stream=None) -> None:
        self.write(f"[launch] {text}", stream or sys.stdout)

    def write(self, line: str, stream) -> None:
        with self.lock, self.progress.printing():
            stream.write(line + "\n")
            stream.flush()

    def advance(self, simulated: float, postfix: str) -> None:
        with self.lock:
            self.progress.update(simulated, postfix)

    def close(self) -> None:
        with self.lock:
            self.progress.close()


# What a node's closing line says about a guarantee it broke (plant_node, runtime.outbox.Outbox)
VERDICT = re.compile(r"not deterministic: \d+ steps on fallback|lost: [^;]*")
# The plant's progress line (plant_node, `progress_period`): drawn as the bar, not echoed
PROGRESS = re.compile(r"progress: ([\d.]+) s simulated of ([\d.]+) s, (real-time factor [\d.]+)")


def _pump(child: Child, pipe, stream, console: Console) -> None:
    prefix = f"[{child.name}] "
    for raw in iter(pipe.readline, b""):
        child.first_line.set()
        line = raw.decode(errors="replace").rstrip("\n")
        found = VERDICT.findall(line)
        if found:
            child.verdict = "; ".join(found)
        progress = PROGRESS.search(line) if "plant" in child.name.split("+") else None
        if progress:
            console.advance(float(progress[1]), progress[3])
            continue
        console.write(prefix + line, stream)
    pipe.close()


def start(child: Child, env: dict, console: Console | None = None) -> None:
    console = console or Console()
    # own process group and session; ended by the kernel if this supervisor dies (SIGKILL)
    child.proc = child_process.popen(child.argv, env=env, stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    for pipe, stream in ((child.proc.stdout, sys.stdout), (child.proc.stderr, sys.stderr)):
        t = threading.Thread(target=_pump, args=(child, pipe, stream, console), daemon=True)
        t.start()
        child.threads.append(t)
    console.say(f"started {child.name} (pid {child.proc.pid})")


def _alive(child: Child) -> bool:
    """The node or anything it started in its process group is still running."""
    if child.proc is None:
        return False
    return child.proc.poll() is None or bool(child_process.group_pids(child.proc.pid))


def _killed(child: Child, shm_removed: int, console: Console) -> None:
    child.killed = True
    child.failure = child.failure or "did not stop on SIGINT or SIGTERM: killed"
    console.say(f"{child.name}: did not stop, killed (removed {shm_removed} shared-memory files)",
                sys.stderr)


def stop(children: list[Child], sigint_grace=SIGINT_GRACE, sigterm_grace=SIGTERM_GRACE,
         recorder_grace=RECORDER_SIGINT_GRACE, console: Console | None = None) -> None:
    """SIGINT, SIGTERM, SIGKILL; the nodes first, the recorder after them."""
    console = console or Console()
    nodes = [c for c in children if c.name != "recorder"]
    last = [c for c in children if c.name == "recorder"]
    for group, grace in ((nodes, sigint_grace), (last, recorder_grace)):
        alive = [c for c in group if _alive(c)]
        if not all(c.first_line.is_set() for c in alive):
            grace = max(grace, STARTING_GRACE)
        for c in alive:
            c.stopping = c.stopping or c.proc.poll() is None
        ends = child_process.stop_groups([c.proc for c in alive], wait=(grace, sigterm_grace, KILL_WAIT))
        for c, end in zip(alive, ends):
            if end.signal == signal.SIGKILL:
                _killed(c, end.shm_removed, console)
    for c in children:
        if c.proc is None:
            continue
        c.proc.wait()
        for t in c.threads:
            t.join(timeout=2.0)
        rc = c.proc.returncode
        if not c.failure and c.stopping and rc not in CLEAN_STOP:
            c.failure = f"exited with status {rc} while stopping" + _because(c)


def _because(child: Child) -> str:
    for t in child.threads:         # its last lines are read before they are quoted
        t.join(timeout=2.0)
    return f": {child.verdict}" if child.verdict else ""


def supervise(children: list[Child], env: dict, timeout: float = 0.0,
              progress: Progress | None = None) -> int:
    """Start the children, wait for the plant to finish, stop them all; the exit status.
    `progress`: shows the plant's progress lines (its bar or lines on stderr)."""
    console = Console(progress)
    interrupted = {"signal": 0}

    def on_signal(signum, frame):
        interrupted["signal"] = interrupted["signal"] or signum

    t0 = time.monotonic()
    with stop_signals(on_signal):
        try:
            _start_all(children, env, interrupted, console)
            _watch_plant(children, timeout, t0, interrupted, console)
            if interrupted["signal"]:
                console.say(f"{signal.Signals(interrupted['signal']).name}: stopping every node")
        finally:
            console.close()
            stop(children, console=console)      # also when starting one failed: none is left behind
    return _exit_status(children, interrupted["signal"], t0, console)


def _exit_status(children: list[Child], signum: int, t0: float, console: Console) -> int:
    failed = [c for c in children if c.failure]
    for c in failed:
        console.say(f"FAILED {c.name}: {c.failure}", sys.stderr)
    if failed:
        console.say(f"failed: {', '.join(c.name for c in failed)}", sys.stderr)
        # status 2 from every failed node: each refused its configuration at start (e.g. an
        # OpenFAST deck that OpenFAST does not accept, its message above): bad input, as ours
        return 2 if all(c.proc is not None and c.proc.returncode == 2 for c in failed) else 1
    if signum:
        return 128 + signum
    console.say(f"done in {time.monotonic() - t0:.1f} s wall")
    return 0


def _start_all(children: list[Child], env: dict, interrupted: dict, console: Console) -> None:
    """Start the children in order until a signal; a recorder first gets its subscriptions up."""
    for child in children:
        if interrupted["signal"]:
            return
        start(child, env, console)
        if child.name == "recorder":
            # its subscriptions should exist before the first message is published
            deadline = time.monotonic() + RECORDER_READY_TIMEOUT
            while (not child.first_line.wait(0.05) and child.proc.poll() is None
                   and time.monotonic() < deadline and not interrupted["signal"]):
                pass
            if child.proc.poll() is not None:
                child.failure = f"exited with status {child.proc.returncode} at start"
                return


def _watch_plant(children: list[Child], timeout: float, t0: float, interrupted: dict,
                 console: Console) -> None:
    """Until the plant exits (where it runs here), a child fails, --timeout passes or a signal
    comes."""
    plant = next((c for c in children if "plant" in c.name.split("+")), None)
    while not interrupted["signal"] and not any(c.failure for c in children):
        if plant is not None and plant.proc is not None and plant.proc.poll() is not None:
            rc = plant.proc.returncode
            if rc == 0:
                console.say("plant finished the duration")
            else:
                plant.failure = f"exited with status {rc}" + _because(plant)
            return
        for c in children:
            if c is not plant and c.proc is not None and c.proc.poll() is not None:
                c.failure = f"exited with status {c.proc.returncode} before the plant finished"
        if timeout and time.monotonic() - t0 > timeout:
            (plant or children[0]).failure = f"did not finish within --timeout {timeout:g} s"
            return
        time.sleep(0.05)
