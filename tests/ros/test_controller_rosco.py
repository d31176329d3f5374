"""The controller node with law rosco over DDS: refuses a library it cannot run at start, answers
ticks with the library's numbers, and sends nothing (counted) for a tick it cannot compute."""

from __future__ import annotations

import math
import time

import pytest
from support import needs_rosco_wheel

pytestmark = needs_rosco_wheel


def test_refused_at_start_in_one_line(nodes, tmp_path):
    proc = nodes.start("controller", law="rosco", discon_library=str(tmp_path / "absent.so"))
    assert proc.wait(timeout=60) == 2
    out = nodes.output(proc).strip().splitlines()
    assert len(out) == 1 and "discon_library" in out[0] and "no such file" in out[0], out


def test_rosco_answers_each_tick_once_its_rotor_speed_is_there(nodes, probe):
    """A tick is answered when pose, twist and joints of its stamp arrived (ROSCO reads the
    rotor speed of that step); stamp 0 gets no joints and so no answer."""
    from geometry_msgs.msg import PoseStamped, TwistStamped
    from sensor_msgs.msg import JointState

    from fowt_control.laws import make_law
    from fowt_msgs_py import convert, topics
    from fowt_sim.core.params import load_params

    pub_pose = probe.node.create_publisher(PoseStamped, topics.PLATFORM_POSE.name, 100)
    pub_twist = probe.node.create_publisher(TwistStamped, topics.PLATFORM_TWIST.name, 100)
    pub_joints = probe.node.create_publisher(JointState, topics.ROTOR_JOINTS.name, 100)
    proc = nodes.start("controller", law="rosco", period=0.05)
    assert probe.wait_for(lambda: pub_pose.get_subscription_count() and pub_twist.get_subscription_count()
                          and pub_joints.get_subscription_count(), timeout=60)
    assert probe.wait_for(lambda: probe.node.count_publishers(topics.ACTUATOR_CMD.name) >= 1, timeout=30)
    time.sleep(0.5)
    law = make_law("rosco", load_params(), 0.05, 0.05)
    expected = {}
    for k in range(6):
        stamp_ns, rate, pitch, rotor = k * 50_000_000, 0.2 * math.sin(k), math.cos(k), 12.1 + 0.3 * k
        y = [0.0] * 14
        y[8], y[9], y[13] = rate, pitch, rotor
        stamp = convert.stamp_from_ns(stamp_ns)
        if k:                                 # stamp 0: pose and twist only
            pub_joints.publish(convert.joints_from_outputs(y, 8.0, 0.0, 43.09, 0.0, 97.0, stamp))
            time.sleep(0.2)
            expected[stamp_ns] = law.update(stamp_ns * 1e-9, [rate, pitch, rotor])
        pub_pose.publish(convert.pose_from_outputs(y, stamp))
        pub_twist.publish(convert.twist_from_outputs(y, stamp))
        time.sleep(0.2)
    law.close()
    assert probe.wait_for(lambda: len(probe.commands) >= 5, timeout=10)
    assert probe.wait_for(lambda: probe.last_diagnostics("fowt controller").get("ticks") == "5",
                          timeout=10)
    assert probe.last_diagnostics("fowt controller")["discon failures"] == "0"
    with probe.lock:
        commands = {s: convert.command_from_msg(m) for s, m in probe.commands}
    assert sorted(commands) == sorted(expected)          # nothing for stamp 0
    for stamp_ns, value in commands.items():     # (float32 inside the library: to its resolution)
        assert value == pytest.approx(expected[stamp_ns], rel=1e-6)
    assert nodes.stop(proc) == 0
