"""Missions nobody here wrote: a seeded generator, an independent oracle, and a bench.

Issue 10 item 5 says missions that nobody here has seen will be run against main. This module
writes such missions the way a stranger would (corridors of any width with turns, boxes of any
size to roll round, hop or detour round, walls with windows at any height, platforms, low roofs,
dead ends, open floors, any origin and size, hybrid and fly-only), decides from the geometry alone
what the right decision is where it is clear-cut, runs ``rollo plan`` and ``rollo sim`` on them and
prints what went wrong.

The oracle does not use rollo's planner or mission checks: it rasterises the generated solids
itself and searches a graph of ground cells (0.05 m) and flight cells (0.1 m) twice:

* **strict**: the vehicle as the planners see it, inflated: radius 0.39 m + the mission's buffer
  + 0.05 m, half height 0.225 m + buffer + 0.05 m, flight no lower than the take-off clearance;
* **loose**: a vehicle smaller than any check may assume: 0.325 m half width, 0.4 m tall, flying
  at any height.

The verdict, per leg and then for the mission:

* ``roll`` (0 take-offs): a strict ground route exists and is at most ``ROLL_SLACK_M`` longer
  than the loose route of any mode (a hop costs several kJ at hover power, 6 m of rolling < 1.2 kJ);
* ``fly`` (>= 1 take-off): no loose ground route, a strict hybrid route;
* ``refuse`` (one ``error:`` line, exit 2, no traceback): no loose route at all;
* ``unclear``: anything else; only crashes, collisions and tracebacks count there.

Classes: traceback or multi-line error, not refused, refused with a route, no path where one
exists, unexpected or missing take-off, take-offs other than the run's own plan, collision,
time-out, run energy more than 10 % off the plan's, hung.

Run: ``nice -n 10 python bench/unseen_missions.py --count 48 --seeds 3 --jobs 2 --out runs/unseen
--jsonl runs/unseen.jsonl`` (``--first`` picks the first generator seed, ``--pick`` a list,
``--summarise F`` reprints a ``--jsonl`` file's report, ``--judge-only`` the oracle alone,
``--agree`` rollo's mission checks against its planner, in process, every mobility). A
mission is reproduced from its seed alone: ``python bench/unseen_missions.py --write SEED --out
DIR`` writes it; failing ones are written to ``--out``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml
from scipy import sparse
from scipy.sparse import csgraph

__all__ = [
    "Generated",
    "Verdict",
    "generate",
    "judge",
    "main",
]

ROOT = Path(__file__).resolve().parent.parent

#: The vehicle, from profiles/rollocopter.yaml (the oracle does not import rollo).
RADIUS_M = 0.3895  # propeller discs: the cylinder's radius
HALF_HEIGHT_M = 0.225  # half the cylinder's height (wheels + tilt margin)
HALF_WIDTH_M = 0.325  # across the direction of travel (mission checks' necessary gap)
WHEEL_RADIUS_M = 0.2  # the centre's height above its support when rolling
RESTING_HEIGHT_M = 0.4
TAKEOFF_CLEARANCE_M = 0.5  # wheels above the support when a take-off ends
#: Extra rolling a clear ``roll`` verdict allows over the shortest route of any mode.
ROLL_SLACK_M = 6.0
MARGIN_M = 0.05

GROUND_CELL_M = 0.05
_SOLID_KEYS = ("walls", "boxes", "obstacles", "platforms")
FLIGHT_CELL_M = 0.1

Floats = npt.NDArray[np.float64]
Mask = npt.NDArray[np.bool_]
Doc = dict[str, Any]


# --------------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class _Solid:
    """A box of the generated world, as the oracle reads the YAML (walls already converted)."""

    cx: float
    cy: float
    sx: float
    sy: float
    yaw_rad: float
    base_m: float
    top_m: float
    platform: bool = False

    def distance_xy(self, x: Floats, y: Floats) -> Floats:
        """Horizontal distance of each point to the footprint (0 inside)."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dx, dy = x - self.cx, y - self.cy
        u, v = c * dx + s * dy, -s * dx + c * dy
        du = np.maximum(np.abs(u) - self.sx / 2.0, 0.0)
        dv = np.maximum(np.abs(v) - self.sy / 2.0, 0.0)
        out: Floats = np.hypot(du, dv)
        return out

    def inside_xy(self, x: Floats, y: Floats, shrink_m: float) -> Mask:
        """Whether each point is inside the footprint shrunk by ``shrink_m``."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dx, dy = x - self.cx, y - self.cy
        u, v = c * dx + s * dy, -s * dx + c * dy
        out: Mask = (np.abs(u) <= self.sx / 2.0 - shrink_m) & (
            np.abs(v) <= self.sy / 2.0 - shrink_m
        )
        return out


def _solids(doc: Doc) -> list[_Solid]:
    """The solids a run has (removable obstacles honour ``obstacles``), the ceiling included."""
    world = doc["world"]
    out: list[_Solid] = []
    keep_removable = doc.get("obstacles", True)
    for key in ("walls", "boxes", "obstacles", "platforms"):
        for s in world.get(key, []):
            removable = s.get("removable", key == "obstacles")
            if removable and not keep_removable:
                continue
            base = float(s.get("base_m", 0.0))
            top = base + float(s["height_m"])
            if "from_m" in s:
                (x0, y0), (x1, y1) = s["from_m"], s["to_m"]
                t = float(s.get("thickness_m", 0.1))
                out.append(
                    _Solid(
                        (x0 + x1) / 2.0,
                        (y0 + y1) / 2.0,
                        math.hypot(x1 - x0, y1 - y0) + t,
                        t,
                        math.atan2(y1 - y0, x1 - x0),
                        base,
                        top,
                    )
                )
            else:
                out.append(
                    _Solid(
                        float(s["center_m"][0]),
                        float(s["center_m"][1]),
                        float(s["size_m"][0]),
                        float(s["size_m"][1]),
                        math.radians(float(s.get("yaw_deg", 0.0))),
                        base,
                        top,
                        key == "platforms",
                    )
                )
    return out


# ----------------------------------------------------------------------------------- oracle


@dataclass(frozen=True)
class _Vehicle:
    """The vehicle one oracle pass assumes."""

    radius_m: float
    half_height_m: float
    min_flight_centre_m: float  # above the support it took off from (the floor)
    roll_height_m: float  # solids starting above this do not block rolling


def _vehicles(buffer_m: float) -> dict[str, _Vehicle]:
    strict = _Vehicle(
        RADIUS_M + buffer_m + MARGIN_M,
        HALF_HEIGHT_M + buffer_m + MARGIN_M,
        WHEEL_RADIUS_M + TAKEOFF_CLEARANCE_M,
        2 * WHEEL_RADIUS_M + 0.05 + buffer_m + MARGIN_M,
    )
    loose = _Vehicle(HALF_WIDTH_M - 0.01, RESTING_HEIGHT_M / 2.0, RESTING_HEIGHT_M / 2.0, 0.4)
    return {"strict": strict, "loose": loose}


class _Graph:
    """Ground layers (floor, platform tops) at 0.05 m and flight layers at 0.1 m, one graph."""

    def __init__(self, doc: Doc, vehicle: _Vehicle) -> None:
        world = doc["world"]
        (x0, x1), (y0, y1) = world["x_m"], world["y_m"]
        self.x0, self.y0 = float(x0), float(y0)
        top = float(world["height_m"])
        if world.get("ceiling_m") is not None:
            top = min(top, float(world["ceiling_m"]))
        solids = _solids(doc)
        r = vehicle.radius_m
        g = GROUND_CELL_M
        nx, ny = math.ceil((x1 - x0) / g), math.ceil((y1 - y0) / g)
        xs = self.x0 + (np.arange(nx) + 0.5) * g
        ys = self.y0 + (np.arange(ny) + 0.5) * g
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        edge = np.minimum.reduce([gx - x0, x1 - gx, gy - y0, y1 - gy])
        inside = edge >= r
        dists = [s.distance_xy(gx, gy) for s in solids]
        # Ground layers: the floor, then each platform's top.
        supports = [0.0] + [s.top_m for s in solids if s.platform]
        owners: list[_Solid | None] = [None] + [s for s in solids if s.platform]
        layers: list[Mask] = []
        for z, owner in zip(supports, owners, strict=True):
            free = inside.copy()
            if owner is not None:
                free &= owner.inside_xy(gx, gy, HALF_WIDTH_M + MARGIN_M)
            for s, d in zip(solids, dists, strict=True):
                if s is owner:
                    continue
                if s.top_m > z + 1e-9 and s.base_m < z + vehicle.roll_height_m:
                    free &= d >= r
            layers.append(free)
        self.ground = layers
        self.supports = supports
        # Flight layers: the centre at z, the cylinder spanning z ± half height.
        f = FLIGHT_CELL_M
        fx = self.x0 + (np.arange(nx // 2) + 0.5) * f
        fy = self.y0 + (np.arange(ny // 2) + 0.5) * f
        hx, hy = np.meshgrid(fx, fy, indexing="ij")
        fedge = np.minimum.reduce([hx - x0, x1 - hx, hy - y0, y1 - hy])
        fd = [s.distance_xy(hx, hy) for s in solids]
        zs = np.arange(vehicle.half_height_m, top - vehicle.half_height_m + 1e-9, f)
        flight: list[Mask] = []
        for z in zs:
            free = fedge >= r
            for s, d in zip(solids, fd, strict=True):
                if (
                    s.top_m > z - vehicle.half_height_m + 1e-6
                    and s.base_m < z + vehicle.half_height_m - 1e-6
                ):
                    free &= d >= r
            flight.append(free)
        self.flight_z = zs
        self.flight = np.array(flight) if flight else np.zeros((0, nx // 2, ny // 2), dtype=bool)
        self.vehicle = vehicle
        self._build()

    # Node numbering: ground layers first, then flight layers.
    def _build(self) -> None:
        gshape = self.ground[0].shape
        ng = gshape[0] * gshape[1]
        fshape = self.flight.shape
        nf_layer = fshape[1] * fshape[2]
        self.n_ground = ng * len(self.ground)
        n = self.n_ground + nf_layer * fshape[0]
        rows: list[npt.NDArray[np.int64]] = []
        cols: list[npt.NDArray[np.int64]] = []
        wts: list[Floats] = []

        def grid_edges(mask: Mask, offset: int, cell: float) -> None:
            idx = np.arange(mask.size, dtype=np.int64).reshape(mask.shape) + offset
            n0, n1 = mask.shape
            for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
                src = (slice(max(0, -di), n0 - max(0, di)), slice(max(0, -dj), n1 - max(0, dj)))
                dst = (slice(max(0, di), n0 - max(0, -di)), slice(max(0, dj), n1 - max(0, -dj)))
                both = mask[src] & mask[dst]
                rows.append(idx[src][both])
                cols.append(idx[dst][both])
                wts.append(np.full(int(both.sum()), cell * math.hypot(di, dj)))

        for k, mask in enumerate(self.ground):
            grid_edges(mask, k * ng, GROUND_CELL_M)
        self._ground_edges = len(rows)
        for k in range(fshape[0]):
            grid_edges(self.flight[k], self.n_ground + k * nf_layer, FLIGHT_CELL_M)
        # Climbs and descents between flight layers.
        for k in range(fshape[0] - 1):
            both = self.flight[k] & self.flight[k + 1]
            ids = np.flatnonzero(both.ravel()).astype(np.int64)
            rows.append(self.n_ground + k * nf_layer + ids)
            cols.append(self.n_ground + (k + 1) * nf_layer + ids)
            wts.append(np.full(ids.shape[0], FLIGHT_CELL_M))
        # Take-offs and landings: a ground cell to the flight cell above it, through a free column
        # from the centre's resting height to the lowest allowed flight height over that support.
        for k, (mask, z_support) in enumerate(zip(self.ground, self.supports, strict=True)):
            sub = mask[: 2 * fshape[1] : 2, : 2 * fshape[2] : 2]
            # From where the cylinder's bottom clears the support (the support itself is no
            # obstacle to the take-off above it).
            rest = z_support + max(WHEEL_RADIUS_M, self.vehicle.half_height_m)
            lowest = z_support + self.vehicle.min_flight_centre_m
            column = sub.copy()
            entry = -1
            for kz, z in enumerate(self.flight_z):
                if z < rest - 1e-9:
                    continue
                column &= self.flight[kz]
                if z >= lowest - 1e-9:
                    entry = kz
                    break
            if entry < 0:
                continue
            ids = np.flatnonzero(column.ravel()).astype(np.int64)
            i, j = np.divmod(ids, fshape[2])
            gid = k * ng + (2 * i) * gshape[1] + 2 * j
            rows.append(gid)
            cols.append(self.n_ground + entry * nf_layer + ids)
            wts.append(np.full(ids.shape[0], max(lowest - rest, FLIGHT_CELL_M)))
        self.n = n
        self._rows, self._cols, self._wts = rows, cols, wts

    def _matrix(self, ground_only: bool) -> sparse.csr_matrix:
        take = slice(0, self._ground_edges) if ground_only else slice(None)
        r = np.concatenate(self._rows[take]) if self._rows[take] else np.zeros(0, np.int64)
        c = np.concatenate(self._cols[take]) if self._cols[take] else np.zeros(0, np.int64)
        w = np.concatenate(self._wts[take]) if self._wts[take] else np.zeros(0)
        return sparse.csr_matrix((w, (r, c)), shape=(self.n, self.n))

    def node(self, x: float, y: float, z_support: float) -> int | None:
        """The ground node under (x, y) on the support at ``z_support``, if it is free."""
        k = min(range(len(self.supports)), key=lambda i: abs(self.supports[i] - z_support))
        mask = self.ground[k]
        i = int((x - self.x0) // GROUND_CELL_M)
        j = int((y - self.y0) // GROUND_CELL_M)
        # The nearest free cell within two cells absorbs the raster's rounding.
        best: tuple[int, int] | None = None
        for di in range(-2, 3):
            for dj in range(-2, 3):
                a, b = i + di, j + dj
                inside = 0 <= a < mask.shape[0] and 0 <= b < mask.shape[1]
                if inside and mask[a, b] and (best is None or abs(di) + abs(dj) < best[0]):
                    best = (abs(di) + abs(dj), k * mask.size + a * mask.shape[1] + b)
        return None if best is None else best[1]

    def flight_node(self, x: float, y: float) -> int | None:
        """The lowest free flight node over (x, y) (fly-only starts and ends in the air)."""
        i = int((x - self.x0) // FLIGHT_CELL_M)
        j = int((y - self.y0) // FLIGHT_CELL_M)
        fshape = self.flight.shape
        if not (0 <= i < fshape[1] and 0 <= j < fshape[2]):
            return None
        for kz, z in enumerate(self.flight_z):
            if z >= self.vehicle.min_flight_centre_m - 1e-9 and self.flight[kz, i, j]:
                return int(self.n_ground + kz * fshape[1] * fshape[2] + i * fshape[2] + j)
        return None

    def distances(self, source: int, ground_only: bool) -> Floats:
        """Shortest lengths from ``source`` to every node (inf where unreachable)."""
        m = self._matrix(ground_only)
        out: Floats = csgraph.dijkstra(m, directed=False, indices=source)
        return out


@dataclass(frozen=True)
class Verdict:
    """What the geometry says a mission must do.

    Attributes:
        decision: ``roll`` (0 take-offs), ``fly`` (>= 1), ``refuse`` (exit 2) or ``unclear``.
        why: one line per leg, for the report.
        route_m: the strict route's length (for the time limit), or None.
    """

    decision: str
    why: str
    route_m: float | None


def _points(doc: Doc) -> list[tuple[float, float, float]]:
    start = doc["start"]
    pts = [(float(start["x_m"]), float(start["y_m"]), float(start.get("z_m", 0.0)))]
    pts += [(float(g["x_m"]), float(g["y_m"]), float(g.get("z_m") or 0.0)) for g in doc["goals"]]
    return pts


def judge(doc: Doc) -> Verdict:
    """Decide from the geometry alone what ``doc`` must do (see the module docstring)."""
    buffer = float(doc.get("safety_buffer_m", 0.1))
    fly_only = doc.get("mobility", "hybrid") == "fly-only"
    graphs = {k: _Graph(doc, v) for k, v in _vehicles(buffer).items()}
    pts = _points(doc)
    decisions: list[str] = []
    whys: list[str] = []
    total = 0.0
    for leg, (a, b) in enumerate(itertools.pairwise(pts)):
        lengths: dict[str, float] = {}
        for name, g in graphs.items():
            sa, sb = g.node(*a), g.node(*b)
            if sa is None or sb is None:
                lengths[f"{name}-ground"] = lengths[f"{name}-any"] = math.inf
                continue
            lengths[f"{name}-ground"] = float(g.distances(sa, True)[sb])
            if fly_only:
                fa = g.flight_node(a[0], a[1]) if a[2] == 0 else None
                fb = g.flight_node(b[0], b[1])
                # Fly-only takes off at the start and lands at the goal: the any-route must
                # leave the ground at once and land where the goal is.
                dist = g.distances(sa, False) if fa is not None else None
                lengths[f"{name}-any"] = (
                    float(dist[fb]) if dist is not None and fb is not None else math.inf
                )
            else:
                lengths[f"{name}-any"] = float(g.distances(sa, False)[sb])
        sg, sa_ = lengths["strict-ground"], lengths["strict-any"]
        lg, la = lengths["loose-ground"], lengths["loose-any"]
        total += sa_ if math.isfinite(sa_) else 0.0
        if not math.isfinite(la):
            d = "refuse"
        elif fly_only:
            d = "fly" if math.isfinite(sa_) else "unclear"
        elif math.isfinite(sg) and sg <= la + ROLL_SLACK_M:
            d = "roll"
        elif not math.isfinite(lg) and math.isfinite(sa_):
            d = "fly"
        else:
            d = "unclear"
        decisions.append(d)
        whys.append(
            f"leg {leg + 1}: {d} (ground strict {sg:.1f} m / loose {lg:.1f} m, "
            f"any mode strict {sa_:.1f} m / loose {la:.1f} m)"
        )
    if "refuse" in decisions:
        decision = "refuse"
    elif "unclear" in decisions:
        decision = "unclear"
    elif "fly" in decisions:
        decision = "fly"
    else:
        decision = "roll"
    return Verdict(decision, "; ".join(whys), total if decision != "refuse" else None)


# -------------------------------------------------------------------------------- generator


@dataclass(frozen=True)
class Generated:
    """One generated mission: its seed, kind, YAML document and the oracle's verdict.

    The verdict is on every solid, ``prior: false`` ones included: ``rollo plan`` and the mission
    checks see them all (only the simulated vehicle must find them with its lidar).
    """

    seed: int
    kind: str
    doc: Doc
    verdict: Verdict

    @property
    def hidden(self) -> bool:
        """Whether a solid is missing from the prior map (the plan cannot know it)."""
        world = self.doc["world"]
        return any(
            not s.get("prior", True)
            for key in ("walls", "boxes", "obstacles", "platforms")
            for s in world.get(key, [])
        )

    def yaml(self) -> str:
        """The mission file's text."""
        head = f"# generated by bench/unseen_missions.py, seed {self.seed}, kind {self.kind}\n"
        head += f"# oracle: {self.verdict.why}\n"
        return head + yaml.safe_dump(self.doc, sort_keys=False, default_flow_style=None)

    def write(self, folder: Path) -> Path:
        """Write the mission into ``folder`` as ``unseen_<seed>.yaml``."""
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"unseen_{self.seed}.yaml"
        path.write_text(self.yaml(), encoding="utf-8")
        return path


