"""MCAP benchmark: core writer throughput, recorder throughput with nothing lost, replay timing.

    .venv/bin/python bench/bench_mcap.py [--quick]

Uses real DDS on localhost with a ROS_DOMAIN_ID claimed in 40-59 (same flock scheme as
tests/ros/conftest.py). The recorder and the publisher (tests/ros/test_recorder.py publish)
run as separate processes; the publisher's own loop limits the highest rate it reaches.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
PUBLISHER = ROOT / "tests" / "ros" / "test_recorder.py"


def claim_domain():
    for did in range(40, 60):
        fh = open(f"/tmp/fowt_ros_domain_{did}.lock", "w")
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return did, fh
        except OSError:
            fh.close()
    raise SystemExit("no free ROS_DOMAIN_ID in 40-59")


def core_writer_rate(n=100_000) -> float:
    sys.path.insert(0, str(ROOT / "src" / "fowt_sim"))
    from fowt_sim.mcap_io.writer import McapWriter

    payload = bytes(100)
    with tempfile.TemporaryDirectory() as d:
        w = McapWriter(Path(d) / "w.mcap")
        w.add_topic("/x", "geometry_msgs/msg/Vector3Stamped")
        t0 = time.perf_counter()
        for i in range(n):
            w.write("/x", payload, i, i)
        w.close()
        return n / (time.perf_counter() - t0)


def recorder_run(env, rate: float, duration: float, topics) -> dict:
    from fowt_sim.mcap_io.reader import topic_counts

    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / "b.mcap"
        rec = subprocess.Popen([PYTHON, "-m", "fowt_sim.nodes.recorder_node", "-o", str(out),
                                "--topics", *topics], env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
        try:
            res = Path(d) / "pub.json"
            subprocess.run([PYTHON, str(PUBLISHER), "publish", "--rate", str(rate), "--duration",
                            str(duration), "--topics", *topics, "--out", str(res)], env=env,
                           check=True, timeout=duration * 4 + 60, stdout=subprocess.DEVNULL)
            pub = json.loads(res.read_text())
        finally:
            rec.send_signal(signal.SIGTERM)
            rec.wait(timeout=30)
        got = topic_counts(out)
    sent = sum(pub["sent"].values())
    recorded = sum(got.get(t, 0) for t in topics)
    return {"sent": sent, "recorded": recorded, "lost": sent - recorded,
            "msgs_per_s": sent / pub["elapsed"]}


def replay_timing(env, seconds: float) -> dict:
    from fowt_sim.mcap_io.writer import McapWriter

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "r.mcap"
        w = McapWriter(path)
        for t in ("/fowt/wave", "/fowt/wind"):
            w.add_topic(t, "geometry_msgs/msg/Vector3Stamped")
        payload = bytes.fromhex("00010000") + bytes(60)
        for i in range(int(seconds * 100)):
            for k, t in enumerate(("/fowt/wave", "/fowt/wind")):
                w.write(t, payload, 10**18 + i * 10_000_000 + k * 1000)
        w.close()
        stats = Path(d) / "s.json"
        subprocess.run([PYTHON, "-m", "fowt_sim.nodes.replayer_node", str(path), "--rate", "1",
                        "--stats-json", str(stats)], env=env, check=True, timeout=seconds + 60,
                       stdout=subprocess.DEVNULL)
        return json.loads(stats.read_text())


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    did, lock = claim_domain()
    env = dict(os.environ, ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH", sys.prefix))
    os.environ.update(env)
    rows = [("core writer (in-process, 100 B payloads)", f"{core_writer_rate():,.0f} msg/s", "")]
    duration = 3.0 if a.quick else 8.0
    best = None
    for rate, ntop in ((1000, 1), (1000, 3), (2000, 3), (4000, 2), (5000, 3)):
        topics = ["/fowt/platform/pose", "/fowt/wave", "/fowt/wind"][:ntop]
        r = recorder_run(env, rate, duration, topics)
        rows.append((f"recorder, {ntop} topic(s) x {rate} Hz for {duration:.0f} s",
                     f"{r['msgs_per_s']:,.0f} msg/s", f"lost {r['lost']} of {r['sent']}"))
        if r["lost"] == 0:
            best = max(best or 0, r["msgs_per_s"])
    rows.append(("recorder throughput with nothing lost", f"{best or 0:,.0f} msg/s", "(best above)"))
    st = replay_timing(env, 5.0 if a.quick else 20.0)
    rows.append(("replay timing error at --rate 1 (2 x 100 Hz)",
                 f"p50 {st['timing_error_ms_p50']:.3f} ms / p99 {st['timing_error_ms_p99']:.3f} ms",
                 f"max {st['timing_error_ms_max']:.3f} ms, {st['published']} messages"))
    w = max(len(r[0]) for r in rows)
    print(f"| {'measurement'.ljust(w)} | result | note |\n|{'-' * (w + 2)}|---|---|")
    for r in rows:
        print(f"| {r[0].ljust(w)} | {r[1]} | {r[2]} |")
    lock.close()


if __name__ == "__main__":
    main()
