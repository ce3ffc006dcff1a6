"""Euclidean distance transform of the occupancy grid and the map view the planners read.

The paper updates its EDT incrementally with a brushfire (dynamicEDT3D, Lau et al. 2013). rollo
recomputes it from scratch with ``scipy.ndimage.distance_transform_edt`` at map rate: on a
test-course-sized grid that is faster than the octree-based dynamicEDT3D of ``octomap-python``
(measured; see the README's design notes), and it has no extra dependency.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import distance_transform_edt

from rollocli.mapping.occupancy import OccupancyMap, wall_distance_m
from rollocli.mapping.support import SupportMap

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

__all__ = ["MapView", "band_distance_m", "obstacle_distance_m", "surface_distance_m"]


def obstacle_distance_m(m: OccupancyMap) -> NDArray[np.float32]:
    """Return the distance (nx, ny, nz) from each voxel centre to the nearest obstacle voxel.

    Obstacles are the occupied voxels above the floor layer (the floor is support). The value is
    the centre-to-centre distance minus half a voxel, i.e. to the obstacle voxel's near face along
    an axis; 0 inside obstacles; inf everywhere when there is no obstacle. Unknown voxels count as
    free (the planners add their own cost for unknown space). A walled grid's sides
    (:attr:`OccupancyMap.walls_m`) count as obstacles.
    """
    return _walled(_edt(m.obstacle_mask(), m.resolution_m), wall_distance_m(m))


def _walled(d: NDArray[np.float32], walls: NDArray[np.float32] | None) -> NDArray[np.float32]:
    """``d`` (nx, ny, nz), or (N,) at voxels given with ``walls`` already looked up there, no
    farther than the world's side walls (the nearest of two obstacle sets is the nearer one)."""
    if walls is None:
        return d
    w = walls[:, :, None] if d.ndim == 3 else walls
    return np.minimum(d, w).astype(np.float32)


def _edt(obstacle: NDArray[np.bool_], res: float) -> NDArray[np.float32]:
    """:func:`obstacle_distance_m` of an obstacle mask."""
    if not obstacle.any():
        return np.full(obstacle.shape, np.inf, dtype=np.float32)
    d = distance_transform_edt(~obstacle, sampling=res).astype(np.float32)
    return np.where(obstacle, np.float32(0.0), np.maximum(d - 0.5 * res, 0.0)).astype(np.float32)


def band_distance_m(m: OccupancyMap, half_height_m: float) -> NDArray[np.float32]:
    """Horizontal clearance of a flat cylinder centred at each voxel (nx, ny, nz), metres.

    The value at voxel (i, j, k) is the horizontal distance from its centre to the nearest
    obstacle voxel (near face, as :func:`obstacle_distance_m`) among the layers within
    ``half_height_m`` of layer k (the voxels a cylinder of that half height centred there
    overlaps): a cylinder of radius r fits there when the value is at least r. A walled grid's
    sides (:attr:`OccupancyMap.walls_m`) count as obstacles in every layer. One 2-D distance
    transform per layer that holds an obstacle (scipy's EDT; six times faster than one 3-D EDT
    with a vertical spacing that keeps the layers apart), then a running minimum over the band.
    """
    obstacle = m.obstacle_mask()
    walls = wall_distance_m(m)
    if not obstacle.any():
        return _walled(np.full(m.shape, np.inf, dtype=np.float32), walls)
    res = m.resolution_m
    nz = m.shape[2]
    # Layer-major (nz, nx, ny) copies: each layer is then contiguous for the transform, the
    # comparisons and the copies (a layer of the (nx, ny, nz) grid is strided by nz).
    obstacle_t = np.ascontiguousarray(obstacle.transpose(2, 0, 1))
    d = np.full(obstacle_t.shape, np.inf, dtype=np.float32)
    previous = -1
    # The last view's layers of this grid: a layer whose obstacles did not change since keeps
    # its transform (the map changes only where the vehicle scanned in the last half second).
    # Neither array is written after this call, so the views themselves are kept.
    kept = m.band_layers
    fresh: dict[int, tuple[NDArray[np.bool_], NDArray[np.float32]]] = {}
    for k in np.flatnonzero(obstacle_t.reshape(nz, -1).any(axis=1)).tolist():
        layer = obstacle_t[k]
        old = kept.get(k)
        if previous >= 0 and np.array_equal(layer, obstacle_t[previous]):
            d[k] = d[previous]  # walls: the same section layer after layer
        elif old is not None and np.array_equal(layer, old[0]):
            d[k] = old[1]
        else:
            dk = distance_transform_edt(~layer, sampling=res)
            d[k] = np.where(layer, 0.0, np.maximum(dk - 0.5 * res, 0.0))
        fresh[k] = (layer, d[k])
        previous = k
    kept.clear()
    kept.update(fresh)
    # Layers a cylinder centred in layer k overlaps: |z_k' - z_k| < half_height + res/2.
    # The walls are the same in every layer: the band's minimum of them is themselves.
    reach = max(0, math.ceil(half_height_m / res - 0.5 - 1e-9))
    if reach > 0 and nz > 1:
        # The running minimum over layers k - reach … k + reach (none beyond the grid), as
        # whole-layer minima: minimum_filter1d's values, in a few passes instead of its line
        # by line filter.
        band = d.copy()
        for r in range(1, min(reach, nz - 1) + 1):
            np.minimum(band[r:], d[:-r], out=band[r:])
            np.minimum(band[:-r], d[r:], out=band[:-r])
        d = band
    out = np.ascontiguousarray(d.transpose(1, 2, 0))
    if walls is not None:
        np.minimum(out, walls[:, :, None], out=out)  # _walled's values, in place
    return out


