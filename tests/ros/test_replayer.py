"""Replayer tests with real rclpy + DDS: replayer and listener run as separate processes.

This file doubles as the listener helper: `python test_replayer.py listen ...`.
"""

from __future__ import annotations

import argparse
import json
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

T0 = 1_700_000_000_000_000_000


def write_recording(path, topics=("/fowt/wave", "/fowt/wind"), rate=100.0, duration=1.5,
                    stagger_ns=3_000_000):
    """A recording made by the core writer with rclpy-serialized Vector3Stamped messages."""
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.serialization import serialize_message

    from fowt_sim.mcap_io.writer import McapWriter, qos_dict, qos_to_yaml

    w = McapWriter(path)
    for t in topics:
        w.add_topic(t, "geometry_msgs/msg/Vector3Stamped",
                    offered_qos_profiles=qos_to_yaml([qos_dict(depth=100)]))
    out = []
    n = int(round(rate * duration))
    for i in range(n):
        for k, t in enumerate(topics):
            m = Vector3Stamped()
            m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(i / rate * 1e9), 1_000_000_000)
            m.header.frame_id = "world"
            m.vector.x, m.vector.y, m.vector.z = float(i), float(k), 0.5
            data = serialize_message(m)
            log = T0 + int(i / rate * 1e9) + k * stagger_ns
            w.write(t, data, log)
            out.append((log, t, data))
    w.close()
    return out


# ----------------------------------------------------------------------------- helper process
def listen_main(argv) -> int:
    import rclpy
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from fowt_sim.mcap_io.definitions import get_message_class

    p = argparse.ArgumentParser()
    p.add_argument("--topics", nargs="+", required=True, help="topic=type")
    p.add_argument("--expect", type=int, default=0, help="stop after this many (non-clock)")
    p.add_argument("--timeout", type=float, default=30)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    rclpy.init()
    node = Node("test_listener")
    got = []
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    for spec in a.topics:
        name, typ = spec.split("=")

        def cb(data, info, _name=name):
            got.append((_name, data.hex(), time.monotonic(), info["source_timestamp"]))
        node.create_subscription(get_message_class(typ), name, cb, qos, raw=True)
    Path(a.out + ".ready").write_text("1")
    t_end = time.monotonic() + a.timeout
    while time.monotonic() < t_end:
        rclpy.spin_once(node, timeout_sec=0.05)
        if a.expect and sum(1 for g in got if g[0] != "/clock") >= a.expect:
            break
    Path(a.out).write_text(json.dumps(got))
    node.destroy_node()
    rclpy.shutdown()
    return 0


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture
def procs():
    started = []
    yield started
    for p in started:
        if p.poll() is None:
            kill_and_clean_shm(p)


def listen(ros_env, procs, tmp_path, topics, expect, timeout=30):
    out = tmp_path / f"listen{len(procs)}.json"
    p = spawn([PYTHON, str(HERE), "listen", "--topics", *topics, "--expect",
               str(expect), "--timeout", str(timeout), "--out", str(out)], env=ros_env)
    procs.append(p)
    t0 = time.monotonic()
    while not Path(str(out) + ".ready").exists():
        assert time.monotonic() - t0 < 30 and p.poll() is None, "listener did not start"
        time.sleep(0.05)
    return p, out


