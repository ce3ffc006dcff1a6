"""Support map, obstacle distance transform, local window and mapper."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rollocli.config import load_profile
from rollocli.geometry import Box
from rollocli.mapping import (
    L_HIT,
    LocalMap,
    Mapper,
    MapView,
    OccupancyMap,
    SupportMap,
    obstacle_distance_m,
)
from rollocli.vehicle import PointCloud

BOUNDS = ((0.0, 0.0, 0.0), (4.0, 4.0, 2.0))
R_ROLL, H_ROLL = 0.325, 0.45


def test_floor_is_support_everywhere() -> None:
    m = OccupancyMap.from_boxes([], BOUNDS, 0.1)
    s = SupportMap.from_occupancy(m, R_ROLL, H_ROLL)
    assert_allclose(s.height_m, 0.0, atol=1e-12)
    assert s.rollable.all()
    assert np.isinf(obstacle_distance_m(m)).all()


def test_platform_top_is_support_and_its_rim_is_an_edge() -> None:
    platform = Box((2.0, 2.0, 0.25), (2.0, 2.0, 0.5), name="platform")
    m = OccupancyMap.from_boxes([platform], BOUNDS, 0.1)
    s = SupportMap.from_occupancy(m, R_ROLL, H_ROLL)
    assert_allclose(s.height_at([2.0, 2.0]), 0.5, atol=1e-9)
    assert_allclose(s.height_at([0.5, 0.5]), 0.0, atol=1e-9)
    # Centre of the platform is rollable; within the half-width of the rim it is not (either side).
    assert s.rollable_at([2.0, 2.0])
    assert not s.rollable_at([1.15, 2.0])  # on top, 0.15 m from the rim
    assert not s.rollable_at([0.85, 2.0])  # on the floor, 0.15 m from the platform
    assert s.rollable_at([0.45, 2.0])  # on the floor, 0.55 m away
    # Distance from the floor cell centre (0.85) to the platform's face (1.0): 0.15 m.
    assert_allclose(s.distance_m[s.cell_of([0.85, 2.0])[0], s.cell_of([0.85, 2.0])[1]], 0.15)


@pytest.mark.parametrize(("roof_z", "rollable"), [(0.6, True), (0.4, False)])
def test_tunnel_headroom(roof_z: float, rollable: bool) -> None:
    roof = Box((2.0, 2.0, roof_z + 0.05), (4.0, 1.6, 0.1), name="roof")
    m = OccupancyMap.from_boxes([roof], BOUNDS, 0.1)
    s = SupportMap.from_occupancy(m, R_ROLL, H_ROLL)
    assert_allclose(s.height_at([2.0, 2.0]), 0.0, atol=1e-9)
    assert_allclose(s.headroom_m[20, 20], roof_z, atol=1e-9)
    assert bool(s.rollable_at([2.0, 2.0])) is rollable


def test_wall_blocks_rolling_and_the_floor_beside_it_does_not() -> None:
    wall = Box((2.05, 2.0, 0.75), (0.1, 4.0, 1.5))
    m = OccupancyMap.from_boxes([wall], BOUNDS, 0.1)
    view = MapView.build(m, R_ROLL, H_ROLL)
    s = view.support
    # Floor cell centres at x = 1.65 (0.35 m from the face) and 1.75 (0.25 m).
    assert s.rollable_at([1.65, 1.0])
    assert not s.rollable_at([1.75, 1.0])
    # 3-D distance at the axle height: to the face, the floor below never counts.
    assert_allclose(view.distance_at([1.65, 1.05, 0.25]), 0.35, atol=1e-6)


def test_distance_transform_matches_brute_force() -> None:
    rng = np.random.default_rng(7)
    m = OccupancyMap(((0.0, 0.0, 0.0), (1.0, 0.8, 0.6)), 0.1)
    idx = np.column_stack(
        [rng.integers(0, 10, 6), rng.integers(0, 8, 6), rng.integers(1, m.shape[2], 6)]
    )
    m.logodds[idx[:, 0], idx[:, 1], idx[:, 2]] = 1.0
    m.observed[idx[:, 0], idx[:, 1], idx[:, 2]] = True
    d = obstacle_distance_m(m)
    obstacles = m.voxel_centers_m(idx)
    for i, j, k in itertools.product(range(10), range(8), range(m.shape[2])):
        c = m.voxel_centers_m(np.array([[i, j, k]]))[0]
        nearest = np.min(np.linalg.norm(obstacles - c, axis=1))
        expected = 0.0 if nearest < 1e-9 else nearest - 0.05
        assert_allclose(d[i, j, k], expected, atol=1e-6)


def test_local_map_keeps_what_it_saw_when_it_moves() -> None:
    local = LocalMap([1.0, 1.0, 0.2])
    assert local.shape == (50, 50, 30)
    hit = np.array([2.05, 1.05, 0.55])
    local.integrate_rays([1.05, 1.05, 0.55], hit[None, :])
    assert local.follow([2.5, 1.0, 0.2])
    assert_allclose(local.center_m, [2.5, 1.0], atol=1e-9)
    assert_allclose(local.logodds[tuple(local.index_of(hit))], L_HIT, rtol=1e-6)
    assert not local.follow([2.6, 1.0, 0.2])  # within the re-centring distance
    local.clear()
    assert not local.observed[:, :, 1:].any()
    assert local.occupied[:, :, 0].all()


def test_mapper_clears_only_the_local_window_on_localization_loss() -> None:
    profile = load_profile()
    mapper = Mapper(BOUNDS, profile)
    pts = np.array([[1.0, 0.0, 0.2], [0.0, 1.0, 0.1]])  # body frame, at the lidar's height
    cloud = PointCloud(0.0, pts, ray_count=2)
    q = np.array([0.0, 0.0, 0.0, 1.0])
    mapper.integrate_scan(cloud, [2.0, 2.0, 0.2], q)
    mapper.integrate_heights(0.2, None, [2.0, 2.0, 0.2], q)
    assert mapper.local_map is not None
    assert mapper.global_map.obstacle_mask().sum() == 2
    assert mapper.local_map.obstacle_mask().sum() == 2
    mapper.localization_lost()
    assert mapper.local_map.obstacle_mask().sum() == 0
    assert mapper.global_map.obstacle_mask().sum() == 2


def test_support_height_is_the_run_of_occupied_voxels_from_the_floor() -> None:
    """Random columns, some full to the top: the surface is the top of the floor's run."""
    rng = np.random.default_rng(8)
    m = OccupancyMap(((0.0, 0.0, 0.0), (3.0, 2.0, 1.0)), 0.1)
    m.observed[:] = True
    m.logodds[:] = np.where(rng.random(m.shape) < 0.8, 1.0, -1.0).astype(np.float32)
    m.logodds[:4] = 1.0  # full columns
    occ = m.occupied
    occ[:, :, 0] = True
    run = np.cumprod(occ, axis=2, dtype=np.uint8).sum(axis=2, dtype=np.intp)
    support = SupportMap.from_occupancy(m, 0.325, 0.45)
    assert np.array_equal(support.height_m, m.origin_m[2] + run * m.resolution_m)
    assert (run[:4] == m.shape[2]).all()
    assert (run[4:] < m.shape[2]).any()


