"""The bytes the nodes publish every step (nodes.runtime.serialized) are the messages convert builds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from fowt_msgs_py import convert
from fowt_sim.nodes.runtime import serialized

STAMPS = [0, 50_000_000, 1_199_950_000_000, 1_797_561_814_690_643_980]


def _same(a, b) -> None:
    """Field by field, floats bit for bit (message equality would let -0.0 == 0.0 pass)."""
    for name in a.get_fields_and_field_types():
        x, y = getattr(a, name), getattr(b, name)
        if hasattr(x, "get_fields_and_field_types"):
            _same(x, y)
        elif isinstance(x, float):
            same_sign = math.copysign(1, x) == math.copysign(1, y)
            assert same_sign and (x == y or math.isnan(x) and math.isnan(y)), name
        else:
            assert list(x) == list(y) if not isinstance(x, (str, int)) else x == y, name


@pytest.mark.parametrize("stamp_ns", STAMPS)
def test_every_step_message_is_convert_s_message(stamp_ns):
    rng = np.random.default_rng(stamp_ns % 1000)
    y = rng.normal(size=21) * 3
    stamp = convert.stamp_from_ns(stamp_ns)
    cases = [
        (serialized.pose(y, stamp_ns), convert.pose_from_outputs(y, stamp), PoseStamped),
        (serialized.twist(y, stamp_ns), convert.twist_from_outputs(y, stamp), TwistStamped),
        (serialized.joints(y, 7.5, -0.25, 43.1, 5.5, 97.0, stamp_ns),
         convert.joints_from_outputs(y, 7.5, -0.25, 43.1, 5.5, 97.0, stamp), JointState),
        (serialized.wave(1.25, -0.5, 30.0, stamp_ns), convert.wave_msg(1.25, -0.5, 30.0, stamp),
         Vector3Stamped),
        (serialized.wind(15.5, stamp_ns), convert.wind_msg(15.5, stamp), Vector3Stamped),
        (serialized.command(9.0, -0.0, stamp_ns), convert.command_msg(9.0, -0.0, stamp), JointState),
    ]
    for data, expected, msg_type in cases:
        _same(deserialize_message(data, msg_type), expected)
    clock = Clock()
    clock.clock = stamp
    _same(deserialize_message(serialized.clock(stamp_ns), Clock), clock)
