"""ROS 2 runtime benchmark: real nodes in separate processes over real DDS (localhost only).

Prints one table: plant -> controller -> plant round trip, realtime deadline latency and
jitter at 100 Hz and 1 kHz with the share of steps later than 2 ms, the real-time factor
of fast and lockstep with the full graph (disturbance + plant + controller) at the 100 Hz
exchange, and lockstep closed loop with a 20 Hz control period, with the graph exchanging
every plant step (100 Hz) and at the control rate (`--exchange-period 0.05`: outputs,
/clock and disturbance at 20 Hz, the plant stepping at 100 Hz). Rows marked --compose run
the controller in the plant's process (fowt_control.nodes.container), the disturbance
apart. Every number is the plant's own /diagnostics at the end of its run. The baseline,
measured in the same run, is a plain rclpy ping-pong between two processes (PoseStamped out, JointState back,
EventsExecutor, back to back): the floor for one exchange on this machine.

    .venv/bin/python bench/bench_ros.py [--domain 88] [--scale 1.0]

Every row but the baseline is the median of `--repeat` runs (3).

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


def popen(env, args):
    return subprocess.Popen([PYTHON, "-m", *args], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)


def start(env, node, **params):
    from fowt_control.bringup.graph import MODULES, ros_args

    return popen(env, [MODULES[node], *ros_args(params)])


def start_container(env, nodes: dict[str, dict]):
    """Several nodes in one process (fowt_control.nodes.container), each with its own parameters."""
    from fowt_control.bringup.graph import container_arguments

    return popen(env, ["fowt_control.nodes.container", *container_arguments(nodes)])


def stop(proc):
    from fowt_sim.child_process import stop_groups

    stop_groups([proc], (signal.SIGTERM, signal.SIGKILL), wait=10)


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


def run_graph(env, diag, mode, duration, dt=0.01, control_period=0.05, controller=True,
              publish_period=0.0, disturbance_period=0.0, compose=False):
    """One run; with `compose` the controller runs in the plant's process."""
    diag.last = {}
    procs = [start(env, "disturbance", mode=mode, dt=disturbance_period or dt)]
    law = {"law": "pd", "period": control_period}
    if controller and not compose:
        procs.append(start(env, "controller", **law))
    time.sleep(2.0)     # let discovery settle before the plant's step 0 (realtime has no wait)
    plant_params = dict(mode=mode, dt=dt, duration=float(duration), control_period=control_period,
                        publish_period=publish_period, disturbance_period=disturbance_period,
                        wait_for_subscribers=1 if controller else 0,
                        # step 0 once this process listens to /diagnostics (a composed run
                        # has no remote subscriber to wait for, and it ends within a second)
                        wait_for_recorder="bench", wait_for_topics="/diagnostics")
    plant = (start_container(env, {"plant": plant_params, "controller": law}) if compose
             else start(env, "plant", **plant_params))
    plant.wait(timeout=duration * 20 + 120)
    time.sleep(0.5)
    for p in procs:
        stop(p)
    return dict(diag.last)


def median_runs(repeat, *args, **kwargs) -> dict:
    """Median over `repeat` runs of each numeric diagnostic (runs differ by up to 2x here)."""
    import statistics

    runs = [run_graph(*args, **kwargs) for _ in range(repeat)]
    out = {}
    for key in runs[-1]:
        try:
            out[key] = statistics.median(float(r[key]) for r in runs if key in r)
        except ValueError:
            out[key] = runs[-1][key]
    out["runs"] = [float(r.get("real_time_factor", "nan")) for r in runs]
    return out


def fmt(d, key) -> str:
    return f"{float(d.get(key, 'nan')):.2f}"


