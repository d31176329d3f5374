"""No message kills a node: over 200 malformed messages of 3-14 kinds on every subscription of
the plant (command, wave, wind), the controller (pose, twist) and the disturbance node (/clock,
its own subscription and rclpy's use_sim_time one), a recorder recording some of them. After:
every node alive, its `rejected <topic>` equal to what was sent, the last good value kept and
the node still working. Batches fit the readers' keep-last depth and each is waited for (an
event: a counter, an answer, a sample), so nothing here depends on speed. Wall time ~30 s.
(The controller reads /fowt/rotor/joint_states only for a law reading the rotor, and no law
does: its checks are unit-tested in test_convert.py.)"""

from __future__ import annotations

import itertools
import math
import threading
import time

import pytest

N = 210          # malformed messages per topic
HOUR = 3600 * 10**9
# The controller's malformed poses and twists are stamped at a tick after every good one: one
# that got through would be answered (or make the good ones stale).
BAD_STAMP = 100 * 10**9


def _stamp(msg, ns=None, sec=None, nanosec=None):
    stamp = msg.header.stamp
    if ns is not None:
        stamp.sec, stamp.nanosec = divmod(ns, 10**9)
    if sec is not None:
        stamp.sec = sec
    if nanosec is not None:
        stamp.nanosec = nanosec
    return msg


def header_faults(now_ns, frame: str | None, past: bool = True):
    """(kind, change) of any stamped message: stamps that are no ROS time or lie outside the
    receiver's window, a frame other than the table's."""
    faults = [("nanosec >= 1e9", lambda m: _stamp(m, nanosec=1_500_000_000)),
              ("negative sec", lambda m: _stamp(m, sec=-7)),
              ("far future", lambda m: _stamp(m, ns=now_ns() + HOUR))]
    if past:
        faults.append(("far past", lambda m: _stamp(m, ns=now_ns() - HOUR)))
    if frame:
        faults += [("frame map", lambda m: setattr(m.header, "frame_id", "map") or m),
                   ("frame empty", lambda m: setattr(m.header, "frame_id", "") or m)]
    return faults


def set_attr(path: str, value):
    def change(m):
        *parents, last = path.split(".")
        obj = m
        for p in parents:
            obj = getattr(obj, p)
        setattr(obj, last, value)
        return m
    return change


def malformed(good, faults, n: int = N, good_every: int = 0):
    """n builders of messages cycling through the faults (a good message changed), built when
    sent (stamps near now); with good_every, a good one after every that many."""
    out = []
    for i, (_, change) in enumerate(itertools.islice(itertools.cycle(faults), n)):
        out.append(lambda change=change: change(good()))
        if good_every and i % good_every == good_every - 1:
            out.append(good)
    return out


def deep_publisher(node, msg_type, topic: str):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return node.create_publisher(msg_type, topic, QoSProfile(
        history=HistoryPolicy.KEEP_ALL, depth=5000, reliability=ReliabilityPolicy.RELIABLE))


def wait_matched(probe, pubs, count: int):
    assert probe.wait_for(lambda: all(p.get_subscription_count() >= count for p in pubs), timeout=60), \
        [(p.topic_name, p.get_subscription_count()) for p in pubs]


def send_in_batches(probe, builders: dict, batch: int, after):
    """Publish the messages of every publisher `batch` at a time; after each batch wait until
    `after(sent)` (sent: topic -> messages so far) returns a predicate that holds: the node has
    read the batch, so a reader's keep-last history never overflows."""
    sent = {pub: 0 for pub in builders}
    while any(sent[p] < len(b) for p, b in builders.items()):
        for pub, todo in builders.items():
            for build in todo[sent[pub]:sent[pub] + batch]:
                pub.publish(build())
            sent[pub] = min(len(todo), sent[pub] + batch)
        progress = {p.topic_name: n for p, n in sent.items()}
        assert probe.wait_for(after(progress), timeout=60), progress


# ----------------------------------------------------------------------------- plant + recorder
def command_faults(now_ns):
    j = "blade_pitch", "generator"
    joint_faults = [
        ("NaN position", set_attr("position", [math.nan, 0.0])),
        ("inf effort", set_attr("effort", [0.0, math.inf])),
        ("-inf unused velocity", set_attr("velocity", [0.0, -math.inf])),
        ("no generator", set_attr("name", ["blade_pitch"])),
        ("extra joint", lambda m: set_attr("name", [*j, "rotor"])(set_attr("position", [0.2, 0, 0])(
            set_attr("effort", [0, 4e4, 0])(m)))),
        ("generator twice", set_attr("name", ["generator", "generator"])),
        ("position short", set_attr("position", [0.2])),
        ("effort empty", set_attr("effort", [])),
        ("velocity length 1", set_attr("velocity", [0.0])),
        ("pitch beyond any angle", set_attr("position", [1e307, 0.0])),
    ]
    return joint_faults + header_faults(now_ns, frame=None)


