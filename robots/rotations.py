"""Rotations shared by robots and planner: roll-pitch-yaw, quaternions (x y z w, Pinocchio's
order), the cross-product matrix and the SO(3) exponential and logarithm.

Roll-pitch-yaw is R = Rz(yaw) Ry(pitch) Rx(roll), angles in radians, world frame.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "exp_so3",
    "log_so3",
    "quat_xyzw_to_matrix",
    "rpy_rotation_t_and_quat",
    "rpy_to_matrix",
    "rpy_to_quat_xyzw",
    "skew",
]

FloatArray = NDArray[np.float64]


def skew(v: FloatArray) -> FloatArray:
    """The cross-product matrix [v x] (3x3): ``skew(a) @ b == np.cross(a, b)``."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rpy_to_matrix(rpy: FloatArray) -> FloatArray:
    """Rotation matrix (3x3) of roll-pitch-yaw (rad): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = (
        math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y),
    )  # fmt: skip
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def rpy_rotation_t_and_quat(rpy: FloatArray) -> tuple[list[list[float]], list[float]]:
    """Transposed rotation matrix (rows, plain floats) and quaternion x y z w of roll-pitch-yaw,
    sharing one set of sines and cosines (the hot path of ``leg_ik``)."""
    r, p, y = rpy.tolist()
    cr, sr, cp, sp, cy, sy = (
        math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y),
    )  # fmt: skip
    rt = [
        [cy * cp, sy * cp, -sp],
        [cy * sp * sr - sy * cr, sy * sp * sr + cy * cr, cp * sr],
        [cy * sp * cr + sy * sr, sy * sp * cr - cy * sr, cp * cr],
    ]
    hr, hp, hy = 0.5 * r, 0.5 * p, 0.5 * y
    c1, s1, c2, s2, c3, s3 = (
        math.cos(hr), math.sin(hr), math.cos(hp), math.sin(hp), math.cos(hy), math.sin(hy),
    )  # fmt: skip
    quat = [
        s1 * c2 * c3 - c1 * s2 * s3,
        c1 * s2 * c3 + s1 * c2 * s3,
        c1 * c2 * s3 - s1 * s2 * c3,
        c1 * c2 * c3 + s1 * s2 * s3,
    ]
    return rt, quat


def rpy_to_quat_xyzw(rpy: FloatArray) -> FloatArray:
    """Unit quaternion (x y z w) of roll-pitch-yaw (rad)."""
    r, p, y = (0.5 * float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = (
        math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y),
    )  # fmt: skip
    return np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def quat_xyzw_to_matrix(quat_xyzw: FloatArray) -> FloatArray:
    """Rotation matrix of a unit quaternion (x y z w)."""
    x, y, z, w = (float(a) for a in quat_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def exp_so3(w: FloatArray) -> FloatArray:
    """Rotation matrix exp([w]x) (Rodrigues)."""
    th = float(np.linalg.norm(w))
    k = skew(w)
    if th < 1e-9:
        return np.eye(3) + k
    return np.eye(3) + np.sin(th) / th * k + (1 - np.cos(th)) / th**2 * (k @ k)


def log_so3(rot: FloatArray) -> FloatArray:
    """Rotation vector w with exp([w]x) = rot."""
    c = (np.trace(rot) - 1.0) / 2.0
    th = float(np.arccos(np.clip(c, -1.0, 1.0)))
    v = np.array([rot[2, 1] - rot[1, 2], rot[0, 2] - rot[2, 0], rot[1, 0] - rot[0, 1]])
    if th < 1e-9:
        return 0.5 * v
    return th / (2 * np.sin(th)) * v
