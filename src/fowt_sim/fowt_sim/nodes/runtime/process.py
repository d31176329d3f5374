"""A FOWT node process: the stop flag, the executor, and `run_nodes`, the main() of a
process holding one node or several.

Several nodes in one process (`fowt_control.nodes.container`, ROS 2 composition the rclpy way)
share one executor: a message between them takes Fast DDS's intra-process path (no
transport, no thread hand-off when the receiving node spins in the sending thread).
"""

from __future__ import annotations

import os
import select
import signal
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException

from fowt_msgs_py.checks import InputError

from ...commandline import guarded, split_ros_args
from . import early_stop

ORPHAN_GRACE_S = 15.0      # s a node whose parent died has to close its files before it exits


class StopWhileStarting(BaseException):
    """Raised once (the stop handler, start_building) into an orphan building its nodes (imports
    take seconds under load): nothing is running or written yet, and nobody waits for it to
    come up, so the build ends there and the process shuts down (exit 0)."""


class StopFlag:
    """SIGINT/SIGTERM set it; loops poll it or `wait` on it (rclpy's own handlers are not
    installed). A second signal (the launcher's SIGTERM after SIGINT) is `forced`: stop waiting
    for readers. Signals that came while the process was importing (early_stop) count as if
    they came now.

    The handler only counts, sets a plain flag and writes a byte to a pipe that `wait` selects
    on: a Python handler runs in the main thread between two bytecodes, possibly inside a lock
    that thread holds, and signals come in bursts (the kernel sends the death signal again each
    time a dying launcher's thread hands its children on). `threading.Event.set` in the handler
    deadlocked so (the handler re-entered inside the Event's own lock); so no lock, no logging,
    no print there. The pipe is never read: once set, every wait returns at once."""

    def __init__(self):
        self.signals = 0
        self._set = self._closed = False
        self.cause: str | None = None      # what stopped it first: a signal's name, or set()'s cause
        self.at: float | None = None       # time.monotonic() then
        self.wall_ns: int | None = None    # time.time_ns() then (a recording's cut-off)
        self.building = False           # run_nodes building the nodes: an orphan's stop ends it
        self._wake_r, self._wake_w = os.pipe2(os.O_NONBLOCK | os.O_CLOEXEC)
        self._parent, self._alarm_armed = early_stop.parent(), False
        self.replaced = early_stop.hand_over(self._on_signal)     # what a stop handler replaced
        threading.Thread(target=self._watch_parent, name="orphan-watch", daemon=True).start()

    def _on_signal(self, signum, _frame):
        self.signals += 1
        if os.getppid() != self._parent:
            self._orphaned()
        self.set(signal.Signals(signum).name)
        if self.building and self._alarm_armed:
            self.building = False
            raise StopWhileStarting

    def set(self, cause: str = "stop") -> None:
        """Stop (from the handler or any thread): the time and cause, the flag, then the byte
        that ends each wait. Only the first stop counts."""
        if not self._set:
            self.cause, self.at, self.wall_ns = cause, time.monotonic(), time.time_ns()
            self._set = True
            try:
                os.write(self._wake_w, b"\0")
            except BlockingIOError:       # a full pipe wakes every wait already
                pass

    def wait(self, timeout: float) -> bool:
        """Until stopped or `timeout` s passed; whether stopped."""
        if not self._set:
            select.select([self._wake_r], [], [], timeout)
        return self._set

    def start_building(self) -> None:
        """run_nodes builds the nodes from here: an orphan's stop ends the build, at once if the
        parent died before (its signal kept by early_stop, or seen by the watch)."""
        self.building = True
        if self._alarm_armed:
            self.building = False
            raise StopWhileStarting

    def finish(self) -> None:
        """The process's stopping is done: the handlers back as early_stop.finished says, and
        no more watching of the parent."""
        self._closed = True
        early_stop.finished(self.replaced)

    def _watch_parent(self) -> None:
        while os.getppid() == self._parent:
            if self._closed:
                return
            time.sleep(0.5)
        if not self._closed:
            self._orphaned()
            self.set("parent gone")

    def _orphaned(self) -> None:
        """A node whose parent died (`fowt launch` killed with SIGKILL) gets the death signal
        (fowt_sim.child_process) but never the second signal or the SIGKILL a live parent
        escalates to: its waits end at once (forced), its output to a reader that died goes
        to /dev/null (a print must not fail its shutdown), and SIGALRM, whose default action
        the kernel carries out without Python, ends it should its shutdown hang (seen under
        load: every thread of a plant on a futex, likely the interpreter's lock held in a C call)."""
        self.signals = max(self.signals, 2)
        early_stop.leave_dead_pipes()       # at every notice: a pipe may die after the first
        if not self._alarm_armed:
            self._alarm_armed = True
            signal.alarm(max(1, round(ORPHAN_GRACE_S)))

    @property
    def forced(self) -> bool:
        return self.signals >= 2

    def __bool__(self):
        return self._set