def _r(x: float) -> float:
    return round(float(x), 3)


def _box(
    cx: float, cy: float, sx: float, sy: float, h: float, base: float = 0.0, yaw: float = 0.0
) -> Doc:
    out: Doc = {"center_m": [_r(cx), _r(cy)], "size_m": [_r(sx), _r(sy)], "height_m": _r(h)}
    if base:
        out["base_m"] = _r(base)
    if yaw:
        out["yaw_deg"] = _r(yaw)
    return out


def _rects_of(mask: Mask, x0: float, y0: float, cell: float, h: float) -> list[Doc]:
    """Cover the true cells of ``mask`` with few axis-aligned boxes (greedy row runs, merged)."""
    out: list[Doc] = []
    used = np.zeros_like(mask)
    nx, ny = mask.shape
    for i in range(nx):
        j = 0
        while j < ny:
            if not mask[i, j] or used[i, j]:
                j += 1
                continue
            j1 = j
            while j1 < ny and mask[i, j1] and not used[i, j1]:
                j1 += 1
            i1 = i + 1
            while i1 < nx and mask[i1, j:j1].all() and not used[i1, j:j1].any():
                i1 += 1
            used[i:i1, j:j1] = True
            out.append(
                _box(
                    x0 + (i + i1) / 2 * cell,
                    y0 + (j + j1) / 2 * cell,
                    (i1 - i) * cell,
                    (j1 - j) * cell,
                    h,
                )
            )
            j = j1
    return out


