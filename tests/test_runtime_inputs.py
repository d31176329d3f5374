"""An input's samples by stamp (nodes.runtime.samples), whether its sender is there
(nodes.runtime.presence), and what the plant's supervision and the controller's hub wind
(fowt_control.nodes.hub_wind) make of them, without ROS: times are given, not read from a clock."""

from __future__ import annotations

import subprocess
import sys
from types import SimpleNamespace

import pytest

from fowt_control.nodes.hub_wind import WALL_STAMP, HubWind
from fowt_msgs_py import topics
from fowt_sim.nodes.plant.supervision import InputSupervisor
from fowt_sim.nodes.runtime.presence import Presence
from fowt_sim.nodes.runtime.samples import StampBuffer

MS = 1_000_000


def liveliness(presence: Presence, alive: int) -> None:
    presence.on_liveliness(SimpleNamespace(alive_count=alive))


def test_a_wait_goes_on_while_matched_and_alive_and_ends_after_the_grace():
    presence = Presence()
    presence.heard()
    assert presence.present(matched=1, now=0.0, grace=0.5)            # no liveliness news yet: alive
    liveliness(presence, 0)                                           # its lease lost, still matched
    assert presence.present(matched=1, now=1.0, grace=0.5)            # absent 0 s
    assert presence.present(matched=1, now=1.4, grace=0.5)
    assert not presence.present(matched=1, now=1.5, grace=0.5)        # absent 0.5 s
    liveliness(presence, 1)
    assert presence.present(matched=1, now=2.0, grace=0.5)            # back: the absence is over
    assert presence.present(matched=0, now=3.0, grace=0.5)            # unmatched from 3.0 s
    assert not presence.present(matched=0, now=3.6, grace=0.5)


def test_before_its_first_message_a_sender_may_be_absent_for_the_startup_wait():
    presence = Presence()
    assert presence.present(matched=0, now=10.0, grace=0.5, startup_wait=30.0)
    assert presence.present(matched=0, now=39.9, grace=0.5, startup_wait=30.0)
    assert not presence.present(matched=0, now=40.0, grace=0.5, startup_wait=30.0)
    presence.heard()                                                  # it came: the grace only
    assert presence.present(matched=0, now=40.1, grace=0.5, startup_wait=30.0)
    assert not presence.present(matched=0, now=40.6, grace=0.5, startup_wait=30.0)


def test_without_grace_a_sender_that_has_sent_is_there_only_while_matched_and_alive():
    presence = Presence()
    presence.heard()
    assert not presence.present(matched=0, now=0.0)
    assert presence.present(matched=2, now=0.1)
    liveliness(presence, 0)
    assert not presence.present(matched=2, now=0.2)


def test_hub_wind_waits_for_the_sample_holding_at_a_tick():
    """Simulated stamps: samples every 0.1 s for ticks every 0.05 s; a tick waits while a
    publisher is matched, takes the constant once it is gone or never came."""
    wind = HubWind(constant=14.0, startup_wait=2.0)
    assert wind.at(0, matched=0, now=0.0) is None            # start-up: a publisher may come
    wind.put(0, 13.0)
    assert wind.at(0, matched=1, now=0.1) == 13.0
    assert wind.at(50 * MS, matched=1, now=0.2) is None      # a sample stamped 0.05 s may still come
    wind.put(100 * MS, 15.0)
    assert wind.at(50 * MS, matched=1, now=0.3) == 13.0      # held from 0 s
    assert wind.at(100 * MS, matched=1, now=0.3) == 15.0 and wind.source == "topic"
    liveliness(wind.presence, 0)                             # its liveliness lost
    assert wind.at(150 * MS, matched=1, now=0.4) == 14.0 and wind.constant_ticks == 1
    assert wind.source == "constant"


def test_hub_wind_waits_the_startup_wait_then_counts_each_constant_tick():
    wind = HubWind(constant=14.0, startup_wait=2.0)
    assert wind.at(0, matched=0, now=5.0) is None
    assert wind.at(0, matched=0, now=6.9) is None
    assert wind.at(0, matched=0, now=7.0) == 14.0 and wind.source == "constant"
    assert wind.at(50 * MS, matched=0, now=7.2) == 14.0 and wind.constant_ticks == 2
    wind.put(100 * MS, 15.0)                                 # a disturbance node came after all
    assert wind.at(100 * MS, matched=1, now=8.0) == 15.0 and wind.constant_ticks == 2


