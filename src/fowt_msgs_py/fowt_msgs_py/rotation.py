"""Orientation as the topic table defines it: R = Rz(yaw) Ry(pitch) Rx(roll) (ZYX, REP 103),
a unit quaternion (x, y, z, w) with w >= 0, angles in rad; and the quaternion arithmetic the
turbine's markers are placed by. Pure math, no ROS: the nodes' readers (`convert`), the
markers and the MCAP reader (`fowt_sim.mcap_io`) share it, so a quaternion a node refuses is
one the reader leaves out."""

from __future__ import annotations

import math

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]     # (x, y, z, w)

# |x^2 + y^2 + z^2 + w^2 - 1| up to this: normalised and used; beyond: refused. tf2's rule
# (BufferCore::setTransform, QUATERNION_NORMALIZATION_TOLERANCE = 10e-3), so what a FOWT node
# refuses, tf2 refuses too; a float32 rig is ~1e-7 off, far inside it.
QUATERNION_TOLERANCE = 0.01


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


def not_unit(x: float, y: float, z: float, w: float) -> str | None:
    """Why (x, y, z, w) is no unit quaternion within QUATERNION_TOLERANCE, or None."""
    norm2 = x * x + y * y + z * z + w * w
    if abs(norm2 - 1.0) <= QUATERNION_TOLERANCE:
        return None
    what = "zero quaternion" if norm2 == 0.0 else "not a unit quaternion"
    return f"{what} (squared norm {norm2:.6g}, need 1 +- {QUATERNION_TOLERANCE:g})"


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


def quaternion_product(a: Quat, b: Quat) -> Quat:
    """The rotation b, then a (Hamilton product a b)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)


def quaternion_about(axis: Vec3, angle: float) -> Quat:
    """The rotation by `angle` [rad] about the unit vector `axis`."""
    s = math.sin(0.5 * angle)
    return axis[0] * s, axis[1] * s, axis[2] * s, math.cos(0.5 * angle)


def rotate(q: Quat, v: Vec3) -> Vec3:
    """v rotated by the unit quaternion q."""
    x, y, z, _ = quaternion_product(quaternion_product(q, (*v, 0.0)), (-q[0], -q[1], -q[2], q[3]))
    return x, y, z