def test_plant_and_recorder_survive_malformed_commands_waves_winds(nodes, probe, tmp_path):
    from geometry_msgs.msg import Vector3Stamped
    from sensor_msgs.msg import JointState

    from fowt_msgs_py import convert, topics
    from fowt_sim.mcap_io.reader import iter_raw

    rad = math.pi / 180
    fuzzed = (topics.ACTUATOR_CMD.name, topics.WAVE.name, topics.WIND.name)
    bag = tmp_path / "fuzz.mcap"
    recorder = nodes._popen("recorder", ["fowt_sim.nodes.recorder_node", "-o", str(bag), "--topics", *fuzzed])
    plant = nodes.start("plant", mode="realtime", command_timeout=3600.0, diagnostics_period=0.1)
    cmd = deep_publisher(probe.node, JointState, topics.ACTUATOR_CMD.name)
    wave = deep_publisher(probe.node, Vector3Stamped, topics.WAVE.name)
    wind = deep_publisher(probe.node, Vector3Stamped, topics.WIND.name)
    wait_matched(probe, (cmd, wave, wind), 2)                     # the plant and the recorder

    def good_cmd(beta=9.0):
        return convert.command_msg(beta, 43.09, convert.stamp_from_ns(time.time_ns()))

    def good_wave():
        return convert.wave_msg(0.5, 0.1, 30.0, convert.stamp_from_ns(time.time_ns()))

    def good_wind():
        return convert.wind_msg(14.0, convert.stamp_from_ns(time.time_ns()))

    def pitch_deg():
        with probe.lock:
            return probe.joints[-1][1][1] / rad if probe.joints else math.nan

    cmd.publish(good_cmd())
    assert probe.wait_for(lambda: abs(pitch_deg() - 9.0) < 1e-9, timeout=30), nodes.output(plant)
    vector = [("NaN x", set_attr("vector.x", math.nan)), ("inf y", set_attr("vector.y", math.inf)),
              ("-inf z", set_attr("vector.z", -math.inf))] + header_faults(time.time_ns, "world")
    assert len(command_faults(time.time_ns)) >= 10
    # A good message after every fifth malformed one: taken, not counted.
    sent = {cmd: malformed(good_cmd, command_faults(time.time_ns), good_every=5),
            wave: malformed(good_wave, vector, good_every=5),
            wind: malformed(good_wind, vector, good_every=5)}

    def rejected(topic):
        return int(probe.last_diagnostics().get(f"rejected {topic}", -1))

    def counted(progress):
        return lambda: all(rejected(t) == n - n // 6 for t, n in progress.items())

    send_in_batches(probe, sent, 60, counted)
    diag = probe.last_diagnostics()
    assert [int(diag[f"rejected {t}"]) for t in fuzzed] == [N, N, N], diag
    assert diag["callback errors"] == "0" and int(diag["commands_rejected"]) == N
    assert plant.poll() is None and abs(pitch_deg() - 9.0) < 1e-9         # the last good command held
    steps = int(diag["step_count"])
    cmd.publish(good_cmd(10.0))                                            # and it still works
    assert probe.wait_for(lambda: abs(pitch_deg() - 10.0) < 1e-9, timeout=30)
    assert int(probe.last_diagnostics()["step_count"]) > steps
    out = nodes.output(plant)
    assert "rejected /fowt/cmd/actuators: position[0] (blade_pitch): nan, need a finite number" in out
    assert "rejected /fowt/wave: vector.x: nan, need a finite number; keeping the last good value" in out
    assert "Traceback" not in out
    assert nodes.stop(plant) == 0
    assert nodes.stop(recorder) == 0                                      # recorded them all, alive
    recorded = {t: 0 for t in fuzzed}
    for m in iter_raw(bag):
        recorded[m.topic] += 1
    assert recorded == {pub.topic_name: len(todo) + (2 if pub is cmd else 0) for pub, todo in sent.items()}
    assert "rejected 0 messages, 0 callback errors" in nodes.output(recorder)


# ----------------------------------------------------------------------------- controller
def test_controller_survives_malformed_pose_and_twist(nodes, probe):
    from geometry_msgs.msg import PoseStamped, TwistStamped

    from fowt_control.laws import PitchPD
    from fowt_msgs_py import convert, topics

    controller = nodes.start("controller", law="pd", period=0.05)
    pose = deep_publisher(probe.node, PoseStamped, topics.PLATFORM_POSE.name)
    twist = deep_publisher(probe.node, TwistStamped, topics.PLATFORM_TWIST.name)
    wait_matched(probe, (pose, twist), 1)
    assert probe.wait_for(lambda: probe.last_diagnostics("fowt controller"), timeout=30), \
        nodes.output(controller)
    y = [0.0] * 14
    y[8], y[9] = 0.3, 1.5                                                 # pitch rate, pitch [deg/s, deg]

    def good_pose(stamp_ns=BAD_STAMP):
        return convert.pose_from_outputs(y, convert.stamp_from_ns(stamp_ns))

    def good_twist(stamp_ns=BAD_STAMP):
        return convert.twist_from_outputs(y, convert.stamp_from_ns(stamp_ns))

    pose_faults = [("zero quaternion", set_attr("pose.orientation.w", 0.0)),
                   ("norm 2", set_attr("pose.orientation.w", 2.0)),
                   ("norm 0.5", set_attr("pose.orientation.w", 0.5)),
                   ("NaN quaternion", set_attr("pose.orientation.y", math.nan)),
                   ("inf position", set_attr("pose.position.z", math.inf)),
                   ] + header_faults(time.time_ns, "world", past=False)
    twist_faults = [("NaN linear", set_attr("twist.linear.x", math.nan)),
                    ("inf angular", set_attr("twist.angular.y", math.inf)),
                    ] + header_faults(time.time_ns, "world", past=False)
    answered: list[int] = []

    def answer_behind_batch(progress):
        # A good pose + twist at the next tick: its answer means the batch before it was read.
        stamp = (len(answered) + 1) * 50_000_000
        answered.append(stamp)
        pose.publish(good_pose(stamp))
        twist.publish(good_twist(stamp))
        return lambda: any(s == stamp for s, _ in probe.commands)

    bad = {pose: malformed(good_pose, pose_faults), twist: malformed(good_twist, twist_faults)}
    send_in_batches(probe, bad, 90, answer_behind_batch)
    diag_ok = lambda: probe.last_diagnostics("fowt controller").get(  # noqa: E731
        f"rejected {topics.PLATFORM_TWIST.name}") == str(N)
    assert probe.wait_for(diag_ok, timeout=30), probe.last_diagnostics("fowt controller")
    diag = probe.last_diagnostics("fowt controller")
    assert diag[f"rejected {topics.PLATFORM_POSE.name}"] == str(N) and diag["callback errors"] == "0"
    law = PitchPD(period=0.05)
    with probe.lock:
        got = [(s, convert.command_from_msg(m)) for s, m in probe.commands]
    assert [s for s, _ in got] == answered                                 # nothing malformed answered
    for stamp, value in got:
        assert value == pytest.approx(law.update(stamp * 1e-9, [0.3, 1.5]), abs=1e-9)   # the law as ever
    assert controller.poll() is None and "Traceback" not in nodes.output(controller)
    assert nodes.stop(controller) == 0


# ----------------------------------------------------------------------------- disturbance
def test_disturbance_survives_malformed_clock(nodes, probe):
    import rclpy
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Vector3Stamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import HistoryPolicy, QoSProfile
    from rosgraph_msgs.msg import Clock

    from fowt_msgs_py import convert, topics

    # use_sim_time as `fowt launch` sets it: rclpy's own /clock subscription would die of a
    # negative time; each message is counted once, by the node's subscription.
    dist = nodes.start("disturbance", mode="lockstep", use_sim_time=True, lead=0.5)
    listener = rclpy.create_node("fuzz_listener", context=probe.context)
    waves: list[int] = []
    listener.create_subscription(Vector3Stamped, topics.WAVE.name,
                                 lambda m: waves.append(convert.ns_from_stamp(m.header.stamp)),
                                 QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=5000))
    executor = SingleThreadedExecutor(context=probe.context)
    executor.add_node(listener)
    spinning = True

    def spin():
        while spinning:
            executor.spin_once(timeout_sec=0.05)
    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()
    clock = deep_publisher(probe.node, Clock, topics.CLOCK.name)
    try:
        assert probe.wait_for(lambda: clock.get_subscription_count() >= 2 and
                              listener.count_publishers(topics.WAVE.name) >= 1, timeout=60), \
            nodes.output(dist)
        kinds = [Time(sec=-1), Time(sec=3, nanosec=1_000_000_000), Time(sec=-2**31, nanosec=2**32 - 1)]
        bad = list(itertools.islice(itertools.cycle(kinds), N))
        dt_ns, t_ns = 10_000_000, 0
        while bad:                              # /clock is keep-last 10: 9 bad, 1 good, wait
            for stamp in bad[:9]:
                clock.publish(Clock(clock=stamp))
            del bad[:9]
            t_ns += 10 * dt_ns
            clock.publish(Clock(clock=convert.stamp_from_ns(t_ns)))
            last = t_ns + 50 * dt_ns                                    # the lead's last sample
            assert probe.wait_for(lambda last=last: last in waves, timeout=60), \
                (t_ns, waves[-3:], nodes.output(dist))
        # Far ahead is not malformed (simulated time has no other now), but is no burst of samples,
        clock.publish(Clock(clock=convert.stamp_from_ns(convert.ns_from_seconds(1e6))))
        clock.publish(Clock(clock=convert.stamp_from_ns(t_ns)))   # and a plant waiting at t gets its again
        assert probe.wait_for(lambda: waves.count(t_ns) >= 2, timeout=60), waves[-3:]
        diag_ok = lambda: probe.last_diagnostics("fowt disturbance").get("rejected /clock") == str(N)  # noqa: E731
        assert probe.wait_for(diag_ok, timeout=30), probe.last_diagnostics("fowt disturbance")
        assert probe.last_diagnostics("fowt disturbance")["callback errors"] == "0"
        assert dist.poll() is None and "Traceback" not in nodes.output(dist)
        assert "rejected /clock: clock.sec: -1, need an integer >= 0" in nodes.output(dist)
        assert nodes.stop(dist) == 0
    finally:
        spinning = False
        spinner.join(timeout=2.0)
        executor.shutdown()
        listener.destroy_node()


