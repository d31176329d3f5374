"""ROS 2 runtime benchmark: real nodes in separate processes over real DDS (localhost only).

Prints one table: plant -> controller -> plant round trip, realtime deadline latency and
jitter at 100 Hz and 1 kHz with the share of steps later than 2 ms, the real-time factor
of fast and lockstep with the full graph (disturbance + plant + controller) at the 100 Hz
exchange, and lockstep closed loop with a 20 Hz control period. Every number is the
plant's own /diagnostics at the end of its run.

    .venv/bin/python bench/bench_ros.py [--domain 88] [--scale 1.0]

Targets (issue 3): round trip p99 < 1 ms; 100 Hz jitter p99 < 1 ms with >= 99% of steps
within 2 ms; fast / lockstep >= 10x real time at 100 Hz; lockstep closed loop >= 50x at 20 Hz.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

PYTHON = sys.executable
MODULES = {"plant": "fowt_sim.plant_node", "disturbance": "fowt_sim.disturbance_node",
           "controller": "fowt_control.controller_node"}


def start(env, node, **params):
    args = [PYTHON, "-m", MODULES[node], "--ros-args"]
    for k, v in params.items():
        args += ["-p", f"{k}:={v}"]
    return subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)


def stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


class Diagnostics:
    """The plant's /diagnostics, collected in this process."""

    def __init__(self, domain: int):
        import threading

        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.experimental import EventsExecutor

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("bench", context=self.ctx)
        self.last = {}
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self._on, 100)
        self.ex = EventsExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self):
        while self.running:
            self.ex.spin_once(timeout_sec=0.05)

    def _on(self, msg):
        for s in msg.status:
            if s.name == "fowt plant":
                self.last = {kv.key: kv.value for kv in s.values}

    def close(self):
        import rclpy

        self.running = False
        self.thread.join(2)
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def run_graph(env, diag, mode, duration, dt=0.01, control_period=0.05, controller=True):
    diag.last = {}
    procs = [start(env, "disturbance", mode=mode, dt=dt)]
    if controller:
        procs.append(start(env, "controller", law="pd", period=control_period))
    time.sleep(2.0)     # let discovery settle before the plant's step 0 (realtime has no wait)
    plant = start(env, "plant", mode=mode, dt=dt, duration=float(duration),
                  control_period=control_period, wait_for_subscribers=1 if controller else 0)
    plant.wait(timeout=duration * 20 + 120)
    time.sleep(0.5)
    for p in procs:
        stop(p)
    return dict(diag.last)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", type=int, default=88, help="ROS_DOMAIN_ID (60-89)")
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every run's duration")
    args = ap.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH") or str(Path(PYTHON).parent.parent))
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", AMENT_PREFIX_PATH=env["AMENT_PREFIX_PATH"])
    diag = Diagnostics(args.domain)
    s = args.scale
    rows = []
    try:
        d = run_graph(env, diag, "lockstep", 60 * s, control_period=0.01)
        rows.append(("round trip plant->controller->plant (lockstep, every step)",
                     f"p50 {d.get('round_trip_p50_ms')} ms, p99 {d.get('round_trip_p99_ms')} ms "
                     f"({d.get('round_trips')} trips)", "p99 < 1 ms"))
        rows.append(("lockstep RTF, full graph, 100 Hz exchange (control every step)",
                     f"{float(d.get('real_time_factor', 'nan')):.1f}x", ">= 10x"))
        d = run_graph(env, diag, "lockstep", 120 * s, control_period=0.05)
        rows.append(("lockstep closed loop RTF, 20 Hz control",
                     f"{float(d.get('real_time_factor', 'nan')):.1f}x (round trip p50 "
                     f"{d.get('round_trip_p50_ms')} / p99 {d.get('round_trip_p99_ms')} ms)", ">= 50x"))
        d = run_graph(env, diag, "fast", 120 * s, control_period=0.01)
        rows.append(("fast RTF, full graph, 100 Hz exchange",
                     f"{float(d.get('real_time_factor', 'nan')):.1f}x", ">= 10x"))
        for dt, label, dur in ((0.01, "100 Hz", 30 * s), (0.001, "1 kHz", 10 * s)):
            d = run_graph(env, diag, "realtime", dur, dt=dt, control_period=max(dt, 0.01))
            share = 100 * (1 - float(d.get("late_2ms_share", "nan")))
            rows.append((f"realtime {label} latency (start - deadline)",
                         f"p50 {d.get('latency_p50_ms')} / p99 {d.get('latency_p99_ms')} / max "
                         f"{d.get('latency_max_ms')} ms; {share:.2f}% within 2 ms; "
                         f"overruns {d.get('overruns')} of {d.get('step_count')}",
                         "p99 < 1 ms, >= 99% within 2 ms" if label == "100 Hz" else ""))
            rows.append((f"realtime {label} jitter |interval - period|",
                         f"p50 {d.get('jitter_p50_ms')} / p99 {d.get('jitter_p99_ms')} / max "
                         f"{d.get('jitter_max_ms')} ms", ""))
    finally:
        diag.close()
    load = os.getloadavg()
    width = max(len(r[0]) for r in rows)
    print(f"\nFOWT ROS 2 runtime benchmark ({os.cpu_count()} cores, load avg {load[0]:.1f})")
    print(f"{'measure'.ljust(width)} | measured | target")
    print(f"{'-' * width}-|----------|-------")
    for name, value, target in rows:
        print(f"{name.ljust(width)} | {value} | {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
