"""The hybrid A* search graph: a 2.5-D lattice with a ground layer and flight layers.

Nodes sit on a regular x-y grid (``stride`` voxels apart, 0.2 m by default) in several layers:

* layer 0, **rolling**: on the support surface (node z = surface + wheel radius), feasible where the
  support map says the vehicle can roll (2-D distance to the nearest step or low-headroom column at
  least the rolling half-width);
* layers 1…m, **flying**: one every ``vertical_stride`` voxels (0.1 m) from the take-off
  clearance up to the map's top, feasible where the vehicle's envelope, a flat cylinder
  (:class:`~rollocli.config.envelope.VehicleEnvelope`: radius 0.39 m, 0.45 m tall), fits: the
  horizontal distance to the nearest obstacle voxel within its height band is at least its radius
  (:func:`~rollocli.mapping.distance.band_distance_m`). A ceiling, a tunnel roof or a platform
  under the node is an obstacle, so a low tunnel forbids the flight layers there, and a window in
  a wall is passed at the layers that fit through it.

**A vertical buffer.** A flight node where the cylinder one voxel higher or one voxel lower no
longer fits (a ceiling or a wall top within 0.1 m of the envelope) weighs ``vertical_weight``
more, as a node inside the horizontal buffer does. Layers every 0.1 m (not 0.2) let the search
keep that buffer where there is room: under a 1.2 m ceiling over a 0.59 m wall (h5's generated
seed 51) the only 0.2 m layer that fitted, 0.95 m, left 0.025 m of envelope under the ceiling, and
one noisy voxel under it (the up sensor's hits) closed the gap for the replans; 0.85 m fits with
a voxel to spare. Over a low obstacle the weight keeps the hop a voxel above it, as the 0.2 m
layers happened to.

Edges: 8-connected within a layer; vertical edges between consecutive flight layers (climb and
descent); and between the ground node of a cell and the lowest flight layer at least
``takeoff_clearance_m`` above its surface (take-off up, landing down), when the cylinder fits all
the way up the column between them.

Edge costs are energy in joules, so A* minimises energy, not length:

* in a layer: ``length × c_mode × (1 + (w_u + w_v) / 2)``, with ``c_mode = P_mode / v_mode`` (J/m)
  and a node weight ``w = k_obstacle · (1 - (d - r) / buffer)²`` inside the buffer (d the obstacle
  distance, r the vehicle radius), plus ``vertical_weight`` in flight without the vertical buffer,
  plus ``unknown_weight`` if the node's voxel was never observed;
* a climb between flight layers: hover power × Δz / climb rate × (1 + (w_u + w_v) / 2); a descent
  the same at the descent rate (what the vehicle spends changing height, hovering);
* a take-off: hover power × climb time; a landing: hover power × (descent time + landed hold).

All weights are non-negative, so ``c_min × horizontal distance`` (c_min the cheapest allowed mode)
is a consistent heuristic.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from rollocli.config.envelope import LATTICE_STRIDE
from rollocli.config.mission import Mobility  # the mission's option is the planner's
from rollocli.mapping.distance import MapView
from rollocli.planning.costs import EnergyModel, VehicleEnvelope

__all__ = ["Lattice", "LatticeOptions", "Mobility"]

INF = math.inf


@dataclass(frozen=True)
class LatticeOptions:
    """Options of the lattice and its costs.

    Attributes:
        stride: lattice spacing in map voxels (2 at 0.1 m: nodes 0.2 m apart).
        vertical_stride: flight layers every this many voxels (1: 0.1 m apart, see the module).
        flight_heights_m: world heights of the flight layers; None for every
            ``vertical_stride`` voxels (at voxel centres) from ``takeoff_clearance_m`` above
            the floor up to where the envelope's top meets the map's top. On the paper's course
            (0.4 m obstacles, 1.5 m cover, a 0.45 m tall vehicle) that leaves 0.65–1.25 m
            usable over the obstacles; through a 1.0 m window (0.6–1.6 m) 0.85–1.35 m.
        buffer_m: width beyond the vehicle radius in which the obstacle weight decays to 0.
        obstacle_weight: weight right at the vehicle radius (the edge costs up to 1 + this).
        vertical_weight: weight of a flight node whose cylinder, moved one voxel up or down,
            no longer fits (the vertical buffer, see the module).
        unknown_weight: weight of a node in never-observed space: unknown space is traversable at
            (1 + 0.5) × the energy of known free space by default.
        takeoff_clearance_m: a take-off ends at least this far above the surface (the profile's
            mode-manager clearance).
        max_step_m: step height the wheels climb (for the support map).
    """

    stride: int = LATTICE_STRIDE  # the mission checks' passage rule assumes the same
    vertical_stride: int = 1
    flight_heights_m: tuple[float, ...] | None = None
    buffer_m: float = 0.3
    obstacle_weight: float = 1.0
    vertical_weight: float = 1.0
    unknown_weight: float = 0.5
    takeoff_clearance_m: float = 0.5
    max_step_m: float = 0.1


@dataclass
class Lattice:
    """The graph A* searches, with vectorised node data (padded by one infeasible cell).

    Attributes:
        na, nb: lattice cells along x and y (without padding).
        plane: nodes per layer, (na + 2) × (nb + 2).
        layers: number of layers (ground first).
        layer_z_m: (layers,) world z of the flight layers (NaN for the ground layer).
        x_m, y_m: (na + 2,), (nb + 2,) world coordinates of the lattice columns.
        ground_z_m: (na + 2, nb + 2) node z of the ground layer (surface + wheel radius).
        weight: (layers, na + 2, nb + 2) node weight, inf where infeasible.
        cost_per_m: (layers,) J/m of moving in each layer.
        takeoff_layer: (na + 2, nb + 2) flight layer a take-off from that cell reaches; 0 if none.
        takeoff_j, landing_j: (na + 2, nb + 2) energy of that take-off and landing.
        spacing_m: distance between neighbouring nodes.
        c_min: cheapest J/m among the enabled layers (the heuristic's factor).
    """

    na: int
    nb: int
    layers: int
    layer_z_m: NDArray[np.float64]
    x_m: NDArray[np.float64]
    y_m: NDArray[np.float64]
    ground_z_m: NDArray[np.float64]
    weight: NDArray[np.float64]
    cost_per_m: NDArray[np.float64]
    takeoff_layer: NDArray[np.intp]
    takeoff_j: NDArray[np.float64]
    landing_j: NDArray[np.float64]
    spacing_m: float
    c_min: float
    energy: EnergyModel
    feasible: NDArray[np.bool_] = field(repr=False)
    #: The search's Python lists of this lattice's arrays, shared by its copies (see
    #: :meth:`search_lists`).
    _lists: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def plane(self) -> int:
        """Nodes per layer, padding included."""
        return (self.na + 2) * (self.nb + 2)

    @property
    def size(self) -> int:
        """Number of nodes, padding included."""
        return self.plane * self.layers

    # ------------------------------------------------------------------ building
    @classmethod
    def build(
        cls,
        view: MapView,
        envelope: VehicleEnvelope,
        energy: EnergyModel,
        options: LatticeOptions = LatticeOptions(),
        mobility: Mobility = Mobility.HYBRID,
    ) -> Lattice:
        """Compute node feasibility, weights and vertical edges from a map view (vectorised)."""
        m = view.occupancy
        res = m.resolution_m
        s = options.stride
        nx, ny, nz = m.shape
        off = (s - 1) // 2
        ci = np.arange(off, nx, s)
        cj = np.arange(off, ny, s)
        na, nb = ci.shape[0], cj.shape[0]
        x = m.origin_m[0] + (ci + 0.5) * res
        y = m.origin_m[1] + (cj + 0.5) * res
        top_z = m.origin_m[2] + nz * res
        half_h = envelope.half_height_m
        if options.flight_heights_m is None:
            # Every ``stride`` voxels, at voxel centres, from the take-off clearance above the
            # floor up to where the cylinder's top meets the map's top.
            centres = m.origin_m[2] + (np.arange(nz) + 0.5) * res
            usable = np.flatnonzero(
                (centres >= m.floor_z_m + options.takeoff_clearance_m - 1e-9)
                & (centres + half_h <= top_z + 1e-9)
            )
            k_flight = usable[:: max(1, options.vertical_stride)] if usable.size else usable
            heights = centres[k_flight]
        else:
            heights = np.asarray(options.flight_heights_m, dtype=float)
        layers = 1 + heights.shape[0]
        ii, jj = np.meshgrid(ci, cj, indexing="ij")

        sup = view.support
        # Ground layer.
        surface = sup.height_m[ii, jj]
        ground_z = surface + envelope.wheel_radius_m
        # The voxel holding each height; the epsilon keeps 0.9 m in the voxel [0.9, 1.0) rather
        # than, through (0.9 + 0.1) / 0.1 = 9.999…, the one below it.
        k_ground = np.clip(
            np.floor((ground_z - m.origin_m[2]) / res + 1e-6).astype(np.intp), 0, nz - 1
        )
        d_roll = sup.distance_m[ii, jj]
        w = np.empty((layers, na, nb))
        feasible = np.empty((layers, na, nb), dtype=bool)
        feasible[0] = d_roll >= envelope.rolling_radius_m
        w[0] = _weight(d_roll, envelope.rolling_radius_m, options)
        w[0] += np.where(m.observed[ii, jj, k_ground], 0.0, options.unknown_weight)
        # Flight layers: the cylinder (radius, half height) centred at the node must be clear.
        k_layer = np.floor((heights - m.origin_m[2]) / res + 1e-6).astype(np.intp)
        flight_d = view.flight_distance_m
        for n, k in enumerate(k_layer, start=1):
            if k < 1 or k >= nz:
                feasible[n] = False
                w[n] = INF
                continue
            d3 = flight_d[ii, jj, k].astype(float)
            feasible[n] = d3 >= envelope.flying_radius_m
            w[n] = _weight(d3, envelope.flying_radius_m, options)
            # The vertical buffer: the cylinder a voxel up and a voxel down (the map's top is
            # no obstacle: a mission's ``height_m`` is where its map ends, not a roof).
            up = flight_d[ii, jj, k + 1] if k + 1 < nz else d3
            down = flight_d[ii, jj, k - 1]
            tight = np.minimum(up, down) < envelope.flying_radius_m
            w[n] += np.where(tight, options.vertical_weight, 0.0)
            w[n] += np.where(m.observed[ii, jj, k], 0.0, options.unknown_weight)

        # Take-off / landing: lowest flight layer high enough above the surface, with a clear
        # column (by the rolling half-width) from the ground node up to it.
        takeoff_layer = np.zeros((na, nb), dtype=np.intp)
        takeoff_j = np.full((na, nb), INF)
        landing_j = np.full((na, nb), INF)
        if layers > 1:
            wanted = surface[None] + options.takeoff_clearance_m <= heights[:, None, None]
            wanted &= heights[:, None, None] > ground_z[None]
            has = wanted.any(axis=0)
            first = np.argmax(wanted, axis=0)  # index into heights
            col = flight_d[ii, jj, :].astype(float)  # (na, nb, nz)
            kk = np.arange(nz)
            target_k = k_layer[first]
            # The column is checked from where the cylinder's bottom clears the surface: lower,
            # its band holds the surface itself (a platform top is an obstacle voxel, the floor
            # is not), and the ground node's own feasibility covers the wheels' height.
            k_start = np.ceil((surface + half_h - m.origin_m[2]) / res - 0.5 - 1e-6).astype(np.intp)
            k_start = np.maximum(k_start, k_ground)
            between = (kk[None, None, :] >= k_start[..., None]) & (
                kk[None, None, :] <= target_k[..., None]
            )
            col_min = np.where(between, col, INF).min(axis=2)
            clear = col_min >= envelope.radius_m
            lt = first + 1
            ok = has & clear & feasible[0] & np.take_along_axis(feasible, lt[None], 0)[0]
            takeoff_layer = np.where(ok, lt, 0)
            climb = heights[first] - ground_z
            takeoff_j = np.where(ok, energy.flying_power_w * climb / energy.climb_rate_m_s, INF)
            landing_j = np.where(
                ok,
                energy.flying_power_w * (climb / energy.descent_rate_m_s + energy.landed_hold_s),
                INF,
            )

        cost_per_m = np.array([energy.rolling_j_per_m] + [energy.flying_j_per_m] * (layers - 1))
        pad = ((1, 1), (1, 1))
        weight = np.pad(np.where(feasible, w, INF), ((0, 0), *pad), constant_values=INF)
        lattice = cls(
            na=na,
            nb=nb,
            layers=layers,
            layer_z_m=np.concatenate([[np.nan], heights]),
            x_m=np.pad(x, 1, mode="linear_ramp", end_values=(x[0] - s * res, x[-1] + s * res)),
            y_m=np.pad(y, 1, mode="linear_ramp", end_values=(y[0] - s * res, y[-1] + s * res)),
            ground_z_m=np.pad(ground_z, pad, mode="edge"),
            weight=weight,
            cost_per_m=cost_per_m,
            takeoff_layer=np.pad(takeoff_layer, pad),
            takeoff_j=np.pad(takeoff_j, pad, constant_values=INF),
            landing_j=np.pad(landing_j, pad, constant_values=INF),
            spacing_m=s * res,
            c_min=energy.rolling_j_per_m,
            energy=energy,
            feasible=np.pad(feasible, ((0, 0), *pad)),
        )
        lattice.restrict(mobility)
        return lattice

    def restrict(self, mobility: Mobility) -> None:
        """Disable the layers a mobility option forbids (and set the heuristic's c_min)."""
        self.weight = np.where(self.feasible, self.weight, INF)
        if mobility is Mobility.ROLL_ONLY:
            self.weight[1:] = INF
            self.c_min = float(self.cost_per_m[0])
        elif mobility is Mobility.FLY_ONLY:
            self.weight[0] = INF
            self.c_min = float(self.cost_per_m[1]) if self.layers > 1 else INF
        else:
            self.c_min = float(self.cost_per_m.min())

    def enable(self, node: int) -> None:
        """Make one node usable whatever the mobility (the start, where the vehicle already is)."""
        layer, a, b = self.unravel(node)
        if not math.isfinite(self.weight[layer, a, b]):
            self.weight[layer, a, b] = 0.0

    def search_lists(self) -> tuple[list[float], list[int], list[float], list[float]]:
        """The node weights, take-off layers, take-off and landing energies as flat lists.

        A* reads them element by element, which Python lists do several times faster than
        arrays. The copies a view's plans make share the lists of the vertical edges (never
        changed) and the weights as first converted: a copy's weights are that list, copied,
        with the few entries it changed (the start enabled) written over; a copy that changed
        many (the all-rolling comparison) is converted afresh.
        """
        lists = self._lists
        if "takeoff_layer" not in lists:
            lists["takeoff_layer"] = self.takeoff_layer.reshape(-1).tolist()
            lists["takeoff_j"] = self.takeoff_j.reshape(-1).tolist()
            lists["landing_j"] = self.landing_j.reshape(-1).tolist()
        flat = self.weight.reshape(-1)
        base: tuple[NDArray[np.float64], list[float]] | None = lists.get("weight")
        if base is None or base[0].shape != flat.shape:
            weights: list[float] = flat.tolist()
            lists["weight"] = (flat.copy(), weights)
            weights = weights.copy()
        else:
            changed = np.flatnonzero(flat != base[0])
            if changed.shape[0] > flat.shape[0] // 16:
                weights = flat.tolist()
            else:
                weights = base[1].copy()
                for i, v in zip(changed.tolist(), flat[changed].tolist(), strict=True):
                    weights[i] = v
        return weights, lists["takeoff_layer"], lists["takeoff_j"], lists["landing_j"]

    # ------------------------------------------------------------------ ids and positions
    def node_id(self, layer: int, a: int, b: int) -> int:
        """Flat id of the node at padded lattice cell (a, b) of ``layer``."""
        return (layer * (self.na + 2) + a) * (self.nb + 2) + b

    def unravel(self, node: int) -> tuple[int, int, int]:
        """(layer, a, b) of a flat id."""
        layer, rest = divmod(node, self.plane)
        a, b = divmod(rest, self.nb + 2)
        return layer, a, b

    def position_m(self, node: int) -> tuple[float, float, float]:
        """World position of a node (ground nodes at the axle height over their surface)."""
        layer, a, b = self.unravel(node)
        z = self.ground_z_m[a, b] if layer == 0 else self.layer_z_m[layer]
        return float(self.x_m[a]), float(self.y_m[b]), float(z)

    def heuristic_plane(self, goal_xy_m: tuple[float, float]) -> NDArray[np.float64]:
        """c_min × horizontal distance to the goal, per padded cell (na + 2, nb + 2)."""
        dx = self.x_m[:, None] - goal_xy_m[0]
        dy = self.y_m[None, :] - goal_xy_m[1]
        return np.asarray(self.c_min * np.hypot(dx, dy), dtype=float)

    def flight_heuristic_j(self, goals_on_ground: Iterable[bool]) -> float:
        """What a flight node's heuristic adds to :meth:`heuristic_plane`'s, J.

        When every goal is a ground node, a path from a flight node must land somewhere
        first: at least the cheapest landing of the lattice. The sum stays consistent: a flight
        edge costs at least c_min × its length, a landing at least that cheapest landing, and a
        take-off or climb raises the heuristic by no more than it costs (nothing, or the landing
        it then owes). 0 when a goal is in the air, or nothing can land.
        """
        if not all(goals_on_ground) or self.layers == 1:
            return 0.0
        finite = self.landing_j[np.isfinite(self.landing_j)]
        return float(finite.min()) if finite.size else 0.0

    # ------------------------------------------------------------------ the graph as arrays
    def edge_list(self) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.float64]]:
        """Return every directed edge between usable nodes as (source, target, cost) arrays.

        Built with array shifts, independently of the search's neighbour loop, so a Dijkstra on
        it (scipy.sparse.csgraph) checks the A* search.
        """
        L, A, B = self.weight.shape
        ids = np.arange(L * A * B).reshape(L, A, B)
        w = self.weight
        src: list[NDArray[np.intp]] = []
        dst: list[NDArray[np.intp]] = []
        cost: list[NDArray[np.float64]] = []
        inner = (slice(None), slice(1, A - 1), slice(1, B - 1))
        for da in (-1, 0, 1):
            for db in (-1, 0, 1):
                if da == 0 and db == 0:
                    continue
                length = self.spacing_m * math.hypot(da, db)
                wu = w[inner]
                wv = w[:, 1 + da : A - 1 + da, 1 + db : B - 1 + db]
                ok = np.isfinite(wu) & np.isfinite(wv)
                c = length * self.cost_per_m[:, None, None] * (1.0 + 0.5 * (wu + wv))
                src.append(ids[inner][ok])
                dst.append(ids[:, 1 + da : A - 1 + da, 1 + db : B - 1 + db][ok])
                cost.append(c[ok])
        # Climbs and descents between consecutive flight layers.
        for layer in range(1, L - 1):
            dz = float(self.layer_z_m[layer + 1] - self.layer_z_m[layer])
            wu, wv = w[layer], w[layer + 1]
            ok = np.isfinite(wu) & np.isfinite(wv)
            factor = 1.0 + 0.5 * (wu + wv)
            up = self.energy.climb_j(dz) * factor
            down = self.energy.descent_j(dz) * factor
            for a_, b_, c in ((layer, layer + 1, up), (layer + 1, layer, down)):
                src.append(ids[a_][ok])
                dst.append(ids[b_][ok])
                cost.append(c[ok])
        # Take-offs and landings.
        lt = self.takeoff_layer
        aa, bb = np.nonzero(lt > 0)
        if aa.shape[0]:
            top = lt[aa, bb]
            ok = np.isfinite(w[0, aa, bb]) & np.isfinite(w[top, aa, bb])
            g_ids = ids[0, aa, bb][ok]
            f_ids = ids[top, aa, bb][ok]
            src += [g_ids, f_ids]
            dst += [f_ids, g_ids]
            cost += [self.takeoff_j[aa, bb][ok], self.landing_j[aa, bb][ok]]
        return np.concatenate(src), np.concatenate(dst), np.concatenate(cost)


def _weight(
    d_m: NDArray[np.float64], radius_m: float, options: LatticeOptions
) -> NDArray[np.float64]:
    """Obstacle weight: k (1 - (d - r)/buffer)² inside the buffer, 0 beyond, inf below r."""
    frac = np.clip(1.0 - (d_m - radius_m) / options.buffer_m, 0.0, 1.0)
    return np.where(d_m >= radius_m, options.obstacle_weight * frac * frac, INF)