def test_rclpys_clock_subscription_is_guarded(probe):
    """In-process: use_sim_time's /clock subscription takes a negative time without raising;
    it is counted once per message, by the node's own /clock subscription if it has one."""
    import rclpy
    from builtin_interfaces.msg import Time
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock

    from fowt_msgs_py import topics
    from fowt_sim.nodes.runtime.rejections import Rejections

    for own in (False, True):
        node = rclpy.create_node(f"guarded_{int(own)}", context=probe.context,
                                 parameter_overrides=[Parameter("use_sim_time", value=True)])
        try:
            rejections = Rejections(node)
            if own:
                rejections.subscribe(Clock, topics.CLOCK, lambda msg: None)
            rejections.guard_sim_clock()
            [time_source] = [s for s in node.subscriptions
                             if s.topic_name == "/clock" and s.qos_profile.depth == 1]
            time_source.callback(Clock(clock=Time(sec=-1)))                 # rclpy alone raises here
            time_source.callback(Clock(clock=Time(sec=5)))
            assert node.get_clock().now().nanoseconds == 5 * 10**9
            assert rejections.counts == {"/clock": 0 if own else 1} and rejections.errors == 0
        finally:
            node.destroy_node()


def test_guard_counts_and_outlives_any_exception(probe):
    """In-process: a MalformedMessage is counted; any other exception is counted as well and as
    a callback error, and the callback keeps being called."""
    import rclpy

    from fowt_msgs_py.convert import MalformedMessage
    from fowt_sim.nodes.runtime.rejections import Rejections

    node = rclpy.create_node("guarded", context=probe.context)
    try:
        rejections = Rejections(node)
        taken = []

        def callback(msg):
            if msg == "malformed":
                raise MalformedMessage("field: bad, need good")
            if msg == "bug":
                raise KeyError("a bug")
            taken.append(msg)
        guarded = rejections.guard("/t", callback)
        for msg in ("good", "malformed", "bug", "bug", "good"):
            guarded(msg)
        assert taken == ["good", "good"]
        assert rejections.values() == {"rejected /t": 3, "callback errors": 2}
        assert rejections.summary() == "rejected 3 messages (3 on /t), 2 callback errors"
    finally:
        node.destroy_node()
