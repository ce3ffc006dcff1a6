"""The rolling corridor rule's room beside the vehicle (pipeline.lateral_clearance_m)."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose

from rollocli.autonomy.pipeline import lateral_clearance_m
from rollocli.mapping import MapView, OccupancyMap


def _platform_view(stray: bool) -> MapView:
    """A 0.5 m platform (layers up to z 0.5) with a wall 0.8 m beside the axle point, and
    optionally a stray return of the platform's top just above it (layer z 0.5-0.6), 0.1 m
    behind the axle point: what the platform's seed 1 left under the vehicle's track."""
    m = OccupancyMap(((0.0, 0.0, 0.0), (4.0, 4.0, 2.0)), 0.1)
    m.observed[:] = True
    m.logodds[:] = -1.0
    m.logodds[:, :, 1:6] = 1.0  # the platform: z 0 .. 0.5 everywhere
    m.logodds[:, 28, :] = 1.0  # a wall at y 2.8 .. 2.9
    if stray:
        m.logodds[tuple(m.index_of(np.array([1.85, 2.05, 0.52])))] = 1.0
    return MapView.build(m, 0.39, 0.45, 0.15, 0.225)


AXLE = np.array([[2.05, 2.05, 0.71]])  # in layer z 0.7 .. 0.8


def test_a_stray_return_on_the_surface_rolled_on_is_not_room_beside() -> None:
    clean = lateral_clearance_m(_platform_view(False), AXLE, rolling=True)
    noisy = lateral_clearance_m(_platform_view(True), AXLE, rolling=True)
    assert_allclose(noisy, clean)
    assert_allclose(clean, [0.75], atol=1e-6)  # the wall voxel's near face


def test_flight_points_still_read_the_whole_band() -> None:
    # A cylinder flying there overlaps the stray voxel's layer: it is room it does not have.
    flying = lateral_clearance_m(_platform_view(True), AXLE)
    assert float(flying[0]) < 0.2


def test_a_wall_beside_the_vehicle_is_read_as_before() -> None:
    view = _platform_view(False)
    assert_allclose(lateral_clearance_m(view, AXLE, rolling=True), lateral_clearance_m(view, AXLE))
