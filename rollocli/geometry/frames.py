"""Frame conversions. The only place ENU/FLU meets NED/FRD, and the mission frame meets the
autopilot's local one (:class:`MissionFrame`).

Quaternion order is in every name: ``_xyzw`` is scalar-last (rollo, scipy, pybullet, Foxglove),
``_wxyz`` scalar-first (MAVLink). ``q_wb`` maps body-frame vectors into the world frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.geometry.angles import wrap_pi

__all__ = [
    "MissionFrame",
    "RollingFrame",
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
    "yaw_from_quat_xyzw",
]

Vec = NDArray[np.float64]


def enu_to_ned(v_enu: ArrayLike) -> Vec:
    """Convert a world vector ENU → NED (swap x/y, negate z). Works on (..., 3) arrays."""
    v = np.asarray(v_enu, dtype=float)
    return np.stack([v[..., 1], v[..., 0], -v[..., 2]], axis=-1)


def ned_to_enu(v_ned: ArrayLike) -> Vec:
    """Convert a world vector NED → ENU (the map is its own inverse)."""
    return enu_to_ned(v_ned)


def flu_to_frd(v_flu: ArrayLike) -> Vec:
    """Convert a body vector FLU → FRD (negate y and z)."""
    v = np.asarray(v_flu, dtype=float)
    return np.stack([v[..., 0], -v[..., 1], -v[..., 2]], axis=-1)


def frd_to_flu(v_frd: ArrayLike) -> Vec:
    """Convert a body vector FRD → FLU (the map is its own inverse)."""
    return flu_to_frd(v_frd)


def quat_xyzw_to_wxyz(q_xyzw: ArrayLike) -> Vec:
    """Reorder a quaternion from scalar-last to scalar-first (MAVLink order)."""
    q = np.asarray(q_xyzw, dtype=float)
    return np.concatenate([q[..., 3:4], q[..., 0:3]], axis=-1)


def quat_wxyz_to_xyzw(q_wxyz: ArrayLike) -> Vec:
    """Reorder a quaternion from scalar-first (MAVLink) to scalar-last."""
    q = np.asarray(q_wxyz, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., 0:1]], axis=-1)


def quat_multiply_xyzw(a: ArrayLike, b: ArrayLike) -> Vec:
    """Hamilton product a ⊗ b of scalar-last quaternions (apply b first, then a)."""
    ax, ay, az, aw = np.asarray(a, dtype=float)
    bx, by, bz, bw = np.asarray(b, dtype=float)
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def rotation_matrix_xyzw(q_xyzw: ArrayLike) -> Vec:
    """Rotation matrix (3×3) of a unit scalar-last quaternion."""
    x, y, z, w = np.asarray(q_xyzw, dtype=float)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_rotate_xyzw(q_xyzw: ArrayLike, v: ArrayLike) -> Vec:
    """Rotate vector(s) ``v`` (shape (3,) or (N, 3)) by the quaternion."""
    return np.asarray(np.asarray(v, dtype=float) @ rotation_matrix_xyzw(q_xyzw).T, dtype=np.float64)


def quat_from_euler_xyzw(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Vec:
    """Quaternion (scalar last) of intrinsic Z-Y-X (yaw, then pitch, then roll) Euler angles.

    In ENU/FLU a positive pitch tips the nose **down** (rotation about +y left), so a rolling
    rollocopter pitched by +θ tilts its thrust forward.
    """
    cr, sr = math.cos(roll_rad / 2), math.sin(roll_rad / 2)
    cp, sp = math.cos(pitch_rad / 2), math.sin(pitch_rad / 2)
    cy, sy = math.cos(yaw_rad / 2), math.sin(yaw_rad / 2)
    return np.array(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ]
    )


def euler_from_quat_xyzw(q_xyzw: ArrayLike) -> tuple[float, float, float]:
    """Z-Y-X Euler angles (roll, pitch, yaw) in radians of a scalar-last quaternion."""
    x, y, z, w = (float(c) for c in np.asarray(q_xyzw, dtype=float))
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    sinp = max(-1.0, min(1.0, 2 * (w * y - z * x)))
    pitch = math.asin(sinp)
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def yaw_from_quat_xyzw(q_xyzw: ArrayLike) -> float:
    """Heading (ENU yaw, radians, 0 = east, counter-clockwise positive) of a quaternion."""
    return euler_from_quat_xyzw(q_xyzw)[2]


# ENU→NED as a rotation of the world frame, and FLU→FRD of the body frame, both scalar last.
_Q_NED_ENU_XYZW = np.array([math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0])  # swap x/y, flip z
_Q_FLU_FRD_XYZW = np.array([1.0, 0.0, 0.0, 0.0])  # 180° about x


def quat_enu_flu_to_ned_frd_wxyz(q_enu_flu_xyzw: ArrayLike) -> Vec:
    """Convert an attitude (FLU body in ENU world, scalar last) to MAVLink's FRD-in-NED, w,x,y,z.

    q_ned_frd = q_ned_enu ⊗ q_enu_flu ⊗ q_flu_frd.
    """
    q = quat_multiply_xyzw(quat_multiply_xyzw(_Q_NED_ENU_XYZW, q_enu_flu_xyzw), _Q_FLU_FRD_XYZW)
    q = q / np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return quat_xyzw_to_wxyz(q)


def quat_ned_frd_wxyz_to_enu_flu(q_ned_frd_wxyz: ArrayLike) -> Vec:
    """Convert MAVLink's FRD-in-NED attitude (w,x,y,z) to FLU-in-ENU, scalar last."""
    q_ned_frd = quat_wxyz_to_xyzw(q_ned_frd_wxyz)
    # Both fixed rotations are their own inverse up to sign.
    q = quat_multiply_xyzw(quat_multiply_xyzw(_Q_NED_ENU_XYZW, q_ned_frd), _Q_FLU_FRD_XYZW)
    q = q / np.linalg.norm(q)
    if q[3] < 0:
        q = -q
    return q


