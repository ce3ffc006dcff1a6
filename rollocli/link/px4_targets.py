"""What rollo's attitude targets mean to PX4's attitude loop, and how they are sent so that it
does what the simulation's emulated autopilot does (rollo → PX4 only; ArduPilot's are unchanged).

PX4's ``AttitudeControl`` (``src/modules/mc_att_control/AttitudeControl/AttitudeControl.cpp``)
reads a target as a *thrust axis* first (the "reduced attitude" from the vehicle's body z to the
target's) and a heading second, blended in by ``MC_YAW_WEIGHT``. rollo's targets are Z-Y-X Euler
(roll 0, pitch θ^d, heading ψ^d), and the two readings part whenever the heading is far off.

**Rolling** (:func:`rolling_tilt_about_axle`). rollo's rolling law means "pitch θ^d about the
axle, turn to ψ^d" (the paper's pitch PID about the axle, as the simulation emulates it). PX4
tilts the thrust towards ψ^d instead: with the heading error e the braking or driving pitch
becomes θ^d cos e about the axle and a roll θ^d sin e that the wheels hold; past 90° it pushes
the wrong way. Seen on PX4 main SITL: in a turn on the spot whose heading set-point was 225° off
the nose, 5° of forward pitch asked was held at −1.5° for 3 s (PX4's pitch-rate set-point ≈ 0:
no error in its reading) and the vehicle rolled 3 m backwards at up to 0.9 m/s to the corridor's
end; and the late braking before corners noted in the previous session (pitch −7° reached of
−14.6° asked, the stop in 2.5 s against the simulation's 1.0 s, a 0.2 m overshoot into the
wall) is what a heading error of about 60° does to a braking pitch. So the rolling target is
sent with its thrust axis pitched θ^d about the vehicle's *current* axle and its heading still
ψ^d (turned about the tilted body z, which keeps that axis): PX4 then pitches as the law asks
and turns as it asks.

**Flying** (:func:`limit_yaw_lead`). Measured on PX4 main SITL with rollo's plant as its physics
(``bench/firmware_in_loop.py``): PX4's attitude loop turns a heading error into a yaw-rate
set-point, ``MC_YAW_P`` (2.8) × error, up to ``MC_YAWRATE_MAX`` (200°/s), and its mixer
(``ControlAllocationSequentialDesaturation::mixYaw``: "reduce thrust only") lets a saturating yaw
torque take collective thrust. The test course's second hop takes off heading 110–160° away from
the way it flies, so PX4's yaw-rate set-point sat at 200°/s, the motors' mean fell to 0.67–0.71
while 0.83 was asked, and the vehicle sank from 0.70 m to 0.34 m onto the obstacle it was
hopping, caught a wheel on its edge and rolled over (2 runs of 2). The simulation's emulated
autopilot keeps the collective and gives up yaw first, so there the hop clears.

Capping PX4's ``MC_YAWRATE_MAX`` (60°/s: no thrust lost, the hop clears) also slows every turn on
the spot and every arc on the ground, where at rolling thrust (0.1–0.2) the yaw is torque-bound and
needs the large rate error to get PX4's full yaw torque: rolling took 71 s and 108 s against the
simulation's 37 s. So rollo limits the heading it *sends* while flying instead: a lead of
:data:`PX4_FLYING_YAW_LEAD_RAD` makes PX4's yaw-rate set-point at most 2.8 × 0.35 rad ≈ 56°/s. The
target keeps its thrust axis exactly (the heading turns about the target's own body z), so the
flying controller's tilt, and with it the flight path, is what rollo asked.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.geometry.angles import d_s1
from rollocli.geometry.frames import (
    euler_from_quat_xyzw,
    quat_from_euler_xyzw,
    quat_multiply_xyzw,
    yaw_from_quat_xyzw,
)
from rollocli.vehicle import AttitudeTarget, ControlProfile

__all__ = ["PX4_FLYING_YAW_LEAD_RAD", "limit_yaw_lead", "px4_target", "rolling_tilt_about_axle"]

#: In flight, PX4 is asked for a heading at most this far from the vehicle's.
PX4_FLYING_YAW_LEAD_RAD = math.radians(20.0)


def px4_target(target: AttitudeTarget, q_now_xyzw: ArrayLike) -> AttitudeTarget:
    """The target as PX4 must get it (module docstring): rolling, its pitch about the current
    axle; flying, its heading at most :data:`PX4_FLYING_YAW_LEAD_RAD` ahead."""
    if target.profile is ControlProfile.ROLLING:
        return rolling_tilt_about_axle(target, q_now_xyzw)
    return limit_yaw_lead(target, q_now_xyzw)


def _turned_to(q_axis: NDArray[np.float64], heading_rad: float) -> NDArray[np.float64]:
    """``q_axis`` turned about its own body z (its thrust axis kept) to the heading given."""
    q = q_axis
    turn = 0.0
    for _ in range(4):  # about the tilted body z the heading turns by ≈ the angle: converge
        turn += d_s1(heading_rad, yaw_from_quat_xyzw(q))
        q = quat_multiply_xyzw(q_axis, [0.0, 0.0, math.sin(turn / 2.0), math.cos(turn / 2.0)])
    return np.asarray(q / float(np.linalg.norm(q)), dtype=float)


def _with_q(target: AttitudeTarget, q: NDArray[np.float64]) -> AttitudeTarget:
    return dataclasses.replace(
        target, q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3]))
    )


def rolling_tilt_about_axle(target: AttitudeTarget, q_now_xyzw: ArrayLike) -> AttitudeTarget:
    """A rolling ``target`` with its thrust axis pitched θ^d about the vehicle's current axle
    and its heading ψ^d (module docstring); other targets unchanged."""
    if target.profile is not ControlProfile.ROLLING:
        return target
    roll_d, pitch_d, yaw_d = euler_from_quat_xyzw(target.q_wb_xyzw)
    yaw_now = yaw_from_quat_xyzw(q_now_xyzw)
    if abs(d_s1(yaw_d, yaw_now)) < 1e-9:
        return target
    return _with_q(target, _turned_to(quat_from_euler_xyzw(roll_d, pitch_d, yaw_now), yaw_d))


def limit_yaw_lead(
    target: AttitudeTarget, q_now_xyzw: ArrayLike, lead_rad: float = PX4_FLYING_YAW_LEAD_RAD
) -> AttitudeTarget:
    """``target`` with its heading at most ``lead_rad`` from the vehicle's, thrust axis kept.

    Only flying targets are changed (module docstring). Both quaternions are in the same frame
    (ENU/FLU, the link's local one or the mission's).
    """
    if target.profile is not ControlProfile.FLYING:
        return target
    yaw_now = yaw_from_quat_xyzw(q_now_xyzw)
    error = d_s1(yaw_from_quat_xyzw(target.q_wb_xyzw), yaw_now)
    if abs(error) <= lead_rad:
        return target
    wanted = yaw_now + math.copysign(lead_rad, error)
    return _with_q(target, _turned_to(np.asarray(target.q_wb_xyzw, dtype=float), wanted))
