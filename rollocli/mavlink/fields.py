"""MAVLink's attitude fields (Euler angles, w-first quaternions, FRD in NED) from rollo's values.

Both sides of the wire need them: the link (rollo, the companion computer) sends and reads
ATTITUDE-style fields, and the sitl (rollo's plant as the autopilot) reads and sends them back.
Each is a composition of :mod:`rollocli.geometry.frames`, which stays the only place where ENU/FLU
meets NED/FRD; here they are written once instead of once per side.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.geometry.frames import (
    euler_from_quat_xyzw,
    quat_enu_flu_to_ned_frd_wxyz,
    quat_from_euler_xyzw,
    quat_wxyz_to_xyzw,
    quat_xyzw_to_wxyz,
)

__all__ = ["attitude_ned_frd", "euler_ned_frd_from_enu_flu", "quat_ned_frd_wxyz_from_euler"]


def quat_ned_frd_wxyz_from_euler(
    roll_rad: float, pitch_rad: float, yaw_rad: float
) -> NDArray[np.float64]:
    """MAVLink ATTITUDE Euler angles (FRD in NED, Z-Y-X) as a w, x, y, z quaternion."""
    return quat_xyzw_to_wxyz(quat_from_euler_xyzw(roll_rad, pitch_rad, yaw_rad))


def attitude_ned_frd(
    q_wb_xyzw: ArrayLike,
) -> tuple[NDArray[np.float64], tuple[float, float, float]]:
    """An ENU/FLU attitude as MAVLink carries it: (q FRD in NED w, x, y, z; roll, pitch, yaw)."""
    q_wxyz = quat_enu_flu_to_ned_frd_wxyz(np.asarray(q_wb_xyzw, dtype=float))
    return q_wxyz, euler_from_quat_xyzw(quat_wxyz_to_xyzw(q_wxyz))


def euler_ned_frd_from_enu_flu(q_wb_xyzw: ArrayLike) -> tuple[float, float, float]:
    """Roll, pitch, yaw (FRD in NED, Z-Y-X) of an ENU/FLU attitude, for VISION_POSITION_ESTIMATE."""
    return attitude_ned_frd(q_wb_xyzw)[1]