@dataclass(frozen=True)
class RollingFrame:
    """The paper's rolling frame r: origin under the axle, z along the ground normal, yaw only.

    On flat ground (the paper's assumption) z_r is world z, and r differs from the body frame only
    by the pitch θ about the axle (body y).

    Attributes:
        x_m, y_m: origin in the world frame (ENU), metres.
        yaw_rad: heading ψ of r in the world frame.
    """

    x_m: float
    y_m: float
    yaw_rad: float

    @classmethod
    def from_body(cls, p_world_m: ArrayLike, q_wb_xyzw: ArrayLike) -> RollingFrame:
        """Rolling frame of a body pose: the heading of the body x axis projected on the ground."""
        p = np.asarray(p_world_m, dtype=float)
        x_axis = rotation_matrix_xyzw(q_wb_xyzw)[:, 0]
        return cls(float(p[0]), float(p[1]), math.atan2(x_axis[1], x_axis[0]))

    def world_to_rolling(self, v_world: ArrayLike) -> Vec:
        """Rotate a horizontal world vector (x, y) into the rolling frame: ``R(ψ)^T v``."""
        v = np.asarray(v_world, dtype=float)
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([c * v[0] + s * v[1], -s * v[0] + c * v[1]])

    def rolling_to_world(self, v_rolling: ArrayLike) -> Vec:
        """Rotate a rolling-frame vector (x, y) into the world frame: ``R(ψ) v``."""
        v = np.asarray(v_rolling, dtype=float)
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])

    def yaw_wrapped(self) -> float:
        """Heading wrapped into [-π, π)."""
        return wrap_pi(self.yaw_rad)


