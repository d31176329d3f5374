"""Replayer node: publishes a recording's serialized messages on their topics and types.

Messages are published as recorded (raw CDR bytes, `Publisher.publish(bytes)`), paced
against their recorded log times divided by `--rate`, each at an absolute deadline (sleep
to 1 ms before it, then spin), so lateness never accumulates. `--clock [HZ]` publishes the
recorded time on /clock (rosgraph_msgs/Clock) at HZ (default 40, like rosbag2) of recorded time.

    fowt replay FILE [--rate R] [--clock [HZ]] [--loop] [--start-offset S] [--topics T ...]
                [--remap old:=new ...] [--delay S] [--wait-for-subscribers S]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from rosgraph_msgs.msg import Clock

from fowt_msgs_py.checks import InputError, check_number, user_file
from fowt_sim.commandline import Parser, guarded, number, split_ros_args
from fowt_sim.mcap_io.definitions import get_message_class
from fowt_sim.mcap_io.reader import bag_files, iter_raw
from fowt_sim.mcap_io.scan import refuse_non_mcap
from fowt_sim.mcap_io.writer import qos_from_yaml
from fowt_sim.nodes.runtime import early_stop
from fowt_sim.nodes.runtime.process import StopFlag

SPIN_NS = 1_000_000          # busy-wait the last millisecond before a deadline


def _sleep_until(deadline_ns: int) -> None:
    while True:
        remaining = deadline_ns - time.monotonic_ns()
        if remaining <= 0:
            return
        if remaining > SPIN_NS:
            time.sleep((remaining - SPIN_NS) * 1e-9)


def _publisher_qos(offered_yaml: str, topic: str) -> QoSProfile:
    profiles = qos_from_yaml(offered_yaml)
    reliable = bool(profiles) and all(p.get("reliability") == "reliable" for p in profiles)
    latched = bool(profiles) and all(p.get("durability") == "transient_local" for p in profiles)
    if not profiles:
        reliable = True
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=1000,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class Replayer(Node):
    """Loads a recording (file or split directory) and plays it with `play()`."""

    def __init__(self, path, *, rate: float = 1.0, clock_hz: float = 0.0, loop: bool = False,
                 start_offset: float = 0.0, topics: list[str] | None = None,
                 remap: dict[str, str] | None = None, node_name: str = "fowt_replayer",
                 context=None, stop=False):
        super().__init__(node_name, context=context)
        self.stop = stop            # truthy once playing should end (a StopFlag in the command)
        self.rate = check_number("rate", rate, 0, low_open=True)
        self.loop = loop
        self.clock_hz = float(clock_hz)
        remap = dict(remap or {})
        selected = set(topics) if topics else None
        self.messages: list[tuple[int, str, bytes]] = []
        self.publishers_by_topic: dict[str, object] = {}
        types: dict[str, str] = {}
        for m in iter_raw(path, topics=selected):
            if self.clock_hz and m.topic == "/clock":
                continue                    # --clock replaces the recorded /clock
            out = remap.get(m.topic, m.topic)
            if out not in self.publishers_by_topic:
                types[out] = m.type
                self.publishers_by_topic[out] = self.create_publisher(
                    get_message_class(m.type), out,
                    _publisher_qos(m.channel.metadata.get("offered_qos_profiles", ""), out))
            self.messages.append((m.log_time_ns, out, m.data))
        self.messages.sort(key=lambda x: x[0])            # stable: file order among equal times
        self.types = types
        if self.messages:
            first = self.messages[0][0]
            t_start = first + int(start_offset * 1e9)
            self.messages = [x for x in self.messages if x[0] >= t_start]
            self.t_start = t_start
        else:
            self.t_start = 0
        self.clock_pub = None
        if self.clock_hz:
            self._clock_cls = Clock
            self.clock_pub = self.create_publisher(Clock, "/clock", 10)
        self.published = 0
        self.errors_ns: list[int] = []

    def wait_for_subscribers(self, timeout: float) -> bool:
        """Wait until every publisher has at least one matched subscription."""
        deadline = time.monotonic() + timeout
        pubs = list(self.publishers_by_topic.values())
        while time.monotonic() < deadline and not self.stop:
            if all(p.get_subscription_count() > 0 for p in pubs):
                return True
            time.sleep(0.02)
        return all(p.get_subscription_count() > 0 for p in pubs)

    def _publish_clock(self, t_ns: int) -> None:
        msg = self._clock_cls()
        msg.clock.sec, msg.clock.nanosec = divmod(int(t_ns), 1_000_000_000)
        self.clock_pub.publish(msg)

    def play_once(self) -> None:
        """One pass over the recording at `rate`, absolute deadlines from now."""
        if not self.messages:
            return
        pubs = self.publishers_by_topic
        t0_rec = self.t_start
        scale = 1.0 / self.rate
        start = time.monotonic_ns() + 1_000_000
        clock_period = int(1e9 / self.clock_hz) if self.clock_hz else 0
        next_clock = t0_rec
        errors = self.errors_ns
        for log, topic, data in self.messages:
            if self.stop:
                return
            while clock_period and next_clock <= log:
                _sleep_until(start + int((next_clock - t0_rec) * scale))
                self._publish_clock(next_clock)
                next_clock += clock_period
            deadline = start + int((log - t0_rec) * scale)
            _sleep_until(deadline)
            errors.append(time.monotonic_ns() - deadline)
            pubs[topic].publish(data)
            self.published += 1

    def play(self) -> dict:
        while True:
            self.play_once()
            if not self.loop or self.stop or not self.messages:
                break
        return self.stats()

    def stats(self) -> dict:
        ms = np.asarray(self.errors_ns, dtype=float) * 1e-6
        p50, p99, top = np.percentile(ms, [50, 99, 100]) if ms.size else (float("nan"),) * 3
        return {"published": self.published, "topics": sorted(self.publishers_by_topic),
                "timing_error_ms_p50": float(p50), "timing_error_ms_p99": float(p99),
                "timing_error_ms_max": float(top)}

    def wait_for_acks(self, timeout: float = 5.0) -> bool:
        ok = True
        for p in list(self.publishers_by_topic.values()) + ([self.clock_pub] if self.clock_pub else []):
            ok &= p.wait_for_all_acked(rclpy.duration.Duration(seconds=timeout))
        return ok


def build_parser(prog: str = "fowt replay") -> argparse.ArgumentParser:
    p = Parser(prog=prog, description="Replay a rosbag2 MCAP recording.")
    p.add_argument("file", help="recording: FILE.mcap or a split directory")
    p.add_argument("--rate", type=number(0, low_open=True), default=1.0,
                   help="playback rate factor (default 1)")
    p.add_argument("--clock", type=number(0, unit="Hz"), nargs="?", const=40.0, default=0.0, metavar="HZ",
                   help="publish the recorded time on /clock at HZ (default 40)")
    p.add_argument("--loop", action="store_true", help="play again and again until stopped")
    p.add_argument("--start-offset", type=number(0, unit="s"), default=0.0, metavar="S",
                   help="skip the first S seconds of the recording")
    p.add_argument("--topics", nargs="+", default=None, metavar="TOPIC", help="replay only these")
    p.add_argument("--remap", nargs="+", default=[], metavar="OLD:=NEW", help="rename topics")
    p.add_argument("--delay", type=number(0, unit="s"), default=0.0, metavar="S",
                   help="wait S seconds after creating the publishers")
    p.add_argument("--wait-for-subscribers", type=number(0, unit="s"), default=0.0, metavar="S",
                   help="wait up to S seconds for a subscriber on every topic")
    p.add_argument("--stats-json", default=None, metavar="FILE",
                   help="write the playback statistics (timing error p50/p99) to FILE")
    return p


def parse_args(argv, prog: str = "fowt replay"):
    p = build_parser(prog)
    a = p.parse_args(argv)
    remap = {}
    for r in a.remap:
        old, sep, new = r.partition(":=")
        if not sep or not old.startswith("/") or not new.startswith("/"):
            p.error(f"--remap takes /old:=/new, got {r!r}")
        remap[old] = new
    a.remap = remap
    return a


def replay_main(argv=None, prog: str = "fowt replay") -> int:
    """The `fowt replay` command (and the replayer node's entry): its exit status, a user error
    one line and 2 (commandline.guarded, the one error path)."""
    return guarded(prog, _replay_command, argv, prog)


def _replay_command(argv, prog: str) -> int:
    own, ros_args = split_ros_args(argv)
    args = parse_args(own, prog)
    for f in bag_files(args.file):          # refused before any ROS set-up
        refuse_non_mcap(f)
    stop = StopFlag()                   # the one stop path of every node (also during the imports)
    context = rclpy.Context()
    rclpy.init(args=["x"] + ros_args, context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = Replayer(args.file, rate=args.rate, clock_hz=args.clock, loop=args.loop,
                        start_offset=args.start_offset, topics=args.topics, remap=args.remap,
                        context=context, stop=stop)
        if not node.messages:
            raise InputError(f"nothing to replay in {args.file} (no messages"
                             + (" on the selected topics)" if args.topics else ")"))
        if args.wait_for_subscribers > 0 and not node.wait_for_subscribers(args.wait_for_subscribers):
            print(f"{prog}: warning: not every topic has a subscriber", file=sys.stderr)
        if args.delay > 0:
            stop.wait(args.delay)
        stats = node.play()
        node.wait_for_acks()
        line = (f"replayed {stats['published']} messages on {len(stats['topics'])} topics; "
                f"timing error p50 {stats['timing_error_ms_p50']:.3f} ms, "
                f"p99 {stats['timing_error_ms_p99']:.3f} ms")
        early_stop.closing_line(line)
        if args.stats_json:
            with user_file(args.stats_json):
                Path(args.stats_json).write_text(json.dumps(stats))
    finally:
        if node is not None:
            node.destroy_node()
        if context.ok():
            rclpy.shutdown(context=context)
        stop.finish()
    return 0


def main(argv=None) -> None:
    sys.exit(replay_main(argv, prog="replayer"))


if __name__ == "__main__":
    main()
