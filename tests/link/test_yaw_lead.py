"""PX4 in flight: the heading sent leads the vehicle's by at most 20°, thrust axis kept."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.geometry import quat_from_euler_xyzw, quat_rotate_xyzw, yaw_from_quat_xyzw
from rollocli.link.yaw_lead import PX4_FLYING_YAW_LEAD_RAD, limit_yaw_lead
from rollocli.vehicle import AttitudeTarget, ControlProfile


def _target(roll: float, pitch: float, yaw: float, profile: ControlProfile) -> AttitudeTarget:
    q = quat_from_euler_xyzw(roll, pitch, yaw)
    return AttitudeTarget(0.0, (q[0], q[1], q[2], q[3]), 0.7, None, profile)


def _axis(q: tuple[float, float, float, float]) -> np.ndarray:
    return np.asarray(quat_rotate_xyzw(q, [0.0, 0.0, 1.0]))


def test_a_flying_heading_160_degrees_away_is_sent_20_degrees_ahead() -> None:
    now = quat_from_euler_xyzw(0.0, 0.0, math.radians(-68.0))
    for sign in (1.0, -1.0):
        wanted = math.radians(-68.0 + sign * 160.0)
        target = _target(0.05, 0.1, wanted, ControlProfile.FLYING)
        sent = limit_yaw_lead(target, now)
        assert yaw_from_quat_xyzw(sent.q_wb_xyzw) == pytest.approx(
            math.radians(-68.0) + sign * PX4_FLYING_YAW_LEAD_RAD, abs=1e-6
        )
        # The tilt (where the thrust points) is what the controller asked for.
        assert np.allclose(_axis(sent.q_wb_xyzw), _axis(target.q_wb_xyzw), atol=1e-9)
        assert sent.throttle == target.throttle


def test_small_leads_and_rolling_targets_are_sent_unchanged() -> None:
    now = quat_from_euler_xyzw(0.0, 0.0, 0.3)
    near = _target(0.0, 0.1, 0.3 + math.radians(19.0), ControlProfile.FLYING)
    assert limit_yaw_lead(near, now) is near
    # On the ground a turn on the spot needs every bit of PX4's yaw torque: never limited.
    spot = _target(0.0, 0.05, 0.3 + math.radians(150.0), ControlProfile.ROLLING)
    assert limit_yaw_lead(spot, now) is spot
