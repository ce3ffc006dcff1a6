"""The paper's local map: a 5 m × 5 m × 3 m occupancy window that follows the vehicle."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.mapping.occupancy import L_MAX, OccupancyMap

__all__ = ["LocalMap"]


class LocalMap(OccupancyMap):
    """An occupancy grid whose x-y window is re-centred on the vehicle as it moves.

    The window is ``size_m`` = (5, 5, 3) m at 0.1 m by default (paper, section "Mapping"); in z it
    starts at the floor layer (the vehicle never goes below the floor), so 3 m covers it flying
    in any of rollo's worlds. When the vehicle is more than ``recentre_m`` from the window's
    centre the grid shifts by whole voxels: what stays inside is kept, what enters is unknown.

    The window itself is not walled (its edges are not the world's), but it knows the world's
    side walls (:attr:`world_walls_m`, set by the :class:`~rollocli.mapping.Mapper` from its
    walled map): :meth:`occupied_points_m` adds points on them, so that the local planner keeps
    the vehicle inside the world as the global planner and the mission checks do.
    """

    def __init__(
        self,
        center_m: ArrayLike,
        size_m: tuple[float, float, float] = (5.0, 5.0, 3.0),
        resolution_m: float = 0.1,
        floor_z_m: float = 0.0,
        recentre_m: float = 1.0,
        grid_origin_m: ArrayLike | None = None,
    ) -> None:
        """Make an unknown window centred (in x, y) on ``center_m``.

        ``grid_origin_m``: snap the window's voxels to the grid of a map with this origin (the
        run's map), so that the window can mirror that map's updates voxel for voxel
        (:meth:`mirror`); None snaps them to multiples of the resolution.
        """
        c = np.asarray(center_m, dtype=float).reshape(3)
        sx, sy, sz = size_m
        base = np.zeros(2) if grid_origin_m is None else np.asarray(grid_origin_m, float)[:2]
        half = np.array([sx / 2.0, sy / 2.0])
        snapped = base + np.round((c[:2] - half - base) / resolution_m) * resolution_m + half
        bounds = (
            (float(snapped[0] - sx / 2), float(snapped[1] - sy / 2), floor_z_m),
            (float(snapped[0] + sx / 2), float(snapped[1] + sy / 2), floor_z_m - resolution_m + sz),
        )
        super().__init__(bounds, resolution_m, floor_z_m)
        self.recentre_m = float(recentre_m)
        #: (xmin, xmax, ymin, ymax) of the world's side walls the window moves in, or None.
        self.world_walls_m: tuple[float, float, float, float] | None = None
        #: For :meth:`mirror`: (offset and shape of the map mirrored, the window's first voxel
        #: of each of that map's columns, -1 outside the window).
        self._columns: tuple[tuple[int, int, tuple[int, int, int]], NDArray[np.intp]] | None = None

    @property
    def center_m(self) -> np.ndarray:
        """(2,) x-y centre of the window."""
        return np.asarray(
            self.origin_m[:2] + 0.5 * np.array(self.shape[:2]) * self.resolution_m, dtype=float
        )

    def occupied_points_m(
        self,
        center_m: ArrayLike | None = None,
        radius_m: float | None = None,
        *,
        without_m: ArrayLike | None = None,
        z_range_m: tuple[float, float] | None = None,
    ) -> NDArray[np.float64]:
        """:meth:`OccupancyMap.occupied_points_m`, plus points on the world's side walls.

        The wall points lie on the wall lines themselves (a voxel apart along them, at the
        layers' heights above the floor layer), within the cube asked for (or the window) and
        strictly between the heights of ``z_range_m``: a cylinder clears them by its radius
        exactly where the mission checks say it fits.
        """
        pts = super().occupied_points_m(
            center_m, radius_m, without_m=without_m, z_range_m=z_range_m
        )
        if self.world_walls_m is None:
            return pts
        (wx0, wy0, _), (wx1, wy1, wz1) = self.bounds
        if center_m is not None and radius_m is not None:
            c = np.asarray(center_m, dtype=float).reshape(3)
            lo = np.maximum(c - radius_m, (wx0, wy0, -np.inf))
            hi = np.minimum(c + radius_m, (wx1, wy1, wz1))
        else:
            lo, hi = np.array([wx0, wy0, -np.inf]), np.array([wx1, wy1, wz1])
        res = self.resolution_m
        zs = self.origin_m[2] + (np.arange(1, self.shape[2]) + 0.5) * res
        zs = zs[(zs >= lo[2]) & (zs <= hi[2])]
        if z_range_m is not None:
            zs = zs[(zs > z_range_m[0]) & (zs < z_range_m[1])]
        x0, x1, y0, y1 = self.world_walls_m
        walls = []
        for axis, line, along_lo, along_hi in (
            (0, x0, y0, y1),
            (0, x1, y0, y1),
            (1, y0, x0, x1),
            (1, y1, x0, x1),
        ):
            if not lo[axis] <= line <= hi[axis]:
                continue
            other = 1 - axis
            start = self.origin_m[other] + 0.5 * res
            first = math.ceil((max(lo[other], along_lo) - start) / res - 1e-9)
            last = math.floor((min(hi[other], along_hi) - start) / res + 1e-9)
            along = start + np.arange(first, last + 1) * res
            if along.size == 0 or zs.size == 0:
                continue
            a, z = np.meshgrid(along, zs, indexing="ij")
            side = np.empty((a.size, 3))
            side[:, axis] = line
            side[:, other] = a.reshape(-1)
            side[:, 2] = z.reshape(-1)
            walls.append(side)
        return np.vstack([pts, *walls]) if walls else pts

    def follow(self, p_world_m: ArrayLike) -> bool:
        """Re-centre the window on ``p_world_m`` if it has drifted off centre; True if it moved."""
        p = np.asarray(p_world_m, dtype=float).reshape(3)
        off = p[:2] - self.center_m
        if np.max(np.abs(off)) <= self.recentre_m:
            return False
        shift = np.round(off / self.resolution_m).astype(int)
        self._shift(int(shift[0]), int(shift[1]))
        return True

    def mirror(self, m: OccupancyMap) -> bool:
        """Apply ``m``'s last scan update to the voxels of this window it covers.

        Both grids must share voxel boundaries and resolution (``grid_origin_m`` = ``m``'s
        origin); then one ray traversal serves both maps. Returns False (nothing applied) when
        they do not, or when ``m`` has no update.
        """
        if m.last_update is None or abs(m.resolution_m - self.resolution_m) > 1e-12:
            return False
        offset_f = (self.origin_m - m.origin_m) / self.resolution_m
        offset = np.round(offset_f).astype(np.intp)
        if np.max(np.abs(offset_f - offset)) > 1e-6:
            return False
        touched, hit = m.last_update
        ny, nz = m.shape[1], m.shape[2]
        sx, sy, sz = self.shape
        if offset[2] == 0 and sz >= nz:
            # The usual case (both grids start at the floor layer, the window at least as
            # tall): only the column moves, so a table of the window's columns in the run map
            # does it with one division per voxel.
            key = (int(offset[0]), int(offset[1]), m.shape)
            cached = self._columns
            if cached is None or cached[0] != key:  # kept until the window moves
                column = np.full(m.shape[0] * ny, -1, dtype=np.intp)
                ci = np.arange(max(0, offset[0]), min(m.shape[0], offset[0] + sx))
                cj = np.arange(max(0, offset[1]), min(ny, offset[1] + sy))
                column[(ci[:, None] * ny + cj[None, :]).reshape(-1)] = (
                    ((ci[:, None] - offset[0]) * sy + (cj[None, :] - offset[1])) * sz
                ).reshape(-1)
                cached = (key, column)
                self._columns = cached
            column = cached[1]
            col, k = np.divmod(touched, nz)
            base = column[col]
            inside = np.flatnonzero(base >= 0)
            self.apply_update(base[inside] + k[inside], hit[inside])
            return True
        i, rest = np.divmod(touched, ny * nz)
        j, k = np.divmod(rest, nz)
        li, lj, lk = i - offset[0], j - offset[1], k - offset[2]
        inside = np.flatnonzero(
            (li >= 0) & (li < sx) & (lj >= 0) & (lj < sy) & (lk >= 0) & (lk < sz)
        )
        local = (li[inside] * sy + lj[inside]) * sz + lk[inside]
        self.apply_update(local, hit[inside])
        return True

    def _shift(self, di: int, dj: int) -> None:
        nx, ny, _ = self.shape
        new_l = np.zeros_like(self.logodds)
        new_o = np.zeros_like(self.observed)
        # Old voxel (i, j) becomes (i - di, j - dj).
        src_i = slice(max(di, 0), min(nx, nx + di))
        dst_i = slice(max(-di, 0), min(nx, nx - di))
        src_j = slice(max(dj, 0), min(ny, ny + dj))
        dst_j = slice(max(-dj, 0), min(ny, ny - dj))
        if abs(di) < nx and abs(dj) < ny:
            new_l[dst_i, dst_j] = self.logodds[src_i, src_j]
            new_o[dst_i, dst_j] = self.observed[src_i, src_j]
        self.logodds = new_l
        self.observed = new_o
        self.origin_m = self.origin_m + np.array([di, dj, 0]) * self.resolution_m
        # The floor layer is known everywhere, also in the part that just entered.
        self.logodds[:, :, 0] = L_MAX
        self.observed[:, :, 0] = True
