"""When step k runs, per mode, what it does on the step grid, and what the step loop waits
for before step 0.

- realtime: absolute wall-clock deadlines (core.realtime.DeadlineScheduler); stamps are the
  deadlines in system time, step 0 on a multiple of the control period.
- fast: as fast as possible, or paced at `real_time_factor`; stamps from 0.
- lockstep: no pacing at all: the inputs' waits (supervision) set the pace; stamps from 0.
Nothing here decides anything in lockstep from the wall clock. The periods are checked
against the grid of dt (`grid_error`) and counted in steps once (`StepGrid`), not every step.
"""

from __future__ import annotations

import time

from fowt_msgs_py import convert, topics

from ...core.realtime import DeadlineScheduler, not_a_multiple

NS = convert.NS
START_WAIT = 30.0      # s wall: the longest the plant waits for its readers before step 0


def _steps(period: float, dt: float) -> int:
    return max(1, int(round(period / dt))) if period else 1


class StepGrid:
    """Which step k does what: a control tick (the command stamped t_k), outputs published, a
    new disturbance sample, markers, the end of the run. `duration` and `control_period`
    change at run time (the parameters); the others are fixed at start."""

    def __init__(self, dt: float, duration: float, control_period: float, publish_period: float,
                 disturbance_period: float, markers_period: float):
        self.dt, self.publish_period = dt, publish_period
        self.publish_every = _steps(publish_period, dt)
        self.disturbance_every = _steps(disturbance_period, dt)
        self.markers_every = int(round(markers_period / dt))       # 0: no markers
        self.set_duration(duration)
        self.set_control_period(control_period)

    def set_duration(self, duration: float) -> None:
        self.duration = duration
        self.n_end = int(round(duration / self.dt)) if duration > 0 else None

    def set_control_period(self, control_period: float) -> None:
        self.control_period = control_period
        self.every = _steps(control_period, self.dt)

    def done(self, k: int) -> bool:
        return self.n_end is not None and k >= self.n_end

    def tick(self, k: int) -> bool:
        return k % self.every == 0

    def publishes(self, k: int) -> bool:
        """Control ticks are always published."""
        return self.tick(k) or k % self.publish_every == 0

    def new_disturbance(self, k: int) -> bool:
        """A sample starts at k (each is held until the next)."""
        return k % self.disturbance_every == 0

    def markers(self, k: int) -> bool:
        return bool(self.markers_every) and k % self.markers_every == 0


def grid_error(new: dict, current: dict) -> str | None:
    """The periods against the step grid: `new` values, the others from `current` (which holds
    the read-only dt and publish_period); None if they fit."""
    dt, publish = current["dt"], current["publish_period"]
    period = new.get("control_period")
    for name, value, base, base_name in (("publish_period", new.get("publish_period"), dt, "dt"),
                                         ("disturbance_period", new.get("disturbance_period"), dt, "dt"),
                                         ("markers_period", new.get("markers_period"), dt, "dt"),
                                         ("control_period", period, dt, "dt"),
                                         ("control_period", period, publish, "publish_period")):
        reason = value and base and not_a_multiple(name, value, base, base_name)
        if reason:
            return reason
    if publish and period == 0 and publish != dt:
        return f"control_period: 0 (every step) needs publish_period 0 or dt, not {publish} s"
    return None


class Pacing:
    """Lockstep (and fast at factor 0): step 0 stamped 0, no wait before a step."""

    def start(self, control_period: float) -> int:
        """Anchor the steps; the stamp of step 0 [ns]."""
        return 0

    def before(self, k: int) -> None:
        """Wait until step k is due."""

    def set_factor(self, rtf: float) -> None:
        """`real_time_factor` changed: only fast mode paces by it."""

    def diagnostics(self) -> dict:
        return {"overruns": 0}


class RealtimePacing(Pacing):
    def __init__(self, dt: float):
        self.dt = dt
        self.scheduler = DeadlineScheduler(dt)

    def start(self, control_period: float) -> int:
        # Stamps = deadlines in system time, starting on a multiple of the control period so
        # that every node agrees on which stamps are control ticks.
        grid = int(round((control_period or self.dt) * NS))
        now_ns = time.time_ns()
        t0_ns = (now_ns // grid + 2) * grid
        self.scheduler.start(time.monotonic() + (t0_ns - now_ns) / NS)
        return t0_ns

    def before(self, k: int) -> None:
        self.scheduler.wait()

    def diagnostics(self) -> dict:
        s = self.scheduler.summary()
        return {key: s[key] for key in ("overruns", "latency_p50_ms", "latency_p99_ms", "latency_max_ms",
                                        "jitter_p50_ms", "jitter_p99_ms", "jitter_max_ms",
                                        "late_2ms_share")}


class FastPacing(Pacing):
    """Simulated seconds per wall second `rtf` (0: as fast as possible)."""

    def __init__(self, dt: float, rtf: float, stop):
        self.dt, self.rtf, self.stop = dt, rtf, stop
        self.wall_start = None

    def start(self, control_period: float) -> int:
        self.wall_start = None
        return 0

    def set_factor(self, rtf: float) -> None:
        self.rtf, self.wall_start = rtf, None      # re-anchor the pacing

    def before(self, k: int) -> None:
        if self.rtf <= 0:
            return
        if self.wall_start is None:
            self.wall_start = (time.monotonic(), k)
        t_wall = self.wall_start[0] + (k - self.wall_start[1]) * self.dt / self.rtf
        while not self.stop:
            left = t_wall - time.monotonic()
            if left <= 0:
                return
            time.sleep(min(left, 0.05))


def pacing_for(mode: str, dt: float, rtf: float, stop) -> Pacing:
    if mode == "realtime":
        return RealtimePacing(dt)
    return FastPacing(dt, rtf, stop) if mode == "fast" else Pacing()


def wait_for_subscribers(pub, count: int, stop, timeout_s: float = START_WAIT) -> None:
    """Until `pub` has `count` subscribers (a test, a viewer), at most timeout_s."""
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() < count and not stop and time.monotonic() < deadline:
        time.sleep(0.01)


def wait_for_recorder(node, name: str, topic_list: str, stop, timeout_s: float = START_WAIT) -> None:
    """Until `name` subscribes to every topic of `topic_list` (comma-separated; default: each
    topic that has a publisher now): a recording then holds the run from its first message
    (the disturbance and the controller publish only after /clock starts)."""
    listed = [t for t in topic_list.split(",") if t]
    wanted = listed or [t.name for t in topics.ALL_TOPICS if t.name != topics.DIAGNOSTICS.name]
    deadline = time.monotonic() + timeout_s
    while not stop:
        missing = [n for n in wanted if (n in listed or node.count_publishers(n) > 0) and not any(
            info.node_name == name for info in node.get_subscriptions_info_by_topic(n))]
        if not missing:
            time.sleep(0.2)      # graph info first, endpoint matching right behind it
            return
        if time.monotonic() > deadline:
            node.get_logger().warning(f"recorder {name!r} not subscribed to {', '.join(missing)}")
            return
        time.sleep(0.02)