@dataclass(frozen=True)
class MissionFrame:
    """Where the mission's frame sits in the autopilot's local frame (both ENU): a rotation about
    z and a translation, ``p_mission = R(yaw_offset) p_local + translation``.

    PX4's and ArduPilot's local origin is wherever the EKF started, and their heading is the
    compass's (or the external pose's); a mission's coordinates are a room's. ``rollo fly``
    either anchors the mission at the vehicle (:meth:`anchored`: the vehicle, where it stands
    when the pre-flight runs, *is* the mission's start pose) or takes the local frame as it is
    (:meth:`identity`). Every value that crosses between rollo and the autopilot goes through
    these methods, in both directions: telemetry in (:meth:`point_to_mission`,
    :meth:`vector_to_mission`, :meth:`quat_to_mission`), set-points out (:meth:`point_to_local`,
    :meth:`quat_to_local`, :meth:`yaw_to_local`). Body-frame quantities (rates, the lidar, the
    height sensors) do not change.

    Attributes:
        mode: ``here`` (anchored) or ``as-is``.
        yaw_offset_rad: the mission's heading minus the local one.
        translation_m: the local origin in the mission frame (3,).
    """

    mode: str
    yaw_offset_rad: float
    translation_m: tuple[float, float, float]

    @classmethod
    def identity(cls) -> MissionFrame:
        """``as-is``: the mission frame is the autopilot's local frame."""
        return cls("as-is", 0.0, (0.0, 0.0, 0.0))

    @classmethod
    def anchored(
        cls,
        p_local_m: ArrayLike,
        yaw_local_rad: float,
        p_mission_m: ArrayLike,
        yaw_mission_rad: float,
    ) -> MissionFrame:
        """``here``: the frame in which the vehicle at ``p_local_m``, heading ``yaw_local_rad``,
        is at ``p_mission_m`` heading ``yaw_mission_rad`` (position and heading both anchor)."""
        psi = wrap_pi(yaw_mission_rad - yaw_local_rad)
        rotated = _rot_z(psi) @ np.asarray(p_local_m, dtype=float)
        t = np.asarray(p_mission_m, dtype=float) - rotated
        return cls("here", psi, (float(t[0]), float(t[1]), float(t[2])))

    def point_to_mission(self, p_local_m: ArrayLike) -> Vec:
        """A local position (3,) or (N, 3) in the mission frame."""
        p = np.asarray(p_local_m, dtype=float)
        out: Vec = p @ _rot_z(self.yaw_offset_rad).T + np.asarray(self.translation_m, dtype=float)
        return out

    def point_to_local(self, p_mission_m: ArrayLike) -> Vec:
        """A mission position in the local frame (the inverse of :meth:`point_to_mission`)."""
        p = np.asarray(p_mission_m, dtype=float) - np.asarray(self.translation_m, dtype=float)
        out: Vec = p @ _rot_z(-self.yaw_offset_rad).T
        return out

    def vector_to_mission(self, v_local: ArrayLike) -> Vec:
        """A local world vector (velocity) in the mission frame: rotated only."""
        return np.asarray(
            np.asarray(v_local, dtype=float) @ _rot_z(self.yaw_offset_rad).T, dtype=np.float64
        )

    def vector_to_local(self, v_mission: ArrayLike) -> Vec:
        """A mission world vector in the local frame: rotated only."""
        return np.asarray(
            np.asarray(v_mission, dtype=float) @ _rot_z(-self.yaw_offset_rad).T, dtype=np.float64
        )

    def quat_to_mission(self, q_local_xyzw: ArrayLike) -> Vec:
        """An attitude (body in the local world, scalar last) in the mission world."""
        return _unit(quat_multiply_xyzw(_q_z(self.yaw_offset_rad), q_local_xyzw))

    def quat_to_local(self, q_mission_xyzw: ArrayLike) -> Vec:
        """An attitude in the mission world, in the local world."""
        return _unit(quat_multiply_xyzw(_q_z(-self.yaw_offset_rad), q_mission_xyzw))

    def yaw_to_local(self, yaw_mission_rad: float) -> float:
        """A mission heading as a local one (wrapped to [-π, π))."""
        return wrap_pi(yaw_mission_rad - self.yaw_offset_rad)

    def bounds_to_local_corners(self, bounds_m: tuple[Sequence[float], Sequence[float]]) -> Vec:
        """The eight corners of mission bounds (the geofence) in the local frame, (8, 3)."""
        lo, hi = (np.asarray(b, dtype=float) for b in bounds_m)
        corners = np.array(
            [[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])]
        )
        return self.point_to_local(corners)

    def to_dict(self) -> dict[str, object]:
        """Plain data for the log and ``--json``."""
        return {
            "mode": self.mode,
            "yaw_offset_deg": math.degrees(self.yaw_offset_rad),
            "translation_m": list(self.translation_m),
        }

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> MissionFrame:
        """Read :meth:`to_dict`'s output back (from the log's ``/rollo/frame``)."""
        t = [float(v) for v in data["translation_m"]]
        return cls(
            str(data["mode"]), math.radians(float(data["yaw_offset_deg"])), (t[0], t[1], t[2])
        )


def _rot_z(psi: float) -> Vec:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _q_z(psi: float) -> Vec:
    return np.array([0.0, 0.0, math.sin(psi / 2.0), math.cos(psi / 2.0)])


def _unit(q: Vec) -> Vec:
    q = q / np.linalg.norm(q)
    out: Vec = -q if q[3] < 0 else q
    return out
