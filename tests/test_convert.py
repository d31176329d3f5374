"""fowt_msgs_py.convert: core arrays (paper units) <-> messages (SI, radians, REP 103)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support import import_ros

from fowt_msgs_py import topics

convert = import_ros("fowt_msgs_py.convert")


def test_quaternion_round_trip_and_convention():
    rng = np.random.default_rng(0)
    for roll, pitch, yaw in rng.uniform(-1.5, 1.5, (200, 3)):
        q = convert.quaternion_from_euler(roll, pitch, yaw)
        assert abs(sum(c * c for c in q) - 1) < 1e-12 and q[3] >= 0
        back = convert.euler_from_quaternion(*q)
        np.testing.assert_allclose(back, (roll, pitch, yaw), atol=1e-12)
    # pure pitch is a rotation about +y: (0, sin(p/2), 0, cos(p/2))
    np.testing.assert_allclose(convert.quaternion_from_euler(0, 0.2, 0), (0, math.sin(0.1), 0, math.cos(0.1)))
    # ZYX: R = Rz(yaw) Ry(pitch) Rx(roll) maps body x to (cos y cos p, sin y cos p, -sin p)
    x, y, z, w = convert.quaternion_from_euler(0.3, 0.2, 0.1)
    body_x = (1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y))
    expected = (math.cos(.1) * math.cos(.2), math.sin(.1) * math.cos(.2), -math.sin(.2))
    np.testing.assert_allclose(body_x, expected)
    with pytest.raises(ValueError):
        convert.euler_from_quaternion(0, 0, 0, 0)


def test_stamps():
    for ns in (0, 10_000_000, 299_990_000_000, 1_797_223_827_429_277_089):
        stamp = convert.stamp_from_ns(ns)
        assert convert.ns_from_stamp(stamp) == ns and 0 <= stamp.nanosec < convert.NS
    assert convert.ns_from_seconds(0.07) == 70_000_000           # rounded, not truncated
    assert convert.ns_from_stamp(convert.stamp_from_ns(convert.ns_from_seconds(12.5))) == 12_500_000_000


def test_outputs_round_trip_in_paper_units():
    y = [0.01, 1.5, -0.02, 0.3, 0.05, -0.2, 0.4, 1.2, -0.7, 2.5, 0.03, -0.8, 0.2, 12.3]
    stamp = convert.stamp_from_ns(3 * convert.NS)
    pose, twist = convert.pose_from_outputs(y, stamp), convert.twist_from_outputs(y, stamp)
    joints = convert.joints_from_outputs(y, 9.0, 1.0, 45.0, 0.5, 97.0, stamp)
    assert pose.header.frame_id == "world" and pose.pose.position.x == 1.5
    assert twist.twist.angular.y == pytest.approx(math.radians(-0.7))     # SI on the wire
    assert joints.name == ["rotor", "blade_pitch", "generator"]
    assert joints.velocity[0] == pytest.approx(12.3 * 2 * math.pi / 60)
    assert joints.position[1] == pytest.approx(math.radians(9.0)) and joints.effort[2] == 45000.0
    window = convert.StampWindow.around(convert.ns_from_seconds(3.0), topics.SAMPLE_AHEAD_S)
    back = convert.outputs_from_values(convert.pose_from_msg(pose, window),
                                       convert.twist_from_msg(twist, window),
                                       convert.rotor_speed_from_msg(joints, window))
    expected = list(y)
    expected[12] = math.nan                                  # rotor acceleration is not sent
    np.testing.assert_allclose(back, expected, atol=1e-12)
    no_rotor = convert.outputs_from_values(convert.pose_from_msg(pose), convert.twist_from_msg(twist))
    assert math.isnan(no_rotor[13])
    reused = convert.pose_from_outputs(y, stamp, out=pose)
    assert reused is pose


def test_commands_both_ways_and_refusals():
    msg = convert.command_msg(9.5, 44.0, convert.stamp_from_ns(50_000_000))
    assert msg.position[0] == pytest.approx(math.radians(9.5)) and msg.effort[1] == 44000.0
    beta, tau = convert.command_from_msg(msg)
    assert beta == pytest.approx(9.5, abs=1e-12) and tau == pytest.approx(44.0, abs=1e-12)
    from sensor_msgs.msg import JointState

    swapped = JointState(name=["generator", "blade_pitch"], position=[0.0, 0.1], effort=[43090.0, 0.0])
    assert convert.command_from_msg(swapped) == pytest.approx((math.degrees(0.1), 43.09))
    both = ["blade_pitch", "generator"]
    for bad, why in (
        (JointState(name=["blade_pitch", "generator"], position=[math.nan, 0], effort=[0, 1]),
         r"position\[0\] \(blade_pitch\): nan, need a finite number"),
        (JointState(name=["blade_pitch", "generator"], position=[0, 0], effort=[0, math.inf]),
         r"effort\[1\] \(generator\): inf, need a finite number"),
        (JointState(name=both, position=[0, 0], effort=[0, 1], velocity=[0, -math.inf]),
         r"velocity\[1\] \(generator\): -inf"),                         # NaN/inf anywhere, even unused
        (JointState(name=["blade_pitch", "generator"], position=[1e307, 0], effort=[0, 1]),
         "blade_pitch.*in deg: inf"),                                      # finite in rad, not in deg
        (JointState(name=["blade_pitch"], position=[0], effort=[0]),
         r"name: \['blade_pitch'\] lacks generator"),
        (JointState(name=["generator", "blade_pitch", "rotor"], position=[0] * 3, effort=[0] * 3),
         r"extra \['rotor'\], need exactly blade_pitch, generator"),
        (JointState(name=["blade_pitch", "generator", "generator"], position=[0] * 3, effort=[0] * 3),
         "'generator' 2 times"),
        (JointState(name=["blade_pitch", "generator"], position=[], effort=[0, 1]),
         "position: length 0 for 2 names, need 2$"),
        (JointState(name=["blade_pitch", "generator"], position=[0, 0, 0], effort=[0, 1]),
         "position: length 3 for 2 names"),
        (JointState(name=["blade_pitch", "generator"], position=[0, 0], effort=[0, 1], velocity=[0]),
         "velocity: length 1 for 2 names, need 0 or 2"),
    ):
        with pytest.raises(convert.MalformedMessage, match=why):
            convert.command_from_msg(bad)
    assert issubclass(convert.MalformedMessage, ValueError)


def test_disturbances_and_diagnostics():
    stamp = convert.stamp_from_ns(0)
    wave = convert.wave_msg(1.2, -0.3, 30.0, stamp)
    assert wave.vector.z == pytest.approx(math.pi / 6)
    assert convert.wave_from_msg(wave) == pytest.approx((1.2, -0.3, 30.0))
    assert convert.wind_from_msg(convert.wind_msg(14.0, stamp)) == 14.0
    arr = convert.diagnostic_array("fowt plant", "plant", 1, "watchdog", {"steps": 3, "p99": 0.123456789},
                                   stamp)
    assert arr.status[0].level == b"\x01"
    assert {kv.key: kv.value for kv in arr.status[0].values} == {"steps": "3", "p99": "0.123457"}


def _pose(q=(0.0, 0.0, 0.0, 1.0), position=(1.0, 2.0, 3.0), frame="world", sec=5, nanosec=0):
    from geometry_msgs.msg import PoseStamped

    msg = PoseStamped()
    msg.header.frame_id, msg.header.stamp.sec, msg.header.stamp.nanosec = frame, sec, nanosec
    p, o = msg.pose.position, msg.pose.orientation
    p.x, p.y, p.z = position
    o.x, o.y, o.z, o.w = q
    return msg


def test_pose_orientation_checked_like_tf2():
    near = (0.0, math.sin(0.1), 0.0, math.cos(0.1) * 1.004)            # norm^2 1 + 0.008: normalised
    roll, pitch, yaw = convert.pose_from_msg(_pose(near))[3:]
    assert pitch == pytest.approx(0.2, abs=1e-3) and roll == pytest.approx(0.0, abs=1e-12)
    for q, why in (((0, 0, 0, 0), r"pose.orientation: zero quaternion \(squared norm 0, need 1 \+- 0.01\)"),
                   ((0, 0, 0, 1.01), "not a unit quaternion .squared norm 1.0201"),
                   ((0, 0, 0, 0.99), "squared norm 0.9801"),
                   ((0, 0, 0, 1e200), "squared norm inf"),
                   ((math.nan, 0, 0, 1), r"pose.orientation.x: nan, need a finite number"),
                   ((0, 0, math.inf, 1), r"pose.orientation.z: inf")):
        with pytest.raises(convert.MalformedMessage, match=why):
            convert.pose_from_msg(_pose(q))
    with pytest.raises(convert.MalformedMessage, match=r"pose.position.y: nan"):
        convert.pose_from_msg(_pose(position=(0.0, math.nan, 0.0)))


def test_frames_are_the_topic_tables():
    from fowt_msgs_py import topics

    assert topics.PLATFORM_POSE.frame_id == "world" and topics.ROTOR_JOINTS.frame_id == "platform"
    assert topics.ACTUATOR_CMD.frame_id == ""                     # a command's frame is not checked
    for frame in ("map", "", "World"):
        with pytest.raises(convert.MalformedMessage, match=f"header.frame_id: '{frame}', need 'world'"):
            convert.pose_from_msg(_pose(frame=frame))
    stamp = convert.stamp_from_ns(0)
    joints = convert.joints_from_outputs([0.0] * 14, 9.0, 0.0, 43.0, 0.0, 97.0, stamp, frame_id="base_link")
    with pytest.raises(convert.MalformedMessage, match="need 'platform'"):
        convert.rotor_speed_from_msg(joints)
    wind = convert.wind_msg(14.0, stamp, frame_id="odom")
    with pytest.raises(convert.MalformedMessage, match="header.frame_id: 'odom'"):
        convert.wind_from_msg(wind)
    assert convert.command_from_msg(convert.command_msg(9.0, 43.0, stamp)) == pytest.approx((9.0, 43.0))
    assert "| `/fowt/platform/pose` |" in topics.markdown_table() and "| `world` |" in topics.markdown_table()


def test_stamps_checked_against_the_receivers_window():
    s = convert.NS
    sim = convert.StampWindow.around(10 * s, topics.COMMAND_AHEAD_S)         # simulated time: from 0
    assert (sim.earliest_ns, sim.latest_ns) == (0, 11 * s)
    cmd = convert.command_msg(9.0, 43.0, convert.stamp_from_ns(11 * s))
    assert convert.command_from_msg(cmd, sim) == pytest.approx((9.0, 43.0))  # the bounds are allowed
    cmd.header.stamp = convert.stamp_from_ns(11 * s + 1)
    why = r"header.stamp: 11.000 s, need 0.000 to 11.000 s \(the receiver's time 10.000 s\)"
    with pytest.raises(convert.MalformedMessage, match=why):
        convert.command_from_msg(cmd, sim)
    wall = 1_797_223_827 * s
    realtime = convert.StampWindow.around(wall, topics.SAMPLE_AHEAD_S, convert.REALTIME_BEHIND_S)
    wave = convert.wave_msg(1.0, 0.0, 30.0, convert.stamp_from_ns(wall - 5 * s))
    assert convert.wave_from_msg(wave, realtime) == pytest.approx((1.0, 0.0, 30.0))
    wave.header.stamp = convert.stamp_from_ns(5 * s)                          # simulated time, realtime plant
    with pytest.raises(convert.MalformedMessage, match="header.stamp: 5.000 s, need 1797223817.000 to"):
        convert.wave_from_msg(wave, realtime)
    for sec, nanosec, why in (
            (0, 1_000_000_000, r"header.stamp.nanosec: 1000000000, need an integer in \[0, 1000000000\)"),
            (-1, 0, r"header.stamp.sec: -1, need an integer >= 0")):
        with pytest.raises(convert.MalformedMessage, match=why):
            convert.pose_from_msg(_pose(sec=sec, nanosec=nanosec))
    from rosgraph_msgs.msg import Clock

    assert convert.clock_from_msg(Clock(clock=convert.stamp_from_ns(2 * s + 5))) == 2 * s + 5
    with pytest.raises(convert.MalformedMessage, match="clock.sec: -3"):
        convert.clock_from_msg(Clock(clock=convert.stamp_from_ns(0).__class__(sec=-3)))


def test_disturbances_twist_and_rotor_refusals():
    from geometry_msgs.msg import TwistStamped

    stamp = convert.stamp_from_ns(0)
    wave = convert.wave_msg(1.0, math.nan, 30.0, stamp)
    with pytest.raises(convert.MalformedMessage, match=r"vector.y: nan, need a finite number"):
        convert.wave_from_msg(wave)
    wind = convert.wind_msg(14.0, stamp)
    wind.vector.z = -math.inf                                                 # unused, still refused
    with pytest.raises(convert.MalformedMessage, match=r"vector.z: -inf"):
        convert.wind_from_msg(wind)
    twist = TwistStamped()
    twist.header.frame_id = "world"
    twist.twist.angular.y = math.inf
    with pytest.raises(convert.MalformedMessage, match=r"twist.angular.y: inf"):
        convert.twist_from_msg(twist)
    joints = convert.joints_from_outputs([0.0] * 13 + [12.0], 9.0, 0.0, 43.0, 0.0, 97.0, stamp)
    assert convert.rotor_speed_from_msg(joints) == pytest.approx(12.0 * math.pi / 30)
    joints.velocity = []
    with pytest.raises(convert.MalformedMessage, match="velocity: length 0 for 3 names, need 3"):
        convert.rotor_speed_from_msg(joints)
    joints.velocity, joints.position = [1.0, 0.0, 97.0], []                     # position may be empty
    assert convert.rotor_speed_from_msg(joints) == 1.0
    joints.name = ["rotor", "blade_pitch"]
    with pytest.raises(convert.MalformedMessage, match="lacks generator"):
        convert.rotor_speed_from_msg(joints)


def test_the_literal_state_indices_are_the_cores_state_order():
    """convert.py spells the state indices out (it imports nothing from fowt_sim); they must
    name the same slots as the core's STATE_NAMES, the one state order."""
    from fowt_sim.core.schema import STATE_NAMES

    for name in STATE_NAMES:
        assert getattr(convert, name.upper()) == STATE_NAMES.index(name), name
    assert convert.N_OUTPUTS == len(STATE_NAMES)
