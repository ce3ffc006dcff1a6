"""Pure conversions between rollo's values (ENU/FLU) and MAVLink's fields (NED/FRD).

Every frame change goes through :mod:`rollocli.geometry.frames`; this module only picks the
fields, units and sentinels. No pymavlink here, so the conversions are tested on plain numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rollocli.geometry.angles import wrap_pi
from rollocli.geometry.frames import (
    enu_to_ned,
    flu_to_frd,
    frd_to_flu,
    ned_to_enu,
    quat_enu_flu_to_ned_frd_wxyz,
    quat_ned_frd_wxyz_to_enu_flu,
    quat_rotate_xyzw,
)
from rollocli.link.protocol import ATTITUDE_TARGET_IGNORE_BODY_RATES, Autopilot
from rollocli.mavlink.fields import euler_ned_frd_from_enu_flu, quat_ned_frd_wxyz_from_euler
from rollocli.mavlink.vocabulary import dialect
from rollocli.vehicle import AttitudeTarget, BatteryReading, RangeReading, StateEstimate

#: The "unknown" sentinel of MAVLink's uint16 fields (voltages, distances).
UINT16_MAX = 65535

__all__ = [
    "UINT16_MAX",
    "AttitudeFields",
    "attitude_fields",
    "battery_from_battery_status",
    "battery_from_sys_status",
    "estimate_from_ned",
    "euler_ned_frd_from_enu_flu",
    "quat_ned_frd_wxyz_from_euler",
    "range_from_distance_sensor",
    "ring_from_obstacle_distance",
    "yaw_enu_to_ned",
    "yaw_ned_to_enu",
]

Vec = NDArray[np.float64]


@dataclass(frozen=True)
class AttitudeFields:
    """The fields of one SET_ATTITUDE_TARGET (q is FRD in NED, w, x, y, z)."""

    q_wxyz: tuple[float, float, float, float]
    body_rates_frd_rad_s: tuple[float, float, float]
    thrust: float
    type_mask: int


def attitude_fields(target: AttitudeTarget, autopilot: Autopilot) -> AttitudeFields:
    """Turn the controller's set-point into SET_ATTITUDE_TARGET fields.

    Thrust is the throttle unchanged (clipped to 0..1): on PX4 offboard it is the normalised
    collective thrust; on ArduPilot GUIDED it is throttle only with GUID_OPTIONS bit 3 set (else a
    climb rate, ArduCopter ``GCS_Mavlink.cpp`` ``handle_message_set_attitude_target``), which the
    pre-flight check requires. Body rates are ignored unless a yaw-rate feed-forward is given:
    PX4 (``src/modules/mavlink/mavlink_receiver.cpp``) then takes ``body_yaw_rate`` as the yaw
    set-point's move rate with roll/pitch rates ignored; ArduCopter accepts body rates only all
    three or none (a mix makes it hold position), so there roll and pitch rates are sent as 0.

    The ENU yaw rate (counter-clockwise positive) becomes the FRD body z rate (clockwise seen
    from above positive), its negative, as for a level vehicle.
    """
    q = quat_enu_flu_to_ned_frd_wxyz(np.asarray(target.q_wb_xyzw, dtype=float))
    q_wxyz = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
    thrust = float(min(1.0, max(0.0, target.throttle)))
    if target.yaw_rate_rad_s is None:
        return AttitudeFields(q_wxyz, (0.0, 0.0, 0.0), thrust, ATTITUDE_TARGET_IGNORE_BODY_RATES)
    rate_frd = flu_to_frd(np.array([0.0, 0.0, float(target.yaw_rate_rad_s)]))
    rates = (0.0, 0.0, float(rate_frd[2]))
    if autopilot is Autopilot.PX4:
        mask = (
            dialect.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
            | dialect.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
        )
    else:
        mask = 0
    return AttitudeFields(q_wxyz, rates, thrust, mask)


def yaw_enu_to_ned(yaw_enu_rad: float) -> float:
    """Heading ENU (0 east, counter-clockwise) → NED (0 north, clockwise), wrapped to [-π, π)."""
    return wrap_pi(math.pi / 2.0 - yaw_enu_rad)


def yaw_ned_to_enu(yaw_ned_rad: float) -> float:
    """Heading NED → ENU (the map is its own inverse)."""
    return wrap_pi(math.pi / 2.0 - yaw_ned_rad)


def estimate_from_ned(
    t_s: float,
    p_ned_m: Sequence[float],
    v_ned_m_s: Sequence[float],
    q_ned_frd_wxyz: Sequence[float] | Vec,
    w_frd_rad_s: Sequence[float],
    *,
    valid: bool,
    velocity_in_body: bool = False,
) -> StateEstimate:
    """Build a :class:`StateEstimate` (ENU/FLU) from LOCAL_POSITION_NED/ODOMETRY-style fields.

    Args:
        velocity_in_body: the velocity is in the body FRD frame (ODOMETRY with
            child_frame_id MAV_FRAME_BODY_FRD), not the world NED frame.
    """
    q_xyzw = quat_ned_frd_wxyz_to_enu_flu(np.asarray(q_ned_frd_wxyz, dtype=float))
    if velocity_in_body:
        v_world = quat_rotate_xyzw(q_xyzw, frd_to_flu(np.asarray(v_ned_m_s, dtype=float)))
    else:
        v_world = ned_to_enu(np.asarray(v_ned_m_s, dtype=float))
    return StateEstimate(
        t_s=t_s,
        p_world_m=ned_to_enu(np.asarray(p_ned_m, dtype=float)),
        v_world_m_s=np.asarray(v_world, dtype=float),
        q_wb_xyzw=q_xyzw,
        w_body_rad_s=frd_to_flu(np.asarray(w_frd_rad_s, dtype=float)),
        valid=valid,
    )


def position_ned(p_world_m: Sequence[float] | Vec) -> tuple[float, float, float]:
    """An ENU world position as NED x, y, z for SET_POSITION_TARGET_LOCAL_NED."""
    p = enu_to_ned(np.asarray(p_world_m, dtype=float))
    return float(p[0]), float(p[1]), float(p[2])


def battery_from_battery_status(
    t_s: float,
    voltages_mv: Sequence[int],
    current_ca: int,
    remaining_pct: int,
    voltages_ext_mv: Sequence[int] = (),
) -> BatteryReading | None:
    """Decode BATTERY_STATUS: cell voltages in mV (UINT16_MAX unknown; 0 in extension cells
    means unused), current in cA (-1 unknown), remaining in % (-1 unknown).

    The pack voltage is the sum of the known cells (PX4 puts the whole pack voltage in cell 0
    when it does not know the cell count). Returns None when no voltage is known.
    """
    cells = [v for v in voltages_mv if v != UINT16_MAX]
    cells += [v for v in voltages_ext_mv if v not in (0, UINT16_MAX)]
    if not cells:
        return None
    return BatteryReading(
        t_s=t_s,
        voltage_v=sum(cells) / 1000.0,
        current_a=None if current_ca < 0 else current_ca / 100.0,
        remaining=None if remaining_pct < 0 else remaining_pct / 100.0,
    )


def battery_from_sys_status(
    t_s: float, voltage_mv: int, current_ca: int, remaining_pct: int
) -> BatteryReading | None:
    """Decode SYS_STATUS's battery fields (UINT16_MAX voltage unknown, -1 current or % unknown)."""
    if voltage_mv == UINT16_MAX:
        return None
    return BatteryReading(
        t_s=t_s,
        voltage_v=voltage_mv / 1000.0,
        current_a=None if current_ca < 0 else current_ca / 100.0,
        remaining=None if remaining_pct < 0 else remaining_pct / 100.0,
    )


