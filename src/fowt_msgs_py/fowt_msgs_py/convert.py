"""Core arrays (paper units) <-> the messages of the topic table (SI, radians, REP 103).

The core speaks m, m/s, deg, deg/s, rpm, rpm/s, kN*m in `schema.STATE_NAMES` order
([surge_rate, surge, sway_rate, sway, heave_rate, heave, roll_rate, roll, pitch_rate,
pitch, yaw_rate, yaw, rotor_rate, rotor]); the messages speak SI and radians. Every
conversion between the two lives here, as pure functions, so the nodes only move values.

Orientation: R = Rz(yaw) Ry(pitch) Rx(roll) (ZYX, the topic table's convention), as a
unit quaternion (x, y, z, w) with w >= 0. Stamps: builtin_interfaces/Time <-> integer
nanoseconds (float seconds -> ns rounded); nodes match stamps as integers (floats do not
compare exactly after a round trip).

Reading: every message a FOWT node reads goes through a `*_from_msg` function here, which
checks it before use and raises `MalformedMessage` (one line naming the field and what is
allowed) for a zero, non-finite or non-unit quaternion, NaN/inf in any field, missing,
extra or repeated joint names, arrays of the wrong length, a stamp outside the receiver's
`StampWindow` and a frame other than the topic table's.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray

from . import markers, topics
from .checks import InputError, check_number
from .rotation import euler_from_quaternion, not_unit, quaternion_from_euler
from .units import DEG_TO_RAD, KNM_TO_NM, NS, RPM_TO_RAD_S

# STATE_NAMES indices (kept literal so this module needs nothing from fowt_sim).
SURGE_RATE, SURGE, SWAY_RATE, SWAY, HEAVE_RATE, HEAVE = range(6)
ROLL_RATE, ROLL, PITCH_RATE, PITCH, YAW_RATE, YAW, ROTOR_RATE, ROTOR = range(6, 14)
N_OUTPUTS = 14

ROTOR_JOINTS = ("rotor", "blade_pitch", "generator")
COMMAND_JOINTS = ("blade_pitch", "generator")


# ----------------------------------------------------------------------------- stamps
def ns_from_seconds(t: float) -> int:
    return int(round(t * NS))


def stamp_from_ns(ns: int) -> Time:
    return Time(sec=ns // NS, nanosec=ns % NS)


def ns_from_stamp(stamp) -> int:
    return stamp.sec * NS + stamp.nanosec


# ----------------------------------------------------------------------------- validation
class MalformedMessage(InputError):
    """A received message a node refuses; the text names the field and what is allowed. The
    node counts it (`rejected <topic>` on /diagnostics), logs it and keeps its last good value."""


# Realtime (system-time stamps): a stamp older than this is not a late sample but a wrong
# clock (e.g. simulated time sent to a realtime plant). On simulated time the window starts at 0.
REALTIME_BEHIND_S = 10.0


class StampWindow(NamedTuple):
    """The stamps a receiver accepts (ns, inclusive) and its time, named in a refusal."""
    earliest_ns: int
    latest_ns: int
    now_ns: int

    @classmethod
    def around(cls, now_ns: int, ahead_s: float, behind_s: float | None = None) -> StampWindow:
        """From now - behind_s (None: from 0, the start of simulated time) to now + ahead_s."""
        earliest = 0 if behind_s is None else max(0, now_ns - ns_from_seconds(behind_s))
        return cls(earliest, now_ns + ns_from_seconds(ahead_s), now_ns)


def check_stamp(stamp, window: StampWindow | None = None, field: str = "header.stamp") -> int:
    """The stamp in ns; MalformedMessage if it is not a ROS time (nanosec >= 1e9, negative)
    or lies outside `window`."""
    sec, nanosec = stamp.sec, stamp.nanosec
    if not (0 <= nanosec < NS and sec >= 0):           # (checked on every message: cheap first)
        check_number(f"{field}.nanosec", nanosec, 0, NS, high_open=True, integer=True,
                     error=MalformedMessage)
        check_number(f"{field}.sec", sec, 0, integer=True, error=MalformedMessage)
    ns = sec * NS + nanosec
    if window is not None and not window.earliest_ns <= ns <= window.latest_ns:
        raise MalformedMessage(f"{field}: {ns / NS:.3f} s, need {window.earliest_ns / NS:.3f} to "
                               f"{window.latest_ns / NS:.3f} s (the receiver's time "
                               f"{window.now_ns / NS:.3f} s)")
    return ns


def check_header(header, topic: topics.Topic, window: StampWindow | None = None) -> int:
    """The header's stamp in ns, checked, and its frame against the topic table's."""
    if topic.frame_id and header.frame_id != topic.frame_id:
        raise MalformedMessage(f"header.frame_id: {header.frame_id!r}, need {topic.frame_id!r}")
    return check_stamp(header.stamp, window)


def _finite(values, field_of) -> None:
    """MalformedMessage naming field_of(i) of the first non-finite value. (One sum first: the
    checks sit on the round trip, and a non-finite sum is rare.)"""
    if not math.isfinite(sum(values)):
        for i, value in enumerate(values):
            check_number(field_of(i), value, error=MalformedMessage)


def _vector(field: str, v) -> tuple[float, float, float]:
    values = v.x, v.y, v.z
    _finite(values, lambda i: f"{field}.{'xyz'[i]}")
    return values


def _joint_index(msg, names: tuple[str, ...], required: tuple[str, ...]) -> dict[str, int]:
    """Index of each of `names` in a JointState. Refused: a name missing, extra or repeated;
    an array neither empty nor one entry per name (sensor_msgs/JointState) or empty though
    `required`; a non-finite value in any array."""
    got = list(msg.name)
    for name in got:
        if got.count(name) > 1:
            raise MalformedMessage(f"name: {name!r} {got.count(name)} times, need each of "
                                   f"{', '.join(names)} once")
    extra, missing = [n for n in got if n not in names], [n for n in names if n not in got]
    if extra or missing:
        what = f"extra {extra}" if extra else f"lacks {', '.join(missing)}"
        raise MalformedMessage(f"name: {got} {what}, need exactly {', '.join(names)}")
    for array in ("position", "velocity", "effort"):
        values = getattr(msg, array)
        if len(values) != len(got) and (len(values) or array in required):
            allowed = f"{len(got)}" if array in required else f"0 or {len(got)}"
            raise MalformedMessage(f"{array}: length {len(values)} for {len(got)} names, need {allowed}")
        _finite(values, lambda i, array=array: f"{array}[{i}] ({got[i]})")
    return {name: got.index(name) for name in names}


# ----------------------------------------------------------------------------- orientation
def orientation_from_msg(q, field: str = "pose.orientation") -> tuple[float, float, float]:
    """(roll, pitch, yaw) rad of a geometry_msgs/Quaternion (finite, unit within
    rotation.QUATERNION_TOLERANCE)."""
    x, y, z, w = values = q.x, q.y, q.z, q.w
    _finite(values, lambda i: f"{field}.{'xyzw'[i]}")
    why = not_unit(x, y, z, w)
    if why:
        raise MalformedMessage(f"{field}: {why}")
    return euler_from_quaternion(x, y, z, w)


# ----------------------------------------------------------------------------- plant outputs
def pose_from_outputs(y, stamp: Time, frame_id: str = topics.PLATFORM_POSE.frame_id,
                      out: PoseStamped | None = None) -> PoseStamped:
    """`out`: a message to fill instead of a new one (the plant reuses its messages: building
    one costs about as much as publishing it)."""
    msg = PoseStamped() if out is None else out
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    p, o = msg.pose.position, msg.pose.orientation
    (p.x, p.y, p.z), (o.x, o.y, o.z, o.w) = platform_pose(y)
    return msg


def platform_pose(y) -> tuple[tuple[float, float, float], tuple[float, float, float, float]]:
    """Position [m] and orientation (x, y, z, w) of the platform in the outputs y."""
    return ((float(y[SURGE]), float(y[SWAY]), float(y[HEAVE])),
            quaternion_from_euler(float(y[ROLL]) * DEG_TO_RAD, float(y[PITCH]) * DEG_TO_RAD,
                                  float(y[YAW]) * DEG_TO_RAD))


_MARKER_SHAPES = {markers.CUBE: Marker.CUBE, markers.CYLINDER: Marker.CYLINDER}


def markers_from_outputs(y, rotor_azimuth: float, stamp: Time,
                         frame_id: str = topics.MARKERS.frame_id) -> MarkerArray:
    """The turbine (markers.turbine_parts) at the platform pose of y, the rotor at
    `rotor_azimuth` [rad], as one marker per part (same ids every time: a viewer replaces them)."""
    array = MarkerArray()
    for part in markers.turbine_parts(*platform_pose(y), rotor_azimuth):
        m = Marker()
        m.header.stamp, m.header.frame_id = stamp, frame_id
        m.ns, m.id, m.type, m.action = "fowt", part.id, _MARKER_SHAPES[part.shape], Marker.ADD
        p, o = m.pose.position, m.pose.orientation
        (p.x, p.y, p.z), (o.x, o.y, o.z, o.w) = part.position, part.orientation
        m.scale.x, m.scale.y, m.scale.z = part.scale
        m.color.r, m.color.g, m.color.b, m.color.a = part.color
        m.text = part.name
        array.markers.append(m)
    return array


def twist_from_outputs(y, stamp: Time, frame_id: str = topics.PLATFORM_TWIST.frame_id,
                       out: TwistStamped | None = None) -> TwistStamped:
    msg = TwistStamped() if out is None else out
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    lin, ang = msg.twist.linear, msg.twist.angular
    (lin.x, lin.y, lin.z), (ang.x, ang.y, ang.z) = platform_twist(y)
    return msg


def platform_twist(y) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Linear [m/s] and angular [rad/s] rates of the platform in the outputs y."""
    return ((float(y[SURGE_RATE]), float(y[SWAY_RATE]), float(y[HEAVE_RATE])),
            (float(y[ROLL_RATE]) * DEG_TO_RAD, float(y[PITCH_RATE]) * DEG_TO_RAD,
             float(y[YAW_RATE]) * DEG_TO_RAD))


