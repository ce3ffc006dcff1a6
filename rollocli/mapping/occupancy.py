"""A dense probabilistic 3-D occupancy grid with OctoMap's log-odds updates (pure numpy).

Each voxel holds a log-odds value ``L = log(p / (1 - p))``. A scan adds ``L_hit`` to every voxel
that holds a ray's end point and ``L_miss`` to every voxel a ray passes through, clamped to
``[L_min, L_max]`` (OctoMap's clamping thresholds). A voxel both hit and passed through in one scan
counts as hit when the rays ending in it are not outnumbered by the rays passing through it, and
as missed otherwise. OctoMap's ``insertPointCloud`` counts it hit if any ray ends in it: with a
5 760-ray scan, ±3 cm range noise and a pose a centimetre off, that paints every wall a voxel into
the corridor, scan after scan (see :meth:`OccupancyMap._majority_hits`). A voxel is occupied when
``L >= 0`` (occupancy threshold 0.5) and unknown until a ray has touched it (``observed`` False).

The world has a flat floor at ``floor_z_m``: the grid's lowest layer is the floor itself
(``z ∈ [floor - res, floor)``), always occupied and never cleared, and ray end points within
``floor_band_m`` of the floor plane land in it. That keeps the ±3 cm lidar noise on floor returns
from painting a layer of spurious obstacles just above the floor.

Rays are traversed by sampling every ``resolution / 2`` along them (vectorised over all rays of a
scan, no Python loop per ray): a ray that only clips a voxel's corner may miss it, which OctoMap's
exact 3-D DDA would not. The free-space carving is the only thing affected, never the hits.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.geometry.frames import rotation_matrix_xyzw
from rollocli.geometry.shapes import Box

__all__ = [
    "L_HIT",
    "L_MAX",
    "L_MIN",
    "L_MISS",
    "Bounds",
    "OccupancyMap",
    "logodds",
    "wall_distance_m",
]

Bounds = tuple[tuple[float, float, float], tuple[float, float, float]]

#: Up to this many rays, :meth:`OccupancyMap.integrate_rays` runs in Python floats (the same
#: update as the vectorised path; a numpy call costs more than a ray's arithmetic there).
_FEW_RAYS = 4


def logodds(p: float) -> float:
    """Return log(p / (1 - p))."""
    return math.log(p / (1.0 - p))


#: OctoMap defaults: prob_hit 0.7, prob_miss 0.4, clamping 0.1192 / 0.971.
L_HIT = logodds(0.7)  # +0.847
L_MISS = logodds(0.4)  # -0.405
L_MIN = -2.0
L_MAX = 3.5


class OccupancyMap:
    """A dense log-odds voxel grid over an axis-aligned box of the world (ENU).

    Attributes:
        origin_m: (3,) world position of the corner of voxel (0, 0, 0); its z is
            ``floor_z_m - resolution_m`` so that layer 0 is the floor.
        resolution_m: voxel edge length.
        shape: (nx, ny, nz).
        logodds: (nx, ny, nz) float32 log-odds.
        observed: (nx, ny, nz) bool, True once any ray (or a prior) has touched the voxel.
        floor_z_m: height of the flat floor.
    """

    def __init__(
        self,
        bounds: Bounds,
        resolution_m: float = 0.1,
        floor_z_m: float = 0.0,
        floor_band_m: float = 0.05,
        *,
        walled: bool = False,
    ) -> None:
        """Make an unknown map over ``bounds`` = ((xmin, ymin, zmin), (xmax, ymax, zmax)).

        The z range always starts one layer below the floor; ``zmin`` below the floor is ignored.
        ``walled``: the bounds' x/y sides are walls (a mission's world: the vehicle must stay
        inside it, and the mission checks measure clearance to them), see :attr:`walls_m`; a
        window of a larger world (the local map) is not walled.
        """
        (xmin, ymin, _), (xmax, ymax, zmax) = bounds
        if resolution_m <= 0:
            msg = f"resolution_m must be positive, got {resolution_m}"
            raise ValueError(msg)
        self.resolution_m = float(resolution_m)
        self.floor_z_m = float(floor_z_m)
        self.floor_band_m = float(floor_band_m)
        self.origin_m = np.array([xmin, ymin, floor_z_m - resolution_m], dtype=float)
        #: (xmin, xmax, ymin, ymax) of the world's side walls, or None: beyond these lines is
        #: solid for every distance the planners read (:func:`wall_distance_m`), so that a map of
        #: an open world does not let a plan put the vehicle's cylinder outside it.
        self.walls_m: tuple[float, float, float, float] | None = (
            (float(xmin), float(xmax), float(ymin), float(ymax)) if walled else None
        )
        extent = np.array([xmax - xmin, ymax - ymin, zmax - self.origin_m[2]])
        shape = np.maximum(np.ceil(extent / resolution_m - 1e-9).astype(int), 1)
        self.shape: tuple[int, int, int] = (int(shape[0]), int(shape[1]), int(shape[2]))
        self.logodds = np.zeros(self.shape, dtype=np.float32)
        self.observed = np.zeros(self.shape, dtype=bool)
        self._scratch = np.zeros(self.size, dtype=np.uint8)
        self._ids = np.zeros(self.size, dtype=np.int32)
        #: The last scan's outcome (flat voxel ids touched, hit mask), for a window to mirror.
        self.last_update: tuple[NDArray[np.intp], NDArray[np.bool_]] | None = None
        #: Flat mask of the voxels a known prior holds occupied (:meth:`keep_known`), or None.
        self.known: NDArray[np.bool_] | None = None
        #: Layer k's obstacle section and its 2-D distance transform, as the last
        #: :func:`~rollocli.mapping.distance.band_distance_m` of this grid computed them (it
        #: reuses a layer whose section is unchanged).
        self.band_layers: dict[int, tuple[NDArray[np.bool_], NDArray[np.float32]]] = {}
        self.clear()

    # ------------------------------------------------------------------ basic geometry
    @property
    def size(self) -> int:
        """Number of voxels."""
        return self.shape[0] * self.shape[1] * self.shape[2]

    @property
    def bounds(self) -> Bounds:
        """((xmin, ymin, zmin), (xmax, ymax, zmax)) of the grid, floor layer included."""
        hi = self.origin_m + np.array(self.shape) * self.resolution_m
        lo = self.origin_m
        return (
            (float(lo[0]), float(lo[1]), float(lo[2])),
            (float(hi[0]), float(hi[1]), float(hi[2])),
        )

    def voxel_centers_m(self, indices: NDArray[np.intp]) -> NDArray[np.float64]:
        """Return the world centres (N, 3) of voxel indices (N, 3)."""
        centres = self.origin_m + (np.asarray(indices, dtype=float) + 0.5) * self.resolution_m
        return np.asarray(centres, dtype=np.float64)

    def index_of(self, p_world_m: ArrayLike) -> NDArray[np.intp]:
        """Return the (…, 3) integer voxel index of world point(s) (not bounds-checked)."""
        p = np.asarray(p_world_m, dtype=float)
        return np.asarray(np.floor((p - self.origin_m) / self.resolution_m), dtype=np.intp)

    def contains_index(self, idx: NDArray[np.intp]) -> NDArray[np.bool_]:
        """Return whether each (…, 3) index lies inside the grid."""
        return np.asarray(np.all((idx >= 0) & (idx < np.array(self.shape)), axis=-1), dtype=bool)

    def clear(self) -> None:
        """Forget everything but the floor (e.g. on localization failure)."""
        self.known = None
        self.logodds.fill(0.0)
        self.observed.fill(False)
        self.logodds[:, :, 0] = L_MAX
        self.observed[:, :, 0] = True

    # ------------------------------------------------------------------ views
    @property
    def occupied(self) -> NDArray[np.bool_]:
        """(nx, ny, nz) bool: observed and L ≥ 0 (probability ≥ 0.5)."""
        return self.observed & (self.logodds >= 0.0)

    @property
    def free(self) -> NDArray[np.bool_]:
        """(nx, ny, nz) bool: observed and L < 0."""
        return self.observed & (self.logodds < 0.0)

    def obstacle_mask(self) -> NDArray[np.bool_]:
        """Occupied voxels that are not the floor layer (what the 3-D distance transform sees)."""
        occ = self.occupied
        occ[:, :, 0] = False
        return occ

    def occupied_points_m(
        self,
        center_m: ArrayLike | None = None,
        radius_m: float | None = None,
        *,
        without_m: ArrayLike | None = None,
        z_range_m: tuple[float, float] | None = None,
    ) -> NDArray[np.float64]:
        """Return the centres (N, 3) of occupied voxels above the floor layer.

        Args:
            center_m: if given with ``radius_m``, only voxels within the axis-aligned cube of
                half-size ``radius_m`` around it (cheap: a slice of the grid).
            radius_m: half-size of that cube, metres.
            without_m: optional (M, 3) world points: the voxels that hold one of them are left
                out (the local planner's cloud is exact there).
            z_range_m: optional (low, high): only voxels whose centre lies strictly between
                the two heights (a slice of layers: a rolling vehicle's obstacles are a few of
                them, and the rest need not be gathered to be dropped).
        """
        if center_m is None or radius_m is None:
            lo = np.zeros(3, dtype=np.intp)
            lo[2] = 1
            hi = np.array(self.shape, dtype=np.intp)
        else:
            c = np.asarray(center_m, dtype=float)
            lo = np.clip(self.index_of(c - radius_m), 0, np.array(self.shape))
            hi = np.clip(self.index_of(c + radius_m) + 1, 0, np.array(self.shape))
            lo[2] = max(int(lo[2]), 1)  # never the floor layer
        if z_range_m is not None:
            k_lo, k_hi = self._layers_between(*z_range_m)
            lo[2] = max(int(lo[2]), k_lo)
            hi[2] = max(min(int(hi[2]), k_hi), int(lo[2]))
        sub = (slice(lo[0], hi[0]), slice(lo[1], hi[1]), slice(lo[2], hi[2]))
        block = self.observed[sub] & (self.logodds[sub] >= 0.0)
        block = np.ascontiguousarray(block)
        sx, sy, sz = block.shape
        if without_m is not None and block.size:
            pts = np.asarray(without_m, dtype=float).reshape(-1, 3)
            if sz < self.shape[2]:
                # A block of a few layers (a rolling vehicle's): first the points in them, by
                # the layer index alone (index_of's arithmetic on the z column).
                res = self.resolution_m
                k = np.floor((pts[:, 2] - self.origin_m[2]) / res).astype(np.intp) - lo[2]
                pts = pts[np.flatnonzero(k.astype(np.uintp) < sz)]
            idx = self.index_of(pts) - lo
            # Negative indices wrap to huge unsigned ones: one comparison per axis.
            u = idx.astype(np.uintp)
            inside = u[:, 0] < sx
            inside &= u[:, 1] < sy
            inside &= u[:, 2] < sz
            i = np.flatnonzero(inside)
            # Flat indices into the (contiguous) block: one gather each, not a 3-D scatter.
            block.reshape(-1)[(idx[i, 0] * sy + idx[i, 1]) * sz + idx[i, 2]] = False
        # np.argwhere's indices (C order) from the flat ones: argwhere itself is several times
        # slower on a block this size.
        flat = np.flatnonzero(block)
        ij, k = np.divmod(flat, sz)
        i_, j = np.divmod(ij, sy)
        return self.voxel_centers_m(np.stack([i_, j, k], axis=1) + lo)

    def _layers_between(self, low_m: float, high_m: float) -> tuple[int, int]:
        """The layers ``[first, last)`` whose centres lie strictly between two heights.

        The centres are computed as :meth:`voxel_centers_m` computes them, so a voxel this
        leaves out is one whose centre a test ``low < z < high`` on it would drop.
        """
        zs = self.origin_m[2] + (np.arange(self.shape[2], dtype=float) + 0.5) * self.resolution_m
        inside = np.flatnonzero((zs > low_m) & (zs < high_m))
        if inside.shape[0] == 0:
            return 0, 0
        return int(inside[0]), int(inside[-1]) + 1

    # ------------------------------------------------------------------ updates
    def integrate_rays(
        self,
        origin_world_m: ArrayLike,
        ends_world_m: ArrayLike,
        hit: ArrayLike | None = None,
    ) -> None:
        """Integrate rays from one origin: end voxels hit, voxels on the way missed.

        Args:
            origin_world_m: (3,) the sensor's position.
            ends_world_m: (N, 3) end points; for a ray without return, the point at max range.
            hit: (N,) bool, False for rays without return (their end voxel is missed, not hit);
                default all True.
        """
        o = np.asarray(origin_world_m, dtype=float).reshape(3)
        ends = np.asarray(ends_world_m, dtype=float).reshape(-1, 3)
        if ends.shape[0] == 0:
            return
        is_hit = (
            np.ones(ends.shape[0], dtype=bool)
            if hit is None
            else np.asarray(hit, dtype=bool).reshape(-1)
        )
        if ends.shape[0] <= _FEW_RAYS:
            self._integrate_few(o, ends, is_hit)
            return
        res = self.resolution_m
        ny, nz = self.shape[1], self.shape[2]
        # Floor returns (within the noise band of the plane) belong to the floor layer.
        floor_hit = _where(is_hit & (ends[:, 2] < self.floor_z_m + self.floor_band_m))
        ends = ends.copy()
        ends[floor_hit, 2] = np.minimum(ends[floor_hit, 2], self.floor_z_m - 0.5 * res)

        # Work in voxel units: the grid is the box [0, n) on each axis.
        o_v = (o - self.origin_m) / res
        shape = np.array(self.shape)
        ends_v = (ends - self.origin_m) / res
        hidx = np.floor(ends_v).astype(np.intp)
        # In the grid: 0 <= index < shape on each axis, one unsigned comparison per axis (a
        # negative index wraps to a huge one).
        unsigned = hidx.astype(np.uintp)
        grouped = is_hit & (unsigned[:, 0] < shape[0])
        grouped &= unsigned[:, 1] < shape[1]
        grouped &= unsigned[:, 2] < shape[2]
        g = _where(grouped)
        hg = hidx[g]
        hflat = (hg[:, 0] * ny + hg[:, 1]) * nz + hg[:, 2]
        # Rays that end in the same voxel are carved once (the first of them) and count as
        # many times as they are, as OctoMap's "discretize" insertion: a dense scan ends a few
        # rays in each voxel, so this carves a third to a quarter of the rays.
        voxels, first, hits = self._group(hflat)
        single = _where(~grouped)  # no return, or a return outside the grid: carved as they are
        ray_ends = ends_v[np.concatenate([g[first], single])]
        ray_hit = np.concatenate([np.ones(voxels.shape[0], bool), np.zeros(single.shape[0], bool)])
        weight = np.concatenate([hits, np.ones(single.shape[0], np.intp)])
        flat, sample_weight = self._carve(o_v, ray_ends, ray_hit, weight)
        if voxels.shape[0]:
            hit_voxels = self._majority_hits(voxels, hits, flat, sample_weight)
        else:
            hit_voxels = voxels
        self._apply(self._unique(flat), hit_voxels)

    def _integrate_few(
        self, o: NDArray[np.float64], ends: NDArray[np.float64], is_hit: NDArray[np.bool_]
    ) -> None:
        """:meth:`integrate_rays` for a handful of rays (the height sensors' two, ten times a
        second), in Python floats instead of some hundred numpy calls on arrays of two.

        Every step is the vectorised path's, in its order and with its arithmetic (IEEE doubles
        are the same in Python; the carve's samples are computed in float32 by numpy as there;
        the ray length by the same ``einsum``), so the update is the same voxel for voxel and
        bit for bit (``tests/mapping/test_few_rays.py`` compares the two on random rays).
        """
        res = self.resolution_m
        shape = self.shape
        ny, nz = shape[1], shape[2]
        ox, oy, oz = (float(v) for v in self.origin_m)
        floor_top = self.floor_z_m + self.floor_band_m
        floor_end = self.floor_z_m - 0.5 * res
        rays: list[tuple[float, float, float]] = []
        hits: list[bool] = []
        grouped: dict[int, list[int]] = {}  # end voxel -> [first ray, rays ending there]
        singles: list[tuple[float, float, float]] = []
        for (ex, ey, z), h in zip(ends.tolist(), is_hit.tolist(), strict=True):
            ez = min(z, floor_end) if h and z < floor_top else z
            end_v = ((ex - ox) / res, (ey - oy) / res, (ez - oz) / res)
            i, j, k = (math.floor(c) for c in end_v)
            if h and 0 <= i < shape[0] and 0 <= j < shape[1] and 0 <= k < shape[2]:
                voxel = (i * ny + j) * nz + k
                entry = grouped.get(voxel)
                if entry is None:
                    grouped[voxel] = [len(rays), 1]
                else:
                    entry[1] += 1
                rays.append(end_v)
            else:
                singles.append(end_v)
                rays.append(end_v)
            hits.append(h)
        voxels = sorted(grouped)
        ray_ends = [rays[grouped[v][0]] for v in voxels] + singles
        ray_hit = [True] * len(voxels) + [False] * len(singles)
        weight = [grouped[v][1] for v in voxels] + [1] * len(singles)
        o_v = ((float(o[0]) - ox) / res, (float(o[1]) - oy) / res, (float(o[2]) - oz) / res)
        flat, flat_weight = self._carve_few(o_v, ray_ends, ray_hit, weight)
        if voxels and flat:
            passes: dict[int, int] = {}
            wanted = set(voxels)
            for f, w in zip(flat, flat_weight, strict=True):
                if f in wanted:
                    passes[f] = passes.get(f, 0) + w
            hit_voxels = [v for v in voxels if grouped[v][1] >= passes.get(v, 0)]
        else:
            hit_voxels = voxels
        # _unique's order: each voxel once, at its last sample; then _apply's.
        last: dict[int, None] = {}
        for f in reversed(flat):
            last.setdefault(f)
        hit_set = set(hit_voxels)
        passed = [f for f in reversed(last) if f not in hit_set]
        touched = np.array(passed + hit_voxels, dtype=np.intp)
        kind = np.zeros(touched.shape[0], dtype=bool)
        kind[len(passed) :] = True
        self.last_update = (touched, kind)
        self.apply_update(touched, kind)

    def _carve_few(
        self,
        o_v: tuple[float, float, float],
        ends_v: list[tuple[float, float, float]],
        hit: list[bool],
        weight: list[int],
    ) -> tuple[list[int], list[int]]:
        """:meth:`_carve` of a few rays: the voxels kept (a sample repeating the previous one
        dropped, across rays too) and the weight of each sample's ray."""
        if not ends_v:
            return [], []
        d = np.array(ends_v, dtype=float) - np.array(o_v)
        lengths = np.sqrt(np.einsum("ij,ij->i", d, d)).tolist()
        shape = self.shape
        inf = math.inf
        counts: list[int] = []
        starts: list[list[float]] = []
        incs: list[list[float]] = []
        weights: list[int] = []
        for r, (dv, length) in enumerate(zip(d.tolist(), lengths, strict=True)):
            if not length > 1e-9:
                continue
            t_enter = -inf
            t_exit = inf
            t_end_voxel = -inf
            u_axes: list[float] = []
            for axis in range(3):
                u = dv[axis] / length
                inv = 1.0 / u if u != 0.0 else math.copysign(inf, u)
                t_a = (1e-3 - o_v[axis]) * inv
                t_b = ((shape[axis] - 1e-3) - o_v[axis]) * inv
                t_a = -inf if math.isnan(t_a) else t_a
                t_b = inf if math.isnan(t_b) else t_b
                t_enter = max(t_enter, min(t_a, t_b))
                t_exit = min(t_exit, max(t_a, t_b))
                cell = float(math.floor(ends_v[r][axis]))
                face = cell if u > 0 else cell + 1.0
                t_face = (face - o_v[axis]) * inv if abs(u) > 1e-12 else -inf
                t_end_voxel = max(t_end_voxel, t_face)
                u_axes.append(u)
            t_enter = max(t_enter, 0.0)
            t_stop = min(t_end_voxel if hit[r] else length, t_exit)
            span = (t_stop - t_enter) / 0.5
            if not (math.isfinite(span) and span > 0.0):
                continue  # the vectorised cast of a non-finite span clips to no sample too
            counts.append(math.ceil(span))
            starts.append([o_v[axis] + u_axes[axis] * t_enter for axis in range(3)])
            incs.append([u_axes[axis] * 0.5 for axis in range(3)])
            weights.append(weight[r])
        if not counts:
            return [], []
        # The samples in float32, as the vectorised carve computes them (one array for all).
        reps = np.array(counts)
        k = np.concatenate([np.arange(c, dtype=np.float32) for c in counts])
        c = np.repeat(np.array(incs, dtype=np.float32), reps, axis=0)
        c *= k[:, None]
        c += np.repeat(np.array(starts, dtype=np.float32), reps, axis=0)
        index = c.astype(np.int32)
        stride_x, stride_y = shape[1] * shape[2], shape[2]
        flat: list[int] = []
        flat_weight: list[int] = []
        previous: int | None = None
        ray_weight = np.repeat(np.array(weights), reps).tolist()
        for (i, j, kk), w in zip(index.tolist(), ray_weight, strict=True):
            f = i * stride_x + j * stride_y + kk
            if f != previous:
                flat.append(f)
                flat_weight.append(w)
                previous = f
        return flat, flat_weight

    def _carve(
        self,
        o_v: NDArray[np.float64],
        ends_v: NDArray[np.float64],
        hit: NDArray[np.bool_],
        weight: NDArray[np.intp],
    ) -> tuple[NDArray[np.int32], _SampleWeights]:
        """Flat indices of the voxels each ray passes through (in voxel units), and their weights.

        Each ray is sampled every half voxel from the origin (or where it enters the grid) to
        where it enters its end voxel (a hit) or to its end (no return), clipped to the grid;
        a sample repeating the previous sample's voxel is dropped, so a ray counts once per
        voxel. A ray that only clips a voxel's corner may miss it (OctoMap's 3-D DDA would not):
        only the free-space carving is affected, never the hits.
        """
        ny, nz = self.shape[1], self.shape[2]
        d = ends_v - o_v
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        ok = _where(length > 1e-9)
        if ok.shape[0] < length.shape[0]:
            d, length, ends_v, hit, weight = d[ok], length[ok], ends_v[ok], hit[ok], weight[ok]
        u = d / length[:, None]
        lo_a = np.full(3, 1e-3)
        hi_a = np.array(self.shape, dtype=float) - 1e-3
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / u
            t_a = (lo_a - o_v) * inv
            t_b = (hi_a - o_v) * inv
            t_a = np.where(np.isnan(t_a), -np.inf, t_a)
            t_b = np.where(np.isnan(t_b), np.inf, t_b)
            t_enter = _max3(np.minimum(t_a, t_b)).clip(min=0.0)
            t_exit = _min3(np.maximum(t_a, t_b))
            cell = np.floor(ends_v)
            face = np.where(u > 0, cell, cell + 1.0)
            t_face = np.where(np.abs(u) > 1e-12, (face - o_v) * inv, -np.inf)
        t_end_voxel = _max3(t_face)
        t_stop = np.minimum(np.where(hit, t_end_voxel, length), t_exit)
        step = 0.5
        counts = np.ceil((t_stop - t_enter) / step).astype(np.intp).clip(min=0)
        total = int(counts.sum())
        if total == 0:
            return np.zeros(0, dtype=np.int32), _SampleWeights(counts, weight, np.zeros(0, np.intp))
        # Sample k of a ray sits at start + k * increment (float32: exact enough for indices
        # below 2^16 and half the memory traffic of float64); np.repeat is several times faster
        # than gathering with a per-sample ray index.
        start = np.ascontiguousarray((o_v + u * t_enter[:, None]).astype(np.float32).T)
        inc = np.ascontiguousarray((u * step).astype(np.float32).T)
        first = np.cumsum(counts) - counts
        k = np.arange(total, dtype=np.float32)
        k -= np.repeat(first.astype(np.float32), counts)
        flat = np.empty(0, dtype=np.int32)
        for axis, stride in ((0, ny * nz), (1, nz), (2, 1)):
            c = np.repeat(inc[axis], counts)
            c *= k
            c += np.repeat(start[axis], counts)
            index = c.astype(np.int32)
            if stride != 1:
                index *= np.int32(stride)
            if axis == 0:
                flat = index
            else:
                flat += index
        fresh = np.empty(total, dtype=bool)
        fresh[0] = True
        np.not_equal(flat[1:], flat[:-1], out=fresh[1:])
        keep = _where(fresh)
        return flat[keep], _SampleWeights(counts, weight, keep)

    def _group(
        self, flat: NDArray[np.intp]
    ) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.intp]]:
        """``np.unique(flat, return_index=True, return_counts=True)`` through the scratch ids.

        Each voxel's first position is written in reverse order (numpy assigns repeated indices
        in order, so the first one stays); only the distinct voxels are sorted, not every ray:
        five times faster than ``np.unique`` on a scan, and the same three arrays.
        """
        n = flat.shape[0]
        ids = self._ids
        position = np.arange(1, n + 1, dtype=np.int32)
        ids[flat[::-1]] = position[::-1]
        first_of = ids[flat]  # the 1-based position of each entry's voxel's first entry
        ids[flat] = 0
        first = _where(first_of == position)
        counts = np.bincount(first_of, minlength=n + 1)[first + 1]
        voxels = flat[first]
        order = np.argsort(voxels)
        return (
            np.asarray(voxels[order], dtype=np.intp),
            np.asarray(first[order], dtype=np.intp),
            np.asarray(counts[order], dtype=np.intp),
        )

    def _unique(self, flat: NDArray[np.int32]) -> NDArray[np.intp]:
        """The distinct values of ``flat`` in O(len) (the last writer of a scratch array wins)."""
        if flat.shape[0] == 0:
            return np.zeros(0, dtype=np.intp)
        ids = self._ids
        pos = np.arange(flat.shape[0], dtype=np.int32)
        ids[flat] = pos
        out = np.asarray(flat[_where(ids[flat] == pos)], dtype=np.intp)
        ids[out] = 0
        return out

    def _majority_hits(
        self,
        voxels: NDArray[np.intp],
        hits: NDArray[np.intp],
        pass_flat: NDArray[np.int32],
        pass_weight: _SampleWeights,
    ) -> NDArray[np.intp]:
        """The end voxels (``voxels``, ``hits`` rays each) that count as hit in this scan.

        OctoMap's rule (a voxel hit by one ray of a scan is not missed by the others) lets one
        ray in a hundred that ends early, through range noise or a pose a centimetre off, paint a
        wall one voxel into a corridor, scan after scan. Here a voxel of a scan is a hit only
        when the rays that end in it are not outnumbered by the rays that pass through it (each
        ray counted once per voxel); a thin obstacle is still a hit when no more rays pass its
        voxel than end in it, and a single ray keeps OctoMap's behaviour.
        """
        if pass_flat.shape[0] == 0:
            return voxels
        ids = self._ids
        ids[voxels] = np.arange(1, voxels.shape[0] + 1, dtype=np.int32)
        sid = ids[pass_flat]
        ids[voxels] = 0
        on = _where(sid > 0)
        passes = np.bincount(sid[on] - 1, weights=pass_weight.of(on), minlength=voxels.shape[0])
        return np.asarray(voxels[_where(hits >= passes)], dtype=np.intp)

    def _apply(self, passed: NDArray[np.intp], hit: NDArray[np.intp]) -> None:
        """Add L_miss to the voxels passed (and not hit) and L_hit to those hit; clamp."""
        scratch = self._scratch
        scratch[passed] = 1
        scratch[hit] = 2
        touched = np.concatenate([passed[_where(scratch[passed] == 1)], hit])
        kind = scratch[touched]
        scratch[touched] = 0
        self.last_update = (touched, kind == 2)
        self.apply_update(touched, kind == 2)

    def keep_known(self) -> None:
        """Hold the voxels occupied now (a known prior's solids) occupied whatever rays say.

        A mission's known map states that its solids are there. Rasterised, a solid fills every
        voxel it overlaps, and rays carve the voxels it only partly fills: grazing rays with a
        little range noise run on through the top voxel of a 0.2 m platform's rim (the support
        map then reads two 0.1 m steps, a ramp the planner rolls up and the wheels cannot), and
        rays passing a divider's end clear the voxel its last 2 cm stand in (the map then puts
        the end a voxel short, and a plan that keeps the radius on the map keeps 4 cm in truth).
        Rays still add what the prior does not hold (a hidden wall). A prior holds only the
        solids present in the run (``Mission.prior_boxes``: removable obstacles taken out of the
        run are out of the prior too), so nothing it holds needs clearing.
        """
        occ = self.obstacle_mask()
        self.known = occ.reshape(-1).copy() if occ.any() else None

    def apply_update(self, touched: NDArray[np.intp], hit: NDArray[np.bool_]) -> None:
        """Apply one scan's outcome: ``touched`` flat voxel ids, ``hit`` True where hit."""
        delta = np.where(hit, np.float32(L_HIT), np.float32(L_MISS))
        flat_l = self.logodds.reshape(-1)
        values = flat_l[touched]
        values += delta
        # np.clip's arithmetic (maximum, then minimum) without its wrapper's overhead.
        np.maximum(values, np.float32(L_MIN), out=values)
        np.minimum(values, np.float32(L_MAX), out=values)
        if self.known is not None:
            values[self.known[touched]] = L_MAX
        flat_l[touched] = values
        self.observed.reshape(-1)[touched] = True
        # The floor is given (flat world); rays never clear it. The whole layer is L_MAX
        # before any update (every constructor and shift sets it), so resetting the layer is
        # resetting the floor voxels touched, without finding them.
        self.logodds[:, :, 0] = L_MAX

    def integrate_scan(
        self,
        points_body_m: ArrayLike,
        p_world_m: ArrayLike,
        q_wb_xyzw: ArrayLike,
        mount_height_m: float,
        *,
        no_return_dirs_body: ArrayLike | None = None,
        max_range_m: float = 100.0,
    ) -> None:
        """Integrate one lidar scan taken at the pose (p_world_m, q_wb_xyzw).

        Args:
            points_body_m: (N, 3) returns in the body frame (FLU), metres.
            p_world_m: (3,) body position at the scan.
            q_wb_xyzw: (4,) body attitude at the scan.
            mount_height_m: lidar origin at body (0, 0, mount_height_m).
            no_return_dirs_body: optional (M, 3) directions (body frame) of rays without a return:
                missed up to ``max_range_m`` (within the grid).
            max_range_m: the lidar's range for those rays.
        """
        R = rotation_matrix_xyzw(q_wb_xyzw)
        p = np.asarray(p_world_m, dtype=float).reshape(3)
        origin = p + R[:, 2] * mount_height_m
        ends = np.asarray(points_body_m, dtype=float).reshape(-1, 3) @ R.T + p
        hit = np.ones(ends.shape[0], dtype=bool)
        if no_return_dirs_body is not None:
            dirs = np.asarray(no_return_dirs_body, dtype=float).reshape(-1, 3) @ R.T
            dirs = dirs / np.linalg.norm(dirs, axis=1, keepdims=True)
            ends = np.vstack([ends, origin + dirs * max_range_m])
            hit = np.concatenate([hit, np.zeros(dirs.shape[0], dtype=bool)])
        self.integrate_rays(origin, ends, hit)

    def integrate_range(
        self,
        origin_world_m: ArrayLike,
        direction_world: ArrayLike,
        range_m: float | None,
        max_range_m: float,
    ) -> None:
        """Integrate one height-sensor reading as a single ray (``None``: no return)."""
        o = np.asarray(origin_world_m, dtype=float).reshape(3)
        u = np.asarray(direction_world, dtype=float).reshape(3)
        u = u / np.linalg.norm(u)
        if range_m is None:
            self.integrate_rays(o, (o + u * max_range_m)[None, :], np.array([False]))
        else:
            self.integrate_rays(o, (o + u * range_m)[None, :], np.array([True]))

    # ------------------------------------------------------------------ priors
    @classmethod
    def from_boxes(
        cls,
        boxes: Sequence[Box],
        bounds: Bounds,
        resolution_m: float = 0.1,
        floor_z_m: float = 0.0,
        *,
        walled: bool = False,
    ) -> OccupancyMap:
        """Rasterise a known world into a map: boxes occupied (L_max), the rest free (L_min).

        ``walled``: the bounds' x/y sides are walls (see :attr:`walls_m`).

        A voxel is occupied when it overlaps a box (strict overlap of the voxel's cube with the
        box, tested at the voxel centre against the box grown by half a voxel), so a 5 cm wall
        still shows up and a wall whose faces lie on voxel boundaries is not thickened.
        """
        m = cls(bounds, resolution_m, floor_z_m, walled=walled)
        m.logodds.fill(L_MIN)
        m.observed.fill(True)
        m.logodds[:, :, 0] = L_MAX
        m.add_boxes(boxes)
        return m

    def add_boxes(self, boxes: Sequence[Box]) -> None:
        """Mark the voxels overlapping each box occupied and observed.

        The per-box bounds are worked out in Python floats (the arithmetic of :meth:`index_of`
        and ``np.clip`` on the box's corners, term for term) and the voxels are set with
        ``np.copyto(where=)``: the same voxels as the array version, at a third of its cost per
        box (a tiled course's 705 boxes took 66 ms).
        """
        res = self.resolution_m
        ox, oy, oz = (float(v) for v in self.origin_m)
        nx, ny, nz = self.shape
        tol = 0.5 * res - 1e-9
        for box in boxes:
            cx, cyy, cz = (float(v) for v in box.center_m)
            hx, hy, hz = (0.5 * float(v) for v in box.size_m)
            cy, sy = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
            # Half extents of the box's world-aligned bounding box.
            ex = abs(cy) * hx + abs(sy) * hy
            ey = abs(sy) * hx + abs(cy) * hy
            i0 = min(max(math.floor((cx - ex - res - ox) / res), 0), nx)
            j0 = min(max(math.floor((cyy - ey - res - oy) / res), 0), ny)
            k0 = min(max(math.floor((cz - hz - res - oz) / res), 0), nz)
            i1 = min(max(math.floor((cx + ex + res - ox) / res) + 1, 0), nx)
            j1 = min(max(math.floor((cyy + ey + res - oy) / res) + 1, 0), ny)
            k1 = min(max(math.floor((cz + hz + res - oz) / res) + 1, 0), nz)
            if i1 <= i0 or j1 <= j0 or k1 <= k0:
                continue
            # The test is separable: a 2-D footprint test over (i, j) and a 1-D height test
            # over k (voxel centres computed per axis, as the 3-D grid of centres would be).
            xs = ox + (np.arange(i0, i1) + 0.5) * res
            ys = oy + (np.arange(j0, j1) + 0.5) * res
            zs = oz + (np.arange(k0, k1) + 0.5) * res
            rel_x = (xs - cx)[:, None]
            rel_y = (ys - cyy)[None, :]
            local_x = cy * rel_x + sy * rel_y
            local_y = -sy * rel_x + cy * rel_y
            footprint = (np.abs(local_x) < hx + tol) & (np.abs(local_y) < hy + tol)
            layers = np.abs(zs - cz) < hz + tol
            inside = footprint[:, :, None] & layers[None, None, :]
            np.copyto(self.logodds[i0:i1, j0:j1, k0:k1], L_MAX, where=inside)
            np.copyto(self.observed[i0:i1, j0:j1, k0:k1], True, where=inside)

    def copy(self) -> OccupancyMap:
        """Return an independent copy."""
        other = OccupancyMap.__new__(OccupancyMap)
        other.resolution_m = self.resolution_m
        other.floor_z_m = self.floor_z_m
        other.floor_band_m = self.floor_band_m
        other.origin_m = self.origin_m.copy()
        other.walls_m = self.walls_m
        other.shape = self.shape
        other.logodds = self.logodds.copy()
        other.observed = self.observed.copy()
        other.known = None if self.known is None else self.known.copy()
        other._scratch = np.zeros(self.size, dtype=np.uint8)
        other._ids = np.zeros(self.size, dtype=np.int32)
        other.last_update = None
        other.band_layers = {}
        return other


