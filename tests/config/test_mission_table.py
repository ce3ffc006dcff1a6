"""The mission checks' array of solids against the per-box distance it replaces (seeded)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from rollocli.config.mission import _distance_xy, _label_runs, _Solid, _SolidTable
from rollocli.geometry import Box


@pytest.mark.parametrize("seed", range(5))
def test_table_distances_equal_the_per_box_ones(seed: int) -> None:
    rng = np.random.default_rng(300 + seed)
    solids = [
        _Solid(
            f"world.boxes[{i}]",
            Box(
                (float(rng.uniform(0, 20)), float(rng.uniform(0, 20)), 0.5),
                (float(rng.uniform(0.05, 5)), float(rng.uniform(0.05, 5)), 1.0),
                yaw_rad=float(rng.choice([0.0, math.pi / 2, rng.uniform(-math.pi, math.pi)])),
                name=f"box-{i}",
            ),
            0.0,
            1.0,
            True,
            False,
        )
        for i in range(int(rng.integers(1, 60)))
    ]
    table = _SolidTable.of(solids)
    for x, y in rng.uniform(-2, 22, (40, 2)):
        expected = np.array([_distance_xy(s.box, float(x), float(y)) for s in solids])
        got = table.distance_xy(float(x), float(y))
        assert np.array_equal(got, expected)  # bit for bit: the checks compare with a threshold
    # Some points fall inside a box (distance 0) and some outside.
    centre = solids[0].box.center_m
    assert table.distance_xy(centre[0], centre[1])[0] == 0.0


@pytest.mark.parametrize("seed", range(5))
def test_labels_of_merged_layers_group_cells_as_the_whole_raster(seed: int) -> None:
    rng = np.random.default_rng(400 + seed)
    # A few distinct layers, each repeated: a wall's section, windows, an empty top.
    distinct = rng.random((int(rng.integers(1, 5)), 30, 25)) < 0.55
    repeat = rng.integers(1, 5, distinct.shape[0])
    mask = np.repeat(distinct, repeat, axis=0)
    if seed == 0:
        mask[-2:] = False  # empty layers on top
    full, _ = ndimage.label(mask)
    labels, run_of_layer = _label_runs(mask)
    assert labels.shape[0] <= distinct.shape[0] + 1 < mask.shape[0] + 1
    merged = labels[run_of_layer]  # each layer's labels, through its run
    assert np.array_equal(merged > 0, mask)
    # The same partition: a one-to-one map between the two labelings on the free cells.
    pairs = {(int(a), int(b)) for a, b in zip(full[mask], merged[mask], strict=True)}
    assert len({a for a, _ in pairs}) == len({b for _, b in pairs}) == len(pairs)
