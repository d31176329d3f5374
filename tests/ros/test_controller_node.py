"""The controller node over DDS: answers control ticks only, stamped with the plant stamp,
with the law's numbers; a repeated stamp gets the cached answer. ~10 s."""

from __future__ import annotations

import math
import time

import pytest

RAD = math.pi / 180


def outputs(pitch_rate, pitch):
    y = [0.0] * 14
    y[8], y[9], y[13] = pitch_rate, pitch, 12.1
    return y


def test_pd_controller_answers_ticks(nodes, probe):
    from geometry_msgs.msg import PoseStamped, TwistStamped

    from fowt_control.laws import PitchPD
    from fowt_msgs_py import convert, topics

    pub_pose = probe.node.create_publisher(PoseStamped, topics.PLATFORM_POSE.name, 100)
    pub_twist = probe.node.create_publisher(TwistStamped, topics.PLATFORM_TWIST.name, 100)
    proc = nodes.start("controller", law="pd", period=0.05)
    assert probe.wait_for(lambda: pub_pose.get_subscription_count() and pub_twist.get_subscription_count(),
                          timeout=30)
    assert probe.wait_for(lambda: probe.node.count_publishers(topics.ACTUATOR_CMD.name) >= 1, timeout=30)
    time.sleep(0.5)
    law = PitchPD(period=0.05)
    expected = {}
    steps = [(k, 0.3 * math.sin(0.7 * k), 1.5 * math.cos(0.3 * k)) for k in range(11)]
    for k, rate, pitch in steps + [steps[10]]:         # the last tick is announced twice
        stamp_ns = k * 10_000_000
        y = outputs(rate, pitch)
        stamp = convert.stamp_from_ns(stamp_ns)
        pub_pose.publish(convert.pose_from_outputs(y, stamp))
        pub_twist.publish(convert.twist_from_outputs(y, stamp))
        if k % 5 == 0 and stamp_ns not in expected:
            expected[stamp_ns] = law.update(stamp_ns * 1e-9, [rate, pitch])
        time.sleep(0.02)
    assert probe.wait_for(lambda: len(probe.commands) >= 4, timeout=5)
    time.sleep(0.3)
    with probe.lock:
        commands = [(s, convert.command_from_msg(m)) for s, m in probe.commands if m.name[0] == "blade_pitch"]
    assert [s for s, _ in commands] == [0, 50_000_000, 100_000_000, 100_000_000]
    for stamp_ns, value in commands:
        assert value == pytest.approx(expected[stamp_ns], abs=1e-9)
    assert nodes.stop(proc) == 0


def test_open_loop_law_publishes_its_ticks_ahead_and_again_for_a_waiting_plant(nodes, probe):
    """chirp with lead 0.2 s on simulated time: a pose of stamp s brings every tick up to s + 0.2
    not sent yet, with the law's command at the tick's own time; a pose stamp that does not
    advance (a plant waiting for its command) brings the ticks from there again, the same
    numbers. The node reads the pose only."""
    from geometry_msgs.msg import PoseStamped, TwistStamped

    from fowt_control.laws import make_law
    from fowt_msgs_py import convert, topics
    from fowt_sim.core.params import DEFAULT_PARAMS, load_params

    pub_pose = probe.node.create_publisher(PoseStamped, topics.PLATFORM_POSE.name, 100)
    pub_twist = probe.node.create_publisher(TwistStamped, topics.PLATFORM_TWIST.name, 100)
    proc = nodes.start("controller", law="chirp", period=0.05, lead=0.2, seed=4, duration=20.0,
                       use_sim_time=True)
    assert probe.wait_for(lambda: pub_pose.get_subscription_count(), timeout=30)
    assert probe.wait_for(lambda: probe.node.count_publishers(topics.ACTUATOR_CMD.name) >= 1, timeout=30)
    time.sleep(0.5)
    assert pub_twist.get_subscription_count() == 0
    ms = 1_000_000
    base = 6000 * ms                                    # inside the chirps (they start at 5.05 s)
    for offset in (0, 10, 60, 60):                      # ms after base; the last one: a waiting plant
        stamp = convert.stamp_from_ns(base + offset * ms)
        pub_pose.publish(convert.pose_from_outputs(outputs(0.0, 0.0), stamp))
        time.sleep(0.05)
    assert probe.wait_for(lambda: len(probe.commands) >= 10, timeout=5)
    time.sleep(0.3)
    with probe.lock:
        commands = [(s, convert.command_from_msg(m)) for s, m in probe.commands if m.name[0] == "blade_pitch"]
    ticks = [0, 50, 100, 150, 200, 250, 100, 150, 200, 250]
    assert [s for s, _ in commands] == [base + t * ms for t in ticks]
    law = make_law("chirp", load_params(DEFAULT_PARAMS), 0.05, seed=4, duration=20.0, excitation="chirp")
    for stamp_ns, value in commands:
        assert value == pytest.approx(law.update(stamp_ns * 1e-9, ()), abs=1e-9)
    assert len({value for _, value in commands}) == 6   # a new command at each of the six ticks
    # lead 0 would answer each tick on pose and twist: the node, reading no twist, refuses it
    (refused,) = probe.set_parameters("controller", lead=0.0)
    assert not refused.successful and "twist" in refused.reason, refused.reason
    assert nodes.stop(proc) == 0
