"""Recorder tests with real rclpy + DDS: the recorder and the publisher run as separate processes.

This file doubles as the publisher helper: `python test_recorder.py publish ...`.
The full-length loss tests (100 Hz x 120 s, 1 kHz x 30 s) are marked `slow`; the default
variants are 100 Hz x 20 s and 1 kHz x 6 s.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

HERE = Path(__file__).resolve()
sys.path.insert(0, str(HERE.parent))
from conftest import PYTHON, kill_and_clean_shm  # noqa: E402
from support import spawn  # noqa: E402

ALL_FOWT = ["/fowt/platform/pose", "/fowt/platform/twist", "/fowt/rotor/joint_states",
            "/fowt/wave", "/fowt/wind", "/fowt/cmd/actuators"]


# ----------------------------------------------------------------------------- messages
def make_msg(topic: str, i: int, dt: float):
    """Deterministic message number i of a topic (stamp = i*dt)."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
    from sensor_msgs.msg import JointState

    t = i * dt
    stamp = Time(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)) % 1_000_000_000)
    a = 0.01 * math.sin(0.3 * t) + i * 1e-7
    if topic.endswith("pose"):
        m = PoseStamped()
        m.pose.position.x, m.pose.position.y, m.pose.position.z = 1.0 + a, -a, 0.5 * a
        half = 0.5 * a
        m.pose.orientation.x, m.pose.orientation.w = 0.0, 1.0
        m.pose.orientation.y, m.pose.orientation.w = math.sin(half), math.cos(half)
    elif topic.endswith("twist"):
        m = TwistStamped()
        m.twist.linear.x, m.twist.angular.y = a, 2 * a
    elif topic.endswith("joint_states"):
        m = JointState(name=["rotor", "blade_pitch", "generator"], position=[t, 0.1 + a, 97 * t],
                       velocity=[1.2 + a, 0.0, 116.4], effort=[0.0, 0.0, 4.0e4 + i])
    elif topic.endswith("actuators"):
        m = JointState(name=["blade_pitch", "generator"], position=[0.1 + a, 0.0],
                       effort=[0.0, 4.0e4 + i])
    else:
        m = Vector3Stamped()
        m.vector.x, m.vector.y, m.vector.z = a + i, 0.1 * a, 0.5236
    m.header.stamp = stamp
    m.header.frame_id = "world"
    return m


def same_msg(data: bytes, topic: str, i: int, dt: float) -> bool:
    """The recorded CDR bytes deserialize into message number i (CDR padding bytes are
    unspecified, so equal messages need not have equal bytes)."""
    from rclpy.serialization import deserialize_message

    ref = make_msg(topic, i, dt)
    return deserialize_message(data, type(ref)) == ref


