"""runtime.outbox.publish_waiting and Outbox: a sample is never dropped while a reliable reader
is matched (the writer waits), only when none is left; every loss is counted per topic."""

from __future__ import annotations

import threading
import time

import pytest
from rclpy._rclpy_pybind11 import RCLError

from fowt_sim.nodes.runtime.outbox import Outbox, publish_waiting


class FakeWriter:
    """A KEEP_ALL writer whose history is full for the first `blocked` publishes."""

    def __init__(self, blocked: int, readers: list[int], acked: list[bool] | None = None):
        self.topic_name = "/fowt/platform/pose"
        self.blocked, self.readers, self.acked = blocked, list(readers), list(acked or [True])
        self.sent = []

    def publish(self, msg):
        if self.blocked > 0:
            self.blocked -= 1
            raise RCLError("failed to publish: timeout")
        self.sent.append(msg)

    def get_subscription_count(self):
        return self.readers.pop(0) if len(self.readers) > 1 else self.readers[0]

    def wait_for_all_acked(self, timeout):
        return self.acked.pop(0) if len(self.acked) > 1 else self.acked[0]


class Logger:
    def __init__(self):
        self.lines = []

    def error(self, text, **_):
        self.lines.append(text)

    info = error


class Stop:
    forced = False


def test_waits_while_a_reader_is_matched():
    writer = FakeWriter(blocked=50, readers=[1])
    assert publish_waiting(writer, "m") and writer.sent == ["m"]


def test_drops_only_when_no_reader_is_left_and_counts_it():
    writer = FakeWriter(blocked=10, readers=[1, 1, 1, 0])
    logger = Logger()
    outbox = Outbox(logger)
    assert not outbox.publish(writer, "m") and writer.sent == []
    assert outbox.dropped == {"/fowt/platform/pose": 1} and "no reader matched" in logger.lines[0]
    assert outbox.report() == "lost: 1 dropped on /fowt/platform/pose"


def test_a_second_stop_signal_gives_up():
    stop = Stop()
    outbox = Outbox(Logger(), stop)
    writer = FakeWriter(blocked=10**9, readers=[1])
    threading.Timer(0.2, lambda: setattr(stop, "forced", True)).start()
    assert not outbox.publish(writer, "m") and outbox.dropped == {"/fowt/platform/pose": 1}


@pytest.mark.parametrize("readers, acked, left", [
    ([2], [False, False, True], {}),                     # slow readers: waited for
    ([2, 2, 1], [False, True], {"/fowt/platform/pose": 1}),   # one left with samples pending
    ([1, 0], [False, True], {"/fowt/platform/pose": 1}),      # the only reader vanished
    ([0], [False], {}),                                   # nobody to wait for
])
def test_drain_waits_for_readers_and_counts_the_ones_that_left(readers, acked, left):
    outbox = Outbox(Logger())
    outbox.drain([FakeWriter(0, readers, acked)], step_s=0.01)
    assert outbox.unacknowledged == left
    assert outbox.lost == bool(left)


class Counting:
    """A real publisher that counts how often its history was full."""

    def __init__(self, pub):
        self.pub, self.topic_name, self.full = pub, pub.topic_name, 0

    def publish(self, msg):
        try:
            self.pub.publish(msg)
        except RCLError:
            self.full += 1
            raise

    def get_subscription_count(self):
        return self.pub.get_subscription_count()


READER = """
import sys, rclpy
from rclpy.qos import HistoryPolicy, QoSProfile
from std_msgs.msg import Int32
rclpy.init()
node = rclpy.create_node("stalled_reader")
got = []
node.create_subscription(Int32, "/stall", lambda m: got.append(m.data), QoSProfile(
    history=HistoryPolicy.KEEP_ALL, depth=1))
print("ready", flush=True)
while len(got) < int(sys.argv[1]):
    rclpy.spin_once(node, timeout_sec=0.1)
print("in order" if got == list(range(len(got))) else "out of order", len(got), flush=True)
"""


def test_a_stalled_reader_loses_nothing(node_domain, nodes, tmp_path):
    """Over DDS: a KEEP_ALL writer (deep_qos) and a reliable reader in a process that is
    stopped (SIGSTOP, a recorder on a starved core) until the writer is stuck (its publish
    fails: the histories are full); the writer waits, and every sample arrives, in order."""
    import signal

    import rclpy
    from std_msgs.msg import Int32

    from fowt_msgs_py import topics
    from fowt_sim.nodes.runtime.qos import deep_qos

    n = 6000          # the histories fill after ~5000 samples
    script = tmp_path / "reader.py"
    script.write_text(READER)
    reader = nodes.start_script("reader", [str(script), str(n)])
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=node_domain[0])
    try:
        node = rclpy.create_node("writer", context=context)
        pub = Counting(node.create_publisher(Int32, "/stall", deep_qos(topics.PLATFORM_POSE, "fast")))
        end = time.monotonic() + 60
        while pub.get_subscription_count() == 0 and time.monotonic() < end:
            time.sleep(0.01)
        assert pub.get_subscription_count() == 1, nodes.output(reader)
        reader.send_signal(signal.SIGSTOP)
        outbox, sent, stalled = Outbox(Logger()), [], []

        def resume_when_stuck():
            while len(sent) < n and not stalled:
                before = len(sent)
                time.sleep(0.5)
                if len(sent) == before:
                    stalled.append(before)
            reader.send_signal(signal.SIGCONT)

        resumer = threading.Thread(target=resume_when_stuck)
        resumer.start()
        for i in range(n):
            sent.append(outbox.publish(pub, Int32(data=i)))
        resumer.join()
        assert stalled and stalled[0] < n and pub.full > 0        # the writer waited
        assert all(sent) and not outbox.dropped
        assert reader.wait(timeout=60) == 0
        assert f"in order {n}" in nodes.output(reader)
        node.destroy_node()
    finally:
        reader.send_signal(signal.SIGCONT)
        rclpy.shutdown(context=context)
