"""Frames, rotations and angle maths.

Conventions (fixed; see the README's design notes):

* World frame ENU (x east, y north, z up); body frame FLU (x forward, y left, z up).
* NED/FRD exist only at the MAVLink boundary and are converted in :mod:`rollocli.geometry.frames`.
* Quaternions inside rollo are **x, y, z, w** (scalar last, as scipy, pybullet and Foxglove use);
  MAVLink's are **w, x, y, z**. Every name says which: ``q_wb_xyzw`` rotates body vectors into the
  world frame.
* The paper's rolling frame r (z along the ground normal, yaw only) is :class:`RollingFrame`.
"""

from rollocli.geometry.angles import d_s1, wrap_pi
from rollocli.geometry.frames import (
    RollingFrame,
    enu_to_ned,
    euler_from_quat_xyzw,
    flu_to_frd,
    frd_to_flu,
    ned_to_enu,
    quat_enu_flu_to_ned_frd_wxyz,
    quat_from_euler_xyzw,
    quat_multiply_xyzw,
    quat_ned_frd_wxyz_to_enu_flu,
    quat_rotate_xyzw,
    quat_wxyz_to_xyzw,
    quat_xyzw_to_wxyz,
    rotation_matrix_xyzw,
    yaw_from_quat_xyzw,
)
from rollocli.geometry.shapes import Box

__all__ = [
    "Box",
    "RollingFrame",
    "d_s1",
    "enu_to_ned",
    "euler_from_quat_xyzw",
    "flu_to_frd",
    "frd_to_flu",
    "ned_to_enu",
    "quat_enu_flu_to_ned_frd_wxyz",
    "quat_from_euler_xyzw",
    "quat_multiply_xyzw",
    "quat_ned_frd_wxyz_to_enu_flu",
    "quat_rotate_xyzw",
    "quat_wxyz_to_xyzw",
    "quat_xyzw_to_wxyz",
    "rotation_matrix_xyzw",
    "wrap_pi",
    "yaw_from_quat_xyzw",
]
