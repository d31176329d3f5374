"""The controller node with law rosco over DDS: refuses a library it cannot run at start, answers
ticks with the library's numbers (on the constant hub wind, said, without a disturbance node),
and sends nothing (counted) for a tick it cannot compute."""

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
    proc = nodes.start("controller", law="rosco", period=0.05, wind_startup_wait=1.0)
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
    diag = probe.last_diagnostics("fowt controller")
    # no disturbance node: the parameter file's hub wind (as `law` above has it), counted and said once
    assert diag["discon failures"] == "0" and diag["constant wind ticks"] == "5", diag
    with probe.lock:
        commands = {s: convert.command_from_msg(m) for s, m in probe.commands}
    assert sorted(commands) == sorted(expected)          # nothing for stamp 0
    for stamp_ns, value in commands.items():     # (float32 inside the library: to its resolution)
        assert value == pytest.approx(expected[stamp_ns], rel=1e-6)
    assert nodes.stop(proc) == 0
    assert nodes.output(proc).count("constant hub wind 14 m/s") == 1, nodes.output(proc)


def test_malformed_winds_are_rejected_and_the_topic_still_feeds_the_library(nodes, probe):
    """20 malformed /fowt/wind samples (NaN, inf, another frame, a bad stamp) are counted as
    `rejected /fowt/wind` and kept from the library; the good ones after them feed its ticks
    (no constant wind tick), and the node lives on."""
    from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
    from sensor_msgs.msg import JointState

    from fowt_msgs_py import convert, topics

    pubs = [probe.node.create_publisher(t, topic.name, 100) for t, topic in
            ((PoseStamped, topics.PLATFORM_POSE), (TwistStamped, topics.PLATFORM_TWIST),
             (JointState, topics.ROTOR_JOINTS))]
    wind = probe.node.create_publisher(Vector3Stamped, topics.WIND.name, topics.qos_profile(topics.WIND))
    proc = nodes.start("controller", law="rosco", period=0.05, wind_startup_wait=1.0)
    assert probe.wait_for(lambda: all(p.get_subscription_count() for p in [*pubs, wind]), timeout=60)
    assert probe.wait_for(lambda: probe.last_diagnostics("fowt controller"), timeout=30), nodes.output(proc)

    def bad(i):
        msg = convert.wind_msg(14.0, convert.stamp_from_ns(0))
        if i % 4 == 0:
            msg.vector.x = math.nan
        elif i % 4 == 1:
            msg.vector.x = math.inf
        elif i % 4 == 2:
            msg.header.frame_id = "map"
        else:
            msg.header.stamp.nanosec = 1_500_000_000
        return msg
    for i in range(20):
        wind.publish(bad(i))
    for k in range(1, 4):
        stamp = convert.stamp_from_ns(k * 50_000_000)
        y = [0.0] * 14
        y[9], y[13] = 1.0, 12.1
        wind.publish(convert.wind_msg(15.0, stamp))
        pose, twist = convert.pose_from_outputs(y, stamp), convert.twist_from_outputs(y, stamp)
        joints = convert.joints_from_outputs(y, 8.0, 0.0, 43.09, 0.0, 97.0, stamp)
        for pub, msg in zip(pubs, (pose, twist, joints)):
            pub.publish(msg)
    key = f"rejected {topics.WIND.name}"
    assert probe.wait_for(lambda: probe.last_diagnostics("fowt controller").get("ticks") == "3"
                          and probe.last_diagnostics("fowt controller").get(key) == "20", timeout=20), \
        probe.last_diagnostics("fowt controller")
    diag = probe.last_diagnostics("fowt controller")
    assert diag["constant wind ticks"] == "0" and diag["callback errors"] == "0", diag
    assert len(probe.commands) == 3
    assert proc.poll() is None and "Traceback" not in nodes.output(proc)
    assert nodes.stop(proc) == 0
