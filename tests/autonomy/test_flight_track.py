"""The take-off's own column (rollocli/autonomy/flight_track.py), against hand-computed geometry."""

from __future__ import annotations

import numpy as np

from rollocli.autonomy.flight_track import column_spare_m, takeoff_column_clear
from rollocli.config import load_profile
from rollocli.config.envelope import VehicleEnvelope
from rollocli.geometry import Box
from rollocli.mapping import MapView, OccupancyMap
from rollocli.vehicle import Mode

ENVELOPE = VehicleEnvelope.from_profile(load_profile())
R = ENVELOPE.flying_radius_m


def _view(boxes: list[Box]) -> MapView:
    m = OccupancyMap.from_boxes(boxes, ((0.0, 0.0, 0.0), (6.0, 3.0, 2.0)), 0.1)
    return MapView.build(
        m, ENVELOPE.rolling_radius_m, ENVELOPE.rolling_height_m, 0.15, ENVELOPE.half_height_m
    )


def test_a_column_beside_a_box_corner_is_not_clear_where_the_spot_is() -> None:
    view = _view([Box((1.0, 1.0, 1.0), (1.0, 1.0, 2.0))])  # corner at (1.5, 1.5)
    far = np.array([1.5 + 0.45, 1.5 + 0.45, 0.2])  # 0.64 m from the corner
    near = np.array([1.5 + 0.25, 1.5 + 0.25, 0.2])  # 0.35 m: inside the radius
    assert column_spare_m(view, far, 0.45, 0.75, R) > 0.0
    assert column_spare_m(view, near, 0.45, 0.75, R) < 0.0


def test_a_take_off_climbs_to_the_paths_first_flying_node_from_where_the_vehicle_is() -> None:
    view = _view([Box((1.0, 1.0, 1.0), (1.0, 1.0, 2.0))])  # corner at (1.5, 1.5)
    r, f = Mode.ROLLING, Mode.FLYING
    spot = (1.5 + 0.45, 1.5 + 0.45)
    nodes = [(1.95, 2.6, 0.2, r), (*spot, 0.2, r), (*spot, 0.55, f), (*spot, 0.75, f)]
    on_spot = np.array([*spot, 0.2])
    beside = np.array([1.5 + 0.22, 1.5 + 0.22, 0.2])  # 0.31 m from the corner
    assert takeoff_column_clear(view, nodes, 1, on_spot, ENVELOPE)
    assert not takeoff_column_clear(view, nodes, 1, beside, ENVELOPE)
    # No flight ahead: nothing to climb to.
    assert takeoff_column_clear(view, nodes[:2], 0, beside, ENVELOPE)