@dataclass(frozen=True)
class MapView:
    """What the global planner reads: the grid, its 3-D obstacle distance and its support map.

    Attributes:
        occupancy: the occupancy grid (not copied: do not update it while planning on the view).
        distance_m: (nx, ny, nz) output of :func:`obstacle_distance_m` (lazy: the planners
            read the envelope's :attr:`flight_distance_m`).
        support: the 2.5-D support map of the same grid.
        flight_distance_m: (nx, ny, nz) :func:`band_distance_m` for the vehicle's half height:
            where its cylinder fits in flight.
    """

    occupancy: OccupancyMap
    support: SupportMap
    flight_distance_m: NDArray[np.float32]

    @functools.cached_property
    def distance_m(self) -> NDArray[np.float32]:
        """(nx, ny, nz) :func:`obstacle_distance_m` of the grid (computed when first asked)."""
        grid = _edt(self._obstacles, self.occupancy.resolution_m)
        return _walled(grid, wall_distance_m(self.occupancy))

    @functools.cached_property
    def _obstacles(self) -> NDArray[np.bool_]:
        """The grid's obstacle voxels as they were when a distance was first asked for.

        The grid goes on being updated after the view is built; :attr:`distance_m` and
        :meth:`distance_at` both read this copy, so that every distance read from one view is
        of one moment of the map (the first read's), the grid computed or not.
        """
        return self.occupancy.obstacle_mask()

    @classmethod
    def build(
        cls,
        m: OccupancyMap,
        rolling_radius_m: float,
        rolling_height_m: float,
        max_step_m: float = 0.1,
        half_height_m: float = 0.225,
    ) -> MapView:
        """Compute the distance transforms and the support map of ``m`` (the map-rate work).

        ``half_height_m``: the vehicle envelope's half height, for :attr:`flight_distance_m`.
        """
        return cls(
            occupancy=m,
            support=SupportMap.from_occupancy(m, rolling_radius_m, rolling_height_m, max_step_m),
            flight_distance_m=band_distance_m(m, half_height_m),
        )

    def distance_at(self, p_world_m: ArrayLike) -> NDArray[np.float64]:
        """Return the obstacle distance at world point(s) (…, 3); inf outside the grid.

        The value of :attr:`distance_m` at the points' voxels. Unless that grid is already
        computed, the points are looked up in a k-d tree of the obstacles' surface voxels
        instead (:func:`surface_distance_m`): a path's few hundred points do not need the 3-D
        transform of the whole map.
        """
        m = self.occupancy
        idx = m.index_of(p_world_m)
        inside = m.contains_index(idx)
        hi = np.array(m.shape) - 1
        c = np.clip(idx, 0, hi)
        if "distance_m" in self.__dict__:
            d = self.distance_m[c[..., 0], c[..., 1], c[..., 2]]
        else:
            voxels = c.reshape(-1, 3)
            d = _surface_distance(self._obstacles, m.resolution_m, voxels, self._blocks)
            d = _walled(d, _wall_distance_at(m, voxels))
            d = d.reshape(c.shape[:-1])
        out = np.where(inside, d.astype(float), np.inf)
        if m.walls_m is not None:  # beyond the world's side walls is inside them
            x0, x1, y0, y1 = m.walls_m
            p = np.asarray(p_world_m, dtype=float)
            beyond = (p[..., 0] < x0) | (p[..., 0] > x1) | (p[..., 1] < y0) | (p[..., 1] > y1)
            out = np.where(beyond, 0.0, out)
        return np.asarray(out, dtype=float)

    @functools.cached_property
    def _blocks(self) -> list[_Surface]:
        """The last surface block :meth:`distance_at` built (of :attr:`_obstacles`), kept: the
        local follower asks about nearly the same few points ten times a second."""
        return []


