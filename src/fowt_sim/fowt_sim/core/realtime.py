"""Absolute-deadline stepping and its timing statistics (no ROS here).

`DeadlineScheduler` paces a loop on the grid t0 + k*period of a monotonic clock: it
sleeps until shortly before each deadline and polls the last stretch, because an
OS sleep overshoots by 50-100 us (more on a loaded machine) and an rclpy timer by
over a millisecond. Deadlines are absolute, so a late step does not shift the ones
after it; a step that starts after the *next* deadline has passed is an overrun.

`TimingStats` keeps a window of samples (ms) and reports p50/p99/max.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from fowt_msgs_py.checks import check_number


def not_a_multiple(name: str, value: float, base: float, base_name: str) -> str | None:
    """Why `value` s is no whole multiple (>= 1) of `base` s, or None. A period on the step
    grid must be one: a tick is a step whose stamp is a multiple of the period."""
    ratio = value / base
    if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-6 * max(1.0, ratio):
        return f"{name}: {value} s is not a multiple of {base_name} {base} s"
    return None


class TimingStats:
    """Percentiles over the last `window` samples; max and count over the whole run."""

    def __init__(self, window: int = 8192):
        self._buf = np.zeros(window)
        self._n = 0
        self.max = 0.0

    def add(self, value: float) -> None:
        self._buf[self._n % len(self._buf)] = value
        self._n += 1
        if value > self.max:
            self.max = value

    @property
    def count(self) -> int:
        return self._n

    def samples(self) -> np.ndarray:
        return self._buf[:min(self._n, len(self._buf))]

    def summary(self) -> dict[str, float]:
        s = self.samples()
        if not len(s):      # nothing measured is not zero latency (as the replayer's statistics)
            return {"p50": math.nan, "p99": math.nan, "max": math.nan}
        p50, p99 = np.percentile(s, [50, 99])
        return {"p50": float(p50), "p99": float(p99), "max": float(self.max)}

    def share_above(self, threshold: float) -> float:
        s = self.samples()
        return float(np.mean(s > threshold)) if len(s) else 0.0


class DeadlineScheduler:
    """Wait for the deadlines t0 + k*period (seconds of `clock`, default time.monotonic).

    wait() returns the lateness (s) of step k's start after its deadline; latency is
    that lateness, jitter the deviation of the start-to-start interval from the period.
    `idle` is called while waiting with the time left (s) and must return by then
    (e.g. a short executor spin); by default the wait sleeps.
    """

    def __init__(self, period: float, spin_margin: float = 0.0005,
                 clock: Callable[[], float] = time.monotonic, window: int = 8192):
        self.period = check_number("period", period, 0, low_open=True, unit="s")
        self.spin_margin = spin_margin
        self.clock = clock
        self.latency = TimingStats(window)   # ms
        self.jitter = TimingStats(window)    # ms
        self.overruns = 0
        self.k = 0
        self.t0: float | None = None
        self._last_start: float | None = None

    def start(self, t0: float | None = None) -> None:
        self.t0 = self.clock() if t0 is None else t0
        self.k = 0
        self._last_start = None

    def deadline(self, k: int | None = None) -> float:
        return self.t0 + (self.k if k is None else k) * self.period

    def wait(self, idle: Callable[[float], None] | None = None) -> float:
        """Block until the current step's deadline; record its timing; advance k."""
        if self.t0 is None:
            self.start()
        deadline = self.deadline()
        clock = self.clock
        while True:
            left = deadline - clock() - self.spin_margin
            if left <= 0:
                break
            if idle is not None:
                idle(left)
            else:
                time.sleep(left)
        while clock() < deadline:     # the last stretch: poll, letting other threads run
            time.sleep(0)
        now = clock()
        late = now - deadline
        if late > self.period:
            self.overruns += 1
        self.latency.add(late * 1e3)
        if self._last_start is not None:
            self.jitter.add(abs(now - self._last_start - self.period) * 1e3)
        self._last_start = now
        self.k += 1
        return late

    def summary(self) -> dict[str, float]:
        lat, jit = self.latency.summary(), self.jitter.summary()
        out = {"steps": self.k, "overruns": self.overruns}
        out.update({f"latency_{k}_ms": v for k, v in lat.items()})
        out.update({f"jitter_{k}_ms": v for k, v in jit.items()})
        out["late_2ms_share"] = self.latency.share_above(2.0)
        return out
