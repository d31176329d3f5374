"""Core arrays (paper units) <-> the messages of the topic table (SI, radians, REP 103).

The core speaks m, m/s, deg, deg/s, rpm, rpm/s, kN*m in `schema.STATE_NAMES` order
([surge_rate, surge, sway_rate, sway, heave_rate, heave, roll_rate, roll, pitch_rate,
pitch, yaw_rate, yaw, rotor_rate, rotor]); the messages speak SI and radians. Every
conversion between the two lives here, as pure functions, so the nodes only move values.

Orientation: R = Rz(yaw) Ry(pitch) Rx(roll) (ZYX, the topic table's convention), as a
unit quaternion (x, y, z, w) with w >= 0. Stamps: builtin_interfaces/Time <-> float
seconds or integer nanoseconds; nodes match stamps as integers (floats do not compare
exactly after a round trip).
"""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped, TwistStamped, Vector3Stamped
from sensor_msgs.msg import JointState

from .topics import FRAME_PLATFORM, FRAME_WORLD
from .units import DEG_TO_RAD, KNM_TO_NM, RPM_TO_RAD_S

NS = 1_000_000_000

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


def stamp_from_seconds(t: float) -> Time:
    return stamp_from_ns(ns_from_seconds(t))


def ns_from_stamp(stamp) -> int:
    return stamp.sec * NS + stamp.nanosec


