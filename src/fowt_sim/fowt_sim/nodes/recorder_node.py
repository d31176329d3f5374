"""Recorder node: every topic (like `ros2 bag record -a`) or a selection, to rosbag2 MCAP.

Subscriptions are raw (serialized CDR, never deserialized) with the publishers' reliability
and durability, and a deep queue; every message is written in its callback, stamped with
the middleware's receive time (`log_time`) and the publisher's source time
(`publish_time`). Messages are taken in batches straight from the subscriptions (see
`take_queued`). SIGINT/SIGTERM: no new topic is subscribed, what the middleware had
received by the signal is written (at most STOP_BUDGET s of it) and the file is closed
with its summary and footer, before any ROS teardown; the closing line says how long that
took. The writer closes a small chunk at least every 0.5 s, so a SIGKILL loses only that
chunk; `fowt record --repair FILE` then rewrites the file with a summary and footer.

    fowt record -o FILE.mcap [--topics T ...] [--regex R] [--exclude-regex R]
                [--max-bag-size BYTES] [--max-bag-duration S] [--duration S]
    fowt record --repair FILE.mcap [-o REPAIRED.mcap [--overwrite]]
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from fowt_msgs_py.checks import InputError
from fowt_sim.commandline import Parser, guarded, number, split_ros_args
from fowt_sim.mcap_io.definitions import get_message_class, message_definition
from fowt_sim.mcap_io.repair import repair
from fowt_sim.mcap_io.writer import McapWriter, qos_dict, qos_to_yaml
from fowt_sim.nodes.runtime import early_stop
from fowt_sim.nodes.runtime.process import StopFlag
from fowt_sim.nodes.runtime.rejections import Rejections

SUBSCRIPTION_DEPTH = 5000
STOP_BUDGET = 1.5      # s after SIGINT/SIGTERM to write what had arrived: the file is closed < 2 s
BATCH = 0.05           # s of taking messages between two executor turns (timers, discovery)
# s between two turns of the loop: the executor wakes for every message (a wait set each
# time: in lockstep, where messages trickle in one by one, that cost more CPU than the run's
# four nodes together); asleep, the subscriptions' queues fill and are taken in one batch
# (the writers keep every sample meanwhile: KEEP_ALL, FAST_DEPTH)
POLL = 0.02
INFINITE_NS = 9223372036854775807


def _duration_dict(d) -> dict:
    ns = d.nanoseconds
    if ns >= INFINITE_NS:
        return {"sec": 9223372036, "nsec": 854775807}     # RMW_DURATION_INFINITE, as rosbag2
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _short_key(policy) -> str:
    try:
        return policy.short_key
    except Exception:  # noqa: BLE001 - UNKNOWN has no short key
        return "unknown"


class Recorder(Node):
    """Records topics to `writer` (a `McapWriter`); discovery every `discovery_period` s."""

    def __init__(self, writer: McapWriter, *, topics: list[str] | None = None,
                 regex: str | None = None, exclude_regex: str | None = None,
                 discovery_period: float = 0.2, node_name: str = "fowt_recorder",
                 context=None):
        super().__init__(node_name, context=context)
        self.writer = writer
        self.selected = set(topics) if topics else None
        self.regex = re.compile(regex) if regex else None
        self.exclude = re.compile(exclude_regex) if exclude_regex else None
        self.subs: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self.received = 0
        self._warned: set[str] = set()
        # Raw bytes are never malformed here; the guard keeps the recorder alive if writing fails.
        self.rejections = Rejections(self)
        self.discover()
        self.discovery = self.create_timer(discovery_period, self.discover)
        self.rejections.guard_sim_clock()
        self.create_timer(0.1, self.writer.tick)

    def take_queued(self, deadline: float, received_by_ns: int | None = None) -> tuple[int, bool]:
        """Write what the subscriptions hold, taken directly and not through the executor
        (which builds a wait set for every message: a backlog of thousands takes seconds).

        Round robin over the topics, so they stay interleaved by arrival; a topic is done
        when it is empty or, with `received_by_ns`, after its first message received later.
        Returns (messages taken, True if the monotonic `deadline` came first).
        """
        taken = 0
        active = list(self.subs.values())
        while active:
            for sub in list(active):
                if time.monotonic() >= deadline:
                    return taken, True
                with sub.handle:
                    item = sub.handle.take_message(sub.msg_type, sub.raw)
                if item is None:
                    active.remove(sub)
                    continue
                sub.callback(*item)
                taken += 1
                if received_by_ns is not None and item[1].get("received_timestamp", 0) > received_by_ns:
                    active.remove(sub)
        return taken, False

    def wanted(self, name: str) -> bool:
        if self.exclude is not None and self.exclude.search(name):
            return False
        if self.selected is None and self.regex is None:
            return True                     # -a
        return bool((self.selected and name in self.selected)
                    or (self.regex is not None and self.regex.search(name)))

    def discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name in self.subs or not self.wanted(name):
                continue
            pubs = [p for p in self.get_publishers_info_by_topic(name) if p.topic_type == types[0]]
            if not pubs:
                continue                    # only subscribers so far: wait for a publisher
            if len(types) > 1 and name not in self._warned:
                self._warned.add(name)
                self.get_logger().warn(f"{name} has several types {types}; recording {types[0]}")
            self._subscribe(name, types[0], pubs)

    def _subscribe(self, name: str, type_name: str, pubs) -> None:
        try:
            msg_class = get_message_class(type_name)
            definition = message_definition(type_name)
        except InputError as exc:        # a type the recorder cannot resolve: not recorded, said once
            if name not in self._warned:
                self._warned.add(name)
                self.get_logger().error(f"not recording {name}: {exc}")
            return
        reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_ALL, depth=SUBSCRIPTION_DEPTH,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
        offered = [qos_dict(
            reliability=_short_key(p.qos_profile.reliability),
            durability=_short_key(p.qos_profile.durability),
            history=_short_key(p.qos_profile.history), depth=p.qos_profile.depth,
            deadline=_duration_dict(p.qos_profile.deadline),
            lifespan=_duration_dict(p.qos_profile.lifespan),
            liveliness=_short_key(p.qos_profile.liveliness),
            liveliness_lease_duration=_duration_dict(p.qos_profile.liveliness_lease_duration),
            avoid_ros_namespace_conventions=p.qos_profile.avoid_ros_namespace_conventions)
            for p in pubs]
        self.writer.add_topic(name, type_name, offered_qos_profiles=qos_to_yaml(offered),
                              type_hash=str(pubs[0].topic_type_hash), definition=definition)
        write = self.writer.write
        counts = self.counts
        counts[name] = 0

        def callback(data: bytes, info: dict, _name=name) -> None:
            recv = info.get("received_timestamp") or time.time_ns()
            write(_name, data, recv, info.get("source_timestamp") or recv)
            counts[_name] += 1
            self.received += 1

        self.subs[name] = self.create_subscription(
            msg_class, name, self.rejections.guard(name, callback, with_info=True), qos, raw=True)
        self.get_logger().info(
            f"recording {name} [{type_name}] ({'reliable' if reliable else 'best effort'})")


def build_parser(prog: str = "fowt record") -> argparse.ArgumentParser:
    p = Parser(prog=prog, description="Record ROS 2 topics to a rosbag2-compatible MCAP.")
    p.add_argument("-o", "--output", default=None,
                   help="output FILE.mcap (a directory of split files with --max-bag-*); "
                        "with --repair: where the repaired file goes (default: in place)")
    p.add_argument("--repair", default=None, metavar="FILE",
                   help="rewrite a recording cut short (recorder killed) with its summary "
                        "and footer, so any MCAP reader opens it; records nothing")
    p.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="record only these")
    p.add_argument("--regex", default=None, help="record topics matching this regular expression")
    p.add_argument("--exclude-regex", default=None, help="do not record topics matching this")
    p.add_argument("--max-bag-size", type=int, default=0, metavar="BYTES",
                   help="split when a file reaches this size (0: no split)")
    p.add_argument("--max-bag-duration", type=number(0, unit="s"), default=0.0, metavar="S",
                   help="split when a file spans this many seconds (0: no split)")
    p.add_argument("--duration", type=number(0, unit="s"), default=0.0, metavar="S",
                   help="stop after S seconds (0: until SIGINT/SIGTERM)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output")
    p.add_argument("--compression", choices=("zstd", "lz4", "none"), default=None,
                   help="chunk compression (default zstd if available)")
    return p


def parse_args(argv, prog: str = "fowt record") -> argparse.Namespace:
    p = build_parser(prog)
    a = p.parse_args(argv)
    if a.output is None and a.repair is None:
        p.error("the following arguments are required: -o/--output")
    for flag in ("regex", "exclude_regex"):
        val = getattr(a, flag)
        if val is not None:
            try:
                re.compile(val)
            except re.error as exc:
                p.error(f"--{flag.replace('_', '-')} {val!r} is not a valid regular expression: {exc}")
    if a.max_bag_size < 0 or 0 < a.max_bag_size < 1024:
        p.error("--max-bag-size must be 0 (no split) or at least 1024 bytes")
    if a.topics:
        bad = [t for t in a.topics if not t.startswith("/")]
        if bad:
            p.error(f"--topics takes absolute topic names (starting with /): {', '.join(bad)}")
    return a


def record_main(argv=None, prog: str = "fowt record") -> int:
    """The `fowt record` command (and the recorder node's entry): its exit status, a user error
    one line and 2 (commandline.guarded, the one error path)."""
    return guarded(prog, _record_command, argv, prog)


def _record_command(argv, prog: str) -> int:
    own, ros_args = split_ros_args(argv)
    args = parse_args(own, prog)
    if args.repair:
        early_stop.release()                    # no node: Ctrl-C ends a long repair
        return repair_main(args)
    writer = McapWriter(args.output, max_bag_size=args.max_bag_size,
                        max_bag_duration=args.max_bag_duration, overwrite=args.overwrite,
                        compression=args.compression)
    stop = StopFlag()                   # the one stop path of every node (a second signal: forced)
    try:
        node, cut = _record(writer, args, ros_args, stop, prog)
    finally:
        stop.finish()
    counts = node.counts if node is not None else {}
    early_stop.closing_line(f"recorded {sum(counts.values())} messages on {len(counts)} topics to "
                            f"{writer.path}" + (f"; {node.rejections.summary()}" if node is not None else ""))
    return 1 if cut else 0


def _record(writer: McapWriter, args, ros_args: list, stop: StopFlag, prog: str):
    """Record until stopped (a signal, or --duration), then what had arrived before the stop
    within STOP_BUDGET; the file closed and ROS shut down however it ends. (node, cut): cut
    when the budget did not suffice."""
    context = rclpy.Context()
    rclpy.init(args=["x"] + ros_args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    executor = SingleThreadedExecutor(context=context)
    node, cut, backlog = None, False, 0
    try:
        node = Recorder(writer, topics=args.topics, regex=args.regex,
                        exclude_regex=args.exclude_regex, context=context)
        executor.add_node(node)
        print(f"recording to {writer.path}", flush=True)
        t_end = time.monotonic() + args.duration if args.duration > 0 else math.inf
        while not stop:
            if time.monotonic() >= t_end:
                stop.set("--duration")
                break
            executor.spin_once(timeout_sec=0.0)     # timers (discovery, the writer's tick)
            taken, _ = node.take_queued(time.monotonic() + BATCH)
            if not taken:
                time.sleep(POLL)
        node.discovery.cancel()
        backlog, cut = node.take_queued(stop.at + STOP_BUDGET, stop.wall_ns)
    finally:
        writer.close()
        if stop:
            early_stop.closing_line(f"{stop.cause}: {writer.path} closed {time.monotonic() - stop.at:.2f} s "
                                    f"after the stop ({backlog} queued messages written after it)")
        if cut:
            early_stop.closing_line(f"{prog}: warning: more arrived before the stop than {STOP_BUDGET:g} s "
                                    "could write; the rest is not in the file", sys.stderr)
        if node is not None:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        if context.ok():
            rclpy.shutdown(context=context)
    return node, cut


def repair_main(args) -> int:
    """`fowt record --repair FILE [-o OUT]`: one line saying what was recovered (an InputError
    if refused)."""
    report = repair(args.repair, args.output, overwrite=args.overwrite)
    if report.complete:
        print(f"{report.path}: complete ({report.messages:,} messages), nothing to repair")
    else:
        print(f"repaired {report.line()}; written to {args.output or args.repair}")
    return 0


def main(argv=None) -> None:
    sys.exit(record_main(argv, prog="recorder"))


if __name__ == "__main__":
    main()
