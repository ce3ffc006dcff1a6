"""What rollo sends PX4 (link/px4_targets.py): rolling pitch about the axle, flying heading lead."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.geometry import quat_from_euler_xyzw, quat_rotate_xyzw, yaw_from_quat_xyzw
from rollocli.link.px4_targets import PX4_FLYING_YAW_LEAD_RAD, limit_yaw_lead, px4_target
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


def _pitch_about(q: tuple[float, float, float, float], heading_rad: float) -> float:
    """The thrust axis's tilt forwards (nose down positive) about the axle of ``heading_rad``."""
    z = _axis(q)
    forward = np.array([math.cos(heading_rad), math.sin(heading_rad), 0.0])
    return math.atan2(float(z @ forward), float(z[2]))


@pytest.mark.parametrize("heading_error_deg", [60.0, -100.0, 225.0])
def test_a_rolling_pitch_is_sent_about_the_vehicles_own_axle(heading_error_deg: float) -> None:
    """rollo's rolling law asks θ^d about the axle; PX4 tilts the thrust towards the target's
    heading. Sent as is, a braking pitch 60° off the nose would be halved, and 225° off it
    would push the other way; sent about the current axle it is what the law asked."""
    yaw_now = math.radians(-100.0)
    now = quat_from_euler_xyzw(0.0, 0.02, yaw_now)
    pitch = math.radians(-14.6)
    target = _target(0.0, pitch, yaw_now + math.radians(heading_error_deg), ControlProfile.ROLLING)
    raw = _pitch_about(target.q_wb_xyzw, yaw_now)
    assert abs(raw - pitch) > math.radians(5.0)  # as PX4 would read the target sent unchanged
    sent = px4_target(target, now)
    assert _pitch_about(sent.q_wb_xyzw, yaw_now) == pytest.approx(pitch, abs=1e-9)
    # No roll of the thrust axis (the wheels hold it), and the heading still asked.
    assert float(_axis(sent.q_wb_xyzw) @ [-math.sin(yaw_now), math.cos(yaw_now), 0.0]) == (
        pytest.approx(0.0, abs=1e-9)
    )
    wanted = yaw_now + math.radians(heading_error_deg)
    assert abs(math.remainder(yaw_from_quat_xyzw(sent.q_wb_xyzw) - wanted, math.tau)) < 1e-5
    assert sent.throttle == target.throttle


def test_flying_targets_keep_their_tilt_and_rolling_ones_their_heading() -> None:
    now = quat_from_euler_xyzw(0.0, 0.0, 0.0)
    fly = _target(0.1, 0.2, 0.1, ControlProfile.FLYING)
    assert px4_target(fly, now) is fly  # 6° of lead: nothing to limit
    roll = _target(0.0, 0.1, 0.0, ControlProfile.ROLLING)
    assert px4_target(roll, now) is roll  # heading on the nose: nothing to turn
