"""The flying clearance's candidate arithmetic against the masked form it replaces.

``LocalPlanner._cylinder_distance`` gathers its candidates candidate-major with an inf appended
for the missing ones instead of masking them; on seeded clouds (dense walls, sparse points, fewer
points than candidates) it must give exactly the masked form's clearances.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.planning import LocalPlanner, ObstaclePoints
from rollocli.planning.primitives import _CANDIDATES
from rollocli.vehicle import Mode


def _masked(planner: LocalPlanner, obstacles: ObstaclePoints, q: np.ndarray) -> np.ndarray:
    """Every query point's clearance, the candidates masked as the planner did before."""
    o = planner.options
    R, H = planner.radius_m(Mode.FLYING), planner.half_height_m()
    s = obstacles.z_scale
    assert obstacles.tree is not None
    bound = math.hypot(o.buffer_m, (H + max(o.buffer_m - R, 0.0)) * s) + 1e-9
    n = obstacles.points_m.shape[0]
    k = min(_CANDIDATES, n)
    _, idx = obstacles.tree.query(q * np.array([1.0, 1.0, s]), k=k, distance_upper_bound=bound)
    idx = np.asarray(idx).reshape(q.shape[0], k)
    valid = idx < n
    rel = obstacles.points_m[np.where(valid, idx, 0)] - q[:, None, :]
    gap = np.maximum(np.hypot(rel[..., 0], rel[..., 1]) - R, np.abs(rel[..., 2]) - H)
    d = np.where(valid, R + gap, np.inf).min(axis=1)
    return np.where(d < o.buffer_m, d, np.inf)


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("points", [3, 60, 4000])
def test_clearances_match_the_masked_candidates(seed: int, points: int) -> None:
    rng = np.random.default_rng(700 + seed)
    planner = LocalPlanner(load_profile())
    p = np.array([2.0, 1.0, 0.8])
    # A wall 0.6 m away (dense) plus scattered points.
    wall = np.column_stack(
        [np.full(points, 2.6), rng.uniform(0.0, 2.0, points), rng.uniform(0.0, 1.6, points)]
    )
    cloud = np.vstack([wall[: points // 2], p + rng.normal(0.0, 0.8, (points - points // 2, 3))])
    obstacles = planner.obstacles(cloud, None, p, Mode.FLYING)
    q = p + rng.normal(0.0, 0.5, (500, 3))
    expected = _masked(planner, obstacles, q)
    for near_fraction in (0.0, 1.0):  # both of the planner's paths to the candidates
        planner._near_fraction = near_fraction
        got = planner._cylinder_distance(obstacles, q)
        assert np.array_equal(got, expected)
    assert np.isfinite(expected).any() or points < 10
