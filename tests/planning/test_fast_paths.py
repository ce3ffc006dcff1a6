"""Speed-only code paths against the plain code they replace, on seeded random inputs.

Each fast path must give exactly what the slower code gave (same points, same order), since the
runs' figures are compared bit for bit before and after a speed change.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.spatial import cKDTree

from rollocli.config import load_profile
from rollocli.geometry import Box
from rollocli.mapping import LocalMap, MapView, OccupancyMap
from rollocli.planning import (
    EnergyModel,
    HybridPath,
    Lattice,
    LocalPlanner,
    ObstaclePoints,
    VehicleEnvelope,
    nearest_node_index,
)
from rollocli.planning import primitives as prim
from rollocli.planning.polynomial import hermite_weights
from rollocli.vehicle import Mode
from tests.support import random_local_window


def _thinned_by_unique(pts: np.ndarray, cell_m: float) -> np.ndarray:
    """The thinning as it was: np.unique's first index per cell, sorted."""
    cell = np.floor(pts / cell_m).astype(np.int64)
    cell -= cell.min(axis=0)
    span = cell.max(axis=0) + 1
    key = (cell[:, 0] * span[1] + cell[:, 1]) * span[2] + cell[:, 2]
    _, first = np.unique(key, return_index=True)
    return np.sort(first)


