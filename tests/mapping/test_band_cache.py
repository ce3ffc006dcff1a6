"""band_distance_m reuses the transform of a layer unchanged since the grid's last view, and only
that: the result equals a fresh computation after the map changes."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from scipy.ndimage import distance_transform_edt

from rollocli.config import load_mission
from rollocli.mapping import OccupancyMap, distance
from rollocli.mapping.distance import band_distance_m


def _noisy_course(seed: int) -> OccupancyMap:
    mission = load_mission("test_course")
    m = OccupancyMap.from_boxes(mission.boxes(), mission.bounds_m, 0.1, walled=True)
    rng = np.random.default_rng(seed)
    flip = rng.random(m.shape) < 0.05
    m.logodds[flip] = -m.logodds[flip]
    m.logodds[:, :, 0] = 3.5
    return m


@pytest.mark.parametrize("seed", [0, 1])
def test_a_changed_layer_is_recomputed_and_the_others_reused(
    monkeypatch: pytest.MonkeyPatch, seed: int
) -> None:
    m = _noisy_course(seed)
    band_distance_m(m, 0.225)
    layers = [int(k) for k in np.flatnonzero(m.obstacle_mask().any(axis=(0, 1)))]
    # A new obstacle voxel in two layers (as a scan between two views leaves them).
    changed = layers[1:3]
    for k in changed:
        free = np.argwhere(~m.obstacle_mask()[:, :, k])[len(changed) * 7]
        m.logodds[free[0], free[1], k] = 3.5
        m.observed[free[0], free[1], k] = True
    calls: list[int] = []

    def counted(*args: Any, **kwargs: Any) -> Any:
        calls.append(1)
        return distance_transform_edt(*args, **kwargs)

    monkeypatch.setattr(distance, "distance_transform_edt", counted)
    again = band_distance_m(m, 0.225)
    assert 1 <= len(calls) <= len(changed)  # the unchanged layers were not transformed again
    monkeypatch.setattr(distance, "distance_transform_edt", distance_transform_edt)
    fresh = band_distance_m(m.copy(), 0.225)  # a copy starts without kept layers
    assert np.array_equal(again, fresh)


def test_a_cleared_map_does_not_reuse_stale_layers() -> None:
    m = _noisy_course(2)
    before = band_distance_m(m, 0.225)
    m.clear()  # no obstacle left: the side walls alone
    assert np.array_equal(band_distance_m(m, 0.225), band_distance_m(m.copy(), 0.225))
    m2 = _noisy_course(3)
    m.logodds[:] = m2.logodds
    m.observed[:] = m2.observed
    assert np.array_equal(band_distance_m(m, 0.225), band_distance_m(m2, 0.225))
    assert not np.array_equal(before, band_distance_m(m2, 0.225))