def joints_from_outputs(y, blade_pitch: float, blade_pitch_rate: float, generator_torque: float,
                        rotor_azimuth: float, gearbox_ratio: float, stamp: Time,
                        frame_id: str = topics.ROTOR_JOINTS.frame_id,
                        out: JointState | None = None) -> JointState:
    """Rotor / blade pitch / generator joints. blade pitch deg and deg/s, torque kN*m,
    rotor azimuth rad (the plant integrates it; the model has no azimuth state)."""
    msg = JointState() if out is None else out
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.name = list(ROTOR_JOINTS)
    position, velocity, effort = rotor_joints(y, blade_pitch, blade_pitch_rate, generator_torque,
                                              rotor_azimuth, gearbox_ratio)
    msg.position, msg.velocity, msg.effort = list(position), list(velocity), list(effort)
    return msg


def next_azimuth(rotor_azimuth: float, y, dt: float) -> float:
    """The rotor azimuth [rad] after a step dt turning at the rotor speed of y."""
    return math.fmod(rotor_azimuth + float(y[ROTOR]) * RPM_TO_RAD_S * dt, 2.0 * math.pi)


def rotor_joints(y, blade_pitch: float, blade_pitch_rate: float, generator_torque: float,
                 rotor_azimuth: float, gearbox_ratio: float) -> tuple[tuple, tuple, tuple]:
    """(position, velocity, effort) of the ROTOR_JOINTS in SI (see joints_from_outputs)."""
    omega = float(y[ROTOR]) * RPM_TO_RAD_S
    return ((float(rotor_azimuth), blade_pitch * DEG_TO_RAD,
             math.fmod(rotor_azimuth * gearbox_ratio, 2.0 * math.pi)),
            (float(omega), blade_pitch_rate * DEG_TO_RAD, omega * gearbox_ratio),
            (0.0, 0.0, generator_torque * KNM_TO_NM))