def _corridor(rng: np.random.Generator) -> tuple[Doc, list[tuple[float, float, float, float]]]:
    """A corridor of 1-4 straight pieces joined by 90° turns; returns the world and its pieces.

    Pieces are (x0, y0, x1, y1) rectangles of the free space; the rest of the bounding box is
    solid up to the wall height, and four outer walls close it.
    """
    cell = 0.1
    w = round(float(rng.uniform(0.9, 3.0)), 1)
    pieces: list[tuple[float, float, float, float]] = []
    for _attempt in range(50):
        pieces = []
        x, y = 0.0, 0.0
        heading = int(rng.integers(4))
        n = int(rng.integers(1, 5))
        ok = True
        for k in range(n):
            length = float(rng.uniform(2.5, 6.0)) if n > 1 else float(rng.uniform(4.0, 9.0))
            dx, dy = [(1, 0), (0, 1), (-1, 0), (0, -1)][heading]
            x1, y1 = x + dx * length, y + dy * length
            # A piece spans the centre line from (x, y) to (x1, y1), w wide, w/2 past each end.
            rect = (
                min(x, x1) - w / 2,
                min(y, y1) - w / 2,
                max(x, x1) + w / 2,
                max(y, y1) + w / 2,
            )
            for other in pieces[:-1]:
                if (
                    rect[0] < other[2] - 1e-9
                    and other[0] < rect[2] - 1e-9
                    and rect[1] < other[3] - 1e-9
                    and other[1] < rect[3] - 1e-9
                ):
                    ok = False
            pieces.append(rect)
            x, y = x1, y1
            if k < n - 1:
                heading = (heading + (1 if rng.random() < 0.5 else 3)) % 4
        if ok:
            break
    xs0 = min(p[0] for p in pieces)
    ys0 = min(p[1] for p in pieces)
    xs1 = max(p[2] for p in pieces)
    ys1 = max(p[3] for p in pieces)
    nx, ny = round((xs1 - xs0) / cell), round((ys1 - ys0) / cell)
    solid = np.ones((nx, ny), dtype=bool)
    for p in pieces:
        i0, i1 = round((p[0] - xs0) / cell), round((p[2] - xs0) / cell)
        j0, j1 = round((p[1] - ys0) / cell), round((p[3] - ys0) / cell)
        solid[i0:i1, j0:j1] = False
    wall_h = round(float(rng.choice([1.2, 1.5, 2.0])), 1)
    height = round(wall_h + float(rng.choice([0.0, 0.5, 1.0, 1.5])), 1)
    covered = height > wall_h and rng.random() < 0.4
    world: Doc = {
        "x_m": [_r(xs0 - 0.3), _r(xs1 + 0.3)],
        "y_m": [_r(ys0 - 0.3), _r(ys1 + 0.3)],
        "height_m": height if height > wall_h else _r(wall_h + 0.5),
    }
    if covered:
        world["ceiling_m"] = wall_h
    t = 0.1
    corners = [
        (xs0 - t / 2, ys0 - t / 2),
        (xs1 + t / 2, ys0 - t / 2),
        (xs1 + t / 2, ys1 + t / 2),
        (xs0 - t / 2, ys1 + t / 2),
    ]
    world["walls"] = [
        {"from_m": [_r(a[0]), _r(a[1])], "to_m": [_r(b[0]), _r(b[1])], "height_m": wall_h}
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True)
    ]
    world["boxes"] = _rects_of(solid, xs0, ys0, cell, wall_h)
    return world, pieces


