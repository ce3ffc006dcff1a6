"""Occupancy mapping: an OctoMap-like log-odds grid, its support surface and distance transform.

Pure numpy/scipy. The planners read a :class:`MapView` (grid + 3-D obstacle distance + 2.5-D
support map) of the accumulated map, and the local window's occupied voxels.
"""

from rollocli.mapping.distance import MapView, obstacle_distance_m
from rollocli.mapping.local import LocalMap
from rollocli.mapping.mapper import Mapper
from rollocli.mapping.occupancy import L_HIT, L_MAX, L_MIN, L_MISS, Bounds, OccupancyMap
from rollocli.mapping.support import SupportMap

__all__ = [
    "L_HIT",
    "L_MAX",
    "L_MIN",
    "L_MISS",
    "Bounds",
    "LocalMap",
    "MapView",
    "Mapper",
    "OccupancyMap",
    "SupportMap",
    "obstacle_distance_m",
]
