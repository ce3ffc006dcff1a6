"""The few-ray path of ``integrate_rays`` (height sensors) against the vectorised path.

The two are two implementations of one update; on random rays (inside and outside the grid,
with and without a return, several ending in one voxel, floor returns, zero length) they must
leave the same log-odds, the same observed voxels and the same ``last_update``, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest

from rollocli.mapping import OccupancyMap
from rollocli.mapping import occupancy as occupancy_module

#: The vectorised path warns on the odd ray from outside the grid (a 0 · inf it then clips).
pytestmark = pytest.mark.filterwarnings("ignore:invalid value encountered:RuntimeWarning")

BOUNDS = ((0.0, 0.0, 0.0), (2.0, 1.5, 1.2))


def _pair(monkeypatch: pytest.MonkeyPatch) -> tuple[OccupancyMap, OccupancyMap]:
    few = OccupancyMap(BOUNDS, 0.1, walled=True)
    wide = few.copy()
    # Noisy starting values, so that clamping and the majority rule both matter.
    rng = np.random.default_rng(7)
    values = rng.uniform(-2.5, 4.0, few.logodds.shape).astype(np.float32)
    values = np.clip(values, -2.0, 3.5).astype(np.float32)
    seen = rng.random(few.observed.shape) < 0.5
    for m in (few, wide):
        m.logodds[:, :, 1:] = values[:, :, 1:]
        m.observed[:, :, 1:] = seen[:, :, 1:]
    return few, wide


def _integrate_both(
    monkeypatch: pytest.MonkeyPatch,
    few: OccupancyMap,
    wide: OccupancyMap,
    origin: np.ndarray,
    ends: np.ndarray,
    hit: np.ndarray,
) -> None:
    few.integrate_rays(origin, ends, hit)
    with monkeypatch.context() as patch:
        patch.setattr(occupancy_module, "_FEW_RAYS", 0)
        wide.integrate_rays(origin, ends, hit)


def _assert_same(few: OccupancyMap, wide: OccupancyMap) -> None:
    assert np.array_equal(few.logodds, wide.logodds)
    assert np.array_equal(few.observed, wide.observed)
    assert few.last_update is not None
    assert wide.last_update is not None
    assert np.array_equal(few.last_update[0], wide.last_update[0])
    assert np.array_equal(few.last_update[1], wide.last_update[1])


@pytest.mark.parametrize("seed", range(6))
def test_few_rays_update_is_the_vectorised_update(
    monkeypatch: pytest.MonkeyPatch, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    few, wide = _pair(monkeypatch)
    lo = np.array([-0.5, -0.5, -0.2])
    hi = np.array([2.5, 2.0, 1.6])
    for _ in range(150):
        n = int(rng.integers(1, 5))
        origin = rng.uniform([0.0, 0.0, 0.0], [2.0, 1.5, 1.2])
        if rng.random() < 0.1:
            origin = rng.uniform(lo, hi)  # outside the grid, sometimes
        ends = rng.uniform(lo, hi, (n, 3))
        kind = rng.random(n)
        ends[kind < 0.2] = ends[0]  # several rays ending in one voxel
        ends[(kind >= 0.2) & (kind < 0.3), 2] = rng.uniform(-0.04, 0.04)  # floor returns
        ends[(kind >= 0.3) & (kind < 0.35)] = origin  # zero length
        # Axis-parallel rays (the height sensors' own): a zero direction component.
        parallel = (kind >= 0.35) & (kind < 0.55)
        ends[parallel, :2] = origin[:2]
        hit = rng.random(n) < 0.7
        _integrate_both(monkeypatch, few, wide, origin, ends, hit)
        _assert_same(few, wide)


def test_height_sensor_rays_match(monkeypatch: pytest.MonkeyPatch) -> None:
    """The case it is for: straight down to the floor and straight up, a tilt of a few degrees."""
    few, wide = _pair(monkeypatch)
    rng = np.random.default_rng(3)
    for _ in range(200):
        p = rng.uniform([0.2, 0.2, 0.1], [1.8, 1.3, 1.0])
        tilt = rng.normal(0.0, 0.03, 2)
        up = np.array([tilt[0], tilt[1], 1.0]) / np.linalg.norm([tilt[0], tilt[1], 1.0])
        down_m = p[2] + rng.normal(0.0, 0.01)
        up_m = rng.uniform(0.1, 3.0)
        ends = np.array([p - up * down_m, p + up * up_m])
        hit = np.array([True, bool(rng.random() < 0.6)])
        _integrate_both(monkeypatch, few, wide, p, ends, hit)
        _assert_same(few, wide)