def replay(ros_env, procs, path, *args, wait=True):
    p = spawn([PYTHON, "-m", "fowt_sim.nodes.replayer_node", str(path),
               "--wait-for-subscribers", "15", "--delay", "0.3", *args],
              env=ros_env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    procs.append(p)
    if wait:
        out, _ = p.communicate(timeout=120)
        assert p.returncode == 0, out
    return p


def received(listener, out, order="received"):
    """(topic, data, receive time) in the order they arrived, or with order="published" in
    the order the writers sent them (their source timestamps: the listener's executor takes
    the samples of two subscriptions in its own order, whatever the replayer did)."""
    listener.wait(timeout=60)
    got = json.loads(out.read_text())
    if order == "published":
        got.sort(key=lambda g: g[3])
    return [(t, bytes.fromhex(h), r) for t, h, r, _ in got]


V3 = "geometry_msgs/msg/Vector3Stamped"


# ----------------------------------------------------------------------------- tests
def test_replay_keeps_every_message_its_order_and_payload(ros_env, procs, tmp_path):
    rec = write_recording(tmp_path / "r.mcap")
    lst, out = listen(ros_env, procs, tmp_path, [f"/fowt/wave={V3}", f"/fowt/wind={V3}"], len(rec))
    replay(ros_env, procs, tmp_path / "r.mcap")
    got = received(lst, out)
    assert len(got) == len(rec)
    for topic in ("/fowt/wave", "/fowt/wind"):
        assert [d for t, d, _ in got if t == topic] == [d for _, t, d in rec if t == topic]
    # messages 3 ms apart are sent in recorded order across topics too
    sent = received(lst, out, order="published")
    assert [(t, d) for t, d, _ in sent] == [(t, d) for _, t, d in rec]


def test_rate_5_plays_in_a_fifth_of_the_duration(ros_env, procs, tmp_path):
    rec = write_recording(tmp_path / "r.mcap", topics=("/fowt/wind",), rate=20, duration=5.0)
    lst, out = listen(ros_env, procs, tmp_path, [f"/fowt/wind={V3}"], len(rec))
    replay(ros_env, procs, tmp_path / "r.mcap", "--rate", "5")
    got = received(lst, out)
    assert len(got) == len(rec)
    span = got[-1][2] - got[0][2]
    expected = (rec[-1][0] - rec[0][0]) * 1e-9 / 5
    assert 0.8 * expected <= span <= 1.2 * expected, (span, expected)


def test_clock_publishes_the_recorded_time(ros_env, procs, tmp_path):
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock

    rec = write_recording(tmp_path / "r.mcap", topics=("/fowt/wind",), rate=50, duration=1.0)
    lst, out = listen(ros_env, procs, tmp_path,
                      [f"/fowt/wind={V3}", "/clock=rosgraph_msgs/msg/Clock"], len(rec))
    replay(ros_env, procs, tmp_path / "r.mcap", "--clock", "100")
    got = received(lst, out)
    clocks = [deserialize_message(d, Clock).clock for t, d, _ in got if t == "/clock"]
    ns = [c.sec * 1_000_000_000 + c.nanosec for c in clocks]
    assert len(ns) >= 90                        # 100 Hz over the 0.98 s recording
    assert ns == sorted(ns)
    assert ns[0] == rec[0][0] and rec[0][0] <= ns[-1] <= rec[-1][0]
    assert all(b - a == 10_000_000 for a, b in zip(ns, ns[1:], strict=False))


def test_topics_remap_and_start_offset(ros_env, procs, tmp_path):
    rec = write_recording(tmp_path / "r.mcap", rate=100, duration=2.0)
    keep = [d for log, t, d in rec if t == "/fowt/wind" and log >= T0 + 1_000_000_000]
    lst, out = listen(ros_env, procs, tmp_path, [f"/replayed/wind={V3}"], len(keep), timeout=20)
    replay(ros_env, procs, tmp_path / "r.mcap", "--topics", "/fowt/wind",
           "--remap", "/fowt/wind:=/replayed/wind", "--start-offset", "1.0")
    got = received(lst, out)
    assert [d for _, d, _ in got] == keep


def test_loop_until_sigterm_and_bad_arguments(ros_env, procs, tmp_path, capsys):
    rec = write_recording(tmp_path / "r.mcap", topics=("/fowt/wind",), rate=50, duration=0.5)
    lst, out = listen(ros_env, procs, tmp_path, [f"/fowt/wind={V3}"], 3 * len(rec), timeout=20)
    p = replay(ros_env, procs, tmp_path / "r.mcap", "--loop", wait=False)
    got_before = 0
    t0 = time.monotonic()
    lst.wait(timeout=30)                         # listener stops after three passes
    got_before = len(json.loads(out.read_text()))
    assert got_before >= 3 * len(rec) and time.monotonic() - t0 < 30
    p.send_signal(signal.SIGTERM)
    text, _ = p.communicate(timeout=20)
    assert p.returncode == 0 and "replayed" in text, text

    from fowt_sim.nodes.replayer_node import replay_main

    for argv in ([str(tmp_path / "r.mcap"), "--rate", "0"],
                 [str(tmp_path / "r.mcap"), "--remap", "/a=/b"]):
        assert replay_main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "error" in err[0]
    assert replay_main([str(tmp_path / "missing.mcap")]) == 2


if __name__ == "__main__":
    if len(sys.argv) > 1 and sys.argv[1] == "listen":
        sys.exit(listen_main(sys.argv[2:]))
    sys.exit("usage: test_replayer.py listen ...")
