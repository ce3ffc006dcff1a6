"""MAVLink's attitude fields (Euler angles, w-first quaternions, FRD in NED) from rollo's values.

Both sides of the wire need them: the link (rollo, the companion computer) sends and reads
ATTITUDE-style fields, and the sitl (rollo's plant as the autopilot) reads and sends them back;
:class:`NedState` is a whole state as the telemetry (ATTITUDE, LOCAL_POSITION_NED, ODOMETRY)
carries it.
Each is a composition of :mod:`rollocli.geometry.frames`, which stays the only place where ENU/FLU
meets NED/FRD; here they are written once instead of once per side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.geometry.frames import (
    enu_to_ned,
    euler_from_quat_xyzw,
    flu_to_frd,
    quat_enu_flu_to_ned_frd_wxyz,
    quat_from_euler_xyzw,
    quat_rotate_xyzw,
    quat_wxyz_to_xyzw,
    quat_xyzw_to_wxyz,
)
from rollocli.vehicle import StateEstimate

__all__ = [
    "NedState",
    "attitude_ned_frd",
    "euler_ned_frd_from_enu_flu",
    "quat_ned_frd_wxyz_from_euler",
]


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


@dataclass(frozen=True)
class NedState:
    """A state as MAVLink's telemetry carries it: NED world, FRD body, w-first quaternion.

    Attributes:
        p_ned_m, v_ned_m_s: position and velocity in the local NED frame.
        q_ned_frd_wxyz: attitude, FRD body in NED, w, x, y, z.
        euler_ned_frd_rad: the same attitude as roll, pitch, yaw (Z-Y-X).
        w_frd_rad_s: body rates, FRD.
        v_body_frd_m_s: the velocity in the FRD body frame (ODOMETRY's child frame).
        valid: the state's own flag (false while localisation is lost).
    """

    p_ned_m: NDArray[np.float64]
    v_ned_m_s: NDArray[np.float64]
    q_ned_frd_wxyz: NDArray[np.float64]
    euler_ned_frd_rad: tuple[float, float, float]
    w_frd_rad_s: NDArray[np.float64]
    v_body_frd_m_s: NDArray[np.float64]
    valid: bool

    @classmethod
    def of(cls, state: StateEstimate) -> NedState:
        """``state`` (ENU world, FLU body) in MAVLink's frames."""
        q_wxyz, euler = attitude_ned_frd(state.q_wb_xyzw)
        x, y, z, w = (float(c) for c in state.q_wb_xyzw)
        v_body_flu = quat_rotate_xyzw((-x, -y, -z, w), state.v_world_m_s)  # world → body
        return cls(
            p_ned_m=enu_to_ned(state.p_world_m),
            v_ned_m_s=enu_to_ned(state.v_world_m_s),
            q_ned_frd_wxyz=q_wxyz,
            euler_ned_frd_rad=euler,
            w_frd_rad_s=flu_to_frd(state.w_body_rad_s),
            v_body_frd_m_s=flu_to_frd(v_body_flu),
            valid=bool(state.valid),
        )
