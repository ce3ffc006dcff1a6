"""Rolling speed per stretch: caps, corners, fixed speed, energy against hand sums."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.planning.speed import (
    PAPER_SPEED_M_S,
    SpeedLimits,
    rolling_power_w,
    rolling_speed_plan,
    rolling_stretches,
)
from rollocli.power.turns import best_spot_turn
from rollocli.vehicle import Mode

PROFILE = load_profile()


def _line(length_m: float, step: float = 0.2) -> np.ndarray:
    xs = np.arange(0.0, length_m + 1e-9, step)
    return np.stack([xs, np.zeros_like(xs)], axis=1)


def test_rolling_power_matches_the_plant_bench() -> None:
    # bench/speed_energy.py: fixed 193 W, adaptive 67.4 W at 0.3–0.6 m/s.
    assert rolling_power_w(PROFILE, 0.3, "fixed") == pytest.approx(193.0, rel=0.02)
    assert rolling_power_w(PROFILE, 0.6, "adaptive") == pytest.approx(67.4, rel=0.03)


def test_straight_rolls_at_the_cap_when_j_per_m_falls_with_speed() -> None:
    limits = SpeedLimits.from_profile(PROFILE)
    plan = rolling_speed_plan(_line(10.0), PROFILE, limits, thrust_mode="adaptive")
    assert plan.segment_speed_m_s.max() == pytest.approx(0.6, abs=0.02)
    assert plan.spot_turn.size == 0
    # Time: ramps at 0.4 m/s² from and to rest, cruise between.
    v, a = plan.segment_speed_m_s[0], 0.4
    expected_t = 2 * v / a + (10.0 - v * v / a) / v
    assert plan.time_s == pytest.approx(expected_t, rel=1e-9)
    # Speeding up and braking (2 v / a) at the thrust 0.4 m/s² asks; cruising at the steady one.
    ramps = 2 * v / a
    ramp_w = rolling_power_w(PROFILE, v, "adaptive", accel_m_s2=a)
    cruise_w = rolling_power_w(PROFILE, v, "adaptive")
    assert ramp_w > cruise_w
    straight_j = ramp_w * ramps + cruise_w * (expected_t - ramps)
    # Without a map the corridor's steering allowance is counted; on open floor it is not.
    assert plan.energy_j == pytest.approx(straight_j + limits.steering_w * expected_t)
    line = _line(10.0)
    open_floor = rolling_speed_plan(
        line, PROFILE, limits, clearance_m=[math.inf] * len(line), thrust_mode="adaptive"
    )
    assert open_floor.energy_j == pytest.approx(straight_j)


def test_mission_cap_and_fixed_speed() -> None:
    capped = rolling_speed_plan(
        _line(5.0), PROFILE, SpeedLimits.from_profile(PROFILE, cap_m_s=0.4), thrust_mode="fixed"
    )
    assert capped.segment_speed_m_s.max() <= 0.4 + 1e-9
    paper = rolling_speed_plan(
        _line(5.0), PROFILE, SpeedLimits.from_profile(PROFILE, fixed_m_s=PAPER_SPEED_M_S)
    )
    assert paper.segment_speed_m_s.tolist() == [PAPER_SPEED_M_S]


def test_narrow_corridor_and_short_sight_slow_down() -> None:
    limits = SpeedLimits.from_profile(PROFILE)
    line = _line(4.0)
    narrow = rolling_speed_plan(line, PROFILE, limits, clearance_m=[0.40] * len(line))
    # spare 0.40 + 0.05 − 0.39 = 0.06 m over two RMS of cross-track error per m/s (0.17 s).
    cap = 0.06 / 0.17
    assert narrow.segment_speed_m_s.max() <= cap + 1e-9
    assert narrow.segment_speed_m_s.max() == pytest.approx(cap, abs=0.02)
    short = SpeedLimits(cap_m_s=0.6, sensing_range_m=0.2)
    cap = short.stopping_cap_m_s()
    assert cap * short.reaction_s + cap**2 / (2 * short.braking_m_s2) == pytest.approx(0.2)
    assert rolling_speed_plan(line, PROFILE, short).segment_speed_m_s.max() <= cap + 1e-9


def test_corners_arc_where_legs_allow_and_turn_on_the_spot_where_not() -> None:
    limits = SpeedLimits.from_profile(PROFILE)
    # An L with 3 m legs: a 90° arc of 0.5 m.
    leg = _line(3.0)
    ell = np.vstack([leg, np.stack([np.full(15, 3.0), np.arange(1, 16) * 0.2], axis=1)])
    plan = rolling_speed_plan(ell, PROFILE, limits)
    assert plan.corner_rad.tolist() == pytest.approx([math.pi / 2])
    assert plan.spot_turn.tolist() == [False]
    assert plan.spot_energy_j == 0.0
    # A 180° switchback cannot be an arc: a turn on the spot, priced by the turn model.
    back = np.vstack([leg, np.stack([3.0 - np.arange(1, 16) * 0.2, np.full(15, 0.05)], axis=1)])
    hairpin = rolling_speed_plan(back, PROFILE, limits)
    assert hairpin.spot_turn.tolist() == [True]
    assert hairpin.spot_energy_j == pytest.approx(
        best_spot_turn(PROFILE, float(hairpin.corner_rad[0])).energy_j
    )


def test_stretches_split_at_flight_and_drop_repeats() -> None:
    r, f = Mode.ROLLING, Mode.FLYING
    nodes = [
        (0, 0, 0.2, r),
        (1, 0, 0.2, r),
        (1, 0, 0.2, r),
        (1, 0, 0.8, f),
        (2, 0, 0.2, r),
        (3, 0, 0.2, r),
        (4, 0, 0.8, f),
        (5, 0, 0.2, r),
    ]
    out = rolling_stretches(nodes)
    assert [s.tolist() for s in out] == [[[0, 0], [1, 0]], [[2, 0], [3, 0]]]


def test_empty_and_single_node_stretches() -> None:
    limits = SpeedLimits.from_profile(PROFILE)
    one = rolling_speed_plan(np.zeros((1, 3)), PROFILE, limits)
    assert one.energy_j == 0.0
    assert one.time_s == 0.0
    assert one.node_speed_m_s.tolist() == [0.0]


def test_mission_options_reach_the_pipeline_and_the_plan() -> None:
    import dataclasses  # noqa: PLC0415

    from rollocli.autonomy.estimate import estimate_mission  # noqa: PLC0415
    from rollocli.autonomy.pipeline import rolling_speed_m_s  # noqa: PLC0415
    from rollocli.config import load_mission  # noqa: PLC0415

    mission = load_mission("open_floor")
    assert rolling_speed_m_s(mission, PROFILE) == pytest.approx(0.6, abs=0.02)
    paper = dataclasses.replace(mission, rolling_speed_m_s=PAPER_SPEED_M_S)
    assert rolling_speed_m_s(paper, PROFILE) == PAPER_SPEED_M_S
    capped = dataclasses.replace(mission, max_rolling_speed_m_s=0.45)
    assert rolling_speed_m_s(capped, PROFILE) <= 0.45
    # Slower costs more per metre (the avionics' constant power), and the plan says so.
    fast, slow = estimate_mission(mission, PROFILE), estimate_mission(paper, PROFILE)
    assert slow.energy_j > 1.5 * fast.energy_j
    assert slow.rolling[0].segment_speed_m_s.max() == PAPER_SPEED_M_S


def test_the_follower_is_told_to_slow_into_a_corner_and_speed_up_after() -> None:
    # The L of 3 m legs: the node speeds hold the corner's arc speed around the corner (its arc
    # and a lead before it), ramp at the braking rate outside it, and cruise far from it (flat
    # per segment before: a corner taken at 0.6 m/s stopped at the full rolling thrust).
    limits = SpeedLimits.from_profile(PROFILE)
    leg = _line(3.0)
    ell = np.vstack([leg, np.stack([np.full(15, 3.0), np.arange(1, 16) * 0.2], axis=1)])
    plan = rolling_speed_plan(ell, PROFILE, limits)
    corner = len(leg) - 1
    cap = limits.corner_cap_m_s(limits.arc_radius_m)
    assert plan.node_speed_m_s[corner] == pytest.approx(cap)
    assert cap < 0.5 * plan.segment_speed_m_s.max()
    arc_in = limits.arc_radius_m  # tan(45°) = 1
    lead = arc_in + limits.corner_lead_m
    before = 3.0 - leg[:, 0]  # distance to the corner along the first leg
    held = before <= lead + 1e-9
    assert plan.node_speed_m_s[: len(leg)][held] == pytest.approx(cap)
    ramp = np.sqrt(cap**2 + 2.0 * limits.braking_m_s2 * np.maximum(before - lead, 0.0))
    expected = np.minimum(ramp, plan.segment_speed_m_s[0])
    assert plan.node_speed_m_s[: len(leg)] == pytest.approx(expected)
    assert plan.node_speed_m_s[0] == pytest.approx(plan.segment_speed_m_s[0])