def make_executor():
    # EventsExecutor: measured here round trip p99 0.71 ms vs 1.15 ms for the default one.
    from rclpy.experimental import EventsExecutor

    return EventsExecutor()


def spin_until_stopped(executor, stop: StopFlag) -> int:
    try:
        while not stop and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)   # always a timeout: spin() ignores signals
    except ExternalShutdownException:
        pass
    return 0


def spin_in_thread(executor, stop: StopFlag) -> threading.Thread:
    thread = threading.Thread(target=spin_until_stopped, args=(executor, stop), name="executor",
                              daemon=True)
    thread.start()
    return thread


def run_nodes(factories: dict, prog: str, argv=None, node_args: dict | None = None) -> int:
    """The main() of a FOWT process: init, build every node (refusing bad configuration with
    one line on stderr, exit 2, before any node runs), run until done or signalled, shut
    down cleanly. `factories`: node name -> class taking (stop, **Node options);
    `node_args`: node name -> that node's own `--ros-args ...` (beside the global `argv`).

    At most one node drives (`drives`: its run() is its own loop, the plant or a realtime
    disturbance); the others only answer messages. A driver that waits for its messages
    step by step (`spins_itself`) spins the shared executor from its loop, so the other
    nodes' callbacks run in its thread; otherwise an executor thread takes the messages.
    The exit status is the highest of the driver's run() and every node's finish(); a bad
    configuration is commandline.guarded's one line and 2, as in every command."""
    return guarded(prog, _run_nodes, factories, argv, node_args)


def _run_nodes(factories: dict, argv, node_args: dict | None) -> int:
    rclpy.init(args=argv, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    stop = StopFlag()
    try:
        return _run_built(factories, stop, node_args)
    except StopWhileStarting:
        return 0
    finally:
        stop.finish()


def _run_built(factories: dict, stop: StopFlag, node_args: dict | None) -> int:
    """run_nodes once ROS and the stop flag are up: build, run, finish, shut down."""
    built = []
    try:
        try:
            stop.start_building()
            for name, factory in factories.items():
                cli_args = (node_args or {}).get(name)
                built.append(factory(stop, **({"cli_args": cli_args} if cli_args else {})))
        finally:
            stop.building = False       # an orphan's stop no longer ends a build from here on
        drivers = [node for node in built if getattr(node, "drives", False)]
        if len(drivers) > 1:
            raise InputError(f"{' and '.join(n.get_name() for n in drivers)} each run their own "
                             "loop; start all but one in a process of its own")
        driver = drivers[0] if drivers else None
        executor = make_executor()
        for node in built:
            executor.add_node(node)
        own = driver is not None and getattr(driver, "spins_itself", False)
        if own:
            driver.executor_here = executor
        spinner = spin_in_thread(executor, stop) if driver is not None and not own else None
        try:
            code = driver.run() if driver is not None else spin_until_stopped(executor, stop)
            # A node's `finish` (drain its writers, its closing line) may fail the run.
            return max([code] + [node.finish() for node in built if hasattr(node, "finish")])
        finally:
            # Also on an exception: stop the executor thread before the nodes are destroyed, or
            # the process hangs instead of exiting non-zero.
            stop.set()
            if spinner is not None:
                spinner.join(timeout=2.0)
            executor.shutdown(timeout_sec=1.0)
    finally:
        for node in built:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


def run(node_factory, name: str, argv=None, usage: str = "") -> int:
    """The main() of a process holding one FOWT node: `--help` prints `usage`; any other
    argument before `--ros-args` is refused (a `--mode lockstep` would otherwise be ignored
    and the node run with its defaults)."""
    return guarded(name, _run_one, node_factory, name, argv, usage)


def _run_one(node_factory, name: str, argv, usage: str) -> int:
    own, _ = split_ros_args(argv)
    if own[:1] in (["-h"], ["--help"]):
        print(usage)
        return 0
    if own:
        raise InputError(f"unrecognized argument {own[0]!r}: parameters go after --ros-args as "
                         "-p NAME:=VALUE; --help lists them")
    return _run_nodes({name: node_factory}, argv, None)