def _across(
    piece: tuple[float, float, float, float], frac: float, depth: float
) -> tuple[float, float, float, float, bool]:
    """A slab across ``piece`` at ``frac`` of its length: (cx, cy, sx, sy, along_x)."""
    x0, y0, x1, y1 = piece
    along_x = (x1 - x0) >= (y1 - y0)
    if along_x:
        return x0 + frac * (x1 - x0), (y0 + y1) / 2, depth, y1 - y0, True
    return (x0 + x1) / 2, y0 + frac * (y1 - y0), x1 - x0, depth, False


def _ends(pieces: list[tuple[float, float, float, float]]) -> tuple[Doc, list[Doc]]:
    """Start at the first piece's far end, goal at the last piece's, waypoints at the turns."""
    w = min(min(p[2] - p[0], p[3] - p[1]) for p in pieces)

    def end(p: tuple[float, float, float, float], first: bool, other: int) -> tuple[float, float]:
        x0, y0, x1, y1 = p
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        o = pieces[other]
        ocx, ocy = (o[0] + o[2]) / 2, (o[1] + o[3]) / 2
        inset = w / 2
        if (x1 - x0) > (y1 - y0) + 1e-9:  # along x: the end away from the neighbour
            far_right = ocx < cx
            return (x1 - inset if far_right else x0 + inset), cy
        if (y1 - y0) > (x1 - x0) + 1e-9:
            far_top = ocy < cy
            return cx, (y1 - inset if far_top else y0 + inset)
        return cx, cy

    if len(pieces) == 1:
        x0, y0, x1, y1 = pieces[0]
        if x1 - x0 >= y1 - y0:
            a, b = (x0 + w / 2, (y0 + y1) / 2), (x1 - w / 2, (y0 + y1) / 2)
        else:
            a, b = ((x0 + x1) / 2, y0 + w / 2), ((x0 + x1) / 2, y1 - w / 2)
    else:
        a = end(pieces[0], True, 1)
        b = end(pieces[-1], False, len(pieces) - 2)
    start: Doc = {"x_m": _r(a[0]), "y_m": _r(a[1]), "yaw_deg": 0.0}
    return start, [{"x_m": _r(b[0]), "y_m": _r(b[1])}]


