"""Noisy scans must not move walls into corridors; the local window mirrors the run map."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from rollocli.config import load_profile
from rollocli.mapping import Mapper, OccupancyMap
from rollocli.vehicle import PointCloud

BOUNDS = ((0.0, 0.0, 0.0), (6.0, 2.0, 1.0))
FACE_Y_M = 1.5  # a wall's face on a voxel boundary: half the noisy returns land before it


def _fan(n_az: int = 360, n_el: int = 16) -> np.ndarray:
    el = np.radians(np.linspace(-15.0, 15.0, n_el))
    az = np.radians(np.arange(n_az) * 360.0 / n_az)
    e, a = np.meshgrid(el, az, indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], -1).reshape(-1, 3)


def _wall_scan(origin: np.ndarray, rng: np.random.Generator, noise_m: float) -> np.ndarray:
    """World end points of the rays that hit the plane y = FACE_Y_M (±``noise_m`` in range)."""
    d = _fan()
    d = d[d[:, 1] > 0.05]
    r = (FACE_Y_M - origin[1]) / d[:, 1]
    keep = r < 4.0
    r = r[keep] + noise_m * rng.standard_normal(int(keep.sum()))
    ends: np.ndarray = origin + d[keep] * r[:, None]
    return ends[(ends[:, 2] > 0.05) & (ends[:, 2] < 0.95)]


def _scan_wall(m: OccupancyMap, scans: int, seed: int = 0) -> None:
    rng = np.random.default_rng(seed)
    for k in range(scans):
        origin = np.array([1.0 + 0.05 * k, 0.9, 0.32])
        m.integrate_rays(origin, _wall_scan(origin, rng, 0.03))


def test_range_noise_does_not_grow_a_wall_into_the_corridor() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    _scan_wall(m, 30)
    j_face = round(FACE_Y_M / 0.1)  # the wall's first voxel row, y ∈ [1.5, 1.6)
    seen = m.observed[15:45, :, 1:9]
    occupied = m.occupied[15:45, :, 1:9]
    # The wall itself is mapped where the scans looked.
    assert occupied[:, j_face].mean() > 0.9
    # The row in front of it (y ∈ [1.4, 1.5)) holds about half the returns of every scan, and
    # more rays pass through it than end in it: it stays free. OctoMap's any-hit rule would
    # occupy nearly all of it. (What remains is where only a few rays of the fan reach.)
    assert seen[:, j_face - 1].mean() > 0.9
    assert occupied[:, j_face - 1].mean() < 0.3  # OctoMap's rule: 0.91 here
    assert not occupied[:, : j_face - 1].any()


def test_a_single_ray_still_hits_and_a_thin_obstacle_is_kept() -> None:
    m = OccupancyMap(BOUNDS, 0.1)
    origin = np.array([0.25, 0.55, 0.55])
    # Five rays end in voxel (20, 5, 6); two others pass through it to x = 3.05.
    ends = [[2.05, 0.55, 0.55]] * 5 + [[3.05, 0.55, 0.55]] * 2
    m.integrate_rays(origin, ends)
    assert m.occupied[20, 5, 6]
    assert m.occupied[30, 5, 6]
    # Outnumbered: one ray ends in the voxel, three pass through it.
    m2 = OccupancyMap(BOUNDS, 0.1)
    m2.integrate_rays(origin, [[2.05, 0.55, 0.55]] + [[3.05, 0.55, 0.55]] * 3)
    assert not m2.occupied[20, 5, 6]
    assert m2.observed[20, 5, 6]


@pytest.mark.parametrize("window_height_m", [1.5, 3.0])  # lower than the run map, and taller
def test_local_window_mirrors_the_run_map_voxel_for_voxel(window_height_m: float) -> None:
    profile = load_profile()
    bounds = ((-0.25, -0.35, 0.0), (6.0, 2.0, 1.5))  # an origin off the 0.1 m multiples
    mapper = Mapper(bounds, profile, 0.1, local_size_m=(3.0, 2.0, window_height_m))
    rng = np.random.default_rng(3)
    q = np.array([0.0, 0.0, 0.0, 1.0])
    for k in range(6):
        p = np.array([1.5 + 0.1 * k, 0.9, 0.2])  # within the window's re-centring distance
        origin = p + np.array([0.0, 0.0, profile.sensors.lidar.mount_height_m])
        ends = _wall_scan(origin, rng, 0.03)
        mapper.integrate_scan(PointCloud(0.1 * k, ends - p, ends.shape[0]), p, q)
    local = mapper.local_map
    assert local is not None
    g = mapper.global_map
    offset_f = (local.origin_m - g.origin_m) / 0.1
    offset = np.round(offset_f).astype(int)
    assert_allclose(offset_f, offset, atol=1e-9)  # the window sits on the run map's voxels
    sub = tuple(slice(o, o + n) for o, n in zip(offset, local.shape, strict=True))
    nz = min(local.shape[2], g.shape[2])  # a taller window's top is beyond the run map
    assert local.observed[:, :, 1:].sum() > 500
    assert_array_equal(local.observed[:, :, :nz], g.observed[sub])
    assert_array_equal(local.logodds[:, :, :nz], g.logodds[sub])
    assert not local.observed[:, :, nz:].any()
    # Cleared on localization loss, the window forgets; the run map keeps what it saw.
    mapper.localization_lost()
    assert not local.observed[:, :, 1:].any()
    assert g.observed[sub][:, :, 1:].sum() > 500
