"""The hybrid global planner: A* over the ground/flight lattice, minimising energy.

The search runs over integer node ids with the node weights and vertical edges precomputed by
:class:`~rollocli.planning.lattice.Lattice` (numpy), in a plain ``heapq`` loop over Python lists,
which is what keeps a test-course-sized plan within tens of milliseconds. The heuristic,
``c_min × horizontal distance``, is consistent (see the lattice's docstring), so the first goal
node popped is optimal.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.config.profile import Profile
from rollocli.errors import RolloError
from rollocli.mapping.distance import MapView
from rollocli.planning.costs import EnergyModel, VehicleEnvelope
from rollocli.planning.lattice import Lattice, LatticeOptions, Mobility
from rollocli.vehicle.types import Mode

__all__ = [
    "GlobalPlannerOptions",
    "HybridPath",
    "LocalGoal",
    "NoPathError",
    "astar",
    "local_goal",
    "nearest_node_index",
    "plan",
    "rolling_turn_rad",
]

INF = math.inf


class NoPathError(RolloError):
    """No path joins the start and the goal on the map (or one of them is unusable)."""

    exit_code = 1

    def __init__(self, message: str) -> None:
        self.message = message
        super().__init__(message)


@dataclass(frozen=True)
class GlobalPlannerOptions:
    """Options of :func:`plan`.

    Attributes:
        mobility: hybrid, roll-only or fly-only.
        lattice: lattice spacing, flight heights and cost weights.
        goal_mode: the mode the path must end in; None: rolling when the goal cell can be rolled
            on (and rolling is allowed), else flying.
        snap_radius_m: start and goal move to the nearest usable node within this distance.
        rolling_speed_m_s, flying_speed_m_s: nominal speeds for energy and time.
        takeoff_margin_s: hysteresis of the take-off decision, as seconds of hover power
            (J = P_hover × this; 1 s ≈ 970 J for the Rollocopter). From a rolling start, a
            path that takes off is kept only when it saves more than that against the best
            path that never leaves the ground; otherwise the rolling path is returned. So a
            stretch the ground layer rolls at a small extra cost is never flown, and two paths
            whose costs differ by map noise do not alternate between rolling and a hop.
        centre_flight: move the path's flying nodes to the middle of their free band
            (:func:`centred_flight_nodes`).
    """

    mobility: Mobility = Mobility.HYBRID
    lattice: LatticeOptions = field(default_factory=LatticeOptions)
    goal_mode: Mode | None = None
    snap_radius_m: float = 0.6
    rolling_speed_m_s: float = 0.3
    flying_speed_m_s: float = 0.3
    takeoff_margin_s: float = 1.0
    centre_flight: bool = True


@dataclass(frozen=True)
class HybridPath:
    """A planned hybrid path.

    Attributes:
        nodes: [(x, y, z, mode)] world positions (the axle over the surface for rolling nodes) and
            the mobility mode (``Mode.ROLLING`` or ``Mode.FLYING``) at each node.
        length_m: total path length (vertical take-off and landing segments included).
        rolling_distance_m, flying_distance_m: length rolled and flown (vertical segments flown).
        takeoffs: number of take-offs.
        estimated_energy_j: energy at the nominal speeds (no obstacle or unknown weights).
        estimated_time_s: duration at the nominal speeds, transitions included.
        planning_time_s: wall time of :func:`plan` (lattice and search).
        cost_j: the search's cost (energy with the obstacle and unknown weights).
        expanded: nodes the search expanded.
    """

    nodes: list[tuple[float, float, float, Mode]]
    length_m: float
    rolling_distance_m: float
    flying_distance_m: float
    takeoffs: int
    estimated_energy_j: float
    estimated_time_s: float
    planning_time_s: float
    cost_j: float
    expanded: int = 0

    def points_m(self) -> NDArray[np.float64]:
        """Return the node positions as an (N, 3) array."""
        return np.array([n[:3] for n in self.nodes], dtype=float).reshape(-1, 3)

    def to_dict(self) -> dict[str, Any]:
        """Return the ``rollo plan --json`` record."""
        return {
            "length_m": self.length_m,
            "rolling_distance_m": self.rolling_distance_m,
            "flying_distance_m": self.flying_distance_m,
            "takeoffs": self.takeoffs,
            "estimated_energy_j": self.estimated_energy_j,
            "estimated_time_s": self.estimated_time_s,
            "planning_time_s": self.planning_time_s,
            "path": [[x, y, z, mode.value] for x, y, z, mode in self.nodes],
        }


class LocalGoal(NamedTuple):
    """The local planner's goal taken from the global path (paper, "Local Waypoint Generation")."""

    point_m: NDArray[np.float64]
    mode: Mode
    mode_change_ahead: bool