def _legal(doc: Doc, x: float, y: float, clearance: float) -> bool:
    """Whether (x, y) on the floor is ``clearance`` from every low solid and the edge."""
    world = doc["world"]
    (x0, x1), (y0, y1) = world["x_m"], world["y_m"]
    if min(x - x0, x1 - x, y - y0, y1 - y) < clearance:
        return False
    px, py = np.array([x]), np.array([y])
    for s in _solids(doc):
        if s.base_m < RESTING_HEIGHT_M + 0.3 and float(s.distance_xy(px, py)[0]) < clearance:
            return False
    return True


def _random_point(
    rng: np.random.Generator, doc: Doc, clearance: float = 0.6
) -> tuple[float, float] | None:
    world = doc["world"]
    (x0, x1), (y0, y1) = world["x_m"], world["y_m"]
    for _ in range(400):
        x, y = float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1))
        if _legal(doc, x, y, clearance):
            return _r(x), _r(y)
    return None


def _kind_corridor(rng: np.random.Generator, feature: str) -> Doc:
    world, pieces = _corridor(rng)
    doc: Doc = {"schema": "rollo.mission/1", "name": "", "mobility": "hybrid", "world": world}
    start, goals = _ends(pieces)
    doc["start"], doc["goals"] = start, goals
    # The heading along the first piece (towards its centre; a straight corridor's goal).
    first = pieces[0] if len(pieces) > 1 else (goals[0]["x_m"],) * 2 + (goals[0]["y_m"],) * 2
    cx, cy = (first[0] + first[2]) / 2, (first[1] + first[3]) / 2
    if len(pieces) == 1:
        cx, cy = goals[0]["x_m"], goals[0]["y_m"]
    doc["_along_deg"] = math.degrees(math.atan2(cy - start["y_m"], cx - start["x_m"]))
    piece = pieces[int(rng.integers(len(pieces)))]
    frac = float(rng.uniform(0.35, 0.65))
    wall_h = world["walls"][0]["height_m"]
    extra: list[Doc] = []
    if feature == "box_partial":
        cx, cy, sx, sy, along_x = _across(piece, frac, float(rng.uniform(0.2, 1.0)))
        width = sy if along_x else sx
        gap = float(rng.uniform(0.4, max(0.5, width - 0.3)))
        block = width - gap
        if block > 0.1:
            side = 1 if rng.random() < 0.5 else -1
            shift = side * (width - block) / 2
            h = float(rng.choice([0.25, 0.4, 0.8, 1.4]))
            if along_x:
                extra.append(_box(cx, cy + shift, sx, block, min(h, wall_h)))
            else:
                extra.append(_box(cx + shift, cy, block, sy, min(h, wall_h)))
    elif feature in {"box_full", "box_tall"}:
        h = (
            float(rng.uniform(0.15, 0.6))
            if feature == "box_full"
            else float(rng.uniform(0.9, wall_h))
        )
        cx, cy, sx, sy, _ = _across(piece, frac, float(rng.uniform(0.15, 0.8)))
        extra.append(_box(cx, cy, sx, sy, h))
    elif feature == "window":
        zb = float(rng.uniform(0.2, 1.0))
        zt = min(wall_h, zb + float(rng.uniform(0.3, 1.3)))
        cx, cy, sx, sy, _ = _across(piece, frac, float(rng.uniform(0.1, 0.3)))
        extra.append(_box(cx, cy, sx, sy, zb))
        if zt < wall_h - 0.05:
            extra.append(_box(cx, cy, sx, sy, wall_h - zt, base=zt))
        world["ceiling_m"] = wall_h
        world["height_m"] = _r(max(world["height_m"], wall_h + 0.3))
    elif feature == "tunnel":
        base = float(rng.uniform(0.45, 1.0))
        cx, cy, sx, sy, along_x = _across(piece, frac, float(rng.uniform(1.0, 2.5)))
        extra.append(_box(cx, cy, sx + (0 if along_x else 0.2), sy, max(0.1, wall_h - base), base))
    elif feature == "dead_end":
        cx, cy, sx, sy, _ = _across(piece, frac, 0.2)
        extra.append(_box(cx, cy, sx, sy, wall_h))
        if rng.random() < 0.5:
            world["ceiling_m"] = wall_h
            world["height_m"] = _r(max(world["height_m"], wall_h + 0.3))
    elif feature == "hidden":
        cx, cy, sx, sy, _ = _across(piece, frac, 0.2)
        b = _box(cx, cy, sx, sy, float(rng.uniform(0.2, 0.5)))
        b["prior"] = False
        extra.append(b)
    if extra:
        world["obstacles"] = [{**e, "removable": False} for e in extra]
    # Waypoints at the turns' centres (some strangers give them).
    if len(pieces) > 2 and rng.random() < 0.4:
        mids = []
        for p, q in itertools.pairwise(pieces):
            ox0, oy0 = max(p[0], q[0]), max(p[1], q[1])
            ox1, oy1 = min(p[2], q[2]), min(p[3], q[3])
            mids.append({"x_m": _r((ox0 + ox1) / 2), "y_m": _r((oy0 + oy1) / 2)})
        doc["goals"] = mids + doc["goals"]
    return doc


