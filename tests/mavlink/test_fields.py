"""MAVLink's telemetry frames of a state (mavlink/fields.py), against hand-derived values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rollocli.geometry.frames import quat_from_euler_xyzw
from rollocli.mavlink.fields import (
    NedState,
    euler_ned_frd_from_enu_flu,
    quat_ned_frd_wxyz_from_euler,
)
from rollocli.vehicle import StateEstimate


def _state(yaw_enu_rad: float, v_world_m_s: tuple[float, float, float]) -> StateEstimate:
    return StateEstimate(
        t_s=1.0,
        p_world_m=np.array([2.0, 1.0, 3.0]),
        v_world_m_s=np.array(v_world_m_s),
        q_wb_xyzw=quat_from_euler_xyzw(0.0, 0.0, yaw_enu_rad),
        w_body_rad_s=np.array([0.1, 0.2, 0.3]),
        valid=False,
    )


def test_facing_north_climbing_is_ned_yaw_0_forward_and_up() -> None:
    ned = NedState.of(_state(math.pi / 2, (0.0, 0.5, 0.1)))  # ENU: north 0.5 m/s, up 0.1 m/s
    assert_allclose(ned.p_ned_m, (1.0, 2.0, -3.0))
    assert_allclose(ned.v_ned_m_s, (0.5, 0.0, -0.1))
    assert_allclose(ned.euler_ned_frd_rad, (0.0, 0.0, 0.0), atol=1e-12)
    assert_allclose(ned.q_ned_frd_wxyz, (1.0, 0.0, 0.0, 0.0), atol=1e-12)
    assert_allclose(ned.w_frd_rad_s, (0.1, -0.2, -0.3))
    assert_allclose(ned.v_body_frd_m_s, (0.5, 0.0, -0.1), atol=1e-12)  # forward, and up is −z
    assert ned.valid is False


def test_facing_east_moving_north_is_yaw_90_and_to_the_left() -> None:
    ned = NedState.of(_state(0.0, (0.0, 1.0, 0.0)))
    assert ned.euler_ned_frd_rad[2] == pytest.approx(math.pi / 2)
    assert_allclose(ned.v_body_frd_m_s, (0.0, -1.0, 0.0), atol=1e-12)  # FRD y is right
    assert euler_ned_frd_from_enu_flu(_state(0.0, (0, 0, 0)).q_wb_xyzw) == pytest.approx(
        ned.euler_ned_frd_rad
    )


def test_euler_and_quaternion_fields_agree() -> None:
    # ATTITUDE's Euler angles and ATTITUDE_QUATERNION's q are the same attitude.
    q_enu = quat_from_euler_xyzw(0.1, -0.2, 0.7)
    state = StateEstimate(0.0, np.zeros(3), np.zeros(3), q_enu, np.zeros(3))
    ned = NedState.of(state)
    q_from_euler = quat_ned_frd_wxyz_from_euler(*ned.euler_ned_frd_rad)
    assert abs(float(np.dot(q_from_euler, ned.q_ned_frd_wxyz))) == pytest.approx(1.0)
    assert ned.euler_ned_frd_rad[2] == pytest.approx(math.pi / 2 - 0.7)  # heading: NED = 90° − ENU