def pose_from_msg(msg: PoseStamped, window: StampWindow | None = None) -> tuple[float, ...]:
    """(surge m, sway m, heave m, roll rad, pitch rad, yaw rad), checked."""
    check_header(msg.header, topics.PLATFORM_POSE, window)
    return (*_vector("pose.position", msg.pose.position), *orientation_from_msg(msg.pose.orientation))


def twist_from_msg(msg: TwistStamped, window: StampWindow | None = None) -> tuple[float, ...]:
    """(surge, sway, heave rates m/s, roll, pitch, yaw rates rad/s), checked."""
    check_header(msg.header, topics.PLATFORM_TWIST, window)
    return (*_vector("twist.linear", msg.twist.linear), *_vector("twist.angular", msg.twist.angular))


def rotor_speed_from_msg(msg: JointState, window: StampWindow | None = None) -> float:
    """Rotor speed rad/s of the rotor joint states, checked (`velocity` required, the other
    arrays empty or full)."""
    check_header(msg.header, topics.ROTOR_JOINTS, window)
    return msg.velocity[_joint_index(msg, ROTOR_JOINTS, ("velocity",))["rotor"]]


def outputs_from_values(pose: tuple, twist: tuple, rotor_speed: float | None = None) -> list:
    """The 14 outputs in paper units (STATE_NAMES order) from what pose_from_msg, twist_from_msg
    and rotor_speed_from_msg return; the rotor entries are NaN without a rotor speed (rotor
    acceleration is never sent: NaN)."""
    (surge, sway, heave, roll, pitch, yaw), (u, v, w, p, q, r) = pose, twist
    y = [math.nan] * N_OUTPUTS
    y[SURGE_RATE], y[SURGE] = u, surge
    y[SWAY_RATE], y[SWAY] = v, sway
    y[HEAVE_RATE], y[HEAVE] = w, heave
    y[ROLL_RATE], y[ROLL] = p / DEG_TO_RAD, roll / DEG_TO_RAD
    y[PITCH_RATE], y[PITCH] = q / DEG_TO_RAD, pitch / DEG_TO_RAD
    y[YAW_RATE], y[YAW] = r / DEG_TO_RAD, yaw / DEG_TO_RAD
    if rotor_speed is not None:
        y[ROTOR] = rotor_speed / RPM_TO_RAD_S
    return y