def _kind_room(rng: np.random.Generator, feature: str) -> Doc:
    sx, sy = float(rng.uniform(4.0, 14.0)), float(rng.uniform(3.0, 10.0))
    ox, oy = float(rng.uniform(-20, 20)), float(rng.uniform(-20, 20))
    walls = rng.random() < 0.6
    wall_h = float(rng.choice([1.0, 1.5, 2.0]))
    height = float(rng.choice([2.0, 2.5, 3.0, 4.0]))
    world: Doc = {"x_m": [_r(ox), _r(ox + sx)], "y_m": [_r(oy), _r(oy + sy)], "height_m": height}
    if rng.random() < 0.3:
        world["ceiling_m"] = _r(float(rng.uniform(1.2, height - 0.1)))
    if walls:
        t = 0.1
        a, b = (ox + 0.2, oy + 0.2), (ox + sx - 0.2, oy + sy - 0.2)
        cs = [(a[0], a[1]), (b[0], a[1]), (b[0], b[1]), (a[0], b[1])]
        world["walls"] = [
            {
                "from_m": [_r(p[0]), _r(p[1])],
                "to_m": [_r(q[0]), _r(q[1])],
                "height_m": wall_h,
                "thickness_m": t,
            }
            for p, q in zip(cs, cs[1:] + cs[:1], strict=True)
        ]
    doc: Doc = {"schema": "rollo.mission/1", "name": "", "mobility": "hybrid", "world": world}
    boxes: list[Doc] = []
    n = int(rng.integers(0, 9)) if feature == "scatter" else int(rng.integers(0, 3))
    for _ in range(n):
        bx, by = float(rng.uniform(ox + 1, ox + sx - 1)), float(rng.uniform(oy + 1, oy + sy - 1))
        h = float(rng.choice([0.2, 0.35, 0.5, 0.9, 1.5, 2.5]))
        h = min(h, height - 0.05)
        yaw = float(rng.choice([0.0, 0.0, 30.0, 45.0, -60.0]))
        boxes.append(_box(bx, by, rng.uniform(0.2, 2.0), rng.uniform(0.2, 2.0), h, yaw=yaw))
    if feature == "divider":
        # A wall across the room with a door at one end (or none): the goal behind it.
        at = ox + sx * float(rng.uniform(0.35, 0.65))
        door = float(rng.uniform(0.6, 2.0))
        h = float(rng.choice([0.3, 0.5, 1.0, wall_h]))
        lo = oy + 0.2
        hi = oy + sy - 0.2 - (door if rng.random() < 0.7 else 0.0)
        boxes.append(_box(at, (lo + hi) / 2, 0.15, hi - lo, h))
    platform: Doc | None = None
    if feature == "platform":
        px, py = ox + sx * 0.6, oy + sy * 0.5
        psx, psy = float(rng.uniform(1.2, 3.0)), float(rng.uniform(1.2, 3.0))
        ph = float(rng.choice([0.2, 0.3, 0.5, 0.8]))
        platform = _box(px, py, psx, psy, ph)
        world["platforms"] = [platform]
    if boxes:
        world["boxes"] = boxes
    start = _random_point(rng, doc)
    if feature == "divider":
        west = {**doc, "world": {**world, "x_m": [world["x_m"][0], _r(at - 0.8)]}}
        start = _random_point(rng, west)
    if start is None:
        return _kind_room(rng, "plain")
    doc["start"] = {"x_m": start[0], "y_m": start[1], "yaw_deg": _r(rng.uniform(-180, 180))}
    goals: list[Doc] = []
    for _ in range(int(rng.integers(1, 4))):
        g = _random_point(rng, doc)
        if g is not None and math.dist(g, start) > 1.0:
            goals.append({"x_m": g[0], "y_m": g[1]})
    if feature == "divider":
        goals = [{"x_m": _r(min(ox + sx - 0.8, at + 1.5)), "y_m": _r(oy + sy / 2)}]
    if platform is not None:
        px, py = platform["center_m"]
        ptop = _r(platform["height_m"])
        goals.append({"x_m": _r(px + float(rng.uniform(-0.2, 0.2))), "y_m": _r(py), "z_m": ptop})
    if not goals:
        goals = [{"x_m": _r(start[0] + 0.0), "y_m": _r(start[1])}]
        g = _random_point(rng, doc, 0.6)
        goals = [{"x_m": g[0], "y_m": g[1]}] if g else goals
    doc["goals"] = goals
    return doc


KINDS = (
    ("corridor", "plain"),
    ("corridor", "box_partial"),
    ("corridor", "box_full"),
    ("corridor", "box_tall"),
    ("corridor", "window"),
    ("corridor", "tunnel"),
    ("corridor", "dead_end"),
    ("corridor", "hidden"),
    ("room", "plain"),
    ("room", "scatter"),
    ("room", "divider"),
    ("room", "platform"),
)


def generate(seed: int) -> Generated:
    """The mission of generator seed ``seed`` (deterministic), with the oracle's verdict."""
    rng = np.random.default_rng(seed)
    group, feature = KINDS[int(rng.integers(len(KINDS)))]
    doc = _kind_corridor(rng, feature) if group == "corridor" else _kind_room(rng, feature)
    fly_only = rng.random() < 0.15
    along = doc.pop("_along_deg", None)
    if along is not None:
        # A corridor's start faces along it 7 times in 10, any way otherwise (its own generator:
        # the missions' geometry stays what it was).
        heading = np.random.default_rng([seed, 1])
        yaw = along if heading.random() < 0.7 else float(heading.uniform(-180.0, 180.0))
        doc["start"]["yaw_deg"] = _r(yaw)
    if fly_only:
        doc["mobility"] = "fly-only"
    kind = f"{group}/{feature}" + ("/fly-only" if fly_only else "")
    doc["name"] = f"unseen_{seed}"
    doc["description"] = f"generated ({kind})"
    doc["known_map"] = True
    buffer = float(rng.choice([0.05, 0.1, 0.1, 0.15]))
    doc["safety_buffer_m"] = buffer
    doc["tolerance_m"] = 0.3
    # Keys in the README's order.
    order = ["schema", "name", "description", "mobility", "known_map", "safety_buffer_m"]
    ordered: Doc = {k: doc[k] for k in order}
    ordered["tolerance_m"] = doc["tolerance_m"]
    ordered["world"] = doc["world"]
    ordered["start"] = doc["start"]
    ordered["goals"] = doc["goals"]
    verdict = judge(ordered)
    route = verdict.route_m or 10.0
    # Time a stranger would allow: generous (turns on the spot, hops), not the planner's estimate.
    ordered["time_limit_s"] = _r(min(300.0, 40.0 + 6.0 * route))
    keys = [*order, "tolerance_m", "time_limit_s", "world", "start", "goals"]
    return Generated(seed, kind, {k: ordered[k] for k in keys}, verdict)


# ------------------------------------------------------------------------------------ bench


@dataclass
class Case:
    """One generated mission's runs and what went wrong."""

    gen: Generated
    path: Path
    plan: Doc | None = None
    plan_code: int = 0
    plan_err: str = ""
    sims: list[tuple[int, int, Doc | None, str]] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)