@pytest.mark.parametrize("seed", range(6))
def test_first_per_cell_matches_unique(seed: int, monkeypatch: pytest.MonkeyPatch) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4000))
    # Clustered points (many per cell, as a wall's returns) around a random offset, some far.
    pts = rng.normal(0.0, 0.3, (n, 3)) + rng.uniform(-50.0, 50.0, 3)
    pts[: n // 3] = np.round(pts[: n // 3] / 0.05) * 0.05  # points on cell boundaries too
    expected = _thinned_by_unique(pts, 0.05)
    got = prim._first_per_cell(pts, 0.05)
    assert np.array_equal(got, expected)
    assert got.shape[0] < n or n < 50  # the clusters do share cells
    # The fallback for spreads too wide for a table gives the same.
    monkeypatch.setattr(prim, "_TABLE_CELLS", 1)
    assert np.array_equal(prim._first_per_cell(pts, 0.05), expected)


def _voxels_without_cloud_as_before(
    local: LocalMap, cloud: np.ndarray, p: np.ndarray, crop: float
) -> np.ndarray:
    """The cloud's voxels removed from the occupied ones as the planner did (a lookup table)."""
    voxels = local.occupied_points_m(p, crop)
    shape = np.array(local.shape)
    vi = local.index_of(voxels)
    ci = local.index_of(cloud)
    ci = ci[local.contains_index(ci)]
    vkey = (vi[:, 0] * shape[1] + vi[:, 1]) * shape[2] + vi[:, 2]
    ckey = (ci[:, 0] * shape[1] + ci[:, 1]) * shape[2] + ci[:, 2]
    has_point = np.zeros(local.size, dtype=bool)
    has_point[ckey] = True
    return voxels[np.flatnonzero(~has_point[vkey])]


@pytest.mark.parametrize("seed", range(4))
def test_occupied_points_without_cloud_matches_lookup(seed: int) -> None:
    # A cloud partly in occupied voxels, partly outside the window and the crop cube.
    local, p, cloud = random_local_window(100 + seed)
    crop = 2.0
    expected = _voxels_without_cloud_as_before(local, cloud, p, crop)
    got = local.occupied_points_m(p, crop, without_m=cloud)
    assert np.array_equal(got, expected)
    assert got.shape[0] < local.occupied_points_m(p, crop).shape[0]  # some were removed
    # Without a centre: the whole grid (floor layer excluded), as obstacle_mask gives it.
    whole = local.occupied_points_m()
    assert np.array_equal(whole, local.voxel_centers_m(np.argwhere(local.obstacle_mask())))


def test_tree_shape_does_not_change_the_neighbours() -> None:
    """The planner's tree (midpoint splits, loose boxes) finds what scipy's default tree does."""
    rng = np.random.default_rng(7)
    cloud = rng.normal(0.0, 1.0, (4000, 3)) + np.array([5.0, 4.0, 1.0])
    planner = LocalPlanner(load_profile())
    p = np.array([5.0, 4.0, 1.0])
    obstacles = planner.obstacles(cloud, None, p, Mode.FLYING)
    assert obstacles.tree is not None
    default = cKDTree(obstacles.points_m * np.array([1.0, 1.0, obstacles.z_scale]))
    q = p + rng.normal(0.0, 1.0, (500, 3))
    for k in (1, 8):
        d_new, i_new = obstacles.tree.query(q, k=k, distance_upper_bound=0.8)
        d_old, i_old = default.query(q, k=k, distance_upper_bound=0.8)
        assert np.array_equal(d_new, d_old)
        assert np.array_equal(i_new, i_old)
    empty = ObstaclePoints.build(np.empty((0, 3)))
    assert empty.tree is None


@pytest.mark.parametrize("seed", range(4))
def test_grouping_of_end_voxels_matches_unique(seed: int) -> None:
    rng = np.random.default_rng(200 + seed)
    m = OccupancyMap(((0.0, 0.0, 0.0), (10.0, 8.0, 2.0)), 0.1)
    n = int(rng.integers(1, 6000))
    voxels = rng.integers(0, m.size, int(rng.integers(1, n + 1)))
    flat = voxels[rng.integers(0, voxels.shape[0], n)].astype(np.intp)
    expected = np.unique(flat, return_index=True, return_counts=True)
    got = m._group(flat)
    for a, b in zip(got, expected, strict=True):
        assert np.array_equal(a, b)
    assert not m._ids.any()  # the scratch is left clean for the next scan


def test_search_lists_of_lattice_copies_equal_fresh_conversions() -> None:
    """Copies of one lattice share its converted lists; each copy's weights are its own."""
    profile = load_profile()
    envelope = VehicleEnvelope.from_profile(profile)
    m = OccupancyMap.from_boxes(
        [Box((2.0, 1.5, 0.2), (0.2, 1.2, 0.4))], ((0.0, 0.0, 0.0), (4.0, 3.0, 1.6)), 0.1
    )
    view = MapView.build(m, envelope.rolling_radius_m, envelope.rolling_height_m)
    original = Lattice.build(view, envelope, EnergyModel.from_profile(profile))
    rng = np.random.default_rng(11)
    for n_changes in (0, 1, 3, original.size // 2):
        copy = dataclasses.replace(original, weight=original.weight.copy())
        flat = copy.weight.reshape(-1)
        flat[rng.integers(0, flat.shape[0], n_changes)] = rng.choice([0.0, 0.5, np.inf])
        weights, up, up_j, down_j = copy.search_lists()
        assert weights == flat.tolist()
        assert up == copy.takeoff_layer.reshape(-1).tolist()
        assert up_j == copy.takeoff_j.reshape(-1).tolist()
        assert down_j == copy.landing_j.reshape(-1).tolist()
        weights[0] = -1.0  # the search writes into its list: never into the shared one
        assert copy.search_lists()[0] == flat.tolist()


def test_nearest_node_reads_the_path_points_once_and_follows_a_grown_path() -> None:
    rng = np.random.default_rng(5)
    nodes = [(float(x), float(y), 0.2, Mode.ROLLING) for x, y in rng.uniform(0, 5, (30, 2))]
    path = HybridPath(nodes, 0.0, 0.0, 0.0, 0, 0.0, 0.0, 0.0, 0.0)
    for p in rng.uniform(0, 5, (20, 3)):
        for start in (0, 7):
            d = np.linalg.norm(path.points_m()[start:] - p, axis=1)
            assert nearest_node_index(path, p, start) == start + int(np.argmin(d))
    nodes.append((9.0, 9.0, 0.2, Mode.ROLLING))  # a path whose node list grew
    assert nearest_node_index(path, np.array([9.0, 9.0, 0.2])) == len(nodes) - 1


def test_the_set_point_weights_table_holds_hermite_weights() -> None:
    # _weights_at keeps hermite_weights at one τ per (τ, order): the same numbers, read-only,
    # and a full table is emptied rather than grown.
    prim._WEIGHTS.clear()
    for tau in (0.09, 0.3, 1.0 / 3.0, 0.09):
        for order in (0, 1, 2):
            kept = prim._weights_at(tau, order)
            np.testing.assert_array_equal(kept, hermite_weights(np.array([tau]), order))
            assert not kept.flags.writeable
    assert len(prim._WEIGHTS) == 9
    for k in range(prim._WEIGHTS_KEPT + 5):
        prim._weights_at(k / 1000.0, 0)
    assert len(prim._WEIGHTS) <= prim._WEIGHTS_KEPT
