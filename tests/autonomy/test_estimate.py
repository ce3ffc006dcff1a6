"""The mission estimate prices what the vehicle does, by the controller's and pipeline's rules.

Hand-derived values: the take-off ramp's duration, a climb in place at the cascade's vertical
speed cap, a level hop's speed trapezoid, the descent's mean thrust from the touch-down's
momentum, the goal tolerance cut; and the controller itself for the steering thrust.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
from numpy.testing import assert_allclose
from numpy.typing import NDArray

from rollocli.autonomy.estimate import (
    TAKEOFF_LAG_S,
    _cut_short,
    _fly,
    _pieces,
    _trapezoid_s,
    descent_power_w,
    estimate_mission,
    steering_thrust_n,
    takeoff_s,
)
from rollocli.autonomy.pipeline import FLIGHT_ACCEL_M_S2, AutonomyOptions
from rollocli.config import load_mission, load_profile
from rollocli.control.rolling import RollingController
from rollocli.control.takeoff import TakeoffShape
from rollocli.planning import HybridPath
from rollocli.power.rotor import electrical_power_w
from rollocli.vehicle import Mode

PROFILE = load_profile()
ROOT = Path(__file__).resolve().parents[2]
OPTIONS = AutonomyOptions()


def test_a_takeoff_lasts_its_ramp_half_its_climb_at_the_rate_and_the_z_loops_lag() -> None:
    mode = PROFILE.controller.mode
    climb = mode.takeoff_clearance_m - PROFILE.wheels.radius_m  # 0.3 m from the wheels
    ramp = TakeoffShape().ramp_s
    t, rate = takeoff_s(PROFILE)
    # The ramp covers rate·T/2 = 0.25 m; the rest at the full rate.
    assert climb > mode.takeoff_climb_rate_m_s * ramp / 2.0
    assert_allclose(t, ramp / 2.0 + climb / mode.takeoff_climb_rate_m_s + TAKEOFF_LAG_S)
    assert_allclose(rate, mode.takeoff_climb_rate_m_s)
    # A clearance reached within the ramp: c = r t² / (2 T).
    low = dataclasses.replace(mode, takeoff_clearance_m=PROFILE.wheels.radius_m + 0.1)
    short = dataclasses.replace(
        PROFILE, controller=dataclasses.replace(PROFILE.controller, mode=low)
    )
    t, rate = takeoff_s(short)
    t_ramp = math.sqrt(2.0 * 0.1 * ramp / mode.takeoff_climb_rate_m_s)
    assert_allclose(t, t_ramp + TAKEOFF_LAG_S)
    assert_allclose(rate, mode.takeoff_climb_rate_m_s * t_ramp / ramp)


def _level(x0: float, x1: float, z: float, step: float = 0.2) -> list[list[float]]:
    n = round((x1 - x0) / step)
    return [[x0 + k * step, 0.0, z] for k in range(n + 1)]


def test_a_level_hop_flies_the_speed_trapezoid_into_its_landing_spot() -> None:
    # 1.2 m level, from rest: shorter than v²/a (1.31 m at 1.4 m/s), so a triangle:
    # 2 √(L / a); the landing is asked for 8 cm short, and braking begins 0.2 s early.
    pts = np.array(_level(0.0, 1.2, 0.75))
    t, end, _, _ = _fly(pts, pts[0], np.zeros(3), 1.4, PROFILE, True, None, OPTIONS)
    triangle = 2.0 * math.sqrt((1.2 - OPTIONS.landing_distance_m) / FLIGHT_ACCEL_M_S2)
    assert_allclose(
        _trapezoid_s(1.2 - OPTIONS.landing_distance_m, 1.4, FLIGHT_ACCEL_M_S2), triangle
    )
    assert triangle - 0.1 <= t <= triangle + 0.4
    assert abs(end[0] - 1.2) < OPTIONS.landing_distance_m + 1e-9
    assert_allclose(end[2], 0.75, atol=1e-9)


def test_a_long_level_flight_cruises_between_its_ramps() -> None:
    # 4 m at a 1.4 m/s cruise: L / v + v / a, to the goal's tolerance (it ends there).
    pts = np.array(_level(0.0, 4.0, 1.0))
    t, end, v, _ = _fly(pts, pts[0], np.zeros(3), 1.4, PROFILE, False, 0.3, OPTIONS)
    assert abs(4.0 - end[0] - 0.3) < 0.15
    expected = _trapezoid_s(3.7, 1.4, FLIGHT_ACCEL_M_S2)
    # Ends within the tolerance still moving (braking from √(2 a 0.3) ≈ 0.95 m/s): a bit early.
    assert expected - 0.6 <= t <= expected + 0.2
    assert 0.5 < float(np.linalg.norm(v)) < 1.4


def test_a_climb_that_turns_level_starts_the_level_flight_from_rest() -> None:
    # Climbing at 1 m/s from the take-off, then 2 m level: the vehicle cannot turn its climb
    # into level speed at once, so the level part ramps from rest and the whole flight lasts at
    # least the same level flight from rest (with the climb's speed carried into the level, the
    # plan flew it 0.2 s quicker than that, and runs spend about 0.8 s more after the climb).
    stack = [[0.0, 0.0, 0.55 + 0.2 * k] for k in range(4)]
    pts = np.array(stack + _level(0.0, 2.0, 1.15)[1:])
    climb = np.array([0.0, 0.0, 1.0])
    t, end, _, _ = _fly(pts, np.array([0.0, 0.0, 0.5]), climb, 1.4, PROFILE, True, None, OPTIONS)
    level = np.array(_level(0.0, 2.0, 1.15))
    from_rest, _, _, _ = _fly(level, level[0], np.zeros(3), 1.4, PROFILE, True, None, OPTIONS)
    assert t >= from_rest + 0.1
    assert_allclose(end[2], 1.15, atol=0.05)


def test_a_climb_in_place_costs_its_height_at_the_cascades_vertical_speed_cap() -> None:
    # A 1 m taller stack straight up, then the same level flight: one more metre at
    # max_velocity_z_m_s (1 m/s; the hop's cruise is faster), i.e. about one more second.
    vz = PROFILE.controller.flying.max_velocity_z_m_s

    def flight(top_m: float) -> float:
        stack = [[0.0, 0.0, 0.55 + 0.2 * k] for k in range(round((top_m - 0.55) / 0.2) + 1)]
        pts = np.array(stack + _level(0.0, 2.0, top_m)[1:])
        start = np.array([0.0, 0.0, 0.5])
        t, end, _, _ = _fly(
            pts, start, np.array([0.0, 0.0, 1.0]), 1.4, PROFILE, True, None, OPTIONS
        )
        assert_allclose(end[2], top_m, atol=0.05)
        return t

    extra = flight(2.15) - flight(1.15)
    assert 0.9 / vz <= extra <= 1.2 / vz
    # The search prices the same metre at 30° primitives at 0.6 m/s: 3.3 s.
    assert extra < 1.0 / (0.6 * math.sin(math.radians(30.0))) / 2.0


def test_a_descent_holds_the_weight_less_the_touchdowns_momentum() -> None:
    hover = electrical_power_w(np.full(4, PROFILE.weight_n / 4.0), None, PROFILE)
    avionics = PROFILE.power.avionics_w
    assert_allclose(descent_power_w(PROFILE, 1e9), hover, rtol=1e-9)
    m, v_td = PROFILE.mass.total_kg, PROFILE.controller.mode.landing_descent_rate_m_s
    for t in (0.5, 0.8, 2.0):
        # Momentum theory: rotor power ∝ thrust^1.5.
        share = (1.0 - m * v_td / (PROFILE.weight_n * t)) ** 1.5
        assert_allclose(descent_power_w(PROFILE, t) - avionics, (hover - avionics) * share)


def test_the_steering_thrust_is_what_the_rolling_law_holds_for_a_small_correction() -> None:
    law = RollingController(PROFILE, thrust_mode="adaptive")
    # Steady rolling (no acceleration, no pitch error), a 10° heading correction.
    held = law.adaptive_thrust_n(0.0, yaw_error_rad=math.radians(10.0))
    assert_allclose(
        max(steering_thrust_n(PROFILE), PROFILE.controller.rolling.thrust.floor_n), held
    )


def test_a_stretch_ends_where_it_first_comes_within_the_tolerance_of_its_end() -> None:
    line = np.array([[0.0, 0.0, 0.2], [3.0, 0.0, 0.2]])
    assert_allclose(_cut_short(line, 0.3)[-1], [2.7, 0.0, 0.2])
    # A loop starting beside its end: cut where it enters the circle for good.
    loop = np.array([[0.1, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 0.0]])
    cut = _cut_short(loop, 0.3)
    assert len(cut) == 5
    assert_allclose(cut[-1], [0.0, 0.3])
    assert len(_cut_short(np.array([[0.0, 0.0], [0.1, 0.0]]), 0.3)) == 1


def _path(nodes: list[tuple[float, float, float, Mode]]) -> HybridPath:
    return HybridPath(nodes, 0.0, 0.0, 0.0, 0, 0.0, 0.0, 0.0, 0.0, 0)


def test_a_rolling_goal_is_passed_through_unless_the_next_leg_takes_off() -> None:
    r, f = Mode.ROLLING, Mode.FLYING
    a = _path([(0, 0, 0.2, r), (1, 0, 0.2, r)])
    b = _path([(1, 0, 0.2, r), (1, 1, 0.2, r)])
    hop = _path(
        [(1, 0, 0.2, r), (1, 0.5, 0.2, r), (1, 0.5, 0.75, f), (1, 1, 0.75, f), (1, 1, 0.2, r)]
    )
    through = _pieces([a, b])
    assert len(through) == 1
    assert through[0].ends_at_goal
    assert through[0].final
    stop = _pieces([a, hop])
    assert [len(p.nodes) for p in stop] == [2, 1, 2, 1]
    assert stop[0].ends_at_goal
    assert not stop[0].final
    assert stop[1].after is not None
    assert stop[2].before == stop[1].nodes[-1]
    assert stop[2].after == stop[3].nodes[0]


def test_the_estimate_of_a_hop_adds_its_flight_to_its_rolling() -> None:
    estimate = estimate_mission(load_mission("hop_obstacle"), PROFILE)
    assert estimate.takeoffs == 1
    rolled = sum(r.energy_j for r in estimate.rolling)
    assert_allclose(estimate.energy_j, rolled + estimate.flight_energy_j)
    # Take-off, the trapezoid over the ≈ 1.2 m hop, descent and hold: 3–5 s in the air.
    assert 3.0 < estimate.flight_time_s < 5.0


def test_a_steering_moment_loads_two_rotors_up_and_two_down() -> None:
    # Rotor power ∝ T^1.5: a yaw moment M at collective T moves ±M/(4 k_m) per rotor, i.e. a
    # share u = M / (k_m T) of each quarter, and costs ((1 + u)^1.5 + (1 − u)^1.5) / 2 times
    # the even load. The steering correction's moment at its own thrust is u = YAW_SHARE.
    from rollocli.planning.speed import rolling_power_w  # noqa: PLC0415
    from rollocli.power.turns import YAW_SHARE  # noqa: PLC0415

    thrust = steering_thrust_n(PROFILE)
    moment = PROFILE.mass.izz_kg_m2 * 0.4
    avionics = PROFILE.power.avionics_w
    even = rolling_power_w(PROFILE, 0.6, least_thrust_n=thrust) - avionics
    loaded = rolling_power_w(PROFILE, 0.6, least_thrust_n=thrust, yaw_moment_n_m=moment) - avionics
    u = moment / (PROFILE.rotors.drag_torque_per_thrust_m * thrust)
    assert_allclose(u, YAW_SHARE)
    assert_allclose(loaded, even * ((1 + u) ** 1.5 + (1 - u) ** 1.5) / 2.0)
    # 5.0 N steering on the bundled vehicle: ≈ 86 W, as runs draw on straights (85-92 W).
    assert 82.0 < loaded + avionics < 90.0


def test_the_least_energy_speed_grid_is_the_power_model_itself() -> None:
    from rollocli.planning.speed import _per_metre_grid, rolling_power_w  # noqa: PLC0415

    grid, per_m = _per_metre_grid(PROFILE, None, 0.6)
    assert not per_m.flags.writeable
    direct = np.array([rolling_power_w(PROFILE, float(v)) / v for v in grid])
    assert np.array_equal(per_m, direct)  # bit-identical: the cache only remembers


def test_the_follower_turns_on_the_spot_only_past_its_arc_limit() -> None:
    # From rest 100° off its first segment: 70° (ArcFollowing.max_error_rad) is rolled as the
    # arc out of the turn, 30° on the spot; 60° off is all arc. A 150° corner with no room for
    # an arc: 80° on the spot. Without spot_arc_rad (the search's price) the whole turn.
    from rollocli.control.setpoint import ArcFollowing  # noqa: PLC0415
    from rollocli.planning.speed import SpeedLimits, rolling_speed_plan  # noqa: PLC0415
    from rollocli.power.turns import best_spot_turn  # noqa: PLC0415

    arc = ArcFollowing().max_error_rad
    assert_allclose(arc, math.radians(70.0))
    whole = SpeedLimits.from_profile(PROFILE)
    limits = dataclasses.replace(whole, spot_arc_rad=arc)
    line = np.array([[0.2 * k, 0.0] for k in range(16)])
    straight = rolling_speed_plan(line, PROFILE, limits)
    for off_deg, spot_deg in ((100.0, 30.0), (60.0, 0.0)):
        plan = rolling_speed_plan(line, PROFILE, limits, start_heading_rad=math.radians(off_deg))
        turn = best_spot_turn(PROFILE, math.radians(spot_deg))
        assert_allclose(plan.start_turn_rad, math.radians(off_deg))
        assert_allclose(plan.spot_energy_j, turn.energy_j)
        assert_allclose(plan.spot_time_s, turn.time_s)
        assert_allclose(plan.energy_j, straight.energy_j + turn.energy_j)
    searched = rolling_speed_plan(line, PROFILE, whole, start_heading_rad=math.radians(100.0))
    assert_allclose(searched.spot_energy_j, best_spot_turn(PROFILE, math.radians(100.0)).energy_j)
    # A hairpin of 150° (more than 135°: a turn on the spot wherever its legs leave room).
    a = math.radians(150.0)
    back = [[3.0 + 0.2 * k * math.cos(a), 0.2 * k * math.sin(a)] for k in range(1, 16)]
    hairpin = np.vstack([line, back])
    plan = rolling_speed_plan(hairpin, PROFILE, limits)
    assert plan.spot_turn.tolist() == [True]
    assert_allclose(plan.spot_energy_j, best_spot_turn(PROFILE, math.radians(80.0)).energy_j)


def test_the_estimates_phases_add_up_to_its_energy_and_time() -> None:
    for name in ("hop_obstacle", "window", "roll_around"):
        estimate = estimate_mission(load_mission(name), PROFILE, boxes_known=False)
        phases = estimate.phases
        assert set(phases) == {"rolling", "spot turn", "take-off", "flying", "landing"}
        assert_allclose(sum(j for _, j in phases.values()), estimate.energy_j, rtol=1e-9)
        assert_allclose(sum(t for t, _ in phases.values()), estimate.time_s, rtol=1e-9)
        air = sum(phases[p][1] for p in ("take-off", "flying", "landing"))
        assert_allclose(air, estimate.flight_energy_j, rtol=1e-9)
        assert (phases["take-off"][1] > 0) == (estimate.takeoffs > 0)


def test_a_last_flight_landing_at_the_goal_ends_above_it(tmp_path: Path) -> None:
    # The goal is reached in the air too (x-y within the tolerance, ``Autonomy.local_step``):
    # with the goal just past the hop's landing spot the run ends above it, no descent, no
    # landed hold, nothing rolled after. The flight ends at the tolerance short of the goal.
    text = (ROOT / "missions" / "hop_obstacle.yaml").read_text(encoding="utf-8")
    assert "{x_m: 7.4, y_m: 0.6}" in text
    path = tmp_path / "goal_behind_the_box.yaml"
    path.write_text(text.replace("{x_m: 7.4, y_m: 0.6}", "{x_m: 4.6, y_m: 0.6}"), encoding="utf-8")
    far = estimate_mission(load_mission("hop_obstacle"), PROFILE)
    near = estimate_mission(load_mission(path), PROFILE)
    assert near.takeoffs == 1
    assert near.phases["landing"] == (0.0, 0.0)
    assert far.phases["landing"][1] > 0.0
    # One rolling stretch (to the take-off), the same as the far goal's first one.
    assert len(near.rolling) == 1
    assert_allclose(near.rolling[0].energy_j, far.rolling[0].energy_j)
    assert_allclose(near.phases["take-off"], far.phases["take-off"])
    # The hop flies ≈ 1 m from the take-off to 0.3 m short of x 4.6 (the far one to the landing
    # spot's 8 cm): a little less flying time, and the whole flight in the air is shorter.
    assert near.phases["flying"][0] <= far.phases["flying"][0]
    assert near.flight_time_s < far.flight_time_s - 1.5


def _bent(theta_deg: float) -> NDArray[np.float64]:
    """A 3 m leg along x, then 3 m at ``theta_deg`` off it: one corner at (3, 0)."""
    a = math.radians(theta_deg)
    leg = [[0.2 * k, 0.0] for k in range(16)]
    on = [[3.0 + 0.2 * k * math.cos(a), 0.2 * k * math.sin(a)] for k in range(1, 16)]
    return np.array(leg + on)


def test_a_corner_is_rounded_as_the_followers_pursuit_rounds_it() -> None:
    # Pure pursuit 0.8 m ahead rounds a corner of θ at R = L / (2 sin(θ/2)): 45° at 1.045 m,
    # which holds min(√(0.6 R), 0.6 R) = 0.627 m/s, more than the 0.6 m/s cruise: no slow-down
    # (the search's 0.45 m arc: 0.27 m/s). 90°: 0.566 m, 0.34 m/s.
    from rollocli.autonomy.pipeline import (  # noqa: PLC0415
        PATH_CARROT_M,
        WAYPOINT_CARROT_M,
        WAYPOINT_CARROT_ZONE_M,
    )
    from rollocli.planning.speed import SpeedLimits, rolling_speed_plan  # noqa: PLC0415

    assert_allclose((PATH_CARROT_M, WAYPOINT_CARROT_M), (0.8, 0.45))
    search = SpeedLimits.from_profile(PROFILE)
    limits = dataclasses.replace(
        search,
        pursuit_m=PATH_CARROT_M,
        goal_pursuit_m=WAYPOINT_CARROT_M,
        waypoint_zone_m=WAYPOINT_CARROT_ZONE_M,
    )
    straight = rolling_speed_plan(np.array([[0.2 * k, 0.0] for k in range(31)]), PROFILE, limits)
    shallow = rolling_speed_plan(_bent(45.0), PROFILE, limits)
    assert_allclose(shallow.length_m, straight.length_m)
    assert_allclose(shallow.time_s, straight.time_s)
    assert rolling_speed_plan(_bent(45.0), PROFILE, search).time_s > straight.time_s + 0.5
    right = rolling_speed_plan(_bent(90.0), PROFILE, limits)
    radius = PATH_CARROT_M / (2.0 * math.sin(math.radians(45.0)))
    assert_allclose(radius, 0.566, atol=1e-3)
    assert_allclose(right.node_speed_m_s[15], min(math.sqrt(0.6 * radius), 0.6 * radius))
    # Within the zone of the goal it rolls to, the follower's carrot is 0.45 m: R = 0.318 m,
    # below the search's 0.45 m arc, which is kept.
    near = rolling_speed_plan(_bent(90.0), PROFILE, limits, goal_m=[3.5, 0.5])
    assert_allclose(near.node_speed_m_s[15], search.corner_cap_m_s(search.arc_radius_m))
    # Between walls a pursued corner costs no sharp-corner allowance; the search's does.
    walls = [0.8] * 31
    pursued = rolling_speed_plan(_bent(90.0), PROFILE, limits, clearance_m=walls)
    searched = rolling_speed_plan(_bent(90.0), PROFILE, search, clearance_m=walls)
    allowance = search.corner_j_per_rad * math.pi / 2.0
    assert pursued.energy_j < searched.energy_j - 0.9 * allowance


def test_a_waypoint_corner_or_one_without_room_for_the_pursuit_keeps_the_search_arc() -> None:
    # At a waypoint rolled through the follower counts the goal reached at the tolerance, short
    # of the corner, and turns from there; where the pursuit arc is not clear it follows the
    # primitives: both keep the search's 0.45 m arc (0.27 m/s) and its allowance.
    from rollocli.autonomy.pipeline import PATH_CARROT_M  # noqa: PLC0415
    from rollocli.planning.speed import SpeedLimits, rolling_speed_plan  # noqa: PLC0415

    search = SpeedLimits.from_profile(PROFILE)
    limits = dataclasses.replace(search, pursuit_m=PATH_CARROT_M)
    cap = search.corner_cap_m_s(search.arc_radius_m)
    at = rolling_speed_plan(_bent(90.0), PROFILE, limits, waypoints_m=[[3.0, 0.0]])
    assert_allclose(at.node_speed_m_s[15], cap)
    seen: list[NDArray[np.float64]] = []

    def blocked(xy: NDArray[np.float64]) -> bool:
        seen.append(xy)
        return False

    tight = rolling_speed_plan(_bent(90.0), PROFILE, limits, arc_clear=blocked)
    assert_allclose(tight.node_speed_m_s[15], cap)
    # The points asked about are the pursuit's circle, tangent to both legs at R tan(θ/2) =
    # 0.566 m from the corner and cutting it by R (√2 − 1) = 0.234 m, then the path's nodes
    # within the carrot of the corner.
    (asked,) = seen
    arc = asked[:7]
    assert_allclose(asked[7:], _bent(90.0)[11:20])
    radius = PATH_CARROT_M / math.sqrt(2.0)
    assert_allclose(arc[0], [3.0 - radius, 0.0], atol=1e-9)
    assert_allclose(arc[-1], [3.0, radius], atol=1e-9)
    cut = float(np.min(np.hypot(*(arc - [3.0, 0.0]).T)))
    assert_allclose(cut, radius * (math.sqrt(2.0) - 1.0), atol=1e-9)
