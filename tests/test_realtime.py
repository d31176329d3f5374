"""fowt_sim.core.realtime: deadline scheduling and timing statistics, on a simulated clock."""

from __future__ import annotations

import math

import pytest

from fowt_sim.core.realtime import DeadlineScheduler, TimingStats


class FakeClock:
    """A clock that advances by `tick` per reading, and by what an idle wait asks for."""

    def __init__(self, tick=1e-6):
        self.t, self.tick = 100.0, tick

    def __call__(self):
        self.t += self.tick
        return self.t

    def idle(self, left):
        self.t += left


def test_stats_percentiles_and_window():
    stats = TimingStats(window=100)
    assert all(math.isnan(v) for v in stats.summary().values())      # nothing measured yet
    for v in range(1000):
        stats.add(float(v))
    s = stats.summary()
    assert stats.count == 1000 and s["max"] == 999.0          # max over the whole run
    assert s["p50"] == pytest.approx(949.5)     # window: the last 100, 900..999: (949 + 950) / 2
    assert stats.share_above(989.5) == pytest.approx(0.10)


def test_absolute_deadlines_do_not_drift():
    clock = FakeClock(tick=1e-5)
    sched = DeadlineScheduler(0.01, spin_margin=0.0001, clock=clock)
    sched.start()
    t0 = sched.t0
    for _ in range(1000):
        late = sched.wait(idle=clock.idle)
        assert 0 <= late < 1e-4
    assert sched.k == 1000
    assert clock.t == pytest.approx(t0 + 999 * 0.01, abs=1e-4)
    assert sched.overruns == 0
    s = sched.summary()
    assert s["latency_max_ms"] < 0.1 and s["jitter_p99_ms"] < 0.1 and s["late_2ms_share"] == 0


def test_late_steps_are_counted_and_do_not_shift_the_grid():
    clock = FakeClock()
    sched = DeadlineScheduler(0.01, clock=clock)
    sched.start()
    sched.wait(idle=clock.idle)
    clock.t += 0.025                     # a step's work overran two deadlines
    late = sched.wait(idle=clock.idle)
    assert late == pytest.approx(0.015, abs=1e-4)
    assert sched.overruns == 1
    late = sched.wait(idle=clock.idle)   # the next deadline is still t0 + 2*period: late too
    assert late == pytest.approx(0.005, abs=1e-4)
    sched.wait(idle=clock.idle)
    assert sched.latency.samples()[-1] < 0.1  # back on the grid
    assert sched.summary()["latency_max_ms"] == pytest.approx(15.0, abs=0.1)


def test_real_clock_short_run():
    """On the real clock the 50th step cannot start before its deadline t0 + 49 periods,
    however loaded the machine (a lower bound only: no timing threshold here)."""
    import time

    sched = DeadlineScheduler(0.002)
    sched.start()
    for _ in range(50):
        sched.wait()
    assert time.monotonic() - sched.t0 >= 49 * 0.002
    assert sched.k == 50 and sched.latency.count == 50
    assert min(sched.latency.samples()) >= 0.0


def test_bad_period():
    with pytest.raises(ValueError):
        DeadlineScheduler(0.0)
