"""The messages the nodes send every step, as the bytes a writer publishes.

rclpy publishes a message object by converting it field by field in C and serializing it
(about 70 us a message on this machine, more than the rest of a lockstep step's work in the
sending node); `publish(bytes)` hands serialized bytes to the middleware as they are (20 us).
These topics have a fixed layout (their frame ids, joint names and array lengths are the
topic table's), so each is packed from its numbers by an `mcap_io.cdr.Encoder`, with the
values convert computes for the message objects: a reader gets the message convert builds.
No ROS here.
"""

from __future__ import annotations

from fowt_msgs_py import convert, topics
from fowt_msgs_py.units import NS

from ...mcap_io.cdr import Encoder

FRAME = "header.frame_id"
_POSE = Encoder("geometry_msgs/msg/PoseStamped", {FRAME: topics.PLATFORM_POSE.frame_id})
_TWIST = Encoder("geometry_msgs/msg/TwistStamped", {FRAME: topics.PLATFORM_TWIST.frame_id})
_JOINTS = Encoder("sensor_msgs/msg/JointState", {FRAME: topics.ROTOR_JOINTS.frame_id,
                                                 "name": tuple(convert.ROTOR_JOINTS)},
                  {"position": 3, "velocity": 3, "effort": 3})
_WAVE = Encoder("geometry_msgs/msg/Vector3Stamped", {FRAME: topics.WAVE.frame_id})
_WIND = Encoder("geometry_msgs/msg/Vector3Stamped", {FRAME: topics.WIND.frame_id})
_COMMAND = Encoder("sensor_msgs/msg/JointState", {"name": tuple(convert.COMMAND_JOINTS)},
                   {"position": 2, "effort": 2})
_CLOCK = Encoder("rosgraph_msgs/msg/Clock")


def pose(y, stamp_ns: int) -> bytes:
    """convert.pose_from_outputs."""
    (px, py, pz), (qx, qy, qz, qw) = convert.platform_pose(y)
    return _POSE.pack(*divmod(stamp_ns, NS), px, py, pz, qx, qy, qz, qw)


def twist(y, stamp_ns: int) -> bytes:
    """convert.twist_from_outputs."""
    linear, angular = convert.platform_twist(y)
    return _TWIST.pack(*divmod(stamp_ns, NS), *linear, *angular)


def joints(y, blade_pitch: float, blade_pitch_rate: float, generator_torque: float,
           rotor_azimuth: float, gearbox_ratio: float, stamp_ns: int) -> bytes:
    """convert.joints_from_outputs."""
    position, velocity, effort = convert.rotor_joints(y, blade_pitch, blade_pitch_rate, generator_torque,
                                                      rotor_azimuth, gearbox_ratio)
    return _JOINTS.pack(*divmod(stamp_ns, NS), *position, *velocity, *effort)


def wave(elevation: float, rate: float, heading_deg: float, stamp_ns: int) -> bytes:
    """convert.wave_msg."""
    return _WAVE.pack(*divmod(stamp_ns, NS), *convert.wave_vector(elevation, rate, heading_deg))


def wind(speed: float, stamp_ns: int) -> bytes:
    """convert.wind_msg."""
    return _WIND.pack(*divmod(stamp_ns, NS), float(speed), 0.0, 0.0)


def command(blade_pitch: float, generator_torque: float, stamp_ns: int) -> bytes:
    """convert.command_msg."""
    position, effort = convert.command_values(blade_pitch, generator_torque)
    return _COMMAND.pack(*divmod(stamp_ns, NS), *position, *effort)


def clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock of a simulated time."""
    return _CLOCK.pack(*divmod(stamp_ns, NS))
