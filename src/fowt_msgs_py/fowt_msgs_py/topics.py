"""The FOWT simulator's ROS 2 interface: every topic, its standard type, fields, units,
rate and QoS. Standard interfaces only; SI units and radians (REP 103), x downwind,
z up, y to port (left when looking downwind). Angles keep OpenFAST's sign convention,
which is REP 103's: positive pitch tilts the tower top downwind.

This module imports no rclpy so the recorder's reader, the topic tables (README, docs) and the
tests can use it anywhere; `qos_profile(topic)` builds the rclpy profile lazily.
"""

from __future__ import annotations

from dataclasses import dataclass

NAMESPACE = "/fowt"
FRAME_WORLD = "world"          # inertial frame at the undisplaced platform reference point
FRAME_PLATFORM = "platform"
# s: the liveliness lease the senders of a lockstep plant's inputs offer. A lockstep plant
# waits for a command or a disturbance sample as long as its sender is alive; a SIGKILLed
# sender is noticed after this lease (its participant's lease, 20 s in Fast DDS, is too long).
LIVELINESS_LEASE = 1.0
# s: how far ahead of the receiver's time a stamp may be. A command answers a step the plant
# has published, or, from an open-loop law in lockstep, a step up to the controller's `lead`
# (at most this) ahead of it (1 s: also clock offsets between machines in realtime). A wave or
# wind sample: the disturbance node publishes up to its `lead` (at most 10 s) ahead of
# /clock, + 1 s. The controller allows this plus its control period: the /clock it runs on
# lags the stamps of the pose and twist by up to a publish period.
COMMAND_AHEAD_S = 1.0
SAMPLE_AHEAD_S = 11.0


@dataclass(frozen=True)
class Topic:
    name: str
    type: str                 # "pkg/msg/Name"
    fields: str               # which fields carry what, with units
    rate: str
    publisher: str
    reliable: bool = True
    depth: int = 100
    transient_local: bool = False
    frame_id: str = ""        # header.frame_id a receiver requires ("" = none checked)
    lease: float = 0.0        # liveliness lease [s] a publisher offers (0: infinite)


PLATFORM_POSE = Topic(
    f"{NAMESPACE}/platform/pose", "geometry_msgs/msg/PoseStamped",
    "pose.position.x/y/z = surge/sway/heave [m]; pose.orientation = quaternion of "
    "roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll))",
    "plant step (100 Hz)", "plant", frame_id=FRAME_WORLD)
PLATFORM_TWIST = Topic(
    f"{NAMESPACE}/platform/twist", "geometry_msgs/msg/TwistStamped",
    "twist.linear.x/y/z = surge/sway/heave rates [m/s]; twist.angular.x/y/z = roll/pitch/yaw "
    "rates [rad/s] (Euler-angle rates; equal to body rates at the model's small angles)",
    "plant step (100 Hz)", "plant", frame_id=FRAME_WORLD)
ROTOR_JOINTS = Topic(
    f"{NAMESPACE}/rotor/joint_states", "sensor_msgs/msg/JointState",
    "name = [rotor, blade_pitch, generator]; position = [rotor azimuth rad, applied collective "
    "blade pitch rad, generator azimuth rad]; velocity = [rotor speed rad/s, blade pitch rate "
    "rad/s, generator speed rad/s]; effort = [0, 0, applied generator torque N*m (high-speed "
    "shaft)]",
    "plant step (100 Hz)", "plant", frame_id=FRAME_PLATFORM)
WAVE = Topic(
    f"{NAMESPACE}/wave", "geometry_msgs/msg/Vector3Stamped",
    "vector.x = wave elevation at the platform reference point [m]; vector.y = its rate [m/s]; "
    "vector.z = wave propagation heading from +x toward +y [rad]",
    "disturbance step (100 Hz)", "disturbance", frame_id=FRAME_WORLD, lease=LIVELINESS_LEASE)
WIND = Topic(
    f"{NAMESPACE}/wind", "geometry_msgs/msg/Vector3Stamped",
    "vector.x = hub-height wind speed along +x [m/s]; vector.y, vector.z = 0",
    "disturbance step (100 Hz)", "disturbance", frame_id=FRAME_WORLD, lease=LIVELINESS_LEASE)
ACTUATOR_CMD = Topic(
    f"{NAMESPACE}/cmd/actuators", "sensor_msgs/msg/JointState",
    "name = [blade_pitch, generator]; position[0] = collective blade pitch command [rad]; "
    "effort[1] = generator torque command [N*m, high-speed shaft]; header.stamp = the plant "
    "step the command is for",
    "control period (20-100 Hz)", "controller", lease=LIVELINESS_LEASE)
MARKERS = Topic(
    f"{NAMESPACE}/markers", "visualization_msgs/msg/MarkerArray",
    "markers[] = barge (id 0), tower (1), nacelle (2), rotor disc (3) and blades (4-6) in "
    "`world` [m], placed by the platform pose, the rotor turned by its azimuth (for a 3D view)",
    "plant `markers_period` (0.2 s simulated)", "plant", depth=10, frame_id=FRAME_WORLD)
CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", "clock = simulated time [s]",
              "plant step in fast and lockstep modes", "plant", depth=10)
DIAGNOSTICS = Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray",
                    "status[].values: step count, overruns, latency/jitter p50/p99/max [ms], "
                    "rejected and limited commands, watchdog state, `rejected <topic>` = malformed "
                    "messages received on <topic> and dropped, `dropped <topic>` = samples a writer "
                    "dropped (its reader gone), `fallback steps` = plant steps on the watchdog fallback",
                    "1 Hz", "plant, controller, disturbance", depth=10)

ALL_TOPICS = (PLATFORM_POSE, PLATFORM_TWIST, ROTOR_JOINTS, WAVE, WIND, ACTUATOR_CMD, MARKERS, CLOCK,
              DIAGNOSTICS)


def qos_profile(topic: Topic):
    """The rclpy QoSProfile of a topic (imports rclpy only when called). A reader with this
    profile requests the topic's lease, so it matches only publishers offering one as short."""
    from rclpy.duration import Duration
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

    profile = QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=topic.depth,
        reliability=ReliabilityPolicy.RELIABLE if topic.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if topic.transient_local
        else DurabilityPolicy.VOLATILE)
    if topic.lease:
        profile.liveliness = LivelinessPolicy.AUTOMATIC
        profile.liveliness_lease_duration = Duration(seconds=topic.lease)
    return profile


def markdown_table() -> str:
    """The topic table of the README and of docs/reference/topics.md."""
    rows = ["| topic | type | fields and units | frame | rate | QoS | publisher |",
            "|---|---|---|---|---|---|---|"]
    for t in ALL_TOPICS:
        qos = f"{'reliable' if t.reliable else 'best effort'}, keep last {t.depth}, " + (
            "transient local" if t.transient_local else "volatile") + (
            f", liveliness lease {t.lease:g} s" if t.lease else "")
        frame = f"`{t.frame_id}`" if t.frame_id else "-"
        rows.append(f"| `{t.name}` | `{t.type}` | {t.fields} | {frame} | {t.rate} | {qos} | {t.publisher} |")
    return "\n".join(rows)