def test_hub_wind_waits_as_long_as_a_publisher_is_matched_before_its_first_sample():
    wind = HubWind(constant=14.0, startup_wait=2.0)
    assert wind.at(0, matched=1, now=0.0) is None
    assert wind.at(0, matched=1, now=100.0) is None          # slow, not absent
    wind.put(0, 13.0)
    assert wind.at(0, matched=1, now=100.1) == 13.0 and wind.constant_ticks == 0


def test_hub_wind_on_system_time_takes_the_newest_sample_and_never_waits():
    wind = HubWind(constant=14.0, startup_wait=2.0)
    assert wind.at(WALL_STAMP, matched=1, now=0.0) == 14.0 and wind.constant_ticks == 1
    wind.put(WALL_STAMP + 10 * MS, 12.0)
    wind.put(WALL_STAMP + 20 * MS, 12.5)
    assert wind.at(WALL_STAMP + 15 * MS, matched=0, now=0.1) == 12.5
    assert wind.source == "topic" and wind.constant_ticks == 1


def test_stamp_buffer_gives_a_stamp_s_sample_and_the_newest():
    buf = StampBuffer()
    for k in range(100):
        buf.put(k, k * 1.0)
    assert buf.get(42) == 42.0 and buf.newest == 99.0
    buf.drop_before(90)
    assert buf.get(42) is None and buf.get(95) == 95.0


def test_stamp_buffer_holds_a_sample_until_the_next_has_come():
    buf = StampBuffer()
    assert buf.holding(0) is None
    buf.put(100, 1.0)
    assert buf.holding(50) == 1.0                 # none at or before 50: the oldest
    buf.put(200, 2.0)
    assert buf.holding(150) == 1.0 and buf.holding(200) == 2.0
    assert buf.holding(250) is None               # one stamped 250 or later may still come


def test_a_realtime_plant_keeps_only_the_samples_it_may_still_read():
    """Realtime takes the newest sample: the older ones are dropped, not kept for hours."""
    sup = InputSupervisor("realtime", (8.0, 43.09), 0.5, (0.0, 0.0, 0.0), 14.0, logger=None,
                          stop=False, republish=None, matched=None, publishers=None, executor=None)
    for k in range(1000):
        sup.wave_arrived(k, (0.1 * k, 0.0, 0.0))
        sup.wind_arrived(k, 14.0 + 0.001 * k)
        if k % 5 == 4:
            assert sup.disturbance(k) == ((0.1 * k, 0.0, 0.0), 14.0 + 0.001 * k)
    assert len(sup.wave.by_stamp) <= StampBuffer.KEEP + 1 and len(sup.wind.by_stamp) <= StampBuffer.KEEP + 1


@pytest.mark.parametrize("stamp_ns, value", [(0, None), (7 * MS, (8.0, 43.09))],
                         ids=["rejected", "another stamp"])
def test_a_command_heard_ends_the_startup_wait_so_the_senders_absence_ends_the_wait(stamp_ns, value):
    """Heard is there: once gone, the lockstep wait ends after the watchdog's timeout (0.5 s),
    not after the 30 s start-up wait."""
    sup = InputSupervisor("lockstep", (8.0, 43.09), 0.5, (0.0, 0.0, 0.0), 14.0, logger=None,
                          stop=False, republish=None, matched=None, publishers=None, executor=None)
    sup.command_arrived(stamp_ns, value, "" if value else "blade pitch: nan, need finite")
    presence = sup.presence[topics.ACTUATOR_CMD.name]
    assert presence.present(matched=1, now=100.0, grace=0.5)
    assert presence.present(matched=0, now=101.0, grace=0.5)          # gone from 101 s
    assert presence.present(matched=0, now=101.4, grace=0.5)
    assert not presence.present(matched=0, now=101.5, grace=0.5)      # 0.5 s later, not 30 s
    assert not sup.presence[topics.WIND.name].has_sent                # the disturbance: its own wait


def test_the_input_bookkeeping_loads_no_ros_messages():
    code = ("import sys, fowt_control.nodes.hub_wind, fowt_sim.nodes.plant.supervision\n"
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'rclpy', 'builtin_interfaces',"
            " 'geometry_msgs', 'std_msgs'}))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "[]"
