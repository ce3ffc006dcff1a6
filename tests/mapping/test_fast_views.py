"""The map's speed paths against the plain code they replace, on seeded random grids and boxes.

``band_distance_m`` takes its running minimum over layers as whole-layer minima instead of
``scipy.ndimage.minimum_filter1d``, and ``SupportMap`` finds full and empty columns from
``argmin`` / ``argmax`` instead of ``all`` / ``any``; ``OccupancyMap.add_boxes`` works out each
box's voxel bounds in Python floats and sets the voxels with ``np.copyto``. All must give exactly
the old values, since the runs' figures are compared bit for bit before and after a speed change.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt, minimum_filter1d

from rollocli.geometry import Box
from rollocli.mapping import OccupancyMap, SupportMap
from rollocli.mapping.distance import band_distance_m
from rollocli.mapping.occupancy import L_MAX, wall_distance_m


def _random_grid(seed: int, *, walled: bool) -> OccupancyMap:
    rng = np.random.default_rng(500 + seed)
    m = OccupancyMap(((0.0, 0.0, 0.0), (2.3, 1.9, 1.6)), walled=walled)
    m.logodds[:] = np.where(rng.random(m.shape) < 0.04, 1.0, -1.0).astype(np.float32)
    m.observed[:] = rng.random(m.shape) < 0.8
    m.logodds[4:7, 3:5, :] = 1.0  # a full column block
    m.observed[4:7, 3:5, :] = True
    m.logodds[10:12, 9:12, 1:] = -1.0  # empty columns
    return m


def _band_as_before(m: OccupancyMap, half_height_m: float) -> np.ndarray:
    """Per-layer EDTs, then minimum_filter1d over the band, then the walls (the old code)."""
    obstacle = m.obstacle_mask()
    res = m.resolution_m
    nz = m.shape[2]
    d = np.full((nz, m.shape[0], m.shape[1]), np.inf, dtype=np.float32)
    for k in range(nz):
        layer = obstacle[:, :, k]
        if layer.any():
            dk = distance_transform_edt(~layer, sampling=res)
            d[k] = np.where(layer, 0.0, np.maximum(dk - 0.5 * res, 0.0))
    reach = max(0, math.ceil(half_height_m / res - 0.5 - 1e-9))
    if reach > 0 and nz > 1:
        size = min(2 * reach + 1, 2 * nz - 1)
        d = minimum_filter1d(d, size=size, axis=0, mode="constant", cval=np.inf)
    out = np.ascontiguousarray(d.transpose(1, 2, 0))
    walls = wall_distance_m(m)
    return out if walls is None else np.minimum(out, walls[:, :, None]).astype(np.float32)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("half_height_m", [0.0, 0.1, 0.225, 0.5, 3.0])
def test_band_distance_matches_the_filter(seed: int, half_height_m: float) -> None:
    m = _random_grid(seed, walled=seed % 2 == 0)
    got = band_distance_m(m, half_height_m)
    expected = _band_as_before(m, half_height_m)
    assert got.dtype == np.float32
    assert got.flags["C_CONTIGUOUS"]
    assert np.array_equal(got, expected)
    # The second view of the same grid (its kept layers reused) gives the same again.
    assert np.array_equal(band_distance_m(m, half_height_m), expected)


@pytest.mark.parametrize("seed", range(6))
def test_support_columns_match_all_and_any(seed: int) -> None:
    m = _random_grid(seed, walled=True)
    support = SupportMap.from_occupancy(m, 0.325, 0.3, 0.1)
    occ = m.occupied
    occ[:, :, 0] = True
    nz = occ.shape[2]
    top = np.where(occ.all(axis=2), nz, np.argmin(occ, axis=2))
    above = occ & (np.arange(nz)[None, None, :] >= top[:, :, None])
    first = np.where(above.any(axis=2), np.argmax(above, axis=2), nz)
    assert np.array_equal(support.height_m, m.origin_m[2] + top * m.resolution_m)
    assert np.array_equal(support.headroom_m, (first - top) * m.resolution_m)
    assert (top == nz).any()  # full columns were there
    assert (first == nz).any()  # and open ones


def _add_boxes_as_before(m: OccupancyMap, boxes: list[Box]) -> None:
    """The array version of ``OccupancyMap.add_boxes`` (numpy corners, boolean assignment)."""
    res = m.resolution_m
    shape = np.array(m.shape)
    for box in boxes:
        c = np.asarray(box.center_m, dtype=float)
        half = 0.5 * np.asarray(box.size_m, dtype=float)
        cy, sy = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
        ext = np.array(
            [abs(cy) * half[0] + abs(sy) * half[1], abs(sy) * half[0] + abs(cy) * half[1]]
        )
        ext3 = np.array([ext[0], ext[1], half[2]])
        lo = np.clip(m.index_of(c - ext3 - res), 0, shape)
        hi = np.clip(m.index_of(c + ext3 + res) + 1, 0, shape)
        if np.any(hi <= lo):
            continue
        xs = m.origin_m[0] + (np.arange(lo[0], hi[0]) + 0.5) * res
        ys = m.origin_m[1] + (np.arange(lo[1], hi[1]) + 0.5) * res
        zs = m.origin_m[2] + (np.arange(lo[2], hi[2]) + 0.5) * res
        rel_x = (xs - c[0])[:, None]
        rel_y = (ys - c[1])[None, :]
        local_x = cy * rel_x + sy * rel_y
        local_y = -sy * rel_x + cy * rel_y
        tol = 0.5 * res - 1e-9
        footprint = (np.abs(local_x) < half[0] + tol) & (np.abs(local_y) < half[1] + tol)
        layers = np.abs(zs - c[2]) < half[2] + tol
        inside = footprint[:, :, None] & layers[None, None, :]
        sub = (slice(lo[0], hi[0]), slice(lo[1], hi[1]), slice(lo[2], hi[2]))
        m.logodds[sub][inside] = L_MAX
        m.observed[sub][inside] = True


@pytest.mark.parametrize("seed", range(4))
def test_add_boxes_marks_the_voxels_the_array_version_marked(seed: int) -> None:
    # Yawed, axis-aligned, thin, partly outside the grid and wholly outside it, on a grid whose
    # origin is not a multiple of the resolution.
    rng = np.random.default_rng(900 + seed)
    bounds = ((-0.37, 0.21, 0.0), (4.1, 3.3, 1.7))
    boxes = [
        Box(
            (
                float(rng.uniform(-1.0, 5.0)),
                float(rng.uniform(-0.5, 4.0)),
                float(rng.uniform(0, 2)),
            ),
            (
                float(rng.uniform(0.02, 2.0)),
                float(rng.uniform(0.02, 2.0)),
                float(rng.uniform(0.02, 1.5)),
            ),
            yaw_rad=float(
                rng.choice([0.0, math.pi / 2, -math.pi / 2, math.pi, rng.uniform(-3, 3)])
            ),
        )
        for _ in range(60)
    ]
    fast, slow = OccupancyMap(bounds), OccupancyMap(bounds)
    fast.add_boxes(boxes)
    _add_boxes_as_before(slow, boxes)
    assert fast.observed.any()
    np.testing.assert_array_equal(fast.logodds, slow.logodds)
    np.testing.assert_array_equal(fast.observed, slow.observed)