def test_a_walled_map_measures_every_clearance_to_the_world_s_sides() -> None:
    # An open 4.05 x 4 m world (not a whole number of voxels in x) with one box: every distance
    # the planners read is at most the centre's distance to the nearest side, the box's as before.
    bounds = ((0.0, 0.0, 0.0), (4.05, 4.0, 2.0))
    box = Box((3.0, 2.0, 0.5), (0.4, 0.4, 1.0))
    open_map = OccupancyMap.from_boxes([box], bounds, 0.1)
    walled = OccupancyMap.from_boxes([box], bounds, 0.1, walled=True)
    assert open_map.walls_m is None
    assert walled.walls_m == (0.0, 4.05, 0.0, 4.0)
    assert walled.copy().walls_m == walled.walls_m
    xs = walled.origin_m[0] + (np.arange(walled.shape[0]) + 0.5) * 0.1
    ys = walled.origin_m[1] + (np.arange(walled.shape[1]) + 0.5) * 0.1
    edge = np.maximum(
        np.minimum(np.minimum(xs, 4.05 - xs)[:, None], np.minimum(ys, 4.0 - ys)[None, :]), 0.0
    )
    for a, b in (
        (
            SupportMap.from_occupancy(open_map, R_ROLL, H_ROLL).distance_m,
            SupportMap.from_occupancy(walled, R_ROLL, H_ROLL).distance_m,
        ),
        (obstacle_distance_m(open_map)[:, :, 3], obstacle_distance_m(walled)[:, :, 3]),
        (
            MapView.build(open_map, R_ROLL, H_ROLL).flight_distance_m[:, :, 12],
            MapView.build(walled, R_ROLL, H_ROLL).flight_distance_m[:, :, 12],
        ),
    ):
        assert_allclose(b, np.minimum(a, edge), atol=1e-6)
    assert float(np.max(edge)) == pytest.approx(1.95)
    assert not SupportMap.from_occupancy(walled, R_ROLL, H_ROLL).rollable_at([0.3, 0.5])
    assert SupportMap.from_occupancy(open_map, R_ROLL, H_ROLL).rollable_at([0.3, 0.5])
    # The point look-up (k-d tree) agrees with the grid, and beyond a side is inside the wall.
    view = MapView.build(walled, R_ROLL, H_ROLL)
    pts = np.array([[0.32, 1.0, 0.3], [1.0, 3.9, 1.2], [2.6, 2.0, 0.5], [-0.2, 1.0, 0.3]])
    near = view.distance_at(pts)
    assert near[:3] == pytest.approx(
        obstacle_distance_m(walled)[tuple(walled.index_of(pts[:3]).T)], abs=1e-6
    )
    assert near[0] == pytest.approx(0.35, abs=1e-6)  # its voxel's centre, 0.35 m from x = 0
    assert near[3] == 0.0
    assert np.isinf(MapView.build(open_map, R_ROLL, H_ROLL).distance_at(pts[3]))


