"""A rolling stretch that ends in a take-off: no stop before it, no turn on the spot at its end."""

from __future__ import annotations

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.planning.speed import SpeedLimits, rolling_speed_plan

PROFILE = load_profile()
LIMITS = SpeedLimits.from_profile(PROFILE)


def _l_shape(last_m: float) -> np.ndarray:
    """3 m east, then a right angle and ``last_m`` north, nodes 0.2 m apart."""
    east = np.stack([np.arange(0.0, 3.0 + 1e-9, 0.2), np.zeros(16)], axis=1)
    n = round(last_m / 0.2)
    north = np.stack([np.full(n, 3.0), np.arange(1, n + 1) * 0.2], axis=1)
    return np.vstack([east, north])


def test_a_stretch_into_a_take_off_does_not_brake_to_rest() -> None:
    line = np.stack([np.arange(0.0, 4.0 + 1e-9, 0.2), np.zeros(21)], axis=1)
    stop = rolling_speed_plan(line, PROFILE, LIMITS, thrust_mode="adaptive")
    go = rolling_speed_plan(line, PROFILE, LIMITS, thrust_mode="adaptive", end_speed_m_s=np.inf)
    # Braking from 0.6 m/s at 0.4 m/s² takes 1.5 s over 0.45 m, which the stop spends.
    assert stop.time_s - go.time_s == pytest.approx(0.5 * 0.6 / 0.4, abs=0.05)
    assert go.energy_j < stop.energy_j


def test_the_last_corner_before_a_take_off_is_no_turn_on_the_spot() -> None:
    path = _l_shape(0.4)  # too short an outgoing leg for a 0.36 m arc
    stop = rolling_speed_plan(path, PROFILE, LIMITS, thrust_mode="adaptive", chord=1)
    go = rolling_speed_plan(
        path, PROFILE, LIMITS, thrust_mode="adaptive", chord=1, end_speed_m_s=np.inf
    )
    assert bool(stop.spot_turn[-1])
    assert not bool(go.spot_turn[-1])
    assert go.spot_energy_j == 0.0


def test_a_roof_over_the_way_does_not_narrow_the_corridor() -> None:
    # low_tunnel: a roof 0.4 m above the axle over 1.2 m between walls. The corridor rule keeps
    # the cross-track error, which is sideways, inside the spare width: it reads the room beside
    # the vehicle (0.55 m to the walls), not the 3-D distance to the roof (0.35 m), which made the
    # whole 6 m stretch a 0.11 m/s crawl (57 s for the mission on seed 2 instead of 18 s).
    from rollocli.autonomy.estimate import estimate_mission  # noqa: PLC0415 (the whole planner)
    from rollocli.config import load_mission  # noqa: PLC0415

    estimate = estimate_mission(load_mission("low_tunnel"), PROFILE)
    tunnel = max(estimate.rolling, key=lambda r: r.length_m)
    assert tunnel.length_m > 5.0
    assert float(tunnel.segment_speed_m_s.min()) > 0.5


def test_a_stretch_begun_facing_away_starts_with_a_turn_on_the_spot() -> None:
    from rollocli.power.turns import best_spot_turn  # noqa: PLC0415

    line = np.stack([np.arange(0.0, 4.0 + 1e-9, 0.2), np.zeros(21)], axis=1)
    ahead = rolling_speed_plan(line, PROFILE, LIMITS, thrust_mode="adaptive", start_heading_rad=0.1)
    away = rolling_speed_plan(
        line, PROFILE, LIMITS, thrust_mode="adaptive", start_heading_rad=np.pi
    )
    assert ahead.start_turn_rad == 0.0  # 6° off: below a corner, rolled out
    turn = best_spot_turn(PROFILE, np.pi)
    assert away.start_turn_rad == pytest.approx(np.pi)
    assert away.energy_j - ahead.energy_j == pytest.approx(turn.energy_j)
    assert away.time_s - ahead.time_s == pytest.approx(turn.time_s)
