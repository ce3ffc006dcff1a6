"""The take-off's own column: a take-off climbs where the vehicle is, not where the plan put it.

Why: a take-off is asked for within 0.25 m of the planned spot (``AutonomyOptions.
transition_distance_m``) and climbs where the vehicle stands. In issue 10 B's CORNER_79 it stood
0.15 m off the spot, 0.35 m from the box's corner, where a lidar voxel beside the corner left the
climb no room at all (0.175 m): the vehicle sat on its wheels at hover thrust for 3.4 s, drifting
0.13 m each way, and lifted off towards the box. :func:`takeoff_column_clear` asks the lattice's
own take-off rule of the vehicle's column; where it fails, the vehicle rolls on to the spot,
whose column the lattice checked.

The flight's tracking of the path (the set-point on the path, cross-track error corrected) was
built here too and left out: on the test course it moved seed 45's third hop into a wall at its
landing (the README's design note "Tight flight passages (issue 10 B)" says what was tried).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from rollocli.config.envelope import VehicleEnvelope
from rollocli.mapping.distance import MapView
from rollocli.vehicle import Mode

__all__ = ["column_spare_m", "takeoff_column_clear"]

Vec = NDArray[np.float64]


def column_spare_m(
    view: MapView | None, p: Vec, z_from_m: float, z_to_m: float, radius_m: float
) -> float:
    """Least flight clearance beyond ``radius_m`` in the column over ``p``'s x-y from
    ``z_from_m`` to ``z_to_m`` (the band distance of its voxels); inf without a view, -inf
    where the column leaves the map."""
    if view is None:
        return math.inf
    m = view.occupancy
    zs = np.arange(z_from_m, max(z_to_m, z_from_m) + 1e-9, m.resolution_m)
    pts = np.column_stack([np.full(len(zs), p[0]), np.full(len(zs), p[1]), zs])
    idx = m.index_of(pts)
    if not bool(np.all(m.contains_index(idx))):
        return -math.inf
    free = view.flight_distance_m[idx[:, 0], idx[:, 1], idx[:, 2]]
    return float(np.min(free)) - radius_m


def takeoff_column_clear(
    view: MapView | None,
    nodes: Sequence[tuple[float, float, float, Mode]],
    index: int,
    p: Vec,
    envelope: VehicleEnvelope,
) -> bool:
    """Whether a take-off from ``p`` climbs clear: the lattice's take-off rule (the cylinder
    fits every voxel of the column from where its bottom clears the ground up to the path's
    first flying node ahead of ``index``) asked of the vehicle's own column."""
    first = next((n for n in nodes[max(index, 0) :] if n[3] is Mode.FLYING), None)
    if first is None:
        return True
    bottom = float(p[2]) - envelope.wheel_radius_m + envelope.half_height_m
    return column_spare_m(view, p, bottom, float(first[2]), envelope.flying_radius_m) >= 0.0