def _kd_tree(points: NDArray[np.intp]) -> cKDTree:
    """``scipy.spatial.cKDTree(points)``, with scipy.spatial imported on the first call.

    Not at the top of the module: ``rollo plan`` and the mission checks never look a distance up
    through a tree, and scipy.spatial's import (about 0.1 s of CPU, its k-d tree, Qhull and
    scipy.sparse) was a twentieth of a tiled test course's whole ``rollo plan``.
    """
    from scipy.spatial import cKDTree  # noqa: PLC0415

    return cKDTree(points)


#: How far around the query points (voxels, x and y) :func:`surface_distance_m` looks first.
_CROP_VOXELS = 16
#: A kept block is built this much wider (voxels, x and y), so that the next queries, a few
#: centimetres on, still lie :data:`_CROP_VOXELS` inside it.
_KEEP_VOXELS = 8


@dataclass(frozen=True)
class _Surface:
    """The obstacle voxels of a block of a grid with a free 6-neighbour, and a k-d tree over them.

    The nearest obstacle voxel to a free voxel always has a free neighbour (its neighbour one step
    towards the free voxel is nearer, so it is not an obstacle), so these are the only candidates.
    The block spans x ``lo[0]:hi[0]``, y ``lo[1]:hi[1]`` and every layer; outside it counts as
    obstacle when telling the surface (the step towards a query inside the block stays inside).
    """

    obstacle: NDArray[np.bool_]
    indices: NDArray[np.intp]
    tree: cKDTree | None
    lo: tuple[int, int]
    hi: tuple[int, int]

    @classmethod
    def of(
        cls,
        grid: NDArray[np.bool_],
        lo: tuple[int, int] = (0, 0),
        hi: tuple[int, int] | None = None,
    ) -> _Surface:
        """The surface of the obstacle mask ``grid`` in the block ``lo``–``hi`` (x, y)."""
        hi = (grid.shape[0], grid.shape[1]) if hi is None else hi
        obstacle = grid[lo[0] : hi[0], lo[1] : hi[1]]
        interior = obstacle.copy()  # all six neighbours obstacles (outside the block counts)
        for axis in range(3):
            before = [slice(None)] * 3
            after = [slice(None)] * 3
            before[axis], after[axis] = slice(None, -1), slice(1, None)
            interior[tuple(before)] &= obstacle[tuple(after)]
            interior[tuple(after)] &= obstacle[tuple(before)]
        surface = obstacle & ~interior
        # np.argwhere's indices (C order) from the flat ones, as OccupancyMap.occupied_points_m
        # does: argwhere is several times slower on a block of this size.
        _, sy, sz = surface.shape
        ij, k = np.divmod(np.flatnonzero(surface), sz)
        i, j = np.divmod(ij, sy)
        indices = np.stack([i + lo[0], j + lo[1], k], axis=1)
        tree = _kd_tree(indices) if indices.shape[0] else None
        return cls(obstacle, indices, tree, lo, hi)

    def holds(
        self, q_lo: tuple[int, int], q_hi: tuple[int, int], margin: int, shape: tuple[int, ...]
    ) -> bool:
        """Whether queries spanning ``q_lo``–``q_hi`` (x, y) lie ``margin`` inside the block
        (or the block reaches the grid's edge on that side)."""
        for axis in (0, 1):
            if self.lo[axis] > 0 and q_lo[axis] - margin < self.lo[axis]:
                return False
            if self.hi[axis] < shape[axis] and q_hi[axis] + margin + 1 > self.hi[axis]:
                return False
        return True

    def nearest(self, voxels: NDArray[np.intp], shape: tuple[int, int, int]) -> NDArray[np.intp]:
        """Index into :attr:`indices` of the nearest surface voxel to each voxel (N, 3) of the
        block, or -1 where an obstacle outside the block could be as near."""
        out = np.full(voxels.shape[0], -1, dtype=np.intp)
        if self.tree is None:
            return out
        dist, nearest = self.tree.query(voxels)
        # Distance (voxels) from each query to the nearest voxel outside the block in x or y;
        # no limit on a side where the block reaches the grid's edge.
        room = np.full(voxels.shape[0], np.inf)
        for axis in (0, 1):
            if self.lo[axis] > 0:
                room = np.minimum(room, voxels[:, axis] - self.lo[axis] + 1)
            if self.hi[axis] < shape[axis]:
                room = np.minimum(room, self.hi[axis] - voxels[:, axis])
        exact = np.flatnonzero(dist < room)
        out[exact] = nearest[exact]
        return out


