"""Motion primitives: arcs, costs against hand-placed points, floor as support, set-points."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import polynomial as npoly
from numpy.testing import assert_allclose

from rollocli.config import load_profile
from rollocli.geometry import Box
from rollocli.mapping import LocalMap, OccupancyMap, SupportMap
from rollocli.planning import (
    C_COLLISION,
    LocalPlanner,
    LocalPlannerOptions,
    ObstaclePoints,
    cloud_to_level,
    cloud_to_world,
)
from rollocli.vehicle import Mode

PROFILE = load_profile()
W_G = 10.0
P_ROLL = np.array([5.0, 4.0, 0.2])
P_FLY = np.array([5.0, 4.0, 1.0])


@pytest.fixture
def planner() -> LocalPlanner:
    return LocalPlanner(PROFILE, LocalPlannerOptions(goal_weight=W_G, buffer_m=0.5))


def test_primitive_counts_and_end_points(planner: LocalPlanner) -> None:
    roll, _ = planner.primitives(P_ROLL, [0.3, 0.0, 0.0], 0.0, Mode.ROLLING)
    fly, _ = planner.primitives(P_FLY, [0.0, 0.0, 0.0], 0.0, Mode.FLYING)
    assert roll.count - 1 >= 25  # the stop primitive aside
    assert fly.count >= 200
    r_roll = np.linalg.norm(roll.p1[:-1] - P_ROLL, axis=1)
    assert_allclose(r_roll, 1.0, atol=1e-12)
    assert_allclose(roll.p1[:, 2], P_ROLL[2])  # horizontal plane
    assert_allclose(roll.p1[-1], P_ROLL)  # the stop primitive
    elevations = np.degrees(np.arcsin(np.clip((fly.p1[:-1, 2] - P_FLY[2]) / 1.0, -1, 1)))
    assert_allclose(sorted(set(np.round(elevations, 6))), [-90, -30, -15, 0, 15, 30, 90], atol=1e-6)
    assert np.count_nonzero(np.abs(elevations) > 89.0) == 2  # one climb, one descent in place
    # ±135° about the heading (here the velocity, +x).
    azimuths = np.degrees(np.arctan2(roll.p1[:-1, 1] - 4.0, roll.p1[:-1, 0] - 5.0))
    assert_allclose([azimuths.min(), azimuths.max()], [-135.0, 135.0], atol=1e-9)


def _straight_primitive_cost(
    planner: LocalPlanner, offset_m: float | None
) -> tuple[float, float, float, int]:
    """Put a point ``offset_m`` beside the end of the +x primitive (at rest: straight lines)."""
    goal = P_ROLL + np.array([3.0, 0.0, 0.0])
    roll, _ = planner.primitives(P_ROLL, np.zeros(3), 0.0, Mode.ROLLING)
    i = int(np.argmin(np.linalg.norm(roll.p1 - (P_ROLL + np.array([1.0, 0, 0])), axis=1)))
    end = roll.p1[i]
    cloud = (
        np.empty((0, 3)) if offset_m is None else (end + np.array([0.0, 0.0, offset_m]))[None, :]
    )
    obstacles = ObstaclePoints.build(cloud)
    result = planner.select(P_ROLL, np.zeros(3), 0.0, Mode.ROLLING, goal, obstacles=obstacles)
    return result.collision_cost[i], result.goal_cost[i], result.min_distance_m[i], i


def test_point_at_0_1_m_is_a_collision(planner: LocalPlanner) -> None:
    collision, goal, d, _ = _straight_primitive_cost(planner, 0.1)
    assert_allclose(d, 0.1, atol=1e-12)
    assert collision == C_COLLISION
    assert_allclose(goal, W_G * 2.0)


def test_point_at_0_45_m_is_near_collision(planner: LocalPlanner) -> None:
    # Vehicle radius 0.39 m (the propeller tips; margin 0 by default) < 0.45 m < the 0.5 m buffer.
    assert planner.radius_m(Mode.ROLLING) == pytest.approx(0.3895)
    collision, goal, d, _ = _straight_primitive_cost(planner, 0.45)
    assert_allclose(d, 0.45, atol=1e-12)
    assert_allclose(collision, 100.0 * W_G - 0.45)
    assert_allclose(goal, W_G * 2.0)


def test_point_inside_the_radius_is_a_collision(planner: LocalPlanner) -> None:
    collision, _, d, _ = _straight_primitive_cost(planner, 0.38)
    assert_allclose(d, 0.38, atol=1e-12)
    assert collision == C_COLLISION


def test_no_point_leaves_the_goal_cost_only(planner: LocalPlanner) -> None:
    collision, goal, d, _ = _straight_primitive_cost(planner, None)
    assert collision == 0.0
    assert math.isinf(d)
    assert_allclose(goal, W_G * 2.0)


@pytest.mark.parametrize("mode", [Mode.ROLLING, Mode.FLYING])
def test_best_primitive_points_at_the_goal_in_free_space(planner: LocalPlanner, mode: Mode) -> None:
    p = P_ROLL if mode is Mode.ROLLING else P_FLY
    bearing = math.radians(40.0)
    goal = p + 4.0 * np.array([math.cos(bearing), math.sin(bearing), 0.0])
    result = planner.select(
        p, np.zeros(3), 0.0, mode, goal, obstacles=ObstaclePoints.build(np.empty((0, 3)))
    )
    end = result.trajectories.p1[result.best] - p
    step = 270.0 / 40  # azimuth spacing, degrees
    assert abs(math.degrees(math.atan2(end[1], end[0])) - 40.0) <= step / 2 + 1e-9
    assert_allclose(end[2], 0.0, atol=1e-12)
    assert result.collision_cost[result.best] == 0.0
    # The set-point moves towards the goal.
    assert np.dot(result.setpoint.v_world_m_s, goal - p) > 0


def test_rolling_primitives_do_not_collide_with_the_floor(planner: LocalPlanner) -> None:
    rng = np.random.default_rng(3)
    # Floor returns within the lidar's ±3 cm (datasheet bound) of the plane.
    floor = np.column_stack(
        [rng.uniform(3.0, 7.0, 4000), rng.uniform(2.0, 6.0, 4000), rng.uniform(-0.03, 0.03, 4000)]
    )
    obstacles = planner.obstacles(floor, None, P_ROLL, Mode.ROLLING)
    result = planner.select(
        P_ROLL, np.zeros(3), 0.0, Mode.ROLLING, P_ROLL + np.array([2, 0, 0]), obstacles=obstacles
    )
    assert np.all(result.collision_cost == 0.0)
    # The same points are within the radius of the axle: they would collide if not support.
    unfiltered = ObstaclePoints.build(floor)
    raw = planner.select(
        P_ROLL, np.zeros(3), 0.0, Mode.ROLLING, P_ROLL + np.array([2, 0, 0]), obstacles=unfiltered
    )
    assert np.all(raw.collision_cost == C_COLLISION)


def test_low_obstacle_and_wall_still_count_when_rolling(planner: LocalPlanner) -> None:
    # A 0.3 m box 0.6 m ahead: points on its face, above the step height.
    ys, zs = np.meshgrid(np.linspace(3.4, 4.6, 13), np.linspace(0.0, 0.3, 4))
    face = np.column_stack([np.full(ys.size, 5.6), ys.ravel(), zs.ravel()])
    obstacles = planner.obstacles(face, None, P_ROLL, Mode.ROLLING)
    result = planner.select(
        P_ROLL, np.zeros(3), 0.0, Mode.ROLLING, P_ROLL + np.array([3, 0, 0]), obstacles=obstacles
    )
    ahead = int(
        np.argmin(np.linalg.norm(result.trajectories.p1 - (P_ROLL + np.array([1, 0, 0])), axis=1))
    )
    assert result.collision_cost[ahead] == C_COLLISION
    assert result.collision_cost[result.best] < C_COLLISION


def test_rolling_off_a_platform_rim_is_a_collision(planner: LocalPlanner) -> None:
    platform = Box((5.0, 4.0, 0.25), (1.6, 4.0, 0.5))  # x from 4.2 to 5.8
    m = OccupancyMap.from_boxes([platform], ((0.0, 0.0, 0.0), (10.0, 8.0, 2.0)), 0.1)
    support = SupportMap.from_occupancy(m, 0.325, 0.45)
    p = np.array([5.0, 4.0, 0.7])
    empty = ObstaclePoints.build(np.empty((0, 3)))
    result = planner.select(
        p, np.zeros(3), 0.0, Mode.ROLLING, p + np.array([3, 0, 0]), obstacles=empty, support=support
    )
    ends = result.trajectories.p1
    off = np.abs(ends[:, 0] - 5.0) > 0.8  # end points beyond the rim
    assert np.all(result.collision_cost[off] == C_COLLISION)
    along = np.abs(ends[:, 0] - 5.0) < 0.3  # along the platform (±y)
    assert np.all(result.collision_cost[along] == 0.0)


def test_setpoint_is_the_polynomial_a_fixed_time_ahead(planner: LocalPlanner) -> None:
    v0 = np.array([0.2, 0.1, 0.0])
    result = planner.select(
        P_FLY,
        v0,
        0.3,
        Mode.FLYING,
        P_FLY + np.array([2, 1, 0.5]),
        obstacles=ObstaclePoints.build([]),
    )
    c = result.trajectories.coefficients()[result.best]
    t = 0.3
    want_p = [npoly.polyval(t, c[:, a]) for a in range(3)]
    want_v = [npoly.polyval(t, npoly.polyder(c[:, a])) for a in range(3)]
    want_a = [npoly.polyval(t, npoly.polyder(c[:, a], 2)) for a in range(3)]
    sp = result.setpoint
    assert sp.p_world_m is not None
    assert_allclose(sp.p_world_m, want_p, atol=1e-9)
    assert_allclose(sp.v_world_m_s, want_v, atol=1e-9)
    assert_allclose(sp.a_world_m_s2, want_a, atol=1e-9)


def test_localization_free_mode_gives_velocity_only(planner: LocalPlanner) -> None:
    # A wall 0.8 m ahead in the vehicle-centred frame; the wanted direction is straight ahead.
    ys, zs = np.meshgrid(np.linspace(-1.5, 1.5, 31), np.linspace(-0.2, 0.6, 9))
    wall = np.column_stack([np.full(ys.size, 0.8), ys.ravel(), zs.ravel()])
    q = np.array([0.0, 0.0, 0.0, 1.0])
    level = cloud_to_level(wall, q)
    obstacles = planner.obstacles(level, None, np.zeros(3), Mode.FLYING)
    result = planner.select(
        [99.0, 99.0, 99.0],  # ignored: position unknown
        np.zeros(3),
        0.0,
        Mode.FLYING,
        [3.0, 0.0, 0.0],
        obstacles=obstacles,
        localized=False,
    )
    assert result.setpoint.p_world_m is None
    assert result.collision_cost[result.best] < C_COLLISION
    assert np.linalg.norm(result.setpoint.v_world_m_s) > 0.0
    assert_allclose(result.trajectories.p0[0], 0.0)


def test_cloud_transforms() -> None:
    q = np.array([0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)])  # yaw 90°
    pts = np.array([[1.0, 0.0, 0.5]])
    assert_allclose(cloud_to_world(pts, [1.0, 2.0, 0.2], q), [[1.0, 3.0, 0.7]], atol=1e-12)
    assert_allclose(cloud_to_level(pts, q), [[0.0, 1.0, 0.5]], atol=1e-12)


def test_local_map_voxels_add_what_the_cloud_misses(planner: LocalPlanner) -> None:
    local = LocalMap(P_ROLL)
    # A 0.2 m box 0.6 m ahead that only the map knows (below the lidar's fan).
    local.add_boxes([Box((5.65, 4.0, 0.1), (0.1, 0.6, 0.2))])
    obstacles = planner.obstacles(np.empty((0, 3)), local, P_ROLL, Mode.ROLLING)
    assert obstacles.points_m.shape[0] > 0
    assert np.all(obstacles.points_m[:, 2] > 0.1)  # only above the step height
    result = planner.select(
        P_ROLL, np.zeros(3), 0.0, Mode.ROLLING, P_ROLL + np.array([3, 0, 0]), obstacles=obstacles
    )
    ahead = int(
        np.argmin(np.linalg.norm(result.trajectories.p1 - (P_ROLL + np.array([1, 0, 0])), axis=1))
    )
    assert result.collision_cost[ahead] == C_COLLISION
    # A cloud point inside an occupied voxel replaces that voxel's centre.
    point = np.array([[5.66, 4.01, 0.15]])
    merged = planner.obstacles(point, local, P_ROLL, Mode.ROLLING)
    assert merged.points_m.shape[0] == obstacles.points_m.shape[0]
    assert np.any(np.all(np.isclose(merged.points_m, point), axis=1))


def test_a_climb_steeper_than_the_arcs_is_flown_in_place(planner: LocalPlanner) -> None:
    # A wall 0.8 m ahead, up to 1 m above the vehicle, and the global path's next node straight
    # up (the lattice climbs vertically): every forward arc ends in the wall; the climb in place
    # is free and nearest the goal, so it wins over the stop primitive (which used to win, and
    # the vehicle hovered there until the time-out).
    ys, zs = np.meshgrid(np.arange(-1.5, 1.51, 0.05), np.arange(0.0, 2.01, 0.05))
    wall = np.stack([np.full(ys.size, P_FLY[0] + 0.8), P_FLY[1] + ys.ravel(), zs.ravel()], axis=1)
    goal = P_FLY + np.array([0.0, 0.0, 1.2])
    obstacles = planner.obstacles(wall, None, P_FLY, Mode.FLYING)
    result = planner.select(P_FLY, np.zeros(3), 0.0, Mode.FLYING, goal, obstacles=obstacles)
    assert_allclose(result.trajectories.p1[result.best], P_FLY + np.array([0.0, 0.0, 1.0]))
    assert result.collision_cost[result.best] == 0.0
    assert result.setpoint.v_world_m_s[2] > 0.0
    assert abs(result.setpoint.yaw_rad) < 1e-9  # the heading is kept
    # Without it the best the arcs can do turns away from the wall, nowhere nearer the goal.
    arcs_only = LocalPlanner(PROFILE, LocalPlannerOptions(climb_in_place=False))
    stuck = arcs_only.select(
        P_FLY,
        np.zeros(3),
        0.0,
        Mode.FLYING,
        goal,
        obstacles=arcs_only.obstacles(wall, None, P_FLY, Mode.FLYING),
    )
    assert stuck.goal_cost[stuck.best] > result.goal_cost[result.best] + 5.0


def test_a_goal_ahead_is_not_climbed_to_in_place(planner: LocalPlanner) -> None:
    # 45° up and ahead in the open: an arc (30°) is nearer than the vertical and wins.
    goal = P_FLY + np.array([1.0, 0.0, 1.0])
    result = planner.select(
        P_FLY, np.zeros(3), 0.0, Mode.FLYING, goal, obstacles=ObstaclePoints.build(np.empty((0, 3)))
    )
    end = result.trajectories.p1[result.best] - P_FLY
    assert end[0] > 0.8