def wall_distance_m(m: OccupancyMap) -> NDArray[np.float32] | None:
    """Horizontal distance (nx, ny) from each column's centre to the world's side walls, or None.

    None when ``m`` has no walls (:attr:`OccupancyMap.walls_m`). The value is what an obstacle
    voxel just beyond the wall line would give (its near face is the line), 0 for a column whose
    centre lies beyond it (the last partial column of a grid whose extent is not a whole number
    of voxels), so a distance transform of the obstacles and this, minimum of the two, is the
    transform of a world walled at its bounds.
    """
    if m.walls_m is None:
        return None
    x0, x1, y0, y1 = m.walls_m
    res = m.resolution_m
    xs = m.origin_m[0] + (np.arange(m.shape[0]) + 0.5) * res
    ys = m.origin_m[1] + (np.arange(m.shape[1]) + 0.5) * res
    dx = np.minimum(xs - x0, x1 - xs)[:, None]
    dy = np.minimum(ys - y0, y1 - ys)[None, :]
    return np.asarray(np.maximum(np.minimum(dx, dy), 0.0), dtype=np.float32)


def _where(mask: NDArray[np.bool_]) -> NDArray[np.intp]:
    """The indices where ``mask`` is True.

    Indexing with these is several times faster than indexing with the mask itself when the mask
    is irregular (numpy's boolean gather mispredicts a branch per element), and gives the same
    elements in the same order.
    """
    return np.flatnonzero(mask)


def _max3(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row maxima of an (N, 3) array (``np.max(a, axis=1)``, without the reduction's overhead)."""
    return np.maximum(np.maximum(a[:, 0], a[:, 1]), a[:, 2])


def _min3(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row minima of an (N, 3) array."""
    return np.minimum(np.minimum(a[:, 0], a[:, 1]), a[:, 2])


class _SampleWeights:
    """The weights of a carve's samples (their ray's), looked up only for the samples asked for.

    A carve has tens of thousands of samples and only the few that pass through an end voxel
    need a weight, so the ray of each is found by bisection instead of repeating every ray's
    weight over its samples.
    """

    def __init__(
        self, counts: NDArray[np.intp], weight: NDArray[np.intp], kept: NDArray[np.intp]
    ) -> None:
        self._ends = np.cumsum(counts)  # ray r's samples are [ends[r - 1], ends[r])
        self._weight = weight
        self._kept = kept  # position among all samples of each sample kept

    def of(self, samples: NDArray[np.intp]) -> NDArray[np.intp]:
        """The weights of kept samples ``samples`` (indices into the kept samples)."""
        ray = np.searchsorted(self._ends, self._kept[samples], side="right")
        return np.asarray(self._weight[ray], dtype=np.intp)