def surface_distance_m(m: OccupancyMap, voxels: NDArray[np.intp]) -> NDArray[np.float32]:
    """:func:`obstacle_distance_m` at the (N, 3) voxel indices ``voxels`` only.

    The nearest obstacle voxel comes from a k-d tree over the obstacles' surface voxels (exact on
    integer indices), first in the block of the grid around the query points, then in the whole
    grid for the queries an obstacle outside that block could be nearer to. The distance is then
    computed from that voxel's offset with scipy's own arithmetic (offset × resolution, squared,
    summed x, y, z, square root, float32), so it is the value of the full transform. Where two
    obstacle voxels are equally near the two may differ in the last bit of the float64 distance,
    which the float32 result does not keep (``tests/mapping/test_obstacle_lookup.py`` checks a
    noisy course's whole grid, voxel for voxel).
    """
    return _walled(
        _surface_distance(m.obstacle_mask(), m.resolution_m, voxels), _wall_distance_at(m, voxels)
    )


def _wall_distance_at(m: OccupancyMap, voxels: NDArray[np.intp]) -> NDArray[np.float32] | None:
    """:func:`~rollocli.mapping.occupancy.wall_distance_m` at (N, 3) voxel indices only (the
    follower asks about a few points ten times a second: not the whole grid's columns)."""
    if m.walls_m is None:
        return None
    x0, x1, y0, y1 = m.walls_m
    centre = m.origin_m[:2] + (voxels[:, :2] + 0.5) * m.resolution_m
    dx = np.minimum(centre[:, 0] - x0, x1 - centre[:, 0])
    dy = np.minimum(centre[:, 1] - y0, y1 - centre[:, 1])
    return np.asarray(np.maximum(np.minimum(dx, dy), 0.0), dtype=np.float32)


def _surface_distance(
    obstacle: NDArray[np.bool_],
    res: float,
    voxels: NDArray[np.intp],
    kept: list[_Surface] | None = None,
) -> NDArray[np.float32]:
    """:func:`surface_distance_m` on an obstacle mask.

    ``kept``: a one-block cache (of this mask): its block is used when the queries lie at least
    :data:`_CROP_VOXELS` inside it, else a new block :data:`_KEEP_VOXELS` wider is built and kept.
    Either way every distance is exact (a block only tells which surface voxels to look at).
    """
    out = np.full(voxels.shape[0], np.inf, dtype=np.float32)
    if voxels.shape[0] == 0:
        return out
    shape = (obstacle.shape[0], obstacle.shape[1], obstacle.shape[2])
    blocked = obstacle[voxels[:, 0], voxels[:, 1], voxels[:, 2]]
    free = np.flatnonzero(~blocked)
    out[np.flatnonzero(blocked)] = 0.0
    if free.shape[0] == 0:
        return out
    q = voxels[free]
    q_lo = (int(q[:, 0].min()), int(q[:, 1].min()))
    q_hi = (int(q[:, 0].max()), int(q[:, 1].max()))
    block = kept[0] if kept else None
    if block is None or not block.holds(q_lo, q_hi, _CROP_VOXELS, shape):
        crop = _CROP_VOXELS + (_KEEP_VOXELS if kept is not None else 0)
        lo = (max(0, q_lo[0] - crop), max(0, q_lo[1] - crop))
        hi = (min(shape[0], q_hi[0] + crop + 1), min(shape[1], q_hi[1] + crop + 1))
        block = _Surface.of(obstacle, lo, hi)
        if kept is not None:
            kept[:] = [block]
    lo, hi = block.lo, block.hi
    nearest = block.nearest(q, shape)
    found = block.indices[np.maximum(nearest, 0)] if block.indices.shape[0] else q.copy()
    missing = np.flatnonzero(nearest < 0)
    if missing.shape[0] and (lo != (0, 0) or hi != (shape[0], shape[1])):
        whole = _Surface.of(obstacle)
        again = whole.nearest(q[missing], shape)
        if whole.indices.shape[0]:
            found[missing] = whole.indices[np.maximum(again, 0)]
        nearest[missing] = again
    ok = np.flatnonzero(nearest >= 0)  # the others have no obstacle at all: inf
    dt = (found[ok] - q[ok]).astype(np.float64) * res
    dt *= dt
    d = np.sqrt(dt[:, 0] + dt[:, 1] + dt[:, 2]).astype(np.float32)
    out[free[ok]] = np.maximum(d - 0.5 * res, 0.0)
    return out