# ----------------------------------------------------------------------------- disturbances
def wave_msg(elevation: float, rate: float, heading_deg: float, stamp: Time,
             frame_id: str = topics.WAVE.frame_id) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = wave_vector(elevation, rate, heading_deg)
    return msg


def wave_vector(elevation: float, rate: float, heading_deg: float) -> tuple[float, float, float]:
    """The wave message's vector: elevation m, rate m/s, heading rad."""
    return float(elevation), float(rate), heading_deg * DEG_TO_RAD


def wave_from_msg(msg: Vector3Stamped, window: StampWindow | None = None) -> tuple[float, float, float]:
    """(elevation m, rate m/s, heading deg), checked."""
    check_header(msg.header, topics.WAVE, window)
    elevation, rate, heading = _vector("vector", msg.vector)
    return elevation, rate, heading / DEG_TO_RAD


def wind_msg(speed: float, stamp: Time, frame_id: str = topics.WIND.frame_id) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.vector.x = float(speed)
    return msg


def wind_from_msg(msg: Vector3Stamped, window: StampWindow | None = None) -> float:
    """Hub wind speed along +x, m/s, checked."""
    check_header(msg.header, topics.WIND, window)
    return _vector("vector", msg.vector)[0]


def clock_from_msg(msg) -> int:
    """A rosgraph_msgs/Clock's time in ns, checked (rclpy's own /clock subscription raises on a
    negative one; a node on simulated time has no other notion of now to compare it with)."""
    return check_stamp(msg.clock, field="clock")


# ----------------------------------------------------------------------------- commands
def command_msg(blade_pitch: float, generator_torque: float, stamp: Time) -> JointState:
    """Actuator command: blade pitch deg, generator torque kN*m (absolute) -> rad, N*m."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(COMMAND_JOINTS)
    position, effort = command_values(blade_pitch, generator_torque)
    msg.position, msg.effort = list(position), list(effort)
    return msg


def command_values(blade_pitch: float, generator_torque: float) -> tuple[tuple, tuple]:
    """(position, effort) of the COMMAND_JOINTS: blade pitch deg -> rad, torque kN*m -> N*m."""
    return (blade_pitch * DEG_TO_RAD, 0.0), (0.0, generator_torque * KNM_TO_NM)


def command_from_msg(msg: JointState, window: StampWindow | None = None) -> tuple[float, float]:
    """(blade pitch deg, generator torque kN*m), checked (MalformedMessage saying what is wrong).

    Joints are found by name (any order); blade pitch reads `position`, the generator reads
    `effort` of its index. Range and rate limits are the plant's business."""
    check_header(msg.header, topics.ACTUATOR_CMD, window)
    index = _joint_index(msg, COMMAND_JOINTS, ("position", "effort"))
    beta = msg.position[index["blade_pitch"]] / DEG_TO_RAD
    _finite((beta,), lambda i: "position (blade_pitch) in deg")
    return beta, msg.effort[index["generator"]] / KNM_TO_NM


# ----------------------------------------------------------------------------- diagnostics
def diagnostic_array(name: str, hardware_id: str, level: int, message: str, values: dict, stamp: Time):
    """A DiagnosticArray with one status; values are formatted (floats with 6 significant digits)."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    status = DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=(f"{v:.6g}" if isinstance(v, float) else str(v)))
                     for k, v in values.items()]
    arr = DiagnosticArray(status=[status])
    arr.header.stamp = stamp
    return arr