# ---------------------------------------------------------------------- search
def astar(
    lattice: Lattice,
    start: int,
    goals: set[int],
    goal_xy_m: tuple[float, float],
    max_cost: float = INF,
) -> tuple[list[int], float, int]:
    """Run A* on the lattice from ``start`` to any node of ``goals``.

    ``max_cost`` bounds the search: with a consistent heuristic, once the lowest f on the open
    list exceeds it no path costs less, and the search gives up (NoPathError) early.

    Returns:
        (node ids from start to goal, cost in J, nodes expanded).

    Raises:
        NoPathError: the goals cannot be reached.
    """
    plane = lattice.plane
    nb2 = lattice.nb + 2
    layers = lattice.layers
    w, up_layer, up_j, down_j = lattice.search_lists()
    hplane: list[float] = lattice.heuristic_plane(goal_xy_m).reshape(-1).tolist()
    # Flight nodes bound to the ground goals pay at least the cheapest landing on top.
    landing = lattice.flight_heuristic_j(layer == 0 for layer in (g // plane for g in goals))
    hflight = [h + landing for h in hplane] if landing else hplane
    h_of = [hplane] + [hflight] * (layers - 1)
    s = lattice.spacing_m
    diag = s * math.sqrt(2.0)
    # Per layer: (id offset, half the edge's length × J/m), so cost = k × (2 + w_u + w_v).
    moves = [
        [
            (du, 0.5 * length * float(c))
            for du, length in (
                (1, s),
                (-1, s),
                (nb2, s),
                (-nb2, s),
                (nb2 + 1, diag),
                (nb2 - 1, diag),
                (-nb2 + 1, diag),
                (-nb2 - 1, diag),
            )
        ]
        for c in lattice.cost_per_m
    ]
    # Half the energy of climbing / descending from layer n to n + 1 (× (2 + w_u + w_v)).
    energy = lattice.energy
    gaps = [
        float(lattice.layer_z_m[n + 1] - lattice.layer_z_m[n]) if 1 <= n < layers - 1 else 0.0
        for n in range(layers)
    ]
    climb = [0.5 * energy.climb_j(dz) for dz in gaps]
    descend = [0.5 * energy.descent_j(dz) for dz in gaps]
    if w[start] == INF:  # an unusable start reaches nothing (every edge from it costs inf)
        if start in goals:
            return [start], 0.0, 1
        msg = "no path to the goal (1 nodes expanded)"
        raise NoPathError(msg)
    n_nodes = plane * layers
    g = [INF] * n_nodes
    parent = [-1] * n_nodes
    g[start] = 0.0
    heap: list[tuple[float, int]] = [(h_of[start // plane][start % plane], start)]
    push = heapq.heappush
    pop = heapq.heappop
    expanded = 0
    found = -1
    # The heuristic aims at goal_xy, not at the goal nodes: a path costing at most max_cost
    # has f ≤ max_cost + h(its goal node) all along it.
    f_bound = max_cost + max(h_of[g // plane][g % plane] for g in goals) if goals else max_cost
    # A node is closed by setting its weight to inf: the weight of a closed node is never read
    # again (nothing relaxes it), so one test skips both unusable and closed neighbours.
    last = layers - 1
    while heap:
        f, u = pop(heap)
        if f > f_bound:
            break
        wu = w[u]
        if wu == INF:
            continue  # closed already (a stale entry)
        w[u] = INF
        expanded += 1
        if u in goals:
            found = u
            break
        gu = g[u]
        layer, cell = divmod(u, plane)
        hl = h_of[layer]
        two_wu = 2.0 + wu  # (2 + w_u) + w_v, in this order, as each edge's cost has it
        for du, k in moves[layer]:
            v = u + du
            wv = w[v]
            if wv == INF:
                continue
            ng = gu + k * (two_wu + wv)
            if ng < g[v]:
                g[v] = ng
                parent[v] = u
                push(heap, (ng + hl[cell + du], v))
        # Vertical edges: take-off, landing, climb, descent.
        top = up_layer[cell]
        if layer == 0:
            if top:
                v = top * plane + cell
                if w[v] != INF:
                    ng = gu + up_j[cell]
                    if ng < g[v]:
                        g[v] = ng
                        parent[v] = u
                        push(heap, (ng + hflight[cell], v))
            continue
        h = hl[cell]
        if layer == top and w[cell] != INF:
            ng = gu + down_j[cell]
            if ng < g[cell]:
                g[cell] = ng
                parent[cell] = u
                push(heap, (ng + hplane[cell], cell))
        if layer < last:
            v = u + plane
            wv = w[v]
            if wv != INF:
                ng = gu + climb[layer] * (two_wu + wv)
                if ng < g[v]:
                    g[v] = ng
                    parent[v] = u
                    push(heap, (ng + h, v))
        if layer > 1:
            v = u - plane
            wv = w[v]
            if wv != INF:
                ng = gu + descend[layer - 1] * (two_wu + wv)
                if ng < g[v]:
                    g[v] = ng
                    parent[v] = u
                    push(heap, (ng + h, v))
    if found < 0:
        msg = f"no path to the goal ({expanded} nodes expanded)"
        raise NoPathError(msg)
    path = [found]
    while path[-1] != start:
        path.append(parent[path[-1]])
    path.reverse()
    return path, g[found], expanded


# ---------------------------------------------------------------------- planning
def _nearest_usable(
    lattice: Lattice, p: NDArray[np.float64], layers: list[int], radius_m: float
) -> list[int]:
    """Usable node ids of ``layers`` nearest (horizontally) to ``p`` within ``radius_m``."""
    dx = lattice.x_m[:, None] - p[0]
    dy = lattice.y_m[None, :] - p[1]
    d2 = dx * dx + dy * dy
    best: list[int] = []
    best_d = INF
    for layer in layers:
        usable = np.isfinite(lattice.weight[layer])
        if not usable.any():
            continue
        d = np.where(usable, d2, INF)
        a, b = np.unravel_index(int(np.argmin(d)), d.shape)
        if d[a, b] < best_d - 1e-12:
            best_d = float(d[a, b])
            best = [lattice.node_id(layer, int(a), int(b))]
        elif abs(d[a, b] - best_d) <= 1e-12:
            best.append(lattice.node_id(layer, int(a), int(b)))
    if best_d > radius_m * radius_m:
        return []
    return best


def _cell_of(lattice: Lattice, p: NDArray[np.float64]) -> tuple[int, int]:
    a = int(np.argmin(np.abs(lattice.x_m[1:-1] - p[0]))) + 1
    b = int(np.argmin(np.abs(lattice.y_m[1:-1] - p[1]))) + 1
    return a, b


def _nearest_layer(lattice: Lattice, z: float) -> int:
    return 1 + int(np.argmin(np.abs(lattice.layer_z_m[1:] - z)))


def plan(
    map_view: MapView,
    start_p_world_m: ArrayLike,
    start_mode: Mode,
    goal_p_world_m: ArrayLike,
    profile: Profile,
    *,
    options: GlobalPlannerOptions | None = None,
) -> HybridPath:
    """Plan the least-energy hybrid path from the start to the goal.

    Args:
        map_view: the accumulated map's view (grid, 3-D obstacle distance, support map).
        start_p_world_m: (3,) where the vehicle is.
        start_mode: ``Mode.ROLLING`` or ``Mode.FLYING`` (a transition counts as its target mode).
        goal_p_world_m: (3,) the goal; its z picks the flight layer only when the goal is flown.
        profile: the vehicle (sizes, powers).
        options: mobility, lattice and cost options.

    Raises:
        NoPathError: start or goal unusable, or no path between them.
    """
    t0 = time.perf_counter()
    opts = options or GlobalPlannerOptions()
    envelope = VehicleEnvelope.from_profile(profile)
    energy = EnergyModel.from_profile(profile, opts.rolling_speed_m_s, opts.flying_speed_m_s)
    lattice = _lattice(map_view, envelope, energy, opts)
    start_p = np.asarray(start_p_world_m, dtype=float).reshape(3)
    goal_p = np.asarray(goal_p_world_m, dtype=float).reshape(3)
    if lattice.layers == 1 and (
        start_mode is not Mode.ROLLING or opts.mobility is Mobility.FLY_ONLY
    ):
        msg = "the map has no flight layer (its top is too low)"
        raise NoPathError(msg)

    flying_start = start_mode in (Mode.FLYING, Mode.TAKING_OFF)
    start_layer = _nearest_layer(lattice, float(start_p[2])) if flying_start else 0
    a, b = _cell_of(lattice, start_p)
    start = lattice.node_id(start_layer, a, b)
    if not math.isfinite(lattice.weight[start_layer, a, b]):
        near = _nearest_usable(lattice, start_p, [start_layer], opts.snap_radius_m)
        if near:
            start = near[0]
        elif lattice.feasible[start_layer, a, b]:
            lattice.enable(start)  # the vehicle is there, even if its mobility forbids the mode
        else:
            msg = (
                f"the start ({start_p[0]:.2f}, {start_p[1]:.2f}, {start_p[2]:.2f}) is too close "
                "to an obstacle"
            )
            raise NoPathError(msg)

    goal_layers = _goal_layers(lattice, goal_p, opts)
    goals = set(_nearest_usable(lattice, goal_p, goal_layers, opts.snap_radius_m))
    if not goals:
        msg = (
            f"the goal ({goal_p[0]:.2f}, {goal_p[1]:.2f}, {goal_p[2]:.2f}) is not reachable "
            "in the allowed modes (inside or too close to an obstacle)"
        )
        raise NoPathError(msg)
    goal_xy = (float(goal_p[0]), float(goal_p[1]))
    ids, cost, expanded = astar(lattice, start, goals, goal_xy)
    if start_layer == 0 and any(lattice.unravel(u)[0] > 0 for u in ids):
        ids, cost, more = _prefer_rolling(lattice, ids, cost, start, goals, goal_xy, opts)
        expanded += more
    path = _path(lattice, ids, cost, expanded, time.perf_counter() - t0)
    if opts.centre_flight:
        centred = centred_flight_nodes(map_view, envelope, path.nodes, opts.lattice)
        path = dataclasses.replace(path, nodes=centred)
    return path


#: A flying node moves at most this share of the lattice spacing towards the middle of its
#: free band (:func:`centred_flight_nodes`): half, so it stays in its own cell.
CENTRE_SHARE = 0.5
#: Candidate offsets per axis on the way (a 9 × 9 grid at the default 0.2 m spacing).
_CENTRE_STEPS = 4
#: ... and it moves only while its room is under the envelope's radius plus this (m): the
#: flight's cross-track error, measured (the follower on the test course, seeds 40-41, 10 Hz in
#: flight: p99 5-13 cm by speed band). A hop along a 1.2 m corridor (0.55 m of room) stays.
CENTRE_ROOM_M = 0.1


def centred_flight_nodes(
    view: MapView,
    envelope: VehicleEnvelope,
    nodes: list[tuple[float, float, float, Mode]],
    options: LatticeOptions | None = None,
) -> list[tuple[float, float, float, Mode]]:
    """The path's flying nodes moved, within half the lattice spacing, to where the cylinder
    has the most room.

    Why: the lattice puts a node at every second voxel centre, so in a passage a little wider
    than the vehicle the node line falls where it falls: in issue 10 B's 1.075 m corridor (1.0 m
    of free voxels) at 0.45 m from the box and 0.55 m from the wall, 6 cm beyond the envelope
    where the middle of the same passage has 11 cm on both sides. The room of a point is its
    horizontal distance to the nearest obstacle voxel (the voxel's square, not its centre)
    among the layers its cylinder overlaps (the lattice's band). A node moves only where that
    gains, and the room counts only up to the envelope's radius plus :data:`CENTRE_ROOM_M`
    (beyond it the room does not matter: a node with that much stays). Counted up to the
    lattice's 0.3 m buffer instead, it moved a hop along a 1.2 m corridor by 5 cm off its
    take-off and landing columns, and the flight hovered 2.6 s beside its landing spot
    (``hop_obstacle``: 3.2 -> 6.2 kJ airborne). The path's ends stay, and so do the columns of a
    take-off or a landing (the vehicle lifts off or lands on the lattice's checked spot).
    Rolling nodes stay too: moving them near the test course's obstacles made the rolling
    follower weave (seeds 40-42: rolling 5.1 -> 6.1 kJ).
    """
    lattice = options or LatticeOptions()
    if not any(n[3] is Mode.FLYING for n in nodes):
        return nodes
    m = view.occupancy
    res = m.resolution_m
    spacing = lattice.stride * res
    enough = envelope.radius_m + CENTRE_ROOM_M
    w = math.ceil((enough + spacing) / res)
    fixed = _fixed_nodes(nodes)
    obstacle = m.obstacle_mask()
    band = max(0, math.ceil(envelope.half_height_m / res - 0.5 - 1e-9))
    steps = np.linspace(-1.0, 1.0, 2 * _CENTRE_STEPS + 1) * CENTRE_SHARE * spacing
    ox, oy = np.meshgrid(steps, steps, indexing="ij")
    offsets = np.column_stack([ox.ravel(), oy.ravel()])
    order = np.argsort(np.hypot(offsets[:, 0], offsets[:, 1]), kind="stable")
    offsets = offsets[order]  # the least move first: ties keep the node where it is
    nx, ny, nz = m.shape
    out = []
    for n, (x, y, z, mode) in enumerate(nodes):
        if n in fixed or mode is not Mode.FLYING:
            out.append((x, y, z, mode))
            continue
        i, j, k = (int(v) for v in m.index_of(np.array([x, y, z])))
        i0, i1, j0, j1 = i - w, i + w + 1, j - w, j + w + 1
        a0, a1, b0, b1 = max(i0, 0), min(i1, nx), max(j0, 0), min(j1, ny)
        k0, k1 = max(k - band, 0), min(k + band + 1, nz)
        cells = np.zeros((i1 - i0, j1 - j0), dtype=bool)
        if a0 < a1 and b0 < b1 and k0 < k1:
            inside = obstacle[a0:a1, b0:b1, k0:k1].any(axis=2)
            cells[a0 - i0 : a1 - i0, b0 - j0 : b1 - j0] = inside
        if m.walls_m is not None:  # outside a walled grid is solid
            cells[: max(a0 - i0, 0), :] = True
            cells[a1 - i0 :, :] = True
            cells[:, : max(b0 - j0, 0)] = True
            cells[:, b1 - j0 :] = True
        ci, cj = np.nonzero(cells)
        if ci.shape[0] == 0:
            out.append((x, y, z, mode))
            continue
        cx = m.origin_m[0] + (ci + i0 + 0.5) * res
        cy = m.origin_m[1] + (cj + j0 + 0.5) * res
        px, py = x + offsets[:, 0], y + offsets[:, 1]
        dx = np.maximum(np.abs(px[:, None] - cx[None, :]) - 0.5 * res, 0.0)
        dy = np.maximum(np.abs(py[:, None] - cy[None, :]) - 0.5 * res, 0.0)
        room = np.minimum(np.hypot(dx, dy).min(axis=1), enough)
        best = int(np.argmax(room))  # the first of the best: the least move
        if room[best] > room[0] + 1e-3:
            out.append((float(px[best]), float(py[best]), z, mode))
        else:
            out.append((x, y, z, mode))
    return out


def _fixed_nodes(nodes: list[tuple[float, float, float, Mode]]) -> set[int]:
    """Nodes :func:`centred_flight_nodes` leaves: the ends, and every node at the x-y of a
    take-off's or a landing's ground node (its column)."""
    fixed = {0, len(nodes) - 1}
    spots = set()
    for n, (a, b) in enumerate(itertools.pairwise(nodes)):
        if a[3] is not b[3]:
            ground = a if a[3] is Mode.ROLLING else b
            spots.add((round(ground[0], 6), round(ground[1], 6)))
            fixed.update((n, n + 1))
    for n, node in enumerate(nodes):
        if (round(node[0], 6), round(node[1], 6)) in spots:
            fixed.add(n)
    return fixed


def _lattice(
    view: MapView, envelope: VehicleEnvelope, energy: EnergyModel, opts: GlobalPlannerOptions
) -> Lattice:
    """The lattice of ``view`` for these options: built once per view, a fresh copy per plan.

    A mission's legs are planned on one view; the search changes only the weights (the start
    node, the all-rolling comparison), so each plan gets its own copy of them.
    """
    cache: dict[tuple[object, ...], Lattice] = view.__dict__.setdefault("_lattices", {})
    key = (envelope, energy, opts.lattice, opts.mobility)
    if key not in cache:
        cache[key] = Lattice.build(view, envelope, energy, opts.lattice, opts.mobility)
    return dataclasses.replace(cache[key], weight=cache[key].weight.copy())


def _prefer_rolling(
    lattice: Lattice,
    ids: list[int],
    cost: float,
    start: int,
    goals: set[int],
    goal_xy: tuple[float, float],
    opts: GlobalPlannerOptions,
) -> tuple[list[int], float, int]:
    """Return the all-rolling path instead of ``ids`` unless flying saves the take-off margin."""
    ground_goals = {g for g in goals if lattice.unravel(g)[0] == 0}
    if not ground_goals:
        return ids, cost, 0
    margin_j = lattice.energy.flying_power_w * opts.takeoff_margin_s
    flight = lattice.weight[1:].copy()
    lattice.weight[1:] = INF
    try:
        rolled, rolled_cost, expanded = astar(
            lattice, start, ground_goals, goal_xy, max_cost=cost + margin_j
        )
    except NoPathError:
        return ids, cost, 0
    finally:
        lattice.weight[1:] = flight
    if rolled_cost <= cost + margin_j:
        return rolled, rolled_cost, expanded
    return ids, cost, expanded


def _goal_layers(
    lattice: Lattice, goal_p: NDArray[np.float64], opts: GlobalPlannerOptions
) -> list[int]:
    flight = _flight_goal_layer(lattice, goal_p, opts)
    if opts.goal_mode is Mode.ROLLING:
        return [0]
    if opts.goal_mode is Mode.FLYING:
        return flight
    if opts.mobility is Mobility.FLY_ONLY:
        return flight
    if opts.mobility is Mobility.ROLL_ONLY:
        return [0]
    a, b = _cell_of(lattice, goal_p)
    rollable_near = _nearest_usable(lattice, goal_p, [0], lattice.spacing_m * 1.01)
    if rollable_near or math.isfinite(lattice.weight[0, a, b]):
        return [0]
    return flight


def _flight_goal_layer(
    lattice: Lattice, goal_p: NDArray[np.float64], opts: GlobalPlannerOptions
) -> list[int]:
    """The flight layer a flown goal ends in: the nearest to its height with a usable node near it.

    The layer nearest the goal's height is not always usable: a goal on a platform 0.6-1.0 m
    high has its nearest layer inside the platform (the cylinder's lower half reaches into the
    top's voxels), and the vehicle must end over the goal one layer up. Layers are tried by
    height difference, the higher first on a tie (what blocks a goal's layer is most often the
    surface it stands on); the goal counts as reached over it (the pipeline compares x-y only).
    """
    if lattice.layers <= 1:
        return []
    z = float(goal_p[2])
    heights = lattice.layer_z_m
    order = sorted(range(1, lattice.layers), key=lambda n: (abs(float(heights[n]) - z), -n))
    for n in order:
        if _nearest_usable(lattice, goal_p, [n], opts.snap_radius_m):
            return [n]
    return [order[0]]


def _path(lattice: Lattice, ids: list[int], cost: float, expanded: int, dt: float) -> HybridPath:
    energy = lattice.energy
    nodes: list[tuple[float, float, float, Mode]] = []
    for u in ids:
        layer, _, _ = lattice.unravel(u)
        x, y, z = lattice.position_m(u)
        nodes.append((x, y, z, Mode.ROLLING if layer == 0 else Mode.FLYING))
    rolled = flown = vertical_flown = 0.0
    energy_j = time_s = 0.0
    takeoffs = 0
    for (x0, y0, z0, m0), (x1, y1, z1, m1) in itertools.pairwise(nodes):
        d = math.dist((x0, y0, z0), (x1, y1, z1))
        if m0 is Mode.ROLLING and m1 is Mode.ROLLING:
            rolled += d
            energy_j += d * energy.rolling_j_per_m
            time_s += d / energy.rolling_speed_m_s
        elif m0 is Mode.FLYING and m1 is Mode.FLYING:
            flown += d
            dxy, dz = math.hypot(x1 - x0, y1 - y0), z1 - z0
            energy_j += dxy * energy.flying_j_per_m
            time_s += dxy / energy.flying_speed_m_s
            if dz > 0:
                energy_j += energy.climb_j(dz)
                time_s += dz / energy.climb_rate_m_s
            elif dz < 0:
                energy_j += energy.descent_j(-dz)
                time_s += -dz / energy.descent_rate_m_s
        elif m0 is Mode.ROLLING:
            takeoffs += 1
            vertical_flown += d
            energy_j += energy.takeoff_j(d)
            time_s += energy.takeoff_s(d)
        else:
            vertical_flown += d
            energy_j += energy.landing_j(d)
            time_s += energy.landing_s(d)
    return HybridPath(
        nodes=nodes,
        length_m=rolled + flown + vertical_flown,
        rolling_distance_m=rolled,
        flying_distance_m=flown + vertical_flown,
        takeoffs=takeoffs,
        estimated_energy_j=energy_j,
        estimated_time_s=time_s,
        planning_time_s=dt,
        cost_j=cost,
        expanded=expanded,
    )


def rolling_turn_rad(
    nodes: list[tuple[float, float, float, Mode]], chord: int = 3, least_deg: float = 20.0
) -> float:
    """Sum of the heading changes the rolling stretches of a path need, radians.

    Headings are taken over chords of ``chord`` nodes (0.6 m on the default lattice) so that the
    lattice's 45° zig-zags, which the vehicle smooths, are not counted; changes under
    ``least_deg`` are ignored for the same reason. A stretch starts after every landing.
    """
    total = 0.0
    stretch: list[tuple[float, float]] = []

    def close(points: list[tuple[float, float]]) -> float:
        if len(points) <= chord:
            return 0.0
        pts = np.array(points[::chord] + ([points[-1]] if (len(points) - 1) % chord else []))
        seg = np.diff(pts, axis=0)
        heading = np.arctan2(seg[:, 1], seg[:, 0])
        turns = np.abs((np.diff(heading) + math.pi) % (2 * math.pi) - math.pi)
        return float(np.sum(turns[turns > math.radians(least_deg)]))

    for x, y, _, mode in nodes:
        if mode is Mode.ROLLING:
            stretch.append((x, y))
        else:
            total += close(stretch)
            stretch = []
    return total + close(stretch)


# ---------------------------------------------------------------------- following
def _points_of(path: HybridPath) -> NDArray[np.float64]:
    """The path's node positions, read-only, computed once per path (the follower asks twice
    per 10 Hz cycle); recomputed should the node list grow."""
    cached: tuple[int, NDArray[np.float64]] | None = path.__dict__.get("_points")
    if cached is None or cached[0] != len(path.nodes):
        pts = path.points_m()
        pts.flags.writeable = False
        cached = (len(path.nodes), pts)
        object.__setattr__(path, "_points", cached)
    return cached[1]


def nearest_node_index(path: HybridPath, p_now: ArrayLike, from_index: int = 0) -> int:
    """Return the index of the path node nearest to ``p_now`` (3-D), at or after ``from_index``."""
    pts = _points_of(path)[from_index:]
    if pts.shape[0] == 0:
        return max(len(path.nodes) - 1, 0)
    d = np.linalg.norm(pts - np.asarray(p_now, dtype=float).reshape(3), axis=1)
    return from_index + int(np.argmin(d))


def local_goal(path: HybridPath, p_now: ArrayLike, n_ahead: int, from_index: int = 0) -> LocalGoal:
    """Return the n-th node ahead of the vehicle on the path as the local goal.

    If the mode changes before that node, the goal is the last node of the current mode (where
    the take-off or landing happens), with the new mode and ``mode_change_ahead`` True.

    Args:
        path: the global path.
        p_now: (3,) the vehicle's position.
        n_ahead: how many nodes ahead (paper: "the n-th node further along the path").
        from_index: ignore nodes before this one (progress so far), so a path that passes close
            to itself is not followed backwards.
    """
    if not path.nodes:
        msg = "the path is empty"
        raise NoPathError(msg)
    i = nearest_node_index(path, p_now, from_index)
    mode_now = path.nodes[i][3]
    last = len(path.nodes) - 1
    target = min(i + max(n_ahead, 1), last)
    for j in range(i + 1, target + 1):
        if path.nodes[j][3] is not mode_now:
            x, y, z, _ = path.nodes[j - 1]
            return LocalGoal(np.array([x, y, z]), path.nodes[j][3], True)
    x, y, z, mode = path.nodes[target]
    return LocalGoal(np.array([x, y, z]), mode, False)