def _rollo(args: Sequence[str], timeout_s: float) -> tuple[int, str, str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = ["nice", "-n", "10", sys.executable, "-m", "rollocli", *args]
    try:
        p = subprocess.run(
            cmd, capture_output=True, text=True, timeout=timeout_s, env=env, check=False
        )
    except subprocess.TimeoutExpired:
        return -1, "", "bench: wall-clock timeout"
    return p.returncode, p.stdout, p.stderr


def _error_lines(stderr: str) -> list[str]:
    """stderr without warnings and the progress bar."""
    out = []
    for line in stderr.splitlines():
        s = line.strip()
        if not s or s.startswith("warning:") or s.startswith("sim "):
            continue
        out.append(s)
    return out


def _check_refusal(what: str, code: int, stderr: str, failures: list[str]) -> None:
    lines = _error_lines(stderr)
    if any("Traceback" in s for s in lines):
        failures.append(f"{what}: traceback")
    elif code != 2:
        failures.append(f"{what}: not refused (exit {code}; {lines[:1]})")
    elif len(lines) != 1 or not lines[0].startswith("error:"):
        failures.append(f"{what}: multi-line error ({len(lines)} lines)")


def run_case(gen: Generated, folder: Path, seeds: Sequence[int]) -> Case:
    """Plan and simulate one generated mission; classify what went wrong."""
    path = gen.write(folder)
    case = Case(gen, path)
    v = gen.verdict.decision
    with tempfile.TemporaryDirectory(prefix="unseen-") as tmp:
        code, out, err = _rollo(
            ["plan", str(path), "--json", "--out", f"{tmp}/plan.png"], timeout_s=300
        )
        case.plan_code, case.plan_err = code, err
        lines = _error_lines(err)
        if any("Traceback" in s for s in lines):
            case.failures.append("plan: traceback")
        if v == "refuse":
            _check_refusal("plan", code, err, case.failures)
            code2, _, err2 = _rollo(["sim", str(path), "--json", "--out", f"{tmp}/s.mcap"], 300)
            _check_refusal("sim", code2, err2, case.failures)
            return case
        if code == 0:
            case.plan = json.loads(out)
        elif code == 2 and v in {"roll", "fly"}:
            case.failures.append(f"plan: refused a mission with a route ({lines[:1]})")
        elif code == 2:
            pass  # unclear: a refusal is a fair answer (its one line is checked below)
        elif code == 1 and any("no path" in s or "not reachable" in s for s in lines):
            if v in {"roll", "fly"}:
                case.failures.append(f"plan: no path where one exists ({lines[0]})")
        elif code == -1:
            case.failures.append("plan: hung (> 300 s wall)")
        else:
            case.failures.append(f"plan: exit {code} ({lines[:1]})")
        if len(lines) > 1 and code != 0:
            case.failures.append(f"plan: multi-line error ({len(lines)} lines)")
        if case.plan is not None:
            t = int(case.plan["takeoffs"])
            if v == "roll" and t > 0:
                case.failures.append(f"plan: unexpected take-off ({t})")
            # A fly-only plan starts in the air: its take-off is not counted (planning/pipeline).
            if v == "fly" and t == 0 and gen.doc["mobility"] != "fly-only":
                case.failures.append("plan: missing take-off")
            if gen.doc["mobility"] == "fly-only" and float(case.plan["rolling_distance_m"]) > 0:
                case.failures.append("plan: fly-only plan rolls")
        if code == 2:
            return case
        for s in seeds:
            c, o, e = _rollo(
                ["sim", str(path), "--json", "--seed", str(s), "--out", f"{tmp}/s{s}.mcap"],
                timeout_s=900,
            )
            d: Doc | None = None
            try:
                d = json.loads(o) if o.strip() else None
            except json.JSONDecodeError:
                d = None
            case.sims.append((s, c, d, e))
            el = _error_lines(e)
            tag = f"sim seed {s}"
            if any("Traceback" in x for x in el):
                case.failures.append(f"{tag}: traceback")
                continue
            if d is None:
                if c == -1:
                    case.failures.append(f"{tag}: hung (> 900 s wall)")
                else:
                    case.failures.append(f"{tag}: exit {c} without a result ({el[:1]})")
                continue
            outcome = d["outcome"]
            if outcome == "collision" or int(d.get("collisions", 0)) > 0:
                case.failures.append(f"{tag}: collision")
            if outcome == "timeout":
                case.failures.append(f"{tag}: time-out")
            if outcome == "no_path" and v in {"roll", "fly"}:
                case.failures.append(f"{tag}: no path where one exists")
            t = int(d["takeoffs"])
            if v == "roll" and t > 0:
                case.failures.append(f"{tag}: unexpected take-off ({t})")
            # A fly-only run starts in its take-off: the sim counts changes *into* taking_off
            # (simulation/mission.py), so its first take-off is not counted; not judged here.
            fly_only = gen.doc["mobility"] == "fly-only"
            if v == "fly" and t == 0 and outcome == "goal_reached" and not fly_only:
                case.failures.append(f"{tag}: missing take-off")
            # Whatever the oracle says: the run should do what its own plan (same world) said.
            if case.plan is not None and not fly_only and not gen.hidden:
                planned = int(case.plan["takeoffs"])
                if t != planned and outcome == "goal_reached":
                    case.failures.append(f"{tag}: {t} take-off(s), its plan {planned}")
            pred = d.get("predicted_energy_j")
            if outcome == "goal_reached" and pred and not gen.hidden:
                off = float(d["energy_j"]) / float(pred) - 1.0
                if abs(off) > 0.10:
                    case.failures.append(f"{tag}: energy {off:+.0%} of the plan's")
    return case


def _classes(failure: str) -> str:
    for key in (
        "traceback",
        "multi-line",
        "not refused",
        "refused a mission",
        "no path where",
        "unexpected take-off",
        "its plan",
        "missing take-off",
        "collision",
        "time-out",
        "energy",
        "hung",
        "exit",
    ):
        if key in failure:
            return key
    return failure


def _record(case: Case) -> Doc:
    """What the report needs of one case, JSON-serialisable (``--jsonl``)."""
    plan = None
    if case.plan is not None:
        plan = {k: case.plan[k] for k in ("takeoffs", "estimated_energy_j", "length_m")}
    sims = []
    for s, code, d, err in case.sims:
        keys = ("outcome", "takeoffs", "collisions", "energy_j", "predicted_energy_j", "time_s")
        row: Doc = {"seed": s, "code": code, **({k: d.get(k) for k in keys} if d else {})}
        if d is None:
            row["stderr"] = _error_lines(err)[-3:]
        sims.append(row)
    return {
        "seed": case.gen.seed,
        "kind": case.gen.kind,
        "decision": case.gen.verdict.decision,
        "why": case.gen.verdict.why,
        "plan_code": case.plan_code,
        "plan_error": _error_lines(case.plan_err)[-3:] if case.plan_code else [],
        "plan": plan,
        "sims": sims,
        "failures": case.failures,
    }


def _line(r: Doc) -> str:
    mark = "ok" if not r["failures"] else "; ".join(r["failures"])
    return f"{r['seed']:5d} {r['kind']:30s} {r['decision']:8s} {mark}"


def _report(records: list[Doc], out: Path | None) -> None:
    """The table, the failure classes with their generator seeds, and one repro per failure."""
    print(f"{'verdict':10s} {'missions':>8s} {'all right':>9s} {'sims reaching the goal':>24s}")
    for d in sorted({r["decision"] for r in records}):
        rs = [r for r in records if r["decision"] == d]
        sims = [x for r in rs for x in r["sims"]]
        reached = sum(1 for x in sims if x.get("outcome") == "goal_reached")
        ok = sum(1 for r in rs if not r["failures"])
        print(f"{d:10s} {len(rs):8d} {ok:9d} {f'{reached}/{len(sims)}':>24s}")
    counts: dict[str, set[int]] = {}
    for r in records:
        for f in r["failures"]:
            counts.setdefault(_classes(f), set()).add(r["seed"])
    print("\nfailure class            missions (generator seeds)")
    for k, v in sorted(counts.items()):
        print(f"{k:24s} {len(v):3d}  {sorted(v)}")
    failing = [r for r in records if r["failures"]]
    if not failing:
        return
    print("\nfailing cases (write one: python bench/unseen_missions.py --write SEED --out DIR)")
    for r in failing:
        where = f"{out}/unseen_{r['seed']}.yaml" if out is not None else f"unseen_{r['seed']}.yaml"
        print(f"- {_line(r).strip()}")
        print(f"  rollo sim {where} --json --seed {_first_bad_seed(r)}")


def _first_bad_seed(r: Doc) -> int:
    for f in r["failures"]:
        if f.startswith("sim seed "):
            return int(f.split()[2].rstrip(":"))
    return 0


def _agree(gens: Sequence[Generated], folder: Path) -> None:
    """Print where rollo's mission checks and its planner disagree, and the counts.

    For every mission and mobility: ``check_against`` (accept or refuse) against
    ``plan_mission`` on the same mission without the checks (a path or none). What the checks
    accept the planner must plan (``rollo plan`` passes the checks, then fails), and what they
    refuse should have no path (or be refused for a reason the note gives).
    """
    # In process, unlike the bench (which runs rollo as a stranger would): a few ms a case.
    from rollocli.autonomy.pipeline import plan_mission  # noqa: PLC0415
    from rollocli.config import load_mission, load_profile  # noqa: PLC0415
    from rollocli.errors import RolloError  # noqa: PLC0415

    profile = load_profile()
    counts: dict[tuple[str, str, str], int] = {}
    for gen in gens:
        path = gen.write(folder)
        for mobility in ("hybrid", "roll-only", "fly-only"):
            message = ""
            try:
                load_mission(path, mobility=mobility).check_against(profile)
                checks = "accept"
            except RolloError as e:
                checks, message = "refuse", str(e).replace(str(path), "").lstrip(": ")
            try:
                plan_mission(load_mission(path, mobility=mobility), profile)
                planner = "path"
            except RolloError:
                planner = "no path"
            key = (mobility, checks, planner)
            counts[key] = counts.get(key, 0) + 1
            if (checks == "accept") != (planner == "path"):
                print(f"{gen.seed:5d} {mobility:9s} checks {checks}, planner {planner}: {message}")
    print()
    for (mobility, checks, planner), n in sorted(counts.items()):
        print(f"{mobility:9s} checks {checks:6s} planner {planner:7s} {n:5d}")


def main() -> None:
    """Generate, run and report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=40, help="missions (default 40)")
    parser.add_argument("--first", type=int, default=0, help="first generator seed")
    parser.add_argument("--seeds", type=int, default=3, help="sim seeds 0 … N-1 (default 3)")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("runs/unseen"), help="failing YAMLs")
    parser.add_argument("--pick", type=int, nargs="*", help="these generator seeds instead")
    parser.add_argument("--write", type=int, metavar="SEED", help="only write this mission")
    parser.add_argument("--judge-only", action="store_true", help="print the verdicts, run nothing")
    parser.add_argument(
        "--agree", action="store_true", help="mission checks against the planner, no sims"
    )
    parser.add_argument("--jsonl", type=Path, help="append each case's record as it ends")
    parser.add_argument("--summarise", type=Path, metavar="JSONL", help="report a --jsonl file")
    args = parser.parse_args()
    if args.write is not None:
        gen = generate(args.write)
        print(gen.write(args.out))
        print(gen.verdict.why)
        return
    if args.summarise is not None:
        lines = args.summarise.read_text(encoding="utf-8").splitlines()
        saved = sorted((json.loads(x) for x in lines if x.strip()), key=lambda r: r["seed"])
        for r in saved:
            print(_line(r))
            if r["failures"]:
                generate(r["seed"]).write(args.out)
        print()
        _report(saved, args.out)
        return
    picked = args.pick if args.pick else range(args.first, args.first + args.count)
    gens = [generate(s) for s in picked]
    if args.agree:
        _agree(gens, args.out / "all")
        return
    if args.judge_only:
        for g in gens:
            print(f"{g.seed:5d} {g.kind:30s} {g.verdict.decision:8s} {g.verdict.why}")
        return
    scratch = args.out / "all"
    t0 = time.perf_counter()
    seeds = list(range(args.seeds))
    records: list[Doc] = []
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run_case, g, scratch, seeds) for g in gens]
        for future in as_completed(futures):
            record = _record(future.result())
            records.append(record)
            print(_line(record), flush=True)
            if args.jsonl is not None:
                with args.jsonl.open("a", encoding="utf-8") as f:
                    f.write(json.dumps(record) + "\n")
    records.sort(key=lambda r: r["seed"])
    wall = time.perf_counter() - t0
    print(f"\n{len(records)} missions, sim seeds {seeds}, {wall:.0f} s wall (--jobs {args.jobs})")
    for r in records:
        if r["failures"]:
            generate(r["seed"]).write(args.out)
    _report(records, args.out)


if __name__ == "__main__":
    main()