def test_a_mapper_s_own_map_is_walled_and_its_local_window_is_not() -> None:
    mapper = Mapper(BOUNDS, load_profile())
    assert mapper.global_map.walls_m == (0.0, 4.0, 0.0, 4.0)
    assert LocalMap((2.0, 2.0, 0.0)).walls_m is None
    cloud = PointCloud(0.0, np.array([[1.0, 0.0, 0.2]]), ray_count=1)
    mapper.integrate_scan(cloud, [0.6, 2.0, 0.2], np.array([0.0, 0.0, 0.0, 1.0]))
    assert mapper.local_map is not None
    assert mapper.local_map.walls_m is None  # its own edges are not walls ...
    assert mapper.local_map.world_walls_m == mapper.global_map.walls_m  # ... the world's are


def test_the_local_window_puts_the_world_s_side_walls_in_the_local_planner_s_points() -> None:
    window = LocalMap((0.5, 2.0, 0.0))  # reaches 2 m past the world's x = 0 side
    assert window.occupied_points_m((0.5, 2.0, 0.3), 1.0).shape[0] == 0
    window.world_walls_m = (0.0, 4.0, 0.0, 4.0)
    pts = window.occupied_points_m((0.5, 2.0, 0.3), 1.0)
    assert pts.shape[0] > 0
    assert np.all(pts[:, 0] == 0.0)  # on the x = 0 line only: the others are out of the cube
    assert np.all(np.abs(pts[:, 1] - 2.0) <= 1.0 + 1e-9)
    assert np.all((pts[:, 2] > 0.0) & (pts[:, 2] <= 1.3 + 1e-9))
    nearest = np.min(np.linalg.norm(pts[:, :2] - [0.5, 2.0], axis=1))
    assert nearest == pytest.approx(0.5, abs=0.01)  # the centre's distance to the side
    assert window.occupied_points_m((2.0, 2.0, 0.3), 1.0).shape[0] == 0  # 2 m in: none