def ping_pong(env, n: int = 2000) -> tuple[float, float]:
    """p50, p99 [ms] of a plain rclpy round trip to a child process that echoes."""
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    child = subprocess.Popen([PYTHON, __file__, "--pong"], env=env, start_new_session=True)
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=int(env["ROS_DOMAIN_ID"]))
    node = rclpy.create_node("ping", context=ctx)
    pub = node.create_publisher(PoseStamped, "/bench/ping", 10)
    got, times = [], []
    node.create_subscription(JointState, "/bench/pong", lambda m: got.append(time.perf_counter()), 10)
    ex = EventsExecutor(context=ctx)
    ex.add_node(node)
    try:
        deadline = time.monotonic() + 30
        while not (pub.get_subscription_count() and node.count_publishers("/bench/pong")):
            ex.spin_once(timeout_sec=0.05)
            if time.monotonic() > deadline:
                raise RuntimeError("ping-pong child not discovered")
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            ex.spin_once(timeout_sec=0.05)
        msg = PoseStamped()
        for _ in range(n):
            got.clear()
            sent = time.perf_counter()
            pub.publish(msg)
            while not got:
                ex.spin_once(timeout_sec=1.0)
            times.append((got[0] - sent) * 1e3)
    finally:
        stop(child)
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    p = sorted(times[n // 10:])
    return p[len(p) // 2], p[int(0.99 * len(p))]


def pong() -> int:
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.experimental import EventsExecutor
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("pong")
    pub = node.create_publisher(JointState, "/bench/pong", 10)

    def echo(msg):
        out = JointState()
        out.header = msg.header
        out.position = [0.0, 0.0]
        pub.publish(out)

    node.create_subscription(PoseStamped, "/bench/ping", echo, 10)
    ex = EventsExecutor()
    ex.add_node(node)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    return 0


def main() -> int:
    if sys.argv[1:] == ["--pong"]:
        return pong()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--domain", type=int, default=88, help="ROS_DOMAIN_ID (60-89)")
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every run's duration")
    ap.add_argument("--repeat", type=int, default=3, help="runs per row but the baseline (median)")
    args = ap.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=str(args.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               AMENT_PREFIX_PATH=os.environ.get("AMENT_PREFIX_PATH") or str(Path(PYTHON).parent.parent))
    os.environ.update(ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", AMENT_PREFIX_PATH=env["AMENT_PREFIX_PATH"])
    diag = Diagnostics(args.domain)
    s = args.scale
    rows = []
    try:
        p50, p99 = ping_pong(env)
        rows.append(("baseline: plain rclpy ping-pong, two processes, back to back",
                     f"p50 {p50:.3f} ms, p99 {p99:.3f} ms", ""))
        r = args.repeat

        def rtf(d) -> str:
            spread = ", ".join(f"{x:.1f}" for x in d["runs"])
            return f"{d.get('real_time_factor', float('nan')):.1f}x (runs {spread})"

        d = median_runs(r, env, diag, "lockstep", 60 * s, control_period=0.01)
        rows.append(("round trip plant->controller->plant (lockstep, every step)",
                     f"p50 {fmt(d, 'round_trip_p50_ms')} ms, p99 {fmt(d, 'round_trip_p99_ms')} ms "
                     f"({int(d.get('round_trips', 0))} trips a run)", "p99 < 1 ms"))
        rows.append(("lockstep RTF, full graph, 100 Hz exchange (control every step)", rtf(d), ">= 10x"))
        d = median_runs(r, env, diag, "lockstep", 60 * s, control_period=0.01, compose=True)
        rows.append(("round trip, controller in the plant's process (--compose; lockstep, every step)",
                     f"p50 {fmt(d, 'round_trip_p50_ms')} ms, p99 {fmt(d, 'round_trip_p99_ms')} ms; "
                     f"{rtf(d)}", "p99 < 1 ms"))
        for exchange, label, target in ((0.0, "100 Hz exchange", ""),
                                        (0.05, "20 Hz exchange (--exchange-period 0.05)", ">= 50x")):
            d = median_runs(r, env, diag, "lockstep", 120 * s, control_period=0.05,
                            publish_period=exchange, disturbance_period=exchange)
            rows.append((f"lockstep closed loop RTF, 20 Hz control, {label}",
                         f"{rtf(d)}; round trip p50 {fmt(d, 'round_trip_p50_ms')} / p99 "
                         f"{fmt(d, 'round_trip_p99_ms')} ms", target))
        d = median_runs(r, env, diag, "lockstep", 120 * s, control_period=0.05, publish_period=0.05,
                        disturbance_period=0.05, compose=True)
        rows.append(("lockstep closed loop RTF, 20 Hz control, 20 Hz exchange, --compose",
                     f"{rtf(d)}; round trip p50 {fmt(d, 'round_trip_p50_ms')} / p99 "
                     f"{fmt(d, 'round_trip_p99_ms')} ms", ">= 50x"))
        d = median_runs(r, env, diag, "fast", 120 * s, control_period=0.01)
        rows.append(("fast RTF, full graph, 100 Hz exchange", rtf(d), ">= 10x"))
        for dt, label, dur in ((0.01, "100 Hz", 30 * s), (0.001, "1 kHz", 10 * s)):
            d = median_runs(r, env, diag, "realtime", dur, dt=dt, control_period=max(dt, 0.01))
            share = 100 * (1 - float(d.get("late_2ms_share", "nan")))
            rows.append((f"realtime {label} latency (start - deadline)",
                         f"p50 {fmt(d, 'latency_p50_ms')} / p99 {fmt(d, 'latency_p99_ms')} / max "
                         f"{fmt(d, 'latency_max_ms')} ms; {share:.2f}% within 2 ms; "
                         f"overruns {d.get('overruns', 0):g} of {d.get('step_count', 0):g}",
                         "p99 < 1 ms, >= 99% within 2 ms" if label == "100 Hz" else ""))
            rows.append((f"realtime {label} jitter |interval - period|",
                         f"p50 {fmt(d, 'jitter_p50_ms')} / p99 {fmt(d, 'jitter_p99_ms')} / max "
                         f"{fmt(d, 'jitter_max_ms')} ms", ""))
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
