"""The landing's descent rule: fast high up, the profile's touch-down rate at the wheels."""

from __future__ import annotations

import math

import pytest

from rollocli.config import load_profile
from rollocli.control import ModeManager
from rollocli.power.landing import (
    DESCENT_BRAKING_M_S2,
    DESCENT_LAG_S,
    landing_descent_rate_m_s,
    landing_descent_s,
)
from rollocli.vehicle import Mode
from tests.control.control_support import state

PROFILE = load_profile()
TOUCHDOWN = PROFILE.controller.mode.landing_descent_rate_m_s
TOP = PROFILE.controller.flying.max_velocity_z_m_s


def test_touches_down_at_the_profile_rate_and_sinks_at_the_cascade_cap_high_up() -> None:
    assert landing_descent_rate_m_s(PROFILE, 0.0) == pytest.approx(TOUCHDOWN)
    assert landing_descent_rate_m_s(PROFILE, 0.05) == pytest.approx(TOUCHDOWN)
    assert landing_descent_rate_m_s(PROFILE, 2.0) == pytest.approx(TOP)
    # Unknown height: the safe touch-down rate.
    assert landing_descent_rate_m_s(PROFILE, None) == pytest.approx(TOUCHDOWN)
    assert landing_descent_rate_m_s(PROFILE, math.nan) == pytest.approx(TOUCHDOWN)


def test_the_rate_can_brake_to_the_touch_down_rate_within_the_height_left() -> None:
    # v² − v_td² ≤ 2 a (h − v_max τ): from every height the braking at DESCENT_BRAKING_M_S2 begun
    # DESCENT_LAG_S early reaches the touch-down rate by the surface; and it is monotonic.
    previous = 0.0
    for k in range(200):
        h = k * 0.01
        v = landing_descent_rate_m_s(PROFILE, h)
        room = max(h - TOP * DESCENT_LAG_S, 0.0)
        assert v * v - TOUCHDOWN**2 <= 2.0 * DESCENT_BRAKING_M_S2 * room + 1e-9
        assert v >= previous - 1e-12
        previous = v


def test_a_landing_from_half_a_metre_is_quicker_than_at_the_touch_down_rate() -> None:
    # The old rule sank the whole way at the touch-down rate: 0.55 m / 0.5 m/s = 1.1 s.
    quick = landing_descent_s(PROFILE, 0.55)
    assert quick < 0.8 * 0.55 / TOUCHDOWN
    assert quick > 0.55 / TOP  # never faster than the cascade's cap
    assert landing_descent_s(PROFILE, 0.0) == pytest.approx(0.0)


def test_the_mode_manager_sinks_by_the_rule_of_the_down_clearance() -> None:
    mm = ModeManager(PROFILE)
    mm.request_takeoff()
    mm.update(0.0, None, state(), 0.2)
    mm.update(0.02, None, state((0.0, 0.0, 1.0)), 1.0)
    mm.request_landing()
    mm.update(0.04, None, state((0.0, 0.0, 1.0)), 1.0)
    assert mm.mode is Mode.LANDING
    radius = PROFILE.wheels.radius_m
    high = mm.transition_setpoint(0.06, state((0.0, 0.0, 1.0)), radius + 0.8)
    low = mm.transition_setpoint(0.06, state((0.0, 0.0, 0.25)), radius + 0.02)
    blind = mm.transition_setpoint(0.06, state((0.0, 0.0, 1.0)), None)
    assert high is not None
    assert low is not None
    assert blind is not None
    assert high.v_world_m_s[2] == pytest.approx(-TOP)
    assert low.v_world_m_s[2] == pytest.approx(-TOUCHDOWN)
    assert blind.v_world_m_s[2] == pytest.approx(-TOUCHDOWN)
