"""``occupied_points_m(z_range_m=…)`` is the unrestricted result filtered by height, exactly.

The local planner asks for the voxels of a rolling vehicle's height band only (a few layers)
instead of gathering every layer of the crop cube and dropping most of them; the points it gets,
and their order, must be those the filter would have kept.
"""

from __future__ import annotations

import numpy as np
import pytest

from rollocli.mapping import OccupancyMap
from tests.support import random_local_window


def _filtered(pts: np.ndarray, low_m: float, high_m: float) -> np.ndarray:
    return pts[(pts[:, 2] > low_m) & (pts[:, 2] < high_m)]


@pytest.mark.parametrize("seed", range(6))
def test_band_is_the_filtered_cube(seed: int) -> None:
    local, p, cloud = random_local_window(300 + seed)
    rng = np.random.default_rng(seed)
    # Bands on voxel centres' heights too (0.15 m, 0.25 m, …: open at both ends).
    low = float(rng.choice([p[2] - 0.125 + 0.1, 0.15, -1.0, 0.95]))
    high = float(rng.choice([p[2] + 0.125 + 0.1, 0.35, 5.0, 0.95]))
    for without in (None, cloud):
        full = local.occupied_points_m(p, 2.0, without_m=without)
        band = local.occupied_points_m(p, 2.0, without_m=without, z_range_m=(low, high))
        assert np.array_equal(band, _filtered(full, low, high))


@pytest.mark.parametrize("seed", range(3))
def test_band_keeps_the_world_walls(seed: int) -> None:
    local, p, cloud = random_local_window(300 + seed)
    c = local.center_m
    local.world_walls_m = (c[0] - 1.0, c[0] + 3.0, c[1] - 2.2, c[1] + 1.5)
    full = local.occupied_points_m(p, 2.0, without_m=cloud)
    band = local.occupied_points_m(p, 2.0, without_m=cloud, z_range_m=(0.1, 0.35))
    assert np.array_equal(band, _filtered(full, 0.1, 0.35))
    assert band.shape[0] > 0


def test_band_of_a_whole_grid_and_an_empty_band() -> None:
    rng = np.random.default_rng(9)
    m = OccupancyMap(((0.0, 0.0, 0.0), (3.0, 2.0, 1.5)))
    m.logodds[:] = rng.uniform(-1.0, 1.0, m.shape).astype(np.float32)
    m.observed[:] = True
    full = m.occupied_points_m()
    assert np.array_equal(m.occupied_points_m(z_range_m=(0.2, 0.9)), _filtered(full, 0.2, 0.9))
    assert m.occupied_points_m(z_range_m=(0.21, 0.24)).shape == (0, 3)  # no centre between
    assert m.occupied_points_m((1.0, 1.0, 0.5), 0.5, z_range_m=(3.0, 4.0)).shape == (0, 3)
