"""Recorder stop benchmark: time from SIGINT/SIGTERM to a closed MCAP file, while the
publisher keeps sending (the recorder must not wait for a quiet topic).

    .venv/bin/python bench/bench_recorder_stop.py [--cycles 20] [--load 2] [--domain-id N]

Each cycle: a recorder and a publisher (tests/ros/test_recorder.py publish, 1 kHz on three
topics) on one ROS domain; the signal goes to the recorder 1-3 s (random) after the
publisher started. "closed" is when the file ends with the MCAP magic after its footer
(polled every 2 ms from here), "exit" when the process has ended; every file is then
opened with mcap's standard reader (summary, CRCs). `--load N` runs N busy CPU loops
beside it for the whole benchmark.
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_mcap import PUBLISHER, PYTHON, claim_domain

MAGIC = b"\x89MCAP0\r\n"
TOPICS = ["/fowt/platform/pose", "/fowt/platform/twist", "/fowt/rotor/joint_states"]


def _closed(path: Path) -> bool:
    try:
        with open(path, "rb") as fh:
            fh.seek(-len(MAGIC), 2)
            return path.stat().st_size > 2 * len(MAGIC) and fh.read() == MAGIC
    except OSError:
        return False


def _end(proc: subprocess.Popen, sig=signal.SIGINT, timeout=10.0) -> None:
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


def stop_cycle(env: dict, sig: int, directory: Path, k: int) -> dict:
    """One recorder stopped by `sig` during a 1 kHz stream: times [s] and what was recorded."""
    from mcap.reader import make_reader

    out = directory / f"{signal.Signals(sig).name}{k}.mcap"
    rec = subprocess.Popen([PYTHON, "-m", "fowt_sim.nodes.recorder_node", "-o", str(out), "--topics",
                            *TOPICS], env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                           text=True)
    pub = subprocess.Popen([PYTHON, str(PUBLISHER), "publish", "--rate", "1000", "--duration",
                            "600", "--topics", *TOPICS, "--out", str(directory / "pub.json"),
                            "--ack-timeout", "0.5"], env=env, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
    try:
        t0 = time.monotonic()
        while not (directory / "pub.json").exists() and time.monotonic() - t0 < 60:
            time.sleep(0.05)
        time.sleep(random.uniform(1.0, 3.0))
        t_sig = time.monotonic()
        rec.send_signal(sig)
        while not _closed(out) and rec.poll() is None:
            time.sleep(0.002)
        closed = time.monotonic() - t_sig
        log, _ = rec.communicate(timeout=60)
        exited = time.monotonic() - t_sig
    finally:
        _end(pub)
        _end(rec, signal.SIGKILL)
        (directory / "pub.json").unlink(missing_ok=True)
    with open(out, "rb") as fh:
        count = make_reader(fh, validate_crcs=True).get_summary().statistics.message_count
    line = next((ln for ln in log.splitlines() if " closed " in ln), "")
    return {"closed": closed, "exit": exited, "messages": count, "rc": rec.returncode,
            "line": line}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cycles", type=int, default=20, help="stops per signal (default 20)")
    ap.add_argument("--load", type=int, default=0, help="busy CPU loops beside it (default 0)")
    ap.add_argument("--domain-id", type=int, default=None, help="default: a free one in 40-59")
    a = ap.parse_args()
    lock = None
    if a.domain_id is None:
        did, lock = claim_domain()
    else:
        did = a.domain_id
    env = dict(os.environ, ROS_DOMAIN_ID=str(did), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH", sys.prefix))
    loops = [subprocess.Popen([PYTHON, "-c", "while True: pass"]) for _ in range(a.load)]
    rows = []
    try:
        with tempfile.TemporaryDirectory() as d:
            for sig in (signal.SIGINT, signal.SIGTERM):
                res = [stop_cycle(env, sig, Path(d), k) for k in range(a.cycles)]
                for r in res:
                    print(f"{sig.name}: closed {r['closed']:.3f} s, exit {r['exit']:.3f} s, "
                          f"rc {r['rc']}, {r['messages']} messages | {r['line']}", flush=True)
                closed = [r["closed"] for r in res]
                exits = [r["exit"] for r in res]
                rows.append((sig.name, len(res), statistics.median(closed), max(closed),
                             statistics.median(exits), max(exits),
                             sum(r["rc"] == 0 for r in res)))
    finally:
        for p in loops:
            _end(p, signal.SIGKILL)
        if lock is not None:
            lock.close()
    print(f"\n{a.load} busy CPU loops; publisher 3 topics x 1 kHz, still sending at the signal")
    print("| signal | stops | closed p50 [s] | closed max [s] | exit p50 [s] | exit max [s] | exit 0 |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r[0]} | {r[1]} | {r[2]:.2f} | {r[3]:.2f} | {r[4]:.2f} | {r[5]:.2f} | {r[6]} |")


if __name__ == "__main__":
    main()
