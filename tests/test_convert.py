"""fowt_msgs_py.convert: core arrays (paper units) <-> messages (SI, radians, REP 103)."""

from __future__ import annotations

import math

import numpy as np
import pytest

convert = pytest.importorskip("fowt_msgs_py.convert")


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
    assert convert.ns_from_stamp(convert.stamp_from_seconds(0.07)) == 70_000_000
    assert convert.seconds_from_stamp(convert.stamp_from_seconds(12.5)) == 12.5


def test_outputs_round_trip_in_paper_units():
    y = [0.01, 1.5, -0.02, 0.3, 0.05, -0.2, 0.4, 1.2, -0.7, 2.5, 0.03, -0.8, 0.2, 12.3]
    stamp = convert.stamp_from_seconds(3.0)
    pose, twist = convert.pose_from_outputs(y, stamp), convert.twist_from_outputs(y, stamp)
    joints = convert.joints_from_outputs(y, 9.0, 1.0, 45.0, 0.5, 97.0, stamp)
    assert pose.header.frame_id == "world" and pose.pose.position.x == 1.5
    assert twist.twist.angular.y == pytest.approx(math.radians(-0.7))     # SI on the wire
    assert joints.name == ["rotor", "blade_pitch", "generator"]
    assert joints.velocity[0] == pytest.approx(12.3 * 2 * math.pi / 60)
    assert joints.position[1] == pytest.approx(math.radians(9.0)) and joints.effort[2] == 45000.0
    back = convert.outputs_from_messages(pose, twist, joints)
    expected = list(y)
    expected[12] = math.nan                                  # rotor acceleration is not sent
    np.testing.assert_allclose(back, expected, atol=1e-12)
    assert math.isnan(convert.outputs_from_messages(pose, twist)[13])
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
    for bad, why in (
        (JointState(name=["blade_pitch", "generator"], position=[math.nan, 0], effort=[0, 1]), "non-finite"),
        (JointState(name=["blade_pitch", "generator"], position=[0, 0], effort=[0, math.inf]), "non-finite"),
        (JointState(name=["blade_pitch"], position=[0], effort=[0]), "lack"),
        (JointState(name=["blade_pitch", "generator"], position=[], effort=[0, 1]), "position"),
        (JointState(name=["blade_pitch", "generator"], position=[0], effort=[0]), "effort"),
    ):
        with pytest.raises(ValueError, match=why):
            convert.command_from_msg(bad)


def test_disturbances_and_diagnostics():
    stamp = convert.stamp_from_ns(0)
    wave = convert.wave_msg(1.2, -0.3, 30.0, stamp)
    assert wave.vector.z == pytest.approx(math.pi / 6)
    assert convert.wave_from_msg(wave) == pytest.approx((1.2, -0.3, 30.0))
    assert convert.wind_from_msg(convert.wind_msg(14.0, stamp)) == 14.0
    arr = convert.diagnostic_array("fowt plant", "plant", 1, "watchdog", {"steps": 3, "p99": 0.123456789},
                                   stamp)
    assert arr.status[0].level == b"\x01"
    assert convert.diagnostic_values(arr) == {"steps": "3", "p99": "0.123457"}
    assert convert.diagnostic_values(arr, "other") == {}