def range_from_distance_sensor(
    t_s: float, current_cm: int, min_cm: int, max_cm: int
) -> RangeReading:
    """Decode DISTANCE_SENSOR: a reading outside [min, max] is "no return" (None)."""
    if current_cm == UINT16_MAX or current_cm < min_cm or current_cm > max_cm:
        return RangeReading(t_s=t_s, range_m=None)
    return RangeReading(t_s=t_s, range_m=current_cm / 100.0)


def ring_from_obstacle_distance(
    distances_cm: Sequence[int],
    increment_deg: float,
    angle_offset_deg: float,
    min_cm: int,
    max_cm: int,
    frame: int,
    yaw_ned_rad: float = 0.0,
) -> Vec:
    """Turn OBSTACLE_DISTANCE into body-frame (FLU) points of a horizontal ring, shape (N, 3).

    Sector i is at ``angle_offset + i·increment`` degrees, clockwise from forward in
    MAV_FRAME_BODY_FRD, or clockwise from north in MAV_FRAME_GLOBAL (0, the message's default)
    and MAV_FRAME_LOCAL_NED, which are rotated into the body by the vehicle's NED heading
    (``common.xml`` OBSTACLE_DISTANCE.frame). UINT16_MAX means unknown and ``max + 1`` nothing
    in range; both, and readings below ``min``, give no point.
    """
    d = np.asarray(distances_cm, dtype=float)
    ok = (d >= min_cm) & (d <= max_cm) & (d != UINT16_MAX)
    angle = np.radians(angle_offset_deg + increment_deg * np.arange(d.size))
    if frame != dialect.MAV_FRAME_BODY_FRD:
        angle = angle - yaw_ned_rad
    r = d[ok] / 100.0
    a = angle[ok]
    frd = np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(r)], axis=-1)
    return frd_to_flu(frd).reshape(-1, 3)
