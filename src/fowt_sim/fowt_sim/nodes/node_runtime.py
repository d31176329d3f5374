"""What every FOWT node process shares: QoS for faster-than-real-time runs, parameters
declared with descriptors and refused with a reason, the stop flag, the executor, and
`run_nodes`, the main() of a process holding one node or several.

Several nodes in one process (`fowt_control.nodes.container`, ROS 2 composition the rclpy way)
share one executor: a message between them takes Fast DDS's intra-process path (no
transport, no thread hand-off when the receiving node spins in the sending thread).
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
import traceback

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy._rclpy_pybind11 import RCLError
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import HistoryPolicy

from fowt_msgs_py import topics
from fowt_msgs_py.convert import MalformedMessage, clock_from_msg

from ..core.params import ParameterError

MODES = ("realtime", "fast", "lockstep")


FAST_DEPTH = 2000          # writer history of the outputs in fast/lockstep (see deep_qos)


def deep_qos(topic, mode: str):
    """The topic table's QoS; faster than real time with KEEP_ALL history. A reliable keep-last
    writer drops its oldest unacknowledged sample when its history is full, so a reader that
    lags (a recorder, a test) would lose samples; a keep-all writer blocks instead, and the run
    slows to its slowest reliable reader. Realtime keeps keep-last: a slow reader must not
    stall the real-time loop. History is not part of QoS matching."""
    profile = topics.qos_profile(topic)
    if mode != "realtime":
        profile.history = HistoryPolicy.KEEP_ALL
        profile.depth = max(profile.depth, FAST_DEPTH)
    return profile


def publish_waiting(pub, msg, give_up=None) -> bool:
    """Publish on a KEEP_ALL writer without losing the sample while a reliable reader is
    matched. When a reader has left the history full for Fast DDS's blocking time (100 ms; a
    recorder writing a chunk, a busy core), publish fails: that is backpressure, so wait and
    try again, however long (the run slows). False (not published) only when no reader is
    matched any more or `give_up()` says so (a second stop signal)."""
    while True:
        try:
            pub.publish(msg)
            return True
        except RCLError:
            if pub.get_subscription_count() == 0 or (give_up is not None and give_up()):
                return False
            time.sleep(0.002)


class Outbox:
    """What a node's writers could not deliver, per topic: samples dropped by `publish`
    (publish_waiting gave up) and readers that left, or were given up on at a forced stop,
    with samples unacknowledged (`drain`, the end of a run). Nodes report it on /diagnostics
    (`dropped <topic>`) and in their closing line."""

    def __init__(self, logger, stop=None):
        self.logger, self.stop = logger, stop
        self.dropped: dict[str, int] = {}
        self.unacknowledged: dict[str, int] = {}

    def _forced(self) -> bool:
        return self.stop is not None and self.stop.forced

    def publish(self, pub, msg) -> bool:
        if publish_waiting(pub, msg, self._forced):
            return True
        topic = pub.topic_name
        self.dropped[topic] = self.dropped.get(topic, 0) + 1
        why = "stopped by force" if self._forced() else "no reader matched any more"
        self.logger.error(f"{topic}: sample dropped ({why}); {self.dropped[topic]} dropped so far",
                          throttle_duration_sec=5.0)
        return False

    def drain(self, pubs, step_s: float = 0.1) -> None:
        """Wait until every matched reliable reader of `pubs` acknowledged everything, as long
        as readers stay matched (a second stop signal ends it); count a reader that left while
        samples were pending, and every reader still pending when forced."""
        for pub in pubs:
            readers, pending = pub.get_subscription_count(), False
            said = time.monotonic() + 1.0
            while readers:
                if pending and time.monotonic() > said:     # a reader killed stays matched ~20 s
                    self.logger.info(f"{pub.topic_name}: waiting for {readers} reader(s) to acknowledge "
                                     "before exit (a second stop signal ends the wait)")
                    said = math.inf
                acked = pub.wait_for_all_acked(Duration(seconds=step_s))
                now = pub.get_subscription_count()
                left = readers - now if pending or not acked else 0
                if not acked and self._forced():
                    left = readers
                if left > 0:
                    self.unacknowledged[pub.topic_name] = self.unacknowledged.get(pub.topic_name, 0) + left
                if acked or self._forced():
                    break
                readers, pending = now, True

    @property
    def lost(self) -> bool:
        return bool(self.dropped or self.unacknowledged)

    def report(self) -> str:
        """'lost: ...' naming every topic with a loss, or ''."""
        parts = [f"{n} dropped on {topic}" for topic, n in sorted(self.dropped.items())]
        parts += [f"{n} reader{'s' if n > 1 else ''} of {topic} with samples unacknowledged"
                  for topic, n in sorted(self.unacknowledged.items())]
        return "lost: " + ", ".join(parts) if parts else ""


# ----------------------------------------------------------------------------- parameters
class Spec:
    """A ROS parameter: default, description, numeric range or choices, read-only."""

    def __init__(self, default, description, low=None, high=None, choices=None, read_only=False):
        self.default, self.description = default, description
        self.low, self.high, self.choices, self.read_only = low, high, choices, read_only

    def descriptor(self, name: str) -> ParameterDescriptor:
        d = ParameterDescriptor(name=name, description=self.description, read_only=self.read_only)
        if self.choices:
            d.additional_constraints = "one of " + ", ".join(self.choices)
        if self.low is not None and isinstance(self.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                         to_value=float(self.high))]
        elif self.low is not None and isinstance(self.default, int) and not isinstance(self.default, bool):
            d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
        return d

    def check(self, name: str, value) -> str | None:
        """Why `value` is refused, or None (the range is rclpy's; this adds choices and NaN)."""
        if self.choices and value not in self.choices:
            return f"{name}: {value!r} is not one of {', '.join(self.choices)}"
        if isinstance(value, float) and not math.isfinite(value):
            return f"{name}: must be finite"
        if self.low is not None and not (self.low <= value <= self.high):
            return f"{name}: {value} outside {self.low}..{self.high}"
        return None


def declare_all(node: Node, specs: dict[str, Spec]) -> dict:
    """Declare every parameter; refuse bad start values with ValueError (one line)."""
    values = {}
    for name, spec in specs.items():
        try:
            value = node.declare_parameter(name, spec.default, spec.descriptor(name)).value
        except Exception as exc:   # rclpy raises several types here, each with a clear text
            raise ValueError(f"{name}: {exc}") from None
        reason = spec.check(name, value)
        if reason:
            raise ValueError(reason)
        values[name] = value
    return values


def refuse(specs: dict[str, Spec], params, extra=None) -> SetParametersResult:
    """The set-parameters verdict: per-spec checks, then the node's own cross-checks."""
    for p in params:
        spec = specs.get(p.name)
        if spec is None:
            continue
        if spec.read_only:
            return SetParametersResult(successful=False, reason=f"{p.name}: fixed at start")
        reason = spec.check(p.name, p.value)
        if reason:
            return SetParametersResult(successful=False, reason=reason)
    if extra is not None:
        reason = extra({p.name: p.value for p in params})
        if reason:
            return SetParametersResult(successful=False, reason=reason)
    return SetParametersResult(successful=True)


class StopFlag:
    """SIGINT/SIGTERM set it; loops poll it (rclpy's own handlers are not installed). A second
    signal (the launcher's SIGTERM after SIGINT) is `forced`: stop waiting for readers."""

    def __init__(self):
        self.event = threading.Event()
        self.signals = 0
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._on_signal)

    def _on_signal(self, *_):
        self.signals += 1
        self.event.set()

    @property
    def forced(self) -> bool:
        return self.signals >= 2

    def __bool__(self):
        return self.event.is_set()


