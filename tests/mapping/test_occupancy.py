"""Occupancy grid updates against hand-derived voxel values (OctoMap semantics)."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from rollocli.geometry import Box, quat_from_euler_xyzw
from rollocli.mapping import L_HIT, L_MAX, L_MIN, L_MISS, OccupancyMap

BOUNDS = ((0.0, 0.0, 0.0), (2.0, 2.0, 1.0))


def test_logodds_constants_are_octomaps_defaults() -> None:
    # log(0.7/0.3) and log(0.4/0.6), by hand.
    assert_allclose(L_HIT, 0.8473, atol=1e-4)
    assert_allclose(L_MISS, -0.4055, atol=1e-4)
    assert (L_MIN, L_MAX) == (-2.0, 3.5)


def test_grid_starts_with_the_floor_layer() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    assert m.shape == (20, 20, 11)
    assert_allclose(m.origin_m, [0.0, 0.0, -0.1])
    assert m.occupied[:, :, 0].all()
    assert not m.observed[:, :, 1:].any()
    assert not m.obstacle_mask().any()


def test_one_ray_hits_its_end_and_misses_the_way() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    # Along x at the centre of row (j=5, k=5+1): from x=0.25 to x=1.25.
    y, z = 0.55, 0.55
    m.integrate_rays([0.25, y, z], [[1.25, y, z]])
    j, k = 5, 6
    assert_allclose(m.logodds[12, j, k], L_HIT, rtol=1e-6)
    assert_allclose(m.logodds[2:12, j, k], L_MISS, rtol=1e-6)
    assert not m.observed[13:, j, k].any()
    assert not m.observed[:2, j, k].any()
    # Nothing else in the grid was touched (above the floor).
    touched = m.observed.copy()
    touched[:, :, 0] = False
    assert touched.sum() == 11


def test_repeated_updates_clamp() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    for _ in range(20):
        m.integrate_rays([0.25, 0.55, 0.55], [[1.25, 0.55, 0.55]])
    assert_allclose(m.logodds[12, 5, 6], L_MAX)
    assert_allclose(m.logodds[5, 5, 6], L_MIN)


def test_hit_wins_over_miss_in_one_scan() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    # Ray 1 ends in voxel (8, 5, 6); ray 2 passes through it to x = 1.45.
    m.integrate_rays([0.25, 0.55, 0.55], [[0.85, 0.55, 0.55], [1.45, 0.55, 0.55]], hit=[True, True])
    assert_allclose(m.logodds[8, 5, 6], L_HIT, rtol=1e-6)
    assert_allclose(m.logodds[10, 5, 6], L_MISS, rtol=1e-6)
    assert_allclose(m.logodds[14, 5, 6], L_HIT, rtol=1e-6)


def test_no_return_ray_only_misses_up_to_the_border() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    m.integrate_rays([0.25, 0.55, 0.55], [[100.0, 0.55, 0.55]], hit=[False])
    assert_allclose(m.logodds[2:, 5, 6], L_MISS, rtol=1e-6)
    assert not m.occupied[:, :, 1:].any()


def test_floor_returns_land_in_the_floor_layer() -> None:
    rng = np.random.default_rng(1)
    m = OccupancyMap(BOUNDS, 0.1)
    # Floor returns with 3 cm noise, seen from 0.32 m: none may occupy the layer above the floor.
    ends = np.column_stack(
        [rng.uniform(0.1, 1.9, 500), rng.uniform(0.1, 1.9, 500), rng.normal(0.0, 0.015, 500)]
    )
    m.integrate_rays([1.0, 1.0, 0.32], ends)
    assert not m.obstacle_mask().any()
    assert m.occupied[:, :, 0].all()
    # And a ray straight down into the floor never clears it.
    m.integrate_rays([1.05, 1.05, 0.5], [[1.05, 1.05, -0.5]], hit=[False])
    assert m.occupied[10, 10, 0]


def test_scan_uses_the_pose_and_the_mount_height() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    q = quat_from_euler_xyzw(0.0, 0.0, math.pi / 2)  # facing +y
    # Body point 0.6 m ahead at lidar height → world (1.05, 1.65, 0.35).
    m.integrate_scan([[0.6, 0.0, 0.3]], [1.05, 1.05, 0.05], q, mount_height_m=0.3)
    assert_allclose(m.logodds[10, 16, 4], L_HIT, rtol=1e-6)
    assert_allclose(m.logodds[10, 12, 4], L_MISS, rtol=1e-6)
    assert m.observed[:, :, 1:].sum() == 7  # y from 1.05 to 1.65: voxels 10 … 16


def test_integrate_range_single_rays() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    m.integrate_range([1.05, 1.05, 0.25], [0.0, 0.0, 1.0], 0.4, max_range_m=5.0)
    assert_allclose(m.logodds[10, 10, 7], L_HIT, rtol=1e-6)  # z = 0.65
    assert_allclose(m.logodds[10, 10, 3:7], L_MISS, rtol=1e-6)
    m.integrate_range([0.55, 0.55, 0.25], [0.0, 0.0, 1.0], None, max_range_m=5.0)
    assert_allclose(m.logodds[5, 5, 3:], L_MISS, rtol=1e-6)


def test_from_boxes_rasterises_exactly_and_keeps_thin_walls() -> None:
    walls = [
        Box((1.05, 1.0, 0.5), (0.1, 2.0, 1.0)),  # faces on voxel boundaries: one voxel thick
        Box((0.52, 1.0, 0.25), (0.04, 0.4, 0.5)),  # 4 cm inside one voxel column
    ]
    m = OccupancyMap.from_boxes(walls, BOUNDS, 0.1)
    occ = m.obstacle_mask()
    assert occ[10, :, 1:11].all()
    assert not occ[9].any()
    assert not occ[11].any()
    assert occ[5, 8:12, 1:6].all()
    assert occ.sum() == 20 * 10 + 4 * 5
    assert m.observed.all()
    assert_allclose(m.logodds[3, 3, 3], L_MIN)


def test_from_boxes_yawed_box() -> None:
    box = Box((1.0, 1.0, 0.3), (1.0, 0.2, 0.6), yaw_rad=math.pi / 4)
    m = OccupancyMap.from_boxes([box], BOUNDS, 0.1)
    occ = m.obstacle_mask()
    centre = m.index_of([1.0, 1.0, 0.3])
    along = m.index_of([1.0 + 0.3, 1.0 + 0.3, 0.3])
    across = m.index_of([1.0 - 0.3, 1.0 + 0.3, 0.3])
    assert occ[tuple(centre)]
    assert occ[tuple(along)]
    assert not occ[tuple(across)]


@settings(max_examples=40, deadline=None)
@given(
    st.tuples(*[st.floats(0.1, 1.9)] * 2, st.floats(0.1, 0.9)),
    st.tuples(*[st.floats(0.1, 1.9)] * 2, st.floats(0.1, 0.9)),
)
def test_free_voxels_lie_on_the_ray(
    a: tuple[float, float, float], b: tuple[float, float, float]
) -> None:
    o, e = np.array(a), np.array(b)
    if np.linalg.norm(e - o) < 0.2:
        return
    m = OccupancyMap(BOUNDS, 0.1)
    m.integrate_rays(o, e[None, :])
    touched = m.observed.copy()
    touched[:, :, 0] = False
    centres = m.voxel_centers_m(np.argwhere(touched))
    # Distance from each touched voxel centre to the segment: at most half a voxel diagonal.
    u = (e - o) / np.linalg.norm(e - o)
    t = np.clip((centres - o) @ u, 0.0, np.linalg.norm(e - o))
    dist = np.linalg.norm(o + t[:, None] * u - centres, axis=1)
    assert np.all(dist <= 0.5 * math.sqrt(3) * 0.1 + 1e-9)
    end = m.index_of(e)
    assert_allclose(m.logodds[tuple(end)], L_HIT, rtol=1e-6)
    assert m.occupied[:, :, 1:].sum() == 1


def test_mapping_imports_no_heavy_dependency() -> None:
    code = (
        "import sys, rollocli.mapping, rollocli.planning; "
        "bad = [m for m in ('pybullet', 'matplotlib', 'pymavlink') if m in sys.modules]; "
        "print(','.join(bad))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == ""
