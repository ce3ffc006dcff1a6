"""PX4 in flight: the heading rollo asks for leads the vehicle's by at most 20°.

Why (measured on PX4 main SITL with rollo's plant as its physics, ``bench/firmware_in_loop.py``):
PX4's attitude loop turns a heading error into a yaw-rate set-point, ``MC_YAW_P`` (2.8) × error,
up to ``MC_YAWRATE_MAX`` (200°/s), and its mixer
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
flying controller's tilt, and with it the flight path, is what rollo asked. Rolling targets and
ArduPilot's are sent unchanged.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from rollocli.geometry.angles import d_s1
from rollocli.geometry.frames import quat_multiply_xyzw, yaw_from_quat_xyzw
from rollocli.vehicle import AttitudeTarget, ControlProfile

__all__ = ["PX4_FLYING_YAW_LEAD_RAD", "limit_yaw_lead"]

#: In flight, PX4 is asked for a heading at most this far from the vehicle's.
PX4_FLYING_YAW_LEAD_RAD = math.radians(20.0)


def limit_yaw_lead(
    target: AttitudeTarget, q_now_xyzw: ArrayLike, lead_rad: float = PX4_FLYING_YAW_LEAD_RAD
) -> AttitudeTarget:
    """``target`` with its heading at most ``lead_rad`` from the vehicle's, thrust axis kept.

    Only flying targets are changed (module docstring). Both quaternions are in the same frame
    (ENU/FLU, the link's local one or the mission's).
    """
    if target.profile is not ControlProfile.FLYING:
        return target
    q_t = np.asarray(target.q_wb_xyzw, dtype=float)
    yaw_now = yaw_from_quat_xyzw(q_now_xyzw)
    error = d_s1(yaw_from_quat_xyzw(q_t), yaw_now)
    if abs(error) <= lead_rad:
        return target
    wanted = yaw_now + math.copysign(lead_rad, error)
    q = q_t
    turn = 0.0
    for _ in range(3):  # about the tilted body z the heading turns by ≈ the angle: converge
        turn += d_s1(wanted, yaw_from_quat_xyzw(q))
        q = quat_multiply_xyzw(q_t, [0.0, 0.0, math.sin(turn / 2.0), math.cos(turn / 2.0)])
    q = q / float(np.linalg.norm(q))
    return dataclasses.replace(
        target, q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3]))
    )
