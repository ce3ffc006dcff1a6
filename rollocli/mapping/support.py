"""The 2.5-D support map: the surface the vehicle rolls on, and where it can roll.

For every (x, y) column of an occupancy grid the **support** is the contiguous run of occupied
voxels that starts at the floor layer: its top is the surface a wheel rests on (the floor, 0 m, or
the top of a platform, an obstacle or a wall). Everything occupied above the first free voxel over
that run is overhead (a ceiling, a tunnel roof, a table top).

A column is an **edge** when its surface is more than ``max_step_m`` above one of its 8 neighbours
(the upper side of a step: a wall, an obstacle, a platform's rim), and **low** when the headroom
from its surface to the next occupied voxel above is less than the rolling vehicle's height. The
rolling obstacle distance is the 2-D Euclidean distance transform to the nearest edge or low column;
a column is rollable when that distance is at least the rolling half-width. So the floor under the
wheels never counts as an obstacle, a wall or a 0.4 m box does, and rolling off a platform's rim is
as forbidden as rolling into a wall. A walled grid's sides (a mission's world,
:attr:`OccupancyMap.walls_m`) are edges as well.

Unknown columns (no observed voxel above the floor) count as the flat floor with open headroom:
optimistic, so planners may cross unknown space (at a cost they state).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import distance_transform_edt, minimum_filter

from rollocli.mapping.occupancy import OccupancyMap, wall_distance_m

__all__ = ["SupportMap"]


@dataclass(frozen=True)
class SupportMap:
    """Support surface and rollability per (x, y) cell of an occupancy grid.

    Attributes:
        origin_m: (2,) world x, y of the corner of cell (0, 0).
        resolution_m: cell size.
        height_m: (nx, ny) world z of the support surface.
        headroom_m: (nx, ny) free height above the surface (to the next occupied voxel, or to
            the top of the grid).
        edge: (nx, ny) bool, upper side of a step higher than ``max_step_m``.
        distance_m: (nx, ny) distance from the cell centre to the nearest edge or low cell
            (to its near face: centre distance - resolution/2), metres; inf if there is none.
        rollable: (nx, ny) bool, ``distance_m >= rolling_radius_m``.
        known: (nx, ny) bool, the column has an observed voxel above the floor.
        max_step_m: the step height the wheels climb.
    """

    origin_m: NDArray[np.float64]
    resolution_m: float
    height_m: NDArray[np.float64]
    headroom_m: NDArray[np.float64]
    edge: NDArray[np.bool_]
    distance_m: NDArray[np.float64]
    rollable: NDArray[np.bool_]
    known: NDArray[np.bool_]
    max_step_m: float

    @classmethod
    def from_occupancy(
        cls,
        m: OccupancyMap,
        rolling_radius_m: float,
        rolling_height_m: float,
        max_step_m: float = 0.1,
    ) -> SupportMap:
        """Classify the columns of ``m``.

        Args:
            m: the occupancy grid (layer 0 is the floor).
            rolling_radius_m: half-width of the rolling vehicle (wheel track/2 + wheel width/2).
            rolling_height_m: height the rolling vehicle needs above its surface.
            max_step_m: largest step the wheels climb (0.1 m: one voxel, half a wheel radius).
        """
        res = m.resolution_m
        occ = m.occupied
        occ[:, :, 0] = True
        nz = occ.shape[2]
        # Length of the contiguous occupied run from the floor layer up: the first free layer,
        # or every layer when the column is full. The floor layer is occupied, so the first
        # free layer is never 0, and argmin's 0 means a full column (no reduction with all()).
        first_free = np.argmin(occ, axis=2)
        top = np.where(first_free == 0, nz, first_free).astype(np.intp)
        height = m.origin_m[2] + top * res
        k = np.arange(nz)
        above = occ & (k[None, None, :] >= top[:, :, None])
        # Nothing above layer 0 (top >= 1): argmax's 0 means no occupied voxel above the run.
        first_above = np.argmax(above, axis=2)
        first = np.where(first_above > 0, first_above, nz)
        headroom = (first - top) * res
        lowest_nb = minimum_filter(height, size=3, mode="nearest")
        edge = height - lowest_nb > max_step_m + 1e-6
        low = headroom < rolling_height_m - 1e-6
        blocked = edge | low
        if blocked.any():
            dist = distance_transform_edt(~blocked) * res
            dist = np.where(blocked, 0.0, np.maximum(dist - 0.5 * res, 0.0))
        else:
            dist = np.full(height.shape, np.inf)
        walls = wall_distance_m(m)
        if walls is not None:  # a walled world: its sides are edges too
            dist = np.minimum(dist, walls.astype(float))
        known = np.asarray(m.observed[:, :, 1:].any(axis=2), dtype=bool)
        return cls(
            origin_m=m.origin_m[:2].copy(),
            resolution_m=res,
            height_m=height,
            headroom_m=headroom,
            edge=edge,
            distance_m=dist,
            rollable=dist >= rolling_radius_m,
            known=known,
            max_step_m=max_step_m,
        )

    def cell_of(self, xy_m: ArrayLike) -> NDArray[np.intp]:
        """Return (…, 2) cell indices of world x, y point(s), clipped into the grid."""
        xy = np.asarray(xy_m, dtype=float)[..., :2]
        ij = np.floor((xy - self.origin_m) / self.resolution_m).astype(np.intp)
        hi = np.array(self.height_m.shape) - 1
        return np.asarray(np.clip(ij, 0, hi), dtype=np.intp)

    def height_at(self, xy_m: ArrayLike) -> NDArray[np.float64]:
        """Return the support height (…) under world x, y point(s)."""
        ij = self.cell_of(xy_m)
        return np.asarray(self.height_m[ij[..., 0], ij[..., 1]], dtype=float)

    def rollable_at(self, xy_m: ArrayLike) -> NDArray[np.bool_]:
        """Return whether the vehicle can roll centred at world x, y point(s)."""
        ij = self.cell_of(xy_m)
        return np.asarray(self.rollable[ij[..., 0], ij[..., 1]], dtype=bool)
