"""The point look-up of the obstacle distance equals the full 3-D transform, voxel for voxel."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt

from rollocli.config import load_mission
from rollocli.geometry import Box
from rollocli.mapping import MapView, OccupancyMap, distance, obstacle_distance_m
from rollocli.mapping.distance import band_distance_m, surface_distance_m


def _noisy_course(seed: int) -> OccupancyMap:
    """The test course with a tenth of its voxels flipped (a map as noisy scans leave it)."""
    mission = load_mission("test_course")
    m = OccupancyMap.from_boxes(mission.boxes(), mission.bounds_m, 0.1)
    rng = np.random.default_rng(seed)
    flip = rng.random(m.shape) < 0.1
    m.logodds[flip] = -m.logodds[flip]
    m.observed[rng.random(m.shape) < 0.05] = False
    m.logodds[:, :, 0] = 3.5
    m.observed[:, :, 0] = True
    return m


@pytest.mark.parametrize("seed", [0, 1])
def test_every_voxel_of_a_noisy_course_reads_the_full_transform(seed: int) -> None:
    m = _noisy_course(seed)
    every = np.argwhere(np.ones(m.shape, dtype=bool))
    assert np.array_equal(surface_distance_m(m, every), obstacle_distance_m(m).reshape(-1))


def test_clustered_points_read_the_full_transform_near_the_block_edge() -> None:
    # A lone pillar far from a few points: the block around the points misses it, and the
    # points fall back to the whole grid; points next to it find it in their block.
    pillar = Box((3.5, 3.5, 0.5), (0.2, 0.2, 1.0), name="pillar")
    m = OccupancyMap.from_boxes([pillar], ((0.0, 0.0, 0.0), (4.0, 4.0, 2.0)), 0.1)
    full = obstacle_distance_m(m)
    rng = np.random.default_rng(3)
    for centre in ((3, 3, 5), (20, 20, 5), (33, 33, 8), (38, 2, 1)):
        q = np.clip(np.array(centre) + rng.integers(-3, 4, (40, 3)), 0, np.array(m.shape) - 1)
        assert np.array_equal(surface_distance_m(m, q), full[q[:, 0], q[:, 1], q[:, 2]])


def test_no_obstacle_is_inf_and_the_view_reads_points_as_the_grid() -> None:
    empty = OccupancyMap.from_boxes([], ((0.0, 0.0, 0.0), (2.0, 2.0, 1.0)), 0.1)
    assert np.isinf(surface_distance_m(empty, np.array([[3, 4, 2]]))).all()
    m = _noisy_course(2)
    view = MapView.build(m, 0.325, 0.45)
    points = np.array([[0.6, 0.6, 0.2], [2.2, 0.6, 0.2], [3.8, 4.5, 1.0], [9.0, 9.0, 0.2]])
    lazy = view.distance_at(points)  # by the look-up: the full grid is not computed yet
    assert "distance_m" not in view.__dict__
    idx = np.clip(m.index_of(points), 0, np.array(m.shape) - 1)
    grid = view.distance_m[idx[:, 0], idx[:, 1], idx[:, 2]].astype(float)
    assert np.array_equal(lazy[:3], grid[:3])
    assert np.isinf(lazy[3])  # outside the grid


def test_repeated_layers_share_their_transform_and_match_one_per_layer() -> None:
    m = _noisy_course(4)
    walls = load_mission("test_course")
    clean = OccupancyMap.from_boxes(walls.boxes(), walls.bounds_m, 0.1)
    for grid in (m, clean):  # the clean course repeats its wall section layer after layer
        d = band_distance_m(grid, 0.0)
        obstacle = grid.obstacle_mask()
        for k in range(1, grid.shape[2]):
            layer = obstacle[:, :, k]
            if not layer.any():
                assert np.isinf(d[:, :, k]).all()
                continue
            dk = distance_transform_edt(~layer, sampling=grid.resolution_m)
            want = np.where(layer, 0.0, np.maximum(dk - 0.05, 0.0)).astype(np.float32)
            assert np.array_equal(d[:, :, k], want)


def test_a_view_reads_the_map_as_it_was_at_its_first_read() -> None:
    # The run's map goes on being updated after a replan built the view: every distance read
    # from the view is of the map as it was at the first read, with or without the full grid.
    m = _noisy_course(5)
    points = np.array([[0.6, 0.6, 0.2], [2.2, 1.9, 0.9]])
    lazy, full = MapView.build(m, 0.325, 0.45), MapView.build(m, 0.325, 0.45)
    first = lazy.distance_at(points[:1])
    assert np.array_equal(first, full.distance_at(points[:1]))
    _ = full.distance_m  # the grid, of the map now
    m.add_boxes([Box((2.2, 1.9, 0.9), (0.3, 0.3, 0.3), name="new")])  # a later scan's wall
    assert np.array_equal(lazy.distance_at(points), full.distance_at(points))
    assert lazy.distance_at(points)[1] > 0.0  # not the new box
    assert MapView.build(m, 0.325, 0.45).distance_at(points)[1] == 0.0


@pytest.mark.parametrize("seed", [3, 4])
def test_a_kept_block_serves_a_walk_of_queries_exactly(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A follower's queries drift a few cm per call: the view keeps its block while they lie
    well inside it, builds a new one when they leave, and reads the full transform throughout."""
    m = _noisy_course(seed)
    view = MapView.build(m, 0.325, 0.45)
    full = obstacle_distance_m(m)
    rng = np.random.default_rng(seed)
    p = np.array([1.0, 0.8, 0.25])
    built: list[object] = []
    of = distance._Surface.of

    def counted(cls: object, *args: Any) -> distance._Surface:
        built.append(args)
        return of(*args)

    monkeypatch.setattr(distance._Surface, "of", classmethod(counted))
    for _ in range(60):
        p[:2] += rng.uniform(0.0, 0.15, 2)  # north-east, a metre in ~15 calls
        pts = p + rng.uniform(-0.8, 0.8, (12, 3)) * np.array([1.0, 1.0, 0.2])
        got = view.distance_at(pts)
        idx = m.index_of(pts)
        inside = m.contains_index(idx)
        c = np.clip(idx, 0, np.array(m.shape) - 1)
        expected = np.where(inside, full[c[:, 0], c[:, 1], c[:, 2]].astype(float), np.inf)
        assert np.array_equal(got, expected)
    assert 1 < len(built) < 30  # kept between calls, renewed as the walk moves on