# ----------------------------------------------------------------------------- bad messages
REJECTION_LOG_PERIOD = 2.0     # s: at most one line per topic this often


class Rejections:
    """The guard every subscription callback of a FOWT node runs in, and its counts.

    A `MalformedMessage` is counted per topic (`rejected <topic>`), logged (throttled per
    topic) and dropped: the node keeps its last good value. Any other exception is a bug; it
    must not end the node either: the message is dropped and counted the same way, the
    traceback logged once per topic, and `callback errors` counts it."""

    def __init__(self, node: Node):
        self.node = node
        self.logger_name = node.get_logger().name
        self.counts: dict[str, int] = {}
        self.errors = 0
        self._guarded: set = set()

    def subscribe(self, msg_type, topic, callback, event_callbacks=None):
        """A subscription to a topic of the table, with its QoS, its callback guarded."""
        return self.node.create_subscription(msg_type, topic.name, self.guard(topic.name, callback),
                                             topics.qos_profile(topic), event_callbacks=event_callbacks)

    def guard(self, topic: str, callback, with_info: bool = False, count: bool = True):
        """`callback` guarded (taking (msg, info) if `with_info`: rclpy passes the message info to
        a callback of two parameters). count=False: a second subscription of a topic whose
        messages another one counts already."""
        if count:
            self.counts.setdefault(topic, 0)
        # A logger object of its own per topic: rclpy throttles per logger and call site.
        logger = rclpy.logging.get_logger(self.logger_name)

        def run(msg, *info):
            try:
                callback(msg, *info)
            except MalformedMessage as exc:
                if count:
                    self.counts[topic] += 1
                    logger.warning(f"rejected {topic}: {exc}; keeping the last good value "
                                   f"({self.counts[topic]} rejected)",
                                   throttle_duration_sec=REJECTION_LOG_PERIOD)
            except Exception:  # noqa: BLE001 - a node never dies of a message
                self.errors += 1
                if count:
                    self.counts[topic] += 1
                logger.error(f"{topic}: message dropped, unexpected error in its callback (the node "
                             f"goes on; {self.errors} so far):\n{traceback.format_exc()}", once=True)

        guarded = (lambda msg, info: run(msg, info)) if with_info else (lambda msg: run(msg))
        self._guarded.add(guarded)
        return guarded

    def guard_sim_clock(self) -> None:
        """rclpy's own /clock subscription (use_sim_time) raises on a negative time and so ends
        the spin loop: check its messages first. Call after the node's own subscriptions: a
        node that subscribes to /clock itself counts each message there, once."""
        for sub in self.node.subscriptions:
            if sub.topic_name == topics.CLOCK.name and sub.callback not in self._guarded:
                original = sub.callback

                def checked(msg, _original=original):
                    clock_from_msg(msg)
                    _original(msg)
                sub.callback = self.guard(topics.CLOCK.name, checked,
                                          count=topics.CLOCK.name not in self.counts)

    def values(self) -> dict:
        """The /diagnostics entries: `rejected <topic>` per subscribed topic, `callback errors`."""
        return {**{f"rejected {t}": n for t, n in self.counts.items()}, "callback errors": self.errors}

    def summary(self) -> str:
        """For a closing line: 'rejected 3 messages (2 on /a, 1 on /b), 0 callback errors'."""
        bad = {t: n for t, n in self.counts.items() if n}
        detail = f" ({', '.join(f'{n} on {t}' for t, n in bad.items())})" if bad else ""
        return f"rejected {sum(bad.values())} messages{detail}, {self.errors} callback errors"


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
    The exit status is the highest of the driver's run() and every node's finish()."""
    rclpy.init(args=argv, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    stop = StopFlag()
    built = []
    try:
        try:
            for name, factory in factories.items():
                cli_args = (node_args or {}).get(name)
                built.append(factory(stop, **({"cli_args": cli_args} if cli_args else {})))
        except (ParameterError, ValueError) as exc:
            print(f"{prog}: {exc}", file=sys.stderr, flush=True)
            return 2
        drivers = [node for node in built if getattr(node, "drives", False)]
        if len(drivers) > 1:
            print(f"{prog}: {' and '.join(n.get_name() for n in drivers)} each run their own loop; "
                  "start all but one in a process of its own", file=sys.stderr, flush=True)
            return 2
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
            stop.event.set()
            if spinner is not None:
                spinner.join(timeout=2.0)
            executor.shutdown(timeout_sec=1.0)
    finally:
        for node in built:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


def run(node_factory, name: str, argv=None) -> int:
    """The main() of a process holding one FOWT node."""
    return run_nodes({name: node_factory}, name, argv)
