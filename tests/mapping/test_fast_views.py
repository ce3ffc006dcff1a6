"""The map view's speed paths against the plain code they replace, on seeded random grids.

``band_distance_m`` takes its running minimum over layers as whole-layer minima instead of
``scipy.ndimage.minimum_filter1d``, and ``SupportMap`` finds full and empty columns from
``argmin`` / ``argmax`` instead of ``all`` / ``any``; both must give exactly the old values,
since the runs' figures are compared bit for bit before and after a speed change.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt, minimum_filter1d

from rollocli.mapping import OccupancyMap, SupportMap
from rollocli.mapping.distance import band_distance_m
from rollocli.mapping.occupancy import wall_distance_m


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