def seconds_from_stamp(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


# ----------------------------------------------------------------------------- orientation
def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of R = Rz(yaw) Ry(pitch) Rx(roll), angles in rad."""
    cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
    cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
    cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
    w = cr * cp * cy + sr * sp * sy
    x = sr * cp * cy - cr * sp * sy
    y = cr * sp * cy + sr * cp * sy
    z = cr * cp * sy - sr * sp * cy
    if w < 0.0:
        x, y, z, w = -x, -y, -z, -w
    return x, y, z, w


def euler_from_quaternion(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in rad of a quaternion (normalized here), ZYX; pitch in [-pi/2, pi/2]."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not (norm > 0.0 and math.isfinite(norm)):
        raise ValueError(f"orientation: not a rotation (norm {norm})")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    pitch = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


# ----------------------------------------------------------------------------- plant outputs
def pose_from_outputs(y, stamp: Time, frame_id: str = FRAME_WORLD, out: PoseStamped | None = None
                      ) -> PoseStamped:
    """`out`: a message to fill instead of a new one (the plant reuses its messages: building
    one costs about as much as publishing it)."""
    msg = PoseStamped() if out is None else out
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    p = msg.pose.position
    p.x, p.y, p.z = float(y[SURGE]), float(y[SWAY]), float(y[HEAVE])
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quaternion_from_euler(float(y[ROLL]) * DEG_TO_RAD, float(y[PITCH]) * DEG_TO_RAD,
                                               float(y[YAW]) * DEG_TO_RAD)
    return msg


def twist_from_outputs(y, stamp: Time, frame_id: str = FRAME_WORLD, out: TwistStamped | None = None
                       ) -> TwistStamped:
    msg = TwistStamped() if out is None else out
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    lin, ang = msg.twist.linear, msg.twist.angular
    lin.x, lin.y, lin.z = float(y[SURGE_RATE]), float(y[SWAY_RATE]), float(y[HEAVE_RATE])
    ang.x, ang.y, ang.z = (float(y[ROLL_RATE]) * DEG_TO_RAD, float(y[PITCH_RATE]) * DEG_TO_RAD,
                           float(y[YAW_RATE]) * DEG_TO_RAD)
    return msg


def joints_from_outputs(y, blade_pitch: float, blade_pitch_rate: float, generator_torque: float,
                        rotor_azimuth: float, gearbox_ratio: float, stamp: Time,
                        frame_id: str = FRAME_PLATFORM, out: JointState | None = None) -> JointState:
    """Rotor / blade pitch / generator joints. blade pitch deg and deg/s, torque kN*m,
    rotor azimuth rad (the plant integrates it; the model has no azimuth state)."""
    omega = float(y[ROTOR]) * RPM_TO_RAD_S
    msg = JointState() if out is None else out
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.name = list(ROTOR_JOINTS)
    msg.position = [float(rotor_azimuth), blade_pitch * DEG_TO_RAD,
                    math.fmod(rotor_azimuth * gearbox_ratio, 2.0 * math.pi)]
    msg.velocity = [float(omega), blade_pitch_rate * DEG_TO_RAD, omega * gearbox_ratio]
    msg.effort = [0.0, 0.0, generator_torque * KNM_TO_NM]
    return msg


def outputs_from_messages(pose: PoseStamped, twist: TwistStamped, joints: JointState | None = None):
    """The 14 outputs in paper units (STATE_NAMES order) from pose, twist and joint states;
    the rotor entries are NaN without joint states (rotor acceleration is never sent: NaN)."""
    o = pose.pose.orientation
    roll, pitch, yaw = euler_from_quaternion(o.x, o.y, o.z, o.w)
    p, lin, ang = pose.pose.position, twist.twist.linear, twist.twist.angular
    y = [math.nan] * N_OUTPUTS
    y[SURGE_RATE], y[SURGE] = lin.x, p.x
    y[SWAY_RATE], y[SWAY] = lin.y, p.y
    y[HEAVE_RATE], y[HEAVE] = lin.z, p.z
    y[ROLL_RATE], y[ROLL] = ang.x / DEG_TO_RAD, roll / DEG_TO_RAD
    y[PITCH_RATE], y[PITCH] = ang.y / DEG_TO_RAD, pitch / DEG_TO_RAD
    y[YAW_RATE], y[YAW] = ang.z / DEG_TO_RAD, yaw / DEG_TO_RAD
    if joints is not None:
        i = list(joints.name).index("rotor")
        y[ROTOR] = joints.velocity[i] / RPM_TO_RAD_S
    return y


# ----------------------------------------------------------------------------- disturbances
def wave_msg(elevation: float, rate: float, heading_deg: float, stamp: Time,
             frame_id: str = FRAME_WORLD) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = float(elevation), float(rate), heading_deg * DEG_TO_RAD
    return msg


def wave_from_msg(msg: Vector3Stamped) -> tuple[float, float, float]:
    """(elevation m, rate m/s, heading deg)."""
    v = msg.vector
    return v.x, v.y, v.z / DEG_TO_RAD


def wind_msg(speed: float, stamp: Time, frame_id: str = FRAME_WORLD) -> Vector3Stamped:
    msg = Vector3Stamped()
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.vector.x = float(speed)
    return msg


def wind_from_msg(msg: Vector3Stamped) -> float:
    """Hub wind speed along +x, m/s."""
    return msg.vector.x


# ----------------------------------------------------------------------------- commands
def command_msg(blade_pitch: float, generator_torque: float, stamp: Time) -> JointState:
    """Actuator command: blade pitch deg, generator torque kN*m (absolute) -> rad, N*m."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(COMMAND_JOINTS)
    msg.position = [blade_pitch * DEG_TO_RAD, 0.0]
    msg.effort = [0.0, generator_torque * KNM_TO_NM]
    return msg


def command_from_msg(msg: JointState) -> tuple[float, float]:
    """(blade pitch deg, generator torque kN*m), or ValueError saying what is malformed.

    Joints are found by name (any order); blade pitch reads `position`, the generator
    reads `effort` of its index. Non-finite values are refused here, range and rate
    limits are the plant's business."""
    names = list(msg.name)
    try:
        ib, ig = names.index("blade_pitch"), names.index("generator")
    except ValueError:
        raise ValueError(f"command: names {names} lack blade_pitch and generator") from None
    if len(msg.position) <= ib:
        raise ValueError(f"command: position has {len(msg.position)} entries, blade_pitch is #{ib}")
    if len(msg.effort) <= ig:
        raise ValueError(f"command: effort has {len(msg.effort)} entries, generator is #{ig}")
    beta, tau = msg.position[ib], msg.effort[ig]
    if not (math.isfinite(beta) and math.isfinite(tau)):
        raise ValueError(f"command: non-finite value (blade_pitch {beta} rad, generator {tau} N*m)")
    return beta / DEG_TO_RAD, tau / KNM_TO_NM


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


def diagnostic_values(msg, name: str | None = None) -> dict:
    """The key/value pairs of a DiagnosticArray (of the status called `name`, else the first)."""
    for status in msg.status:
        if name is None or status.name == name:
            return {kv.key: kv.value for kv in status.values}
    return {}
