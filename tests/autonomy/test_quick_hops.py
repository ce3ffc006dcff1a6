"""A hop costs its time at hover power: the flight ramps, cruises fast and brakes, and lands from
its level (issue 13 item 4). Closed loop on the plant (bundled hop_obstacle mission)."""

from __future__ import annotations

import math

import pytest

from rollocli.autonomy.estimate import _trapezoid_s
from rollocli.autonomy.pipeline import flight_cruise_m_s
from rollocli.config import load_mission, load_profile
from rollocli.planning.speed import HOP_ACCEL_M_S2

PROFILE = load_profile()


def test_the_trapezoid_is_the_triangle_when_the_hop_is_too_short_to_cruise() -> None:
    # 1.2 m at 1.5 m/s²: the peak √(a L) = 1.34 m/s is below a 2 m/s cruise: 2 √(L / a).
    assert _trapezoid_s(1.2, 2.0, 1.5) == pytest.approx(2.0 * math.sqrt(1.2 / 1.5))
    # Long enough to cruise: L / v + v / a.
    assert _trapezoid_s(4.0, 1.0, 1.5) == pytest.approx(4.0 + 1.0 / 1.5)
    assert _trapezoid_s(0.0, 1.0, 1.5) == 0.0


def test_hybrid_hops_cruise_at_the_fastest_speed_their_limits_allow() -> None:
    hybrid = load_mission("hop_obstacle")
    fly_only = load_mission("hop_obstacle", mobility="fly-only")
    cruise = flight_cruise_m_s(hybrid, PROFILE)
    assert cruise == pytest.approx(min(math.sqrt(HOP_ACCEL_M_S2 * 1.3), 2.0))
    assert cruise > 2.0 * 0.6  # the hops flew at 0.6 m/s
    assert flight_cruise_m_s(fly_only, PROFILE) == pytest.approx(0.3)  # the paper's comparison


def test_a_hop_spends_less_than_it_did_at_0_6_m_s_with_slow_landings() -> None:
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415 (pybullet)

    result = run_mission(PROFILE, load_mission("hop_obstacle"), seed=0)
    assert result.outcome.value == "goal_reached"
    assert result.collisions == 0
    assert result.takeoffs == 1
    airborne = result.per_mode["flying"].energy_j + result.per_mode["transition"].energy_j
    airborne_s = result.per_mode["flying"].time_s + result.per_mode["transition"].time_s
    # Before (0.6 m/s, a linear creep up to the landing spot, the whole descent at 0.5 m/s):
    # 4.15 kJ and 5.2 s airborne on this seed; now 3.24 kJ and 4.2 s.
    assert airborne < 3.7e3
    assert airborne_s < 4.7
