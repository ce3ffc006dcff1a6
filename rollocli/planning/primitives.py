"""The hybrid local planner: motion primitives in the flat outputs, scored against a KD-tree.

Paper, "Local Planning". End points lie on an arc at ``horizon_m`` around the vehicle, ±135°
about its heading (its velocity when moving, else its yaw): in the horizontal plane when rolling
(2-D polynomials on the support surface), and also above and below it at several elevation angles
when flying (3-D + yaw). Each primitive is a degree-9 polynomial from the current position and
velocity to the end point, arriving at the nominal speed along the radial direction, with zero
acceleration, jerk and snap at both ends; a "stop" primitive ending at rest where the vehicle is
is always added, so a vehicle boxed in by near-collisions can still brake.

Flying, the set also holds a climb and a descent in place (straight up and straight down, ending
at the nominal speed): a quadrotor can change height without moving, and the global path does so
wherever it hops something tall (the lattice's climb edges are vertical, priced as hover power
over the climb time, which is what a climb in place spends; ``EnergyModel.climb_j`` still takes
the arcs' 30° rate for it, half the flying speed, so a long climb in place runs cheaper than its
plan). Without them the steepest primitive
is the top elevation (30°): in front of a wall the path climbs at, every forward primitive ends in
the wall, the stop primitive wins and the vehicle hovers there until the time-out. The goal cost
alone picks them, only when the local goal lies more than halfway between the top elevation and
the vertical (60° with 30°), i.e. where the path climbs steeper than the arcs can.

Scoring at ``query_points`` times along each primitive (the start excluded), with d the distance to
the nearest obstacle point (cKDTree over the latest point cloud plus the local map's occupied
voxels near the vehicle):

(flying, d is the clearance of the vehicle's envelope, a flat cylinder 0.78 m wide and 0.45 m
tall, expressed as a distance; see :meth:`LocalPlanner._cylinder_distance`)

* ``d < radius``: ``C_collision = 1e6``;
* ``d < buffer_m``: ``C_collision = 100·W_g − d`` (near collision);
* ``C_goal = W_g · |end − goal|``; the lowest ``C_collision + C_goal`` wins.

The buffer is an absolute distance like the paper's. The paper's 1 m does not fit rollo's 1.2 m
corridors: no point of such a corridor is more than 0.6 m from a wall, so every primitive would be
"near collision", every one would carry the same 100·W_g, and the planner would lose the
distinction between free and near-collision primitives. 0.5 m leaves the middle 0.2 m of a
1.2 m corridor free and still exceeds both vehicle radii (0.325 m rolling, 0.39 m flying).

For rolling primitives the support under the wheels is not an obstacle: points lower than the
surface under the vehicle plus ``max_step_m`` are dropped from the tree, and, given a support map,
a query point over a surface more than ``max_step_m`` away from the current one counts as a
collision (a platform's rim, a step too high).

Localization-free mode (paper, "Localization-free robustness"): the same primitives from the origin
of a vehicle-centred, world-oriented frame, scored against the instantaneous point cloud in that
frame; the set-point then carries velocity and acceleration only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.config.profile import Profile
from rollocli.geometry.frames import rotation_matrix_xyzw
from rollocli.mapping.occupancy import OccupancyMap
from rollocli.mapping.support import SupportMap
from rollocli.planning.costs import VehicleEnvelope
from rollocli.planning.polynomial import FlatPolynomials, hermite_weights
from rollocli.vehicle.types import Mode

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

__all__ = [
    "C_COLLISION",
    "LocalPlan",
    "LocalPlanner",
    "LocalPlannerOptions",
    "ObstaclePoints",
    "Setpoint",
    "cloud_to_level",
    "cloud_to_world",
]

#: Cost of a primitive in collision (paper).
C_COLLISION = 1e6
#: Nearest obstacle points checked against the flying envelope per query point.
_CANDIDATES = 8
#: Obstacle points closer than this are thinned to one (ObstaclePoints.build).
_THIN_M = 0.05


@dataclass(frozen=True)
class LocalPlannerOptions:
    """Options of the local planner.

    Attributes:
        horizon_m: distance of the end points from the vehicle.
        azimuth_span_deg: end points from -span to +span about the heading.
        azimuth_count: end points per arc (≥ 25).
        elevations_deg: elevation angles of the flying arcs (0 included).
        rolling_speed_m_s, flying_speed_m_s: nominal speed at the end point; the duration is
            horizon / speed.
        query_points: query times per primitive (τ = 1/Q … 1): 7 puts them ≈ 0.15 m apart
            along a 1 m primitive, well inside both vehicle radii.
        buffer_m: near-collision distance (see the module docstring for why not the paper's 1 m).
        goal_weight: W_g.
        setpoint_ahead_s: the set-point is taken this long after the primitive's start.
        max_step_m: step height the wheels climb; lower points are support when rolling.
        include_stop: add the primitive that brakes to rest where the vehicle is.
        climb_in_place: add a straight-up and a straight-down flying primitive (see the module
            docstring: the global path's climbs are vertical, the arcs' at most 30°).
        margin_m: added to the vehicle's radius (0 by default: in the paper's 1.2 m corridors
            the 0.39 m radius leaves 0.21 m each side, and the mapped wall faces come up to half
            a voxel nearer; 0.05 m closes them).
    """

    horizon_m: float = 1.0
    azimuth_span_deg: float = 135.0
    azimuth_count: int = 41
    elevations_deg: tuple[float, ...] = (-30.0, -15.0, 0.0, 15.0, 30.0)
    rolling_speed_m_s: float = 0.3
    flying_speed_m_s: float = 0.3
    query_points: int = 7
    buffer_m: float = 0.5
    goal_weight: float = 10.0
    setpoint_ahead_s: float = 0.3
    max_step_m: float = 0.1
    include_stop: bool = True
    margin_m: float = 0.0
    climb_in_place: bool = True


@dataclass(frozen=True)
class ObstaclePoints:
    """Obstacle points for one planning cycle and their KD-tree (None when there are none)."""

    points_m: NDArray[np.float64]
    tree: cKDTree | None
    z_scale: float = 1.0

    @classmethod
    def build(
        cls,
        cloud_m: ArrayLike,
        voxels_m: ArrayLike | None = None,
        center_m: ArrayLike | None = None,
        crop_radius_m: float | None = None,
        min_z_m: float | None = None,
        max_z_m: float | None = None,
        z_scale: float = 1.0,
    ) -> ObstaclePoints:
        """Stack the point cloud and the map's voxels, crop them, and build the tree.

        Args:
            cloud_m: (N, 3) points in the planning frame (world, or vehicle-centred level).
            voxels_m: optional (M, 3) occupied voxel centres in the same frame.
            center_m: (3,) crop centre (the vehicle); with ``crop_radius_m``.
            crop_radius_m: drop points farther than this from ``center_m`` (cheaper tree).
            min_z_m: drop points at or below this height (the support under a rolling vehicle).
            max_z_m: drop points at or above this height (what a rolling vehicle passes under).
            z_scale: the tree holds (x, y, z × z_scale): a flat envelope's nearest candidates.
        """
        pts = np.asarray(cloud_m, dtype=float).reshape(-1, 3)
        if voxels_m is not None:
            pts = np.concatenate([pts, np.asarray(voxels_m, dtype=float).reshape(-1, 3)])
        keep: NDArray[np.bool_] | None = None
        if center_m is not None and crop_radius_m is not None:
            d = pts - np.asarray(center_m, dtype=float).reshape(3)
            keep = np.einsum("ij,ij->i", d, d) <= crop_radius_m * crop_radius_m
        if min_z_m is not None:
            above = pts[:, 2] > min_z_m
            keep = above if keep is None else keep & above
        if max_z_m is not None:
            below = pts[:, 2] < max_z_m
            keep = below if keep is None else keep & below
        if keep is not None:
            pts = pts[np.flatnonzero(keep)]
        if pts.shape[0] == 0:
            return cls(pts, None, z_scale)
        # One point per 5 cm cell (the first, a real return): a wall a metre away holds a
        # return every 2–3 cm, and the tree and its queries cost by the point.
        pts = pts[_first_per_cell(pts, _THIN_M)]
        scaled = pts * np.array([1.0, 1.0, z_scale]) if z_scale != 1.0 else pts
        # Leaves of 32 points, split at the midpoint of the box rather than the median and
        # without shrinking each node's box to its points: the build is about twice as fast and
        # the queries no slower on these lidar-dense walls (measured on a hybrid lap's trees:
        # build + queries 0.50 s against 0.66 s with scipy's defaults at 32 points). The
        # neighbours found are the same whatever the tree's shape (an exact search).
        # scipy.spatial is imported here, on the first tree (see mapping.distance._kd_tree: a
        # command that plans without the local planner, ``rollo plan``, skips its import).
        from scipy.spatial import cKDTree  # noqa: PLC0415

        tree = cKDTree(scaled, leafsize=32, balanced_tree=False, compact_nodes=False)
        return cls(pts, tree, z_scale)


#: :func:`_weights_at`'s table: ``hermite_weights`` at one τ, by (τ, derivative).
_WEIGHTS: dict[tuple[float, int], NDArray[np.float64]] = {}
#: The table is emptied when it holds this many entries (a run asks for a handful of τ).
_WEIGHTS_KEPT = 256


def _weights_at(tau: float, derivative: int) -> NDArray[np.float64]:
    """``hermite_weights(np.array([tau]), derivative)``, (1, 4), computed once per (τ, order).

    The set-point is read at the same τ cycle after cycle (``setpoint_ahead_s`` into a primitive
    of the horizon's duration), and each call builds the 10-term basis and a matrix product
    (about 25 µs; three to five per cycle). The array is shared: read-only.
    """
    key = (tau, derivative)
    weights = _WEIGHTS.get(key)
    if weights is None:
        if len(_WEIGHTS) >= _WEIGHTS_KEPT:
            _WEIGHTS.clear()
        weights = hermite_weights(np.array([tau]), derivative)
        weights.flags.writeable = False
        _WEIGHTS[key] = weights
    return weights


#: Above this many cells :func:`_first_per_cell` sorts instead of using a scratch table.
_TABLE_CELLS = 1 << 22


def _first_per_cell(pts: NDArray[np.float64], cell_m: float) -> NDArray[np.intp]:
    """Indices (ascending) of the first point (N, 3) in each cubic cell of edge ``cell_m``.

    The cells' ids are written into a table in reverse order, so that each cell keeps its
    first point (numpy assigns repeated indices in order, the last write wins); a point is kept
    when the table holds its own position. That is ``np.unique(key, return_index=True)``
    without its sort, and the same indices; a spread of points whose cells would need a table
    of more than :data:`_TABLE_CELLS` entries falls back to ``np.unique``.
    """
    cell = np.floor(pts / cell_m).astype(np.int64)
    # The least cell of each axis (the cell of the least coordinate: floor is monotonic).
    cell -= cell.min(axis=0)
    span = cell.max(axis=0) + 1
    key = (cell[:, 0] * span[1] + cell[:, 1]) * span[2] + cell[:, 2]
    size = int(span[0]) * int(span[1]) * int(span[2])
    if size > _TABLE_CELLS:
        _, first = np.unique(key, return_index=True)
        return np.sort(first)
    # 32-bit positions (a cycle has far fewer than 2^31 points): half the memory to scatter.
    position = np.arange(key.shape[0], dtype=np.int32)
    table = np.empty(size, dtype=np.int32)
    table[key[::-1]] = position[::-1]
    return np.flatnonzero(table[key] == position)


@dataclass(frozen=True)
class Setpoint:
    """What the local planner hands the controller (plain arrays; world ENU).

    Attributes:
        p_world_m: (3,) position, or None in localization-free mode (velocity only).
        v_world_m_s: (3,) velocity.
        a_world_m_s2: (3,) acceleration (feed-forward).
        yaw_rad: heading.
        yaw_rate_rad_s: heading rate.
    """

    p_world_m: NDArray[np.float64] | None
    v_world_m_s: NDArray[np.float64]
    a_world_m_s2: NDArray[np.float64]
    yaw_rad: float
    yaw_rate_rad_s: float


@dataclass(frozen=True)
class LocalPlan:
    """One planning cycle's primitives, their costs and the chosen set-point.

    Attributes:
        mode: rolling or flying.
        trajectories: the primitives (D = 3 positions; yaw separately).
        query_m: (P, Q, 3) query points.
        min_distance_m: (P,) least obstacle distance over each primitive's query points (inf if
            beyond the buffer).
        collision_cost: (P,), goal_cost: (P,), cost: (P,) their sum.
        best: index of the lowest-cost primitive.
        setpoint: the set-point ``setpoint_ahead_s`` along the best primitive.
    """

    mode: Mode
    trajectories: FlatPolynomials
    query_m: NDArray[np.float64]
    min_distance_m: NDArray[np.float64]
    collision_cost: NDArray[np.float64]
    goal_cost: NDArray[np.float64]
    cost: NDArray[np.float64]
    best: int
    setpoint: Setpoint


def cloud_to_world(
    points_body_m: ArrayLike, p_world_m: ArrayLike, q_wb_xyzw: ArrayLike
) -> NDArray[np.float64]:
    """Transform body-frame (FLU) points to the world frame: ``R p + t`` (N, 3)."""
    R = rotation_matrix_xyzw(q_wb_xyzw)
    pts = np.asarray(points_body_m, dtype=float).reshape(-1, 3)
    return np.asarray(pts @ R.T + np.asarray(p_world_m, dtype=float).reshape(3), dtype=float)


def cloud_to_level(points_body_m: ArrayLike, q_wb_xyzw: ArrayLike) -> NDArray[np.float64]:
    """Rotate body-frame points into the vehicle-centred world-oriented frame (no position)."""
    R = rotation_matrix_xyzw(q_wb_xyzw)
    return np.asarray(np.asarray(points_body_m, dtype=float).reshape(-1, 3) @ R.T, dtype=float)


class LocalPlanner:
    """Generate, score and choose motion primitives (see the module docstring)."""

    def __init__(self, profile: Profile, options: LocalPlannerOptions | None = None) -> None:
        """Precompute the arcs and the polynomial weights at the query times."""
        self.options = options or LocalPlannerOptions()
        self.envelope = VehicleEnvelope.from_profile(profile)
        #: Share of the last flying cycle's query points with an obstacle near (a cost hint only).
        self._near_fraction = 0.0
        o = self.options
        span = math.radians(o.azimuth_span_deg)
        self._azimuths = np.linspace(-span, span, o.azimuth_count)
        self._tau = np.arange(1, o.query_points + 1) / o.query_points
        self._H = hermite_weights(self._tau, 0)  # (Q, 4)
        # Unit directions relative to heading 0: rolling (A, 3) and flying (E·A, 3).
        az = self._azimuths
        self._dirs_rolling = np.stack([np.cos(az), np.sin(az), np.zeros_like(az)], axis=1)
        el = np.radians(np.asarray(o.elevations_deg, dtype=float))
        E, A = np.meshgrid(el, az, indexing="ij")
        self._dirs_flying = np.stack(
            [np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1
        ).reshape(-1, 3)
        if o.climb_in_place:
            # Once each: at ±90° every azimuth is the same primitive.
            self._dirs_flying = np.vstack([self._dirs_flying, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])

    def radius_m(self, mode: Mode) -> float:
        """Collision radius of the vehicle in a mode."""
        if mode is Mode.ROLLING:
            return self.envelope.rolling_radius_m + self.options.margin_m
        return self.envelope.flying_radius_m + self.options.margin_m

    def half_height_m(self) -> float:
        """Half the height of the flying envelope (the cylinder), margin included."""
        return self.envelope.half_height_m + self.options.margin_m

    def crop_radius_m(self) -> float:
        """Obstacle points farther than this from the vehicle cannot change any cost."""
        return self.options.horizon_m * 1.5 + self.options.buffer_m

    def obstacles(
        self,
        cloud_m: ArrayLike,
        local_map: OccupancyMap | None,
        p_m: ArrayLike,
        mode: Mode,
    ) -> ObstaclePoints:
        """Build the cycle's obstacle tree; for rolling, without the support under the wheels.

        The local map adds what the lidar's ±15° fan cannot see now (close low obstacles, the
        ceiling): its occupied voxel centres near the vehicle, except voxels that already hold a
        point of the cloud (the cloud is exact there, and the tree stays small).

        Args:
            cloud_m: (N, 3) the latest point cloud in the planning frame.
            local_map: the local window (same frame), or None (e.g. localization-free mode).
            p_m: (3,) the vehicle in the same frame (its z is the axle's when rolling).
            mode: rolling or flying.
        """
        p = np.asarray(p_m, dtype=float).reshape(3)
        cloud = np.asarray(cloud_m, dtype=float).reshape(-1, 3)
        min_z = max_z = None
        if mode is Mode.ROLLING:
            min_z = p[2] - self.envelope.wheel_radius_m + self.options.max_step_m
            # On the ground the vehicle is a squat cylinder, not a sphere: it passes under
            # anything above its wheel tops (plus the step it may roll up), e.g. a low roof.
            max_z = p[2] + self.envelope.wheel_radius_m + self.options.max_step_m
        else:
            # Flying: only points within the envelope's height band of some query point can
            # count (the primitives climb or sink at most horizon × sin(top elevation), the
            # climb in place the whole horizon).
            top_deg = 90.0 if self.options.climb_in_place else 0.0
            top_deg = max([top_deg, *(abs(e) for e in self.options.elevations_deg)])
            reach = self.options.horizon_m * math.sin(math.radians(top_deg))
            band = (
                reach + self.half_height_m() + max(self.options.buffer_m - self.radius_m(mode), 0.0)
            )
            min_z, max_z = p[2] - band, p[2] + band
        crop = self.crop_radius_m()
        voxels = None
        if local_map is not None:
            # Only the layers the height filter below keeps (the same voxels, fewer gathered).
            voxels = local_map.occupied_points_m(
                p, crop, without_m=cloud if cloud.shape[0] else None, z_range_m=(min_z, max_z)
            )
        z_scale = 1.0 if mode is Mode.ROLLING else self.radius_m(mode) / self.half_height_m()
        return ObstaclePoints.build(cloud, voxels, p, crop, min_z, max_z, z_scale)

    def primitives(
        self,
        p_m: ArrayLike,
        v_m_s: ArrayLike,
        yaw_rad: float,
        mode: Mode,
        horizon_m: float | None = None,
    ) -> tuple[FlatPolynomials, NDArray[np.float64]]:
        """Return the primitives (D = 3) and their end yaws (P,) from the current state.

        ``horizon_m`` overrides the options' horizon (a local goal nearer than the horizon would
        otherwise have every primitive overshoot it, into whatever lies beyond).
        """
        o = self.options
        horizon = o.horizon_m if horizon_m is None else horizon_m
        p = np.asarray(p_m, dtype=float).reshape(3)
        v = np.asarray(v_m_s, dtype=float).reshape(3).copy()
        rolling = mode is Mode.ROLLING
        if rolling:
            v[2] = 0.0
        speed_xy = math.hypot(v[0], v[1])
        heading = math.atan2(v[1], v[0]) if speed_xy > 0.05 else yaw_rad
        c, s = math.cos(heading), math.sin(heading)
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        dirs = (self._dirs_rolling if rolling else self._dirs_flying) @ rot.T
        speed = o.rolling_speed_m_s if rolling else o.flying_speed_m_s
        ends = p + horizon * dirs
        v1 = speed * dirs
        T = np.full(dirs.shape[0], horizon / speed)
        yaw_end = np.arctan2(dirs[:, 1], dirs[:, 0])
        # A climb or descent in place keeps the heading it has.
        yaw_end = np.where(np.hypot(dirs[:, 0], dirs[:, 1]) < 1e-9, yaw_rad, yaw_end)
        if o.include_stop:
            ends = np.vstack([ends, p])
            v1 = np.vstack([v1, np.zeros(3)])
            # Brake over a time that keeps the mean deceleration modest, at least 1 s.
            T = np.append(T, max(1.0, 2.0 * float(np.linalg.norm(v)) / 0.5))
            yaw_end = np.append(yaw_end, yaw_rad)
        return FlatPolynomials.make(p, v, ends, v1, T), yaw_end

    def select(
        self,
        p_m: ArrayLike,
        v_m_s: ArrayLike,
        yaw_rad: float,
        mode: Mode,
        goal_m: ArrayLike,
        *,
        obstacles: ObstaclePoints,
        localized: bool = True,
        support: SupportMap | None = None,
        horizon_m: float | None = None,
    ) -> LocalPlan:
        """Score the primitives and return the best one's set-point.

        Args:
            p_m: (3,) vehicle position (world); ignored when not localized (the origin is used).
            v_m_s: (3,) velocity (world orientation).
            yaw_rad: heading.
            mode: ``Mode.ROLLING`` or ``Mode.FLYING``.
            goal_m: (3,) local goal: world point, or relative to the vehicle when not localized.
            obstacles: from :meth:`obstacles`, in the same frame.
            localized: False for the localization-free mode (velocity-only set-point).
            support: the support map, to forbid rolling over steps (world frame only).
            horizon_m: primitive length for this cycle (None: the options' horizon).
        """
        o = self.options
        p = np.asarray(p_m, dtype=float).reshape(3) if localized else np.zeros(3)
        goal = np.asarray(goal_m, dtype=float).reshape(3)
        traj, yaw_end = self.primitives(p, v_m_s, yaw_rad, mode, horizon_m)
        T = traj.duration_s[:, None, None]
        H = self._H
        q = (
            H[None, :, 0, None] * traj.p0[:, None, :]
            + H[None, :, 1, None] * (T * traj.v0[:, None, :])
            + H[None, :, 2, None] * traj.p1[:, None, :]
            + H[None, :, 3, None] * (T * traj.v1[:, None, :])
        )  # (P, Q, 3)
        P, Q = q.shape[0], q.shape[1]
        if obstacles.tree is None:
            d = np.full((P, Q), np.inf)
        elif mode is Mode.FLYING:
            d = self._cylinder_distance(obstacles, q.reshape(-1, 3)).reshape(P, Q)
        else:
            d, _ = obstacles.tree.query(q.reshape(-1, 3), k=1, distance_upper_bound=o.buffer_m)
            d = np.asarray(d, dtype=float).reshape(P, Q)
        if mode is Mode.ROLLING and support is not None and localized:
            h_now = float(support.height_at(p[:2]))
            step = np.abs(support.height_at(q[..., :2]) - h_now) > o.max_step_m + 1e-6
            d = np.where(step, 0.0, d)
        d_min = d.min(axis=1)
        radius = self.radius_m(mode)
        wg = o.goal_weight
        collision = np.where(
            d_min < radius, C_COLLISION, np.where(d_min < o.buffer_m, 100.0 * wg - d_min, 0.0)
        )
        goal_cost = wg * np.linalg.norm(traj.p1 - goal, axis=1)
        cost = collision + goal_cost
        best = int(np.argmin(cost))
        setpoint = self._setpoint(traj, yaw_end, best, yaw_rad, mode=mode, localized=localized)
        return LocalPlan(mode, traj, q, d_min, collision, goal_cost, cost, best, setpoint)

    def _cylinder_distance(
        self, obstacles: ObstaclePoints, q: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The flying envelope's clearance at query points (N, 3), as a sphere-like distance.

        The envelope is a flat cylinder (radius R, half height H). Its gap to a point is
        ``g = max(d_xy - R, |d_z| - H)`` (negative inside), reported as ``R + g`` so that the
        paper's thresholds read the same: below R a collision, below the buffer near one. The
        candidates are the ``_CANDIDATES`` nearest points in the tree's (x, y, z·R/H) metric, in
        which the cylinder's inscribed ellipsoid is the sphere of radius R, within the scaled
        distance of the farthest point that can be near: the exact gap is computed for those.
        """
        o = self.options
        R, H = self.radius_m(Mode.FLYING), self.half_height_m()
        s = obstacles.z_scale
        assert obstacles.tree is not None
        bound = math.hypot(o.buffer_m, (H + max(o.buffer_m - R, 0.0)) * s) + 1e-9
        qs = q * np.array([1.0, 1.0, s])
        out = np.full(q.shape[0], np.inf)
        # In the open most query points have nothing within the bound: one nearest-point query
        # finds them. In a corridor nearly all have, and that query is skipped (the candidates'
        # query finds nothing for the others just the same); the last cycle tells which.
        if self._near_fraction > 0.5:
            some = np.arange(q.shape[0])
        else:
            near, _ = obstacles.tree.query(qs, k=1, distance_upper_bound=bound)
            some = np.flatnonzero(np.isfinite(near))
            self._near_fraction = some.shape[0] / max(q.shape[0], 1)
            if some.shape[0] == 0:
                return out
        n = obstacles.points_m.shape[0]
        k = min(_CANDIDATES, n)
        _, idx = obstacles.tree.query(qs[some], k=k, distance_upper_bound=bound)
        # Candidate-major (k, m): each candidate rank is a contiguous row, and the minimum over
        # the ranks runs down the rows. A missing candidate's index is n: it gathers the inf
        # appended to each coordinate, whose gap is inf (what the mask of valid ones gave).
        idx_t = np.ascontiguousarray(np.asarray(idx).reshape(some.shape[0], k).T)
        if self._near_fraction > 0.5:
            self._near_fraction = float((idx_t[0] < n).mean()) if some.shape[0] else 0.0
        coords = np.full((3, n + 1), np.inf)
        coords[:, :n] = obstacles.points_m.T
        at = q[some]
        dx = coords[0].take(idx_t)
        dx -= at[:, 0]
        dy = coords[1].take(idx_t)
        dy -= at[:, 1]
        dz = coords[2].take(idx_t)
        dz -= at[:, 2]
        gap = np.hypot(dx, dy)
        gap -= R
        np.abs(dz, out=dz)
        dz -= H
        np.maximum(gap, dz, out=gap)
        # R + the least gap is the least of R + gap (rounding is monotonic).
        d = R + np.minimum.reduce(gap, axis=0)
        out[some] = np.where(d < o.buffer_m, d, np.inf)
        return out

    def _setpoint(
        self,
        traj: FlatPolynomials,
        yaw_end: NDArray[np.float64],
        best: int,
        yaw_rad: float,
        *,
        mode: Mode,
        localized: bool,
    ) -> Setpoint:
        t = min(self.options.setpoint_ahead_s, float(traj.duration_s[best]))
        T = float(traj.duration_s[best])
        tau = t / T
        boundary = np.stack(
            [traj.p0[best], T * traj.v0[best], traj.p1[best], T * traj.v1[best]]
        )  # (4, 3)
        p = (_weights_at(tau, 0) @ boundary)[0]
        v = (_weights_at(tau, 1) @ boundary)[0] / T
        a = (_weights_at(tau, 2) @ boundary)[0] / T**2
        # Yaw: a flat output of its own (rest-to-rest, same polynomial family) when flying; the
        # direction of travel when rolling (the wheels cannot slide sideways).
        if mode is Mode.ROLLING:
            speed = math.hypot(v[0], v[1])
            yaw = math.atan2(v[1], v[0]) if speed > 0.02 else yaw_rad
            yaw_rate = 0.0
            if speed > 0.02:
                yaw_rate = float((v[0] * a[1] - v[1] * a[0]) / (speed * speed))
        else:
            target = yaw_rad + math.remainder(float(yaw_end[best]) - yaw_rad, math.tau)
            yb = np.array([yaw_rad, 0.0, target, 0.0])
            yaw = float((_weights_at(tau, 0) @ yb)[0])
            yaw_rate = float((_weights_at(tau, 1) @ yb)[0] / T)
        return Setpoint(
            p_world_m=p if localized else None,
            v_world_m_s=v,
            a_world_m_s2=a,
            yaw_rad=math.remainder(yaw, math.tau),
            yaw_rate_rad_s=yaw_rate,
        )