# ----------------------------------------------------------------------------- helper process
def publish_main(argv) -> int:
    """Publish `rate` Hz on every topic for `duration` s once the recorder subscribed, as the
    plant's writers do faster than real time: KEEP_ALL history and runtime.outbox.Outbox, so a
    recorder that falls behind on a loaded machine slows the publisher instead of losing samples
    (a keep-last writer overwrites what the reader has not acknowledged yet)."""
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    p = argparse.ArgumentParser()
    p.add_argument("--rate", type=float, required=True)
    p.add_argument("--duration", type=float, required=True)
    p.add_argument("--topics", nargs="+", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--ack-timeout", type=float, default=20.0)
    a = p.parse_args(argv)
    rclpy.init()
    node = Node("test_publisher")
    from fowt_sim.nodes.runtime.outbox import Outbox
    from fowt_sim.nodes.runtime.qos import FAST_DEPTH

    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=FAST_DEPTH,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    pubs = {t: node.create_publisher(type(make_msg(t, 0, 0.01)), t, qos) for t in a.topics}
    t0 = time.monotonic()
    while any(pb.get_subscription_count() == 0 for pb in pubs.values()):
        if time.monotonic() - t0 > 20:
            print("no subscriber", file=sys.stderr)
            return 3
        time.sleep(0.05)
    time.sleep(0.3)
    dt = 1.0 / a.rate
    n = int(round(a.rate * a.duration))
    sent = dict.fromkeys(a.topics, 0)
    outbox = Outbox(node.get_logger())
    start = time.monotonic()
    for i in range(n):
        delay = start + i * dt - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        for t, pb in pubs.items():
            sent[t] += outbox.publish(pb, make_msg(t, i, dt))
        if i % 50 == 0:
            Path(a.out).write_text(json.dumps({"sent": sent, "done": False}))
    acked = all(pb.wait_for_all_acked(rclpy.duration.Duration(seconds=a.ack_timeout)) for pb in pubs.values())
    Path(a.out).write_text(json.dumps({"sent": sent, "done": True, "acked": acked, "dt": dt,
                                       "dropped": outbox.dropped,
                                       "elapsed": time.monotonic() - start}))
    node.destroy_node()
    rclpy.shutdown()
    return 0


# ----------------------------------------------------------------------------- fixtures
def start_recorder(env, out: Path, *extra):
    return spawn([PYTHON, "-m", "fowt_sim.nodes.recorder_node", "-o", str(out), *extra],
                 env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def run_publisher(env, tmp_path, rate, duration, topics, timeout):
    res = tmp_path / "pub.json"
    proc = subprocess.run([PYTHON, str(HERE), "publish", "--rate", str(rate), "--duration",
                           str(duration), "--topics", *topics, "--out", str(res)],
                          env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(res.read_text())


def stop(proc, sig=signal.SIGTERM, timeout=20):
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        kill_and_clean_shm(proc)
        out, _ = proc.communicate()
        pytest.fail(f"recorder did not stop on {sig!r}:\n{out}")
    return out


@pytest.fixture
def recorder(ros_env):
    procs = []

    def _start(out, *extra):
        p = start_recorder(ros_env, out, *extra)
        procs.append(p)
        return p
    yield _start
    for p in procs:
        if p.poll() is None:
            kill_and_clean_shm(p)
        if p.stdout:
            p.stdout.close()


def recorded_by_topic(path):
    from fowt_sim.mcap_io.reader import iter_raw

    out: dict[str, list] = {}
    for m in iter_raw(path, log_time_order=False):
        out.setdefault(m.topic, []).append(m)
    return out


# ----------------------------------------------------------------------------- tests
def test_recording_decodes_into_published_messages(ros_env, recorder, tmp_path):
    import yaml
    from mcap.reader import make_reader
    from mcap_ros2.reader import read_ros2_messages

    from fowt_sim.mcap_io.definitions import message_definition
    from fowt_sim.mcap_io.reader import is_complete

    out = tmp_path / "run.mcap"
    rec = recorder(out)                                   # like `ros2 bag record -a`
    pub = run_publisher(ros_env, tmp_path, 100, 3.0, ALL_FOWT, timeout=90)
    assert pub["acked"]
    log = stop(rec)
    assert rec.returncode == 0, log
    assert is_complete(out)

    by_topic: dict[str, list] = {}
    for m in read_ros2_messages(str(out)):
        by_topic.setdefault(m.channel.topic, []).append(m)
    dt = pub["dt"]
    for topic in ALL_FOWT:
        msgs = by_topic.get(topic, [])
        assert len(msgs) == pub["sent"][topic], (topic, len(msgs), log)
        for i, m in enumerate(msgs):
            ref = make_msg(topic, i, dt)
            assert m.ros_msg.header.stamp.sec == ref.header.stamp.sec
            assert m.ros_msg.header.stamp.nanosec == ref.header.stamp.nanosec
            assert m.ros_msg.header.frame_id == "world"
            if topic.endswith("pose"):
                assert m.ros_msg.pose.position.x == ref.pose.position.x
                assert m.ros_msg.pose.orientation.y == ref.pose.orientation.y
            elif "joint_states" in topic or "actuators" in topic:
                assert list(m.ros_msg.name) == list(ref.name)
                assert list(m.ros_msg.position) == list(ref.position)
                assert list(m.ros_msg.effort) == list(ref.effort)
            elif topic.endswith(("wave", "wind")):
                assert m.ros_msg.vector.x == ref.vector.x
            assert m.log_time_ns >= m.publish_time_ns > 0

    raw = recorded_by_topic(out)
    for topic in ALL_FOWT:                                 # CDR payloads untouched
        assert all(same_msg(m.data, topic, i, dt) for i, m in enumerate(raw[topic]))
    with open(out, "rb") as fh:
        reader = make_reader(fh)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary.statistics.message_count == sum(len(v) for v in raw.values())
        assert summary.statistics.chunk_count >= 1
        for ch in summary.channels.values():
            schema = summary.schemas[ch.schema_id]
            assert ch.message_encoding == "cdr" and schema.encoding == "ros2msg"
            assert schema.data.decode() == message_definition(schema.name)
            assert ch.metadata["topic_type_hash"].startswith("RIHS01_")
            if ch.topic in ALL_FOWT:
                qos = yaml.safe_load(ch.metadata["offered_qos_profiles"])
                assert qos[0]["reliability"] == "reliable" and qos[0]["durability"] == "volatile"
        md = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert len(md) == 1
        meta = yaml.safe_load(md[0].metadata["serialized_metadata"])
        assert meta["storage_identifier"] == "mcap"
        counts = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in meta["topics_with_message_count"]}
        assert all(counts[t] == pub["sent"][t] for t in ALL_FOWT)


# The long variants (100 Hz x 120 s, 1 kHz x 30 s, beside two busy CPU loops) are rows of
# bench/bench_reliability.py: their length proves endurance, which a benchmark reports.
LOSS_CASES = [
    pytest.param(100, 20.0, ALL_FOWT, id="100Hz-20s", marks=pytest.mark.long),
    pytest.param(1000, 6.0, ALL_FOWT[:3], id="1kHz-6s"),
]


@pytest.mark.parametrize("rate,duration,topics", LOSS_CASES)
def test_nothing_lost_on_reliable_topics(ros_env, recorder, tmp_path, rate, duration, topics):
    out = tmp_path / "loss.mcap"
    rec = recorder(out, "--topics", *topics)
    pub = run_publisher(ros_env, tmp_path, rate, duration, topics, timeout=duration * 3 + 60)
    assert pub["acked"] and not pub["dropped"], pub
    log = stop(rec)
    assert rec.returncode == 0, log
    raw = recorded_by_topic(out)
    assert {t: len(raw.get(t, [])) for t in topics} == pub["sent"], log
    dt = pub["dt"]
    for t in topics:                                        # order and values kept
        assert all(same_msg(m.data, t, i, dt) for i, m in enumerate(raw[t]))


def record_a_stream(recorder, env, out, rate, duration, topics):
    """A recorder on `topics` and a publisher sending to it in the background (its counts
    in the returned JSON file)."""
    rec = recorder(out, "--topics", *topics)
    res = out.with_suffix(".pub.json")
    pub = spawn([PYTHON, str(HERE), "publish", "--rate", str(rate), "--duration",
                 str(duration), "--topics", *topics, "--out", str(res), "--ack-timeout", "0.5"],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return rec, pub, res


def wait_sent(res, topic, n, proc):
    t0 = time.monotonic()
    while not (res.exists() and json.loads(res.read_text() or "{}").get("sent", {}).get(topic, 0) >= n):
        assert proc.poll() is None and time.monotonic() - t0 < 60, "publisher did not start"
        time.sleep(0.05)
    return json.loads(res.read_text())["sent"][topic]


def closing_line(log: str, sig: str) -> str:
    lines = [ln for ln in log.splitlines() if ln.startswith(f"{sig}: ") and " closed " in ln]
    assert len(lines) == 1, log
    return lines[0]


def test_sigterm_and_sigint_close_a_complete_file(ros_env, recorder, tmp_path):
    from fowt_sim.mcap_io.reader import is_complete

    for sig in (signal.SIGTERM, signal.SIGINT):
        out = tmp_path / f"sig{int(sig)}.mcap"
        rec = recorder(out, "--topics", ALL_FOWT[0])
        pub = run_publisher(ros_env, tmp_path, 50, 1.0, ALL_FOWT[:1], timeout=60)
        log = stop(rec, sig)
        assert rec.returncode == 0, log
        assert is_complete(out)
        assert len(recorded_by_topic(out)[ALL_FOWT[0]]) == pub["sent"][ALL_FOWT[0]]
        closing_line(log, sig.name)


def test_a_stop_during_a_fast_stream_closes_a_complete_file(ros_env, recorder, tmp_path):
    """The recorder stops taking messages at the signal: it does not wait for a quiet topic."""
    from mcap.reader import make_reader

    out, topics = tmp_path / "live.mcap", ALL_FOWT[:3]
    rec, pub, res = record_a_stream(recorder, ros_env, out, 1000, 60.0, topics)
    try:
        wait_sent(res, topics[0], 500, pub)
        log = stop(rec, signal.SIGINT)        # the publisher keeps sending
    finally:
        kill_and_clean_shm(pub)
    assert rec.returncode == 0, log
    closing_line(log, "SIGINT")
    with open(out, "rb") as fh:               # mcap's own reader, CRCs checked
        reader = make_reader(fh, validate_crcs=True)
        n = reader.get_summary().statistics.message_count
        assert n == sum(1 for _ in reader.iter_messages())
    raw = recorded_by_topic(out)
    assert sum(len(v) for v in raw.values()) == n
    for t in topics:
        assert len(raw[t]) > 0 and all(same_msg(m.data, t, i, 0.001) for i, m in enumerate(raw[t]))


def test_sigkill_leaves_everything_up_to_the_last_chunk(ros_env, recorder, tmp_path, caplog):
    from mcap.reader import make_reader

    from fowt_sim.mcap_io.reader import check, is_complete, iter_raw
    from fowt_sim.mcap_io.repair import repair

    out, topics = tmp_path / "killed.mcap", ALL_FOWT[:2]
    rec, pub, res = record_a_stream(recorder, ros_env, out, 100, 3.5, topics)
    try:
        wait_sent(res, topics[0], 200, pub)
        sent_at_kill = json.loads(res.read_text())["sent"][topics[0]]
        kill_and_clean_shm(rec)
    finally:
        pub.wait(timeout=60)
    assert not is_complete(out)
    raw = recorded_by_topic(out)
    warning = [r.getMessage() for r in caplog.records if "no footer" in r.getMessage()]
    assert len(warning) == 1 and f"recovered {sum(len(v) for v in raw.values()):,} messages" in warning[0]
    for t in topics:
        got = raw.get(t, [])
        # at most the last 0.5 s flush interval (+ scheduling slack) is lost
        assert len(got) >= sent_at_kill - 100, (t, len(got), sent_at_kill)
        assert all(same_msg(m.data, t, i, 0.01) for i, m in enumerate(got))
    (report,) = check(out)
    fixed = tmp_path / "fixed.mcap"
    assert repair(out, fixed).messages == report.messages == sum(len(v) for v in raw.values())
    with open(fixed, "rb") as fh:
        reader = make_reader(fh, validate_crcs=True)
        assert reader.get_summary().statistics.message_count == report.messages
        assert [m.data for _, _, m in reader.iter_messages(log_time_order=False)] == [
            m.data for m in iter_raw(out, log_time_order=False)]


def test_bad_arguments_print_one_line(tmp_path, capsys):
    from fowt_sim.nodes.recorder_node import record_main

    for argv in (["--max-bag-size", "10", "-o", str(tmp_path / "a.mcap")],
                 ["-o", str(tmp_path / "b.mcap"), "--regex", "("],
                 ["--topics", "/x"]):
        assert record_main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "error" in err[0], err
    (tmp_path / "c.mcap").write_bytes(b"")
    assert record_main(["-o", str(tmp_path / "c.mcap")]) == 2
    assert "exists" in capsys.readouterr().err


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "publish":
        sys.exit(publish_main(sys.argv[2:]))
    sys.exit("usage: test_recorder.py publish ...")
