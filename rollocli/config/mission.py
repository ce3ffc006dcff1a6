"""Missions: the world, the start pose, goals or laps, and the options of one run.

A mission is a YAML file (``missions/test_course.yaml``) validated into :class:`Mission`, a tree of
frozen dataclasses, exactly like a profile. Loading checks what the file alone can tell (unknown
keys, types, a start outside the world, a goal inside a wall); :meth:`Mission.check_against` then
checks the mission against a vehicle profile (clearance with the vehicle's width and the mission's
safety buffer, reachability on the ground and in the air) and :meth:`Mission.warnings` lists what
is legal but worth knowing (a tunnel too low to take off in).

World frame ENU, floor at z = 0. Solids are boxes standing on ``base_m`` (0 for the floor), given
either by a centre and a size (with an optional yaw) or, for walls, by the two end points of the
centre line and a thickness.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from rollocli.config import bounds
from rollocli.config.envelope import VehicleEnvelope
from rollocli.config.loader import load_yaml_mapping, resolve
from rollocli.config.profile import Profile
from rollocli.config.schema import build, nonneg, positive, spec
from rollocli.errors import ConfigError
from rollocli.geometry import Box

__all__ = [
    "CEILING_THICKNESS_M",
    "DEFAULT_WALL_THICKNESS_M",
    "Envelope",
    "Laps",
    "LocalizationFailure",
    "Mission",
    "Mobility",
    "Obstacle",
    "Solid",
    "Start",
    "Waypoint",
    "World",
    "load_mission",
]

#: The ceiling is a slab of this thickness whose underside is at ``world.ceiling_m``.
CEILING_THICKNESS_M = 0.1
#: Thickness of a wall given by end points when the file does not say.
DEFAULT_WALL_THICKNESS_M = 0.1
#: Cell size of the reachability rasters: horizontal and vertical.
_CELL_XY_M = 0.05
_CELL_Z_M = 0.1
_EPS = 1e-9
#: The planner moves its start to the nearest usable node within this distance
#: (``planning.GlobalPlannerOptions.snap_radius_m``): a fly-only start's take-off may be there.
_SNAP_RADIUS_M = 0.6

Mask = npt.NDArray[np.bool_]
Floats = npt.NDArray[np.float64]


class Mobility(enum.Enum):
    """Which ways of moving a mission allows."""

    HYBRID = "hybrid"
    ROLL_ONLY = "roll-only"
    FLY_ONLY = "fly-only"


@dataclass(frozen=True, kw_only=True)
class Solid:
    """A solid box of the world: a wall, a box, an obstacle or a platform.

    Give either ``center_m`` and ``size_m`` (with an optional ``yaw_deg``), or ``from_m`` and
    ``to_m``: the end points of the centre line (a wall), with ``thickness_m``. A wall given by end
    points is extended by half its thickness at each end, so walls sharing an end point close the
    corner.
    """

    center_m: tuple[float, float] | None = spec(default=None, doc="centre x, y")
    size_m: tuple[float, float] | None = spec(positive, default=None, doc="extent along own x, y")
    yaw_deg: float = spec(default=0.0, doc="rotation about world z (centre form only)")
    from_m: tuple[float, float] | None = spec(default=None, doc="one end of the centre line")
    to_m: tuple[float, float] | None = spec(default=None, doc="the other end")
    thickness_m: float | None = spec(positive, default=None, doc="end-point form; default 0.1")
    height_m: float = spec(positive, doc="vertical extent")
    base_m: float = spec(nonneg, default=0.0, doc="height of the underside above the floor")
    removable: bool = spec(default=False, doc="left out when the mission runs without obstacles")
    prior: bool = spec(default=True, doc="in the prior map (false: only the lidar finds it)")

    def _validate(self, path: str, prefix: str) -> None:
        centred = self.center_m is not None or self.size_m is not None
        segment = self.from_m is not None or self.to_m is not None
        if centred and segment:
            raise ConfigError(path, prefix, "expected center_m and size_m, or from_m and to_m")
        if segment:
            if self.from_m is None or self.to_m is None:
                missing = "from_m" if self.from_m is None else "to_m"
                raise ConfigError(path, f"{prefix}.{missing}", "missing (required with the other)")
            if math.dist(self.from_m, self.to_m) <= 0:
                raise ConfigError(path, f"{prefix}.to_m", "expected a point other than from_m")
            if self.yaw_deg != 0.0:
                raise ConfigError(
                    path, f"{prefix}.yaw_deg", "expected no yaw with from_m/to_m (they set it)"
                )
            return
        if self.center_m is None or self.size_m is None:
            missing = "center_m" if self.center_m is None else "size_m"
            raise ConfigError(path, f"{prefix}.{missing}", "missing (required)")
        if self.thickness_m is not None:
            raise ConfigError(
                path, f"{prefix}.thickness_m", "expected only with from_m/to_m (use size_m)"
            )

    @property
    def top_m(self) -> float:
        """Height of the top face above the floor."""
        return self.base_m + self.height_m

    def box(self, name: str) -> Box:
        """Return this solid as a :class:`~rollocli.geometry.Box` named ``name``."""
        z = self.base_m + self.height_m / 2.0
        if self.from_m is not None and self.to_m is not None:
            (x0, y0), (x1, y1) = self.from_m, self.to_m
            thickness = self.thickness_m or DEFAULT_WALL_THICKNESS_M
            length = math.hypot(x1 - x0, y1 - y0) + thickness
            return Box(
                center_m=((x0 + x1) / 2.0, (y0 + y1) / 2.0, z),
                size_m=(length, thickness, self.height_m),
                yaw_rad=math.atan2(y1 - y0, x1 - x0),
                name=name,
                removable=self.removable,
            )
        assert self.center_m is not None
        assert self.size_m is not None
        return Box(
            center_m=(self.center_m[0], self.center_m[1], z),
            size_m=(self.size_m[0], self.size_m[1], self.height_m),
            yaw_rad=math.radians(self.yaw_deg),
            name=name,
            removable=self.removable,
        )


@dataclass(frozen=True, kw_only=True)
class Obstacle(Solid):
    """A solid in the way on the floor; removable unless it says otherwise."""

    removable: bool = spec(default=True, doc="left out when the mission runs without obstacles")


@dataclass(frozen=True)
class World:
    """The world: its bounds, a ceiling, and its solids.

    Walls, boxes and obstacles are obstacles; platforms are boxes meant to be landed on and rolled
    along (their top is a support, see :attr:`Waypoint.z_m`).
    """

    x_m: tuple[float, float] = spec(doc="x range of the world, min and max")
    y_m: tuple[float, float] = spec(doc="y range of the world, min and max")
    height_m: float = spec(positive, doc="top of the world; the floor is z = 0")
    ceiling_m: float | None = spec(positive, default=None, doc="underside of a cover, or none")
    walls: tuple[Solid, ...] = spec(default=())
    boxes: tuple[Solid, ...] = spec(default=(), doc="other solids, e.g. a tunnel's roof")
    obstacles: tuple[Obstacle, ...] = spec(default=())
    platforms: tuple[Solid, ...] = spec(default=())

    def _validate(self, path: str, prefix: str) -> None:
        for axis in ("x_m", "y_m"):
            lo, hi = getattr(self, axis)
            if hi <= lo:
                raise ConfigError(
                    path, f"{prefix}.{axis}", f"expected min < max, got [{lo:g}, {hi:g}]"
                )
        if self.ceiling_m is not None and self.ceiling_m + CEILING_THICKNESS_M > self.height_m:
            raise ConfigError(
                path,
                f"{prefix}.ceiling_m",
                f"expected at most height_m - {CEILING_THICKNESS_M:g} = "
                f"{self.height_m - CEILING_THICKNESS_M:g} (room for the ceiling slab), "
                f"got {self.ceiling_m:g}",
            )


@dataclass(frozen=True)
class Start:
    """The start pose. The vehicle stands on the floor, or on the platform under (x, y)."""

    x_m: float
    y_m: float
    yaw_deg: float = spec(default=0.0, doc="heading, counter-clockwise from +x (east)")


@dataclass(frozen=True)
class Waypoint:
    """A place to reach within the mission's ``tolerance_m``.

    ``z_m`` is the top of the platform the waypoint is on; leave it out for the floor.
    """

    x_m: float
    y_m: float
    z_m: float | None = spec(nonneg, default=None, doc="top of the platform it is on")


@dataclass(frozen=True)
class Laps:
    """A loop of waypoints driven ``count`` times; the loop closes from the last to the first."""

    waypoints: tuple[Waypoint, ...]
    count: int = spec(positive, default=1)

    def _validate(self, path: str, prefix: str) -> None:
        if len(self.waypoints) < 2:
            raise ConfigError(
                path,
                f"{prefix}.waypoints",
                f"expected at least 2 waypoints, got {len(self.waypoints)}",
            )


@dataclass(frozen=True)
class LocalizationFailure:
    """An interval of simulated time during which the position estimate is lost."""

    start_s: float = spec(nonneg)
    duration_s: float = spec(positive)


@dataclass(frozen=True)
class Envelope:
    """What of the vehicle the mission checks need: its width and height when resting.

    Taken from :class:`~rollocli.config.envelope.VehicleEnvelope`, the envelope the planners use.
    The start and the goals must keep half the vehicle's width + the buffer from every solid (the
    vehicle fits there); the routes between them need the planner's passage
    (:meth:`~rollocli.config.envelope.VehicleEnvelope.passage_width_m`: the lattice has no
    heading, so it needs the turning circle plus the map's rounding), so that whatever the checks
    accept, the planner can plan.

    Attributes:
        half_width_m: half the vehicle's width across the direction of travel.
        height_m: from the lowest point (the wheels' contact) to the top when resting.
        centre_height_m: height of the centre of mass above the support when resting.
        takeoff_clearance_m: the profile's down clearance that ends a take-off.
        passage_width_m: the narrowest passage the planner surely plans through.
        flight_band_m: the height of the layers a flight node is checked on (the flat
            cylinder's height rounded up to whole map voxels, centred on the node).
        flight_half_height_m: half the flying cylinder's height.
        rolling_height_m: the headroom the planner's support map lets the vehicle roll under,
            between voxel faces (:func:`_rolls_under`).
    """

    half_width_m: float
    height_m: float
    centre_height_m: float
    takeoff_clearance_m: float
    passage_width_m: float
    flight_band_m: float
    flight_half_height_m: float
    rolling_height_m: float

    @classmethod
    def from_profile(cls, profile: Profile) -> Envelope:
        """Take the envelope from the profile's one vehicle envelope (what the planners use)."""
        e = VehicleEnvelope.from_profile(profile)
        return cls(
            e.half_width_m,
            e.resting_height_m,
            e.wheel_radius_m,
            profile.controller.mode.takeoff_clearance_m,
            e.passage_width_m(),
            e.flight_band_m(_CELL_Z_M),
            e.half_height_m,
            e.rolling_height_m,
        )

    def passage_radius_m(self, buffer_m: float) -> float:
        """Half the free width a route needs: the planner's passage, or the vehicle's width + the
        buffer when that is wider (a large buffer is still kept)."""
        return max(0.5 * self.passage_width_m, self.half_width_m + buffer_m)

    @property
    def width_m(self) -> float:
        """Full width."""
        return 2.0 * self.half_width_m

    def takeoff_room_m(self, buffer_m: float) -> float:
        """Room a take-off needs above its support: clearance + the vehicle above its centre."""
        return self.takeoff_clearance_m + (self.height_m - self.centre_height_m) + buffer_m


@dataclass(frozen=True)
class _Solid:
    """A solid with where it came from in the file."""

    field: str
    box: Box
    base_m: float
    top_m: float
    prior: bool
    platform: bool


@dataclass(frozen=True)
class Mission:
    """A validated mission.

    Exactly one of ``goals`` and ``laps`` is given. Options: ``mobility`` (hybrid, roll-only,
    fly-only), ``obstacles`` (removable solids in or out), ``known_map`` (the planner starts from
    :meth:`prior_boxes`, or from nothing), ``time_limit_s``, ``tolerance_m`` (reaching a goal),
    ``safety_buffer_m`` (kept beyond the vehicle's half-width by the checks) and
    ``localization_failures`` to inject. ``source`` is the file as the user named it (for
    messages); it is not a key of the file.
    """

    name: str
    world: World
    start: Start
    description: str = spec(default="")
    goals: tuple[Waypoint, ...] = spec(default=())
    laps: Laps | None = spec(default=None)
    mobility: Mobility = spec(default=Mobility.HYBRID)
    obstacles: bool = spec(default=True, doc="removable obstacles in (true) or out (false)")
    known_map: bool = spec(default=True, doc="a prior map (true) or everything discovered")
    time_limit_s: float = spec(positive, default=300.0)
    tolerance_m: float = spec(positive, default=0.3, doc="distance that counts as reaching a goal")
    safety_buffer_m: float = spec(nonneg, default=0.1, doc="kept beyond the vehicle's half-width")
    localization_failures: tuple[LocalizationFailure, ...] = spec(default=())
    # Rolling speed (planning/speed.py): None lets the planner choose the energy-optimal speed
    # per stretch; 0.3 reproduces the paper's experiments.
    rolling_speed_m_s: float | None = spec(
        positive, default=None, doc="fixed rolling speed (the paper's 0.3), or the optimal"
    )
    max_rolling_speed_m_s: float | None = spec(
        positive, default=None, doc="cap on the rolling speed below the profile's"
    )
    schema: str = spec(default="rollo.mission/1")
    source: str = dataclasses.field(default="", init=False, compare=False, repr=False)

    # ---------------------------------------------------------------- validation of the file alone

    def _validate(self, path: str, prefix: str) -> None:
        object.__setattr__(self, "source", path)
        bounds.check_mission(self, path)
        if self.schema != "rollo.mission/1":
            raise ConfigError(path, "schema", f"expected rollo.mission/1, got {self.schema!r}")
        if self.goals and self.laps is not None:
            raise ConfigError(path, "laps", "expected goals or laps, not both")
        if not self.goals and self.laps is None:
            raise ConfigError(path, "goals", "missing (required): give goals or laps")
        previous_end_s = -math.inf
        for i, failure in enumerate(self.localization_failures):
            if failure.start_s < previous_end_s:
                raise ConfigError(
                    path,
                    f"localization_failures[{i}].start_s",
                    f"expected at least the end of the one before ({previous_end_s:g} s), "
                    f"got {failure.start_s:g}",
                )
            if failure.start_s >= self.time_limit_s:
                raise ConfigError(
                    path,
                    f"localization_failures[{i}].start_s",
                    f"expected before time_limit_s ({self.time_limit_s:g}), "
                    f"got {failure.start_s:g}",
                )
            previous_end_s = failure.start_s + failure.duration_s
        self._check_point("start", self.start.x_m, self.start.y_m)
        for where, point in self._points():
            self._check_point(where, point.x_m, point.y_m)
            if point.z_m is not None:
                self._check_support(where, point)

    def _check_point(self, where: str, x: float, y: float) -> None:
        (x0, x1), (y0, y1) = self.world.x_m, self.world.y_m
        if not (x0 <= x <= x1 and y0 <= y <= y1):
            raise ConfigError(
                self.source,
                where,
                f"outside the world: ({x:g}, {y:g}) is not within "
                f"x {x0:g}..{x1:g} m, y {y0:g}..{y1:g} m",
            )
        z = self._support_m(x, y)
        table = self._solid_table()
        spans = (table.base_m <= z + _EPS) & (z + _EPS < table.top_m)
        inside = np.flatnonzero(spans & (table.distance_xy(x, y) <= 0.0))
        if inside.shape[0]:
            name = self._solids()[int(inside[0])].box.name
            raise ConfigError(self.source, where, f"inside {name}")

    def _check_support(self, where: str, point: Waypoint) -> None:
        assert point.z_m is not None
        x, y = point.x_m, point.y_m
        under = [s for s in self._platforms() if _distance_xy(s.box, x, y) <= 0]
        if not under:
            raise ConfigError(
                self.source,
                f"{where}.z_m",
                f"expected a platform under ({point.x_m:g}, {point.y_m:g}), found none",
            )
        if not any(abs(s.top_m - point.z_m) < 1e-6 for s in under):
            tops = ", ".join(f"{s.box.name} at {s.top_m:g} m" for s in under)
            raise ConfigError(
                self.source,
                f"{where}.z_m",
                f"expected the top of the platform under it ({tops}), got {point.z_m:g}",
            )

    # ---------------------------------------------------------------------------- the world

    @property
    def bounds_m(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The world's bounds ``((xmin, ymin, zmin), (xmax, ymax, zmax))``, metres; floor z = 0."""
        (x0, x1), (y0, y1) = self.world.x_m, self.world.y_m
        return (x0, y0, 0.0), (x1, y1, self.world.height_m)

    def _solids(self, *, prior_only: bool = False) -> list[_Solid]:
        """Every solid present in this run (removable ones only with obstacles), ceiling last.

        Computed once per mission (it is frozen) and kept: the checks ask for it per waypoint and
        per solid, and a 64-tile course has 700 solids.
        """
        key = "_solids_prior" if prior_only else "_solids_all"
        cached: list[_Solid] | None = self.__dict__.get(key)
        if cached is None:
            cached = self._build_solids(prior_only=prior_only)
            object.__setattr__(self, key, cached)
        return list(cached)

    def _build_solids(self, *, prior_only: bool) -> list[_Solid]:
        out: list[_Solid] = []
        groups: tuple[tuple[str, str, tuple[Solid, ...]], ...] = (
            ("walls", "wall", self.world.walls),
            ("boxes", "box", self.world.boxes),
            ("obstacles", "obstacle", self.world.obstacles),
            ("platforms", "platform", self.world.platforms),
        )
        for key, stem, solids in groups:
            for i, solid in enumerate(solids):
                if solid.removable and not self.obstacles:
                    continue
                if prior_only and not solid.prior:
                    continue
                out.append(
                    _Solid(
                        field=f"world.{key}[{i}]",
                        box=solid.box(f"{stem}-{i + 1}"),
                        base_m=solid.base_m,
                        top_m=solid.top_m,
                        prior=solid.prior,
                        platform=key == "platforms",
                    )
                )
        if self.world.ceiling_m is not None:
            (x0, y0, _), (x1, y1, _) = self.bounds_m
            c = self.world.ceiling_m
            ceiling = Box(
                center_m=((x0 + x1) / 2.0, (y0 + y1) / 2.0, c + CEILING_THICKNESS_M / 2.0),
                size_m=(x1 - x0, y1 - y0, CEILING_THICKNESS_M),
                name="ceiling",
            )
            out.append(_Solid("world.ceiling_m", ceiling, c, c + CEILING_THICKNESS_M, True, False))
        return out

    def _solid_table(self) -> _SolidTable:
        """:meth:`_solids` as arrays, kept (the per-waypoint checks read every solid)."""
        cached: _SolidTable | None = self.__dict__.get("_solid_table_all")
        if cached is None:
            cached = _SolidTable.of(self._solids())
            object.__setattr__(self, "_solid_table_all", cached)
        return cached

    def boxes(self) -> list[Box]:
        """Return every solid box of this run's world, the ceiling included as a thin slab.

        Removable obstacles are left out when ``obstacles`` is false. Names: ``wall-3``,
        ``box-1``, ``obstacle-1``, ``platform-1``, ``ceiling`` (numbered from 1 in file order). The
        floor (z = 0) is not a box.
        """
        return [s.box for s in self._solids()]

    def prior_boxes(self) -> list[Box]:
        """Return the boxes of the prior map: none unless ``known_map``; never ``prior: false``."""
        if not self.known_map:
            return []
        return [s.box for s in self._solids(prior_only=True)]

    def _platforms(self) -> list[_Solid]:
        """The platforms among :meth:`_solids`, kept: asked for once per solid by the checks."""
        cached: list[_Solid] | None = self.__dict__.get("_platforms_all")
        if cached is None:
            cached = [s for s in self._solids() if s.platform]
            object.__setattr__(self, "_platforms_all", cached)
        return cached

    def _support_m(self, x: float, y: float) -> float:
        """Height of the support under (x, y): the highest platform top over it, else the floor."""
        tops = [s.top_m for s in self._platforms() if _distance_xy(s.box, x, y) <= 0.0]
        return max(tops, default=0.0)

    # ---------------------------------------------------------------------------- the route

    @property
    def start_p_world_m(self) -> tuple[float, float, float]:
        """The start: (x, y) and the height of the support under it (floor 0 or a platform top).

        This is the ground contact point, not the centre of mass (a wheel radius higher).
        """
        x, y = self.start.x_m, self.start.y_m
        return (x, y, self._support_m(x, y))

    @property
    def start_yaw_rad(self) -> float:
        """The start heading, radians counter-clockwise from +x (east)."""
        return math.radians(self.start.yaw_deg)

    def waypoints(self) -> list[tuple[float, float, float | None]]:
        """Return the waypoints to reach in order, ``(x, y, z or None)``; laps are expanded.

        A lap's loop is its waypoints in order, driven ``count`` times; put the start's position
        last so that a lap ends where it began. ``z`` is the top of the platform, None for the
        floor.
        """
        points = [(p.x_m, p.y_m, p.z_m) for p in self.goals]
        if self.laps is not None:
            lap = [(p.x_m, p.y_m, p.z_m) for p in self.laps.waypoints]
            points = lap * self.laps.count
        return points

    def _points(self) -> list[tuple[str, Waypoint]]:
        """Each distinct waypoint of the file with its field path."""
        if self.laps is not None:
            return [(f"laps.waypoints[{i}]", p) for i, p in enumerate(self.laps.waypoints)]
        return [(f"goals[{i}]", p) for i, p in enumerate(self.goals)]

    # ---------------------------------------------------------------------- against a vehicle

    def check_against(self, profile: Profile) -> list[str]:
        """Check the mission against a vehicle; return the warnings (see :meth:`warnings`).

        Raises:
            ConfigError: the start or a goal is within the vehicle's half-width + the safety
                buffer of a solid or of the world's edge; a goal cannot be reached with the
                mission's mobility (roll-only: on the ground; fly-only: in the air, where a
                ceiling too low to take off under counts as solid; hybrid: either way).
        """
        envelope = Envelope.from_profile(profile)
        bounds.check_mission_against(self, envelope, profile)
        if self.mobility is Mobility.ROLL_ONLY and not profile.has_wheels:
            msg = f"roll-only needs wheels; profile {profile.name} has none"
            raise ConfigError(self.source, "mobility", msg)
        self._check_clearance("start", self.start.x_m, self.start.y_m, envelope)
        for where, point in self._points():
            self._check_clearance(where, point.x_m, point.y_m, envelope)
        reach = self._reachability(envelope)
        reach.check_start(self.mobility)
        for where, point in self._points():
            reach.check(where, point, self.mobility)
        return self.warnings(profile)

    def warnings(self, profile: Profile) -> list[str]:
        """List what is legal but worth knowing, one line each: ``file: field: message``.

        * a tunnel (a box overhead, or the ceiling) that leaves less room above its support than a
          take-off needs (``takeoff_clearance_m`` + the vehicle above its centre + the buffer);
        * hybrid: the first goal that cannot be reached on the ground (it needs flight), with how
          many more cannot.
        """
        envelope = Envelope.from_profile(profile)
        need_m = envelope.takeoff_room_m(self.safety_buffer_m)
        out: list[str] = []
        for solid in self._solids():
            if solid.platform:
                continue
            support, over = self._support_under(solid)
            room = solid.base_m - support
            if room <= _EPS or room >= need_m:
                continue
            passable = bool(_rolls_under(envelope, support, solid.base_m))
            flown = _flight_layer_under_m(envelope, support, solid.base_m, self.bounds_m[1][2])
            if flown is not None:
                how = "rolled or flown" if passable else "flown"
                ending = f"it can be {how} under (flying at {flown:.2f} m), not taken off under"
            else:
                ending = "it can only be rolled under" if passable else "nothing can pass under it"
            above_centre = envelope.height_m - envelope.centre_height_m
            out.append(
                f"{self.source}: {solid.field}: {solid.box.name} leaves {room:.2f} m above {over}, "
                f"less than the {need_m:.2f} m a take-off needs (takeoff_clearance_m "
                f"{envelope.takeoff_clearance_m:g} + {above_centre:g} m of vehicle above its "
                f"centre + {self.safety_buffer_m:g} m buffer): {ending}"
            )
        if self.mobility is Mobility.HYBRID and profile.has_wheels:
            reach = self._reachability(envelope)
            cut_off = [where for where, point in self._points() if not reach.on_ground(point)]
            if cut_off:
                more = f" (and {len(cut_off) - 1} more after it)" if len(cut_off) > 1 else ""
                out.append(
                    f"{self.source}: {cut_off[0]}: not reachable on the ground "
                    f"{_vehicle_phrase(envelope, self.safety_buffer_m)}{more}: "
                    "the vehicle must fly part of the way"
                )
        return out

    def _reachability(self, envelope: Envelope) -> _Reachability:
        """The free-space raster for one vehicle envelope, built once (the checks and the
        warnings both read it)."""
        cache: dict[Envelope, _Reachability] = self.__dict__.setdefault("_reach_cache", {})
        if envelope not in cache:
            cache[envelope] = _Reachability(self, envelope)
        return cache[envelope]

    def _support_under(self, solid: _Solid) -> tuple[float, str]:
        """The highest platform top under a solid's footprint, and what it is."""
        best, what = 0.0, "the floor"
        for other in self._platforms():
            below = best < other.top_m <= solid.base_m + _EPS
            if below and _boxes_overlap_xy(other.box, solid.box):
                best, what = other.top_m, other.box.name
        return best, what

    def _check_clearance(self, where: str, x: float, y: float, envelope: Envelope) -> None:
        need = envelope.half_width_m + self.safety_buffer_m
        phrase = (
            f"the vehicle needs {need:.3g} m (half its {envelope.width_m:.2f} m width "
            f"+ {self.safety_buffer_m:g} m buffer)"
        )
        (x0, x1), (y0, y1) = self.world.x_m, self.world.y_m
        edge = min(x - x0, x1 - x, y - y0, y1 - y)
        if edge < need:
            raise ConfigError(
                self.source, where, f"too close to the world's edge: {edge:.2f} m, {phrase}"
            )
        z = self._support_m(x, y)
        top = z + envelope.height_m + self.safety_buffer_m
        # Every solid at once (a 64-tile course has 700), the first one in file order that is
        # too close reported, as a loop over them would.
        table = self._solid_table()
        distance = table.distance_xy(x, y)
        overlaps = (table.top_m > z + _EPS) & (table.base_m < top)
        close = np.flatnonzero(overlaps & (distance < need))
        if close.shape[0]:
            first = int(close[0])
            name, d = self._solids()[first].box.name, float(distance[first])
            if d <= 0.0:
                raise ConfigError(self.source, where, f"inside {name}")
            raise ConfigError(
                self.source,
                where,
                f"too close to {name}: {d:.2f} m from its face, {phrase}",
            )


def _rolls_under(envelope: Envelope, support_m: Any, base_m: float) -> Any:
    """Whether the vehicle rolls (or rests) on a support at ``support_m`` under a roof's underside.

    The planner's rule: its support map (``mapping/support.py``) measures the headroom from the
    support's voxel face to the roof's lowest occupied voxel, whose lower face is the underside
    rounded down to the map's 0.1 m (a box fills every voxel it overlaps), and rolls where that
    is at least :attr:`Envelope.rolling_height_m` (the wheels' 0.4 m + 0.05 m for the pitch).
    The checks used the exact underside and the vehicle's 0.4 m + the mission's buffer: a roof
    0.475 m over the floor (0.4 m of voxels) was accepted with a 0.05 m buffer and the planner
    found no path (generated seed 359), one 0.528 m up (0.5 m of voxels, rolled under) refused
    with 0.15 m (seed 261). ``support_m`` may be an array of layer heights.
    """
    face_m = math.floor(base_m / _CELL_Z_M + 1e-6) * _CELL_Z_M
    floor_m = np.ceil(np.asarray(support_m) / _CELL_Z_M - 1e-6) * _CELL_Z_M
    return face_m >= floor_m + envelope.rolling_height_m - 1e-6


def _flight_layer_under_m(
    envelope: Envelope, support_m: float, base_m: float, top_m: float
) -> float | None:
    """The lowest flight layer (its centre, m) whose band fits between a support and a roof.

    The lattice's and :class:`_Reachability`'s rule: the band of whole voxels
    (:attr:`Envelope.flight_band_m`) from a voxel face at or above the support to at most the
    roof's underside, its centre at least the take-off clearance above the floor, the cylinder
    under the map's top. None when no layer fits (a low tunnel's roof over the floor).
    """
    band = envelope.flight_band_m
    k0 = math.ceil(support_m / _CELL_Z_M - 1e-6)
    k1 = math.floor((base_m - band) / _CELL_Z_M + 1e-6)
    for k in range(k0, k1 + 1):
        centre = k * _CELL_Z_M + 0.5 * band
        if centre < envelope.takeoff_clearance_m - _EPS:
            continue
        if centre + envelope.flight_half_height_m > top_m + _EPS:
            return None
        return centre
    return None


def _vehicle_phrase(envelope: Envelope, buffer_m: float) -> str:
    width = 2.0 * envelope.passage_radius_m(buffer_m)
    return (
        f"through passages at least {width:.2f} m wide (the vehicle's turning circle, as the "
        "planner has no heading, plus the map's rounding)"
    )


class _Reachability:
    """Free space of one mission for one vehicle, rasterised, and its connected parts.

    Cells are 0.05 m across and 0.1 m high; a cell at layer k stands for the vehicle's lowest point
    at ``k · 0.1`` m. Horizontally a cell is clear when no solid overlapping the vehicle there is
    within :meth:`Envelope.passage_radius_m` of its centre. Vertically the two modes are the
    planner's:

    * **rolling** (and resting): the support map's headroom, whole voxels from the layer up
      to a solid's underside, is at least the rolling height (:func:`_rolls_under`; it may rest
      on a top: touching it is free); rolling cells are such cells on a support: the floor, or
      a platform top with both wheels on it;
    * **flying**: the vehicle spans the flight band (:attr:`Envelope.flight_band_m`, the layers
      the planner checks its cylinder on) above the layer, and flies only where the lattice has
      flight layers: its centre at least the take-off clearance above the floor, its cylinder
      under the map's top. A roof too low to fly under is then solid wherever the band meets
      it, and the sky above it stays open: ``rollo plan low_tunnel --mobility fly-only`` flies
      over the tunnel's roof, and the checks used to refuse it (the roof's footprint was taken
      out of every flying layer).
    * **a take-off** joins a rolling cell to the first flying layer the take-off clearance
      above its support, where the flight band is clear all the way up (the lattice's
      take-off edge); a landing is the same cells down. Hybrid's rolling and flying parts meet
      only there (:meth:`_hybrid`), not wherever their cells touch.

    Connectivity is by faces (6 neighbours), so a platform is never rolled onto from the floor.
    """

    def __init__(self, mission: Mission, envelope: Envelope) -> None:
        self.mission = mission
        self.envelope = envelope
        buffer = mission.safety_buffer_m
        radius = envelope.passage_radius_m(buffer)
        # A start or goal need only keep half-width + buffer (checked before): the free cells
        # nearest it may be this much further off (diagonally, in a corner); the planner snaps
        # its start and goal to a node 0.6 m away at most.
        gap = max(0.0, radius - (envelope.half_width_m + buffer))
        self.reach_cells = 1 + math.ceil(gap * math.sqrt(2.0) / _CELL_XY_M - 1e-9)
        (x0, y0, _), (x1, y1, z1) = mission.bounds_m
        self.origin_m = (x0, y0)
        nx = max(1, math.ceil((x1 - x0) / _CELL_XY_M))
        ny = max(1, math.ceil((y1 - y0) / _CELL_XY_M))
        nz = max(1, math.floor((z1 - envelope.height_m) / _CELL_Z_M + _EPS) + 1)
        xs: Floats = x0 + (np.arange(nx, dtype=np.float64) + 0.5) * _CELL_XY_M
        ys: Floats = y0 + (np.arange(ny, dtype=np.float64) + 0.5) * _CELL_XY_M
        self.z_layers_m = np.arange(nz) * _CELL_Z_M
        inside = (np.minimum(xs - x0, x1 - xs) >= radius)[:, None] & (
            np.minimum(ys - y0, y1 - ys) >= radius
        )[None, :]
        free = np.broadcast_to(inside, (nz, nx, ny)).copy()
        air = free.copy()
        band = envelope.flight_band_m
        support = np.zeros((nz, nx, ny), dtype=bool)
        support[0] = True
        self.low_roofs: list[str] = []
        #: Roofs too low to roll under (:func:`_rolls_under`), named in a ground refusal.
        self.rolling_roofs: list[str] = []
        need_m = envelope.takeoff_room_m(buffer)
        for solid in mission._solids():
            # Each solid touches only the cells within ``radius`` of its footprint: evaluate it
            # on that window of the grid (one slice per solid, not the whole raster).
            window = _window(solid.box, radius, x0, y0, nx, ny)
            if window is None:
                continue
            wi, wj = window
            footprint = _distance_xy_grid(solid.box, xs[wi][:, None], ys[wj][None, :]) < radius
            # Rolling at layer k, a solid blocks the vehicle when it reaches above z_k (resting on
            # its top is free) and leaves less headroom than the planner rolls under. In flight
            # the vehicle spans the band (z_k, z_k + band), whose ends are voxel faces.
            above = solid.top_m > self.z_layers_m + _EPS
            rests = ~_rolls_under(envelope, self.z_layers_m, solid.base_m)
            flies = solid.base_m < self.z_layers_m + band - 2 * _EPS
            for grid, blocks in ((free, rests), (air, flies)):
                ks = np.flatnonzero(above & blocks)
                if ks.shape[0]:
                    grid[ks[0] : ks[-1] + 1, wi, wj] &= ~footprint
            if solid.platform:
                k = min(nz - 1, math.ceil(solid.top_m / _CELL_Z_M - 1e-6))
                support[k, wi, wj] |= _inside_xy_grid(
                    solid.box, xs[wi][:, None], ys[wj][None, :], envelope.half_width_m
                )
            else:
                floor, _ = mission._support_under(solid)
                room = solid.base_m - floor
                if room > _EPS and not _rolls_under(envelope, floor, solid.base_m):
                    voxels = math.floor(solid.base_m / _CELL_Z_M + 1e-6) * _CELL_Z_M
                    voxels -= math.ceil(floor / _CELL_Z_M - 1e-6) * _CELL_Z_M
                    self.rolling_roofs.append(
                        f"{solid.box.name} ({solid.field}) leaves {room:.3g} m, {voxels:.2f} m "
                        f"in whole map voxels; rolling needs {envelope.rolling_height_m:.2f} m"
                    )
                if _EPS < room < need_m:
                    self.low_roofs.append(
                        f"{solid.box.name} ({solid.field}) leaves "
                        f"{solid.base_m - floor:.2f} m < {need_m:.2f} m"
                    )
        self.free = free
        self.rolling = free & support
        centre = self.z_layers_m + 0.5 * band
        layers = (centre >= envelope.takeoff_clearance_m - _EPS) & (
            centre + envelope.flight_half_height_m <= z1 + _EPS
        )
        self.flying = air & layers[:, None, None]
        # Take-offs: from a rolling cell at layer s up the clear band to the first flying layer
        # whose centre is the take-off clearance above the support (the lattice's edge).
        up = max(1, math.ceil((envelope.takeoff_clearance_m - 0.5 * band) / _CELL_Z_M - 1e-6))
        column = np.zeros_like(free)
        for s in np.flatnonzero(self.rolling.any(axis=(1, 2))):
            top = int(s) + up
            if top >= nz:
                continue
            ok = self.rolling[s] & air[s : top + 1].all(axis=0) & self.flying[top]
            column[s:top, ok] = True
        #: fly-only: the flying cells and the take-off columns (from the start, down to a goal).
        self.aloft = self.flying | column
        #: Where a take-off begins (or a landing ends): the only cells where hybrid's rolling
        #: and flying parts meet (see :meth:`_hybrid`).
        self.column_bases = column & self.rolling
        self._labels: dict[str, tuple[npt.NDArray[np.int32], npt.NDArray[np.intp]]] = {}
        self._hybrid_of: npt.NDArray[np.intp] | None = None
        self.start_xy = (mission.start.x_m, mission.start.y_m)
        self.start_layer = self._layer(mission.start_p_world_m[2])

    def _layer(self, z_m: float) -> int:
        return min(len(self.z_layers_m) - 1, math.ceil(z_m / _CELL_Z_M - 1e-6))

    def _cell(self, x: float, y: float) -> tuple[int, int]:
        nx, ny = self.free.shape[1:]
        i = int(np.clip((x - self.origin_m[0]) // _CELL_XY_M, 0, nx - 1))
        j = int(np.clip((y - self.origin_m[1]) // _CELL_XY_M, 0, ny - 1))
        return i, j

    def _labelled(self, kind: str) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.intp]]:
        """Component labels of a run of identical layers each, and each layer's run.

        Consecutive identical layers (a wall's section from the floor to its top, the empty
        layers above everything) are labelled once: a free cell of a layer and the same cell
        of an identical layer next to it are face neighbours, so merging the two joins nothing
        and separates nothing. Which cells share a component is that of the whole raster
        (only the ids' numbering differs), for a fraction of its cost.
        """
        if kind not in self._labels:
            mask = {"rolling": self.rolling, "flying": self.aloft}[kind]
            self._labels[kind] = _label_runs(mask)
        return self._labels[kind]

    def _hybrid(self) -> npt.NDArray[np.intp]:
        """Hybrid component of every rolling id and (offset by the rolling count) flying id.

        The planner's lattice joins its ground layer to its flight layers only by take-off and
        landing edges (``planning/lattice.py``), so rolling and flying cells are joined here only
        at a take-off column's base, not wherever they touch: over a platform under a low
        ceiling the flight band fits from the platform's top (the flying cells share its
        rolling cells' layer) but no take-off column does, and the checks took the vehicle
        down onto it; the planner found no landing (generated seeds 166 and 245).
        """
        if self._hybrid_of is None:
            # Imported here, as in _label_runs: loading a mission need not pay for scipy.
            from scipy import sparse  # noqa: PLC0415
            from scipy.sparse import csgraph  # noqa: PLC0415

            rolling, rolling_run = self._labelled("rolling")
            flying, flying_run = self._labelled("flying")
            offset = int(rolling.max(initial=0))
            size = offset + int(flying.max(initial=0)) + 1
            k, i, j = np.nonzero(self.column_bases)
            a = rolling[rolling_run[k], i, j].astype(np.intp)
            b = flying[flying_run[k], i, j].astype(np.intp) + offset
            links = sparse.coo_matrix((np.ones(a.shape[0]), (a, b)), shape=(size, size))
            _, self._hybrid_of = csgraph.connected_components(links, directed=False)
        return self._hybrid_of

    def _hybrid_ids(self, ids: set[int], kind: str) -> set[int]:
        """The hybrid components (:meth:`_hybrid`) of ``kind``'s component ``ids``."""
        of = self._hybrid()
        offset = 0 if kind == "rolling" else int(self._labelled("rolling")[0].max(initial=0))
        return {int(of[v + offset]) for v in ids}

    def _ids(
        self, kind: str, x: float, y: float, layers: slice, reach_cells: int | None = None
    ) -> set[int]:
        """Component ids of the free cells of ``kind`` at and next to (x, y) in ``layers``.

        ``reach_cells``: how many cells off a free cell may be (default :attr:`reach_cells`).
        """
        labels, run_of_layer = self._labelled(kind)
        runs = run_of_layer[layers]
        if runs.shape[0] == 0:
            return set()
        i, j = self._cell(x, y)
        # The neighbours absorb the cell-centre offset of a point that just clears a face, and
        # the gap between the point's clearance and the passage's (see ``reach_cells``).
        r = self.reach_cells if reach_cells is None else reach_cells
        near = labels[
            int(runs[0]) : int(runs[-1]) + 1, max(0, i - r) : i + r + 1, max(0, j - r) : j + r + 1
        ]
        return {int(v) for v in np.unique(near) if v != 0}

    def _start_ids(self, kind: str) -> set[int]:
        """Component ids the planner can start from with cells of ``kind``.

        A fly-only start is on the ground and its take-off columns are checked with the
        passage's radius, wider than the flight's: under the edge of a roof the nearest column
        may be further off than :attr:`reach_cells`, and the planner starts from the nearest
        take-off node within its snap radius (a generated tunnel, ``unseen_62``, for the
        quad without wheels: the start 0.04 m under a roof 0.69 m up, the node 0.53 m off).
        """
        layers = slice(self.start_layer, self.start_layer + 1)
        if kind == "any":  # a hybrid start rolls (the planner's start is a ground node)
            return self._hybrid_ids(self._ids("rolling", *self.start_xy, layers), "rolling")
        if kind != "flying":
            return self._ids(kind, *self.start_xy, layers)
        reach = max(self.reach_cells, math.ceil(_SNAP_RADIUS_M / _CELL_XY_M - 1e-9))
        return self._ids(kind, *self.start_xy, layers, reach)

    def _connected(self, kind: str, point: Waypoint, *, column: bool) -> bool:
        start = self._start_ids(kind)
        k = self._layer(point.z_m or 0.0)
        layers = slice(None) if point.z_m is None and column else slice(k, k + 1)
        if kind != "any":
            return bool(start & self._ids(kind, point.x_m, point.y_m, layers))
        # Hybrid: the planner's goal is on the ground where it can roll near it, else in the
        # air over it (``planning/global_planner.py`` ``_goal_layers``).
        rolling = self._ids("rolling", point.x_m, point.y_m, slice(k, k + 1))
        if rolling:
            return bool(start & self._hybrid_ids(rolling, "rolling"))
        flying = self._ids("flying", point.x_m, point.y_m, layers)
        return bool(start & self._hybrid_ids(flying, "flying"))

    def on_ground(self, point: Waypoint) -> bool:
        """Whether ``point`` can be rolled to from the start."""
        return self._connected("rolling", point, column=False)

    def check_start(self, mobility: Mobility) -> None:
        """Raise :class:`ConfigError` when the start has no room for the planner to start from."""
        kind = {Mobility.ROLL_ONLY: "rolling", Mobility.FLY_ONLY: "flying"}.get(mobility, "any")
        if not self._start_ids(kind):
            phrase = _vehicle_phrase(self.envelope, self.mission.safety_buffer_m)
            msg = f"no room to start from: the planner needs {phrase.removeprefix('through ')}"
            raise ConfigError(self.mission.source, "start", msg)

    def check(self, where: str, point: Waypoint, mobility: Mobility) -> None:
        """Raise :class:`ConfigError` when ``point`` cannot be reached with ``mobility``."""
        mission, phrase = self.mission, _vehicle_phrase(self.envelope, self.mission.safety_buffer_m)
        roofs = "; ".join(self.rolling_roofs)
        under = f" (too low to roll under: {roofs})" if roofs else ""
        if mobility is Mobility.ROLL_ONLY:
            if not self.on_ground(point):
                msg = f"not reachable on the ground {phrase}{under}"
                raise ConfigError(mission.source, where, msg)
        elif mobility is Mobility.FLY_ONLY:
            if not self._connected("flying", point, column=True):
                roofs = "; ".join(self.low_roofs)
                why = f" (too low to take off or fly under: {roofs})" if roofs else ""
                raise ConfigError(mission.source, where, f"not reachable in flight {phrase}{why}")
        elif not self._connected("any", point, column=True):
            msg = f"not reachable rolling or flying {phrase}{under}"
            raise ConfigError(mission.source, where, msg)


def _label_runs(mask: Mask) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.intp]]:
    """Face-connected components of a (layers, nx, ny) raster, identical layers merged.

    Returns the labels (0 outside) of the raster with each run of identical consecutive
    layers kept once, and the run of each layer: cells of the whole raster share a component
    exactly when their runs' cells do (see :meth:`_Reachability._labelled`).
    """
    # Imported here: loading a mission (and so every CLI start) need not pay for scipy.
    from scipy import ndimage  # noqa: PLC0415

    layers = mask.shape[0]
    fresh = np.ones(layers, dtype=bool)
    for k in range(1, layers):
        fresh[k] = not np.array_equal(mask[k], mask[k - 1])
    run_of_layer = np.cumsum(fresh, dtype=np.intp) - 1
    runs = mask[np.flatnonzero(fresh)]
    labels = np.zeros(runs.shape, dtype=np.int32)
    if runs.any():
        ndimage.label(runs, output=labels)
    return labels, run_of_layer


def _window(
    box: Box, margin_m: float, x0: float, y0: float, nx: int, ny: int
) -> tuple[slice, slice] | None:
    """Slices of the reachability raster within ``margin_m`` of a box's footprint (None: off it)."""
    corners = _corners_xy(box)
    lo = corners.min(axis=0) - margin_m
    hi = corners.max(axis=0) + margin_m
    i0 = max(0, math.floor((lo[0] - x0) / _CELL_XY_M))
    i1 = min(nx, math.ceil((hi[0] - x0) / _CELL_XY_M) + 1)
    j0 = max(0, math.floor((lo[1] - y0) / _CELL_XY_M))
    j1 = min(ny, math.ceil((hi[1] - y0) / _CELL_XY_M) + 1)
    if i1 <= i0 or j1 <= j0:
        return None
    return slice(i0, i1), slice(j0, j1)


def _local_xy(box: Box, x: Any, y: Any) -> tuple[Any, Any]:
    """(x, y) in the box's own frame, centred."""
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    dx, dy = x - box.center_m[0], y - box.center_m[1]
    return c * dx + s * dy, -s * dx + c * dy


@dataclass(frozen=True)
class _SolidTable:
    """Solids' footprints and heights as arrays, in :meth:`Mission._solids` order."""

    cx: Floats
    cy: Floats
    cos: Floats
    sin: Floats
    half_x: Floats
    half_y: Floats
    base_m: Floats
    top_m: Floats

    @classmethod
    def of(cls, solids: list[_Solid]) -> _SolidTable:
        """The table of ``solids`` (cos and sin by :mod:`math`, as :func:`_local_xy` takes them)."""

        def column(values: list[float]) -> Floats:
            return np.array(values, dtype=np.float64)

        boxes = [s.box for s in solids]
        return cls(
            cx=column([b.center_m[0] for b in boxes]),
            cy=column([b.center_m[1] for b in boxes]),
            cos=column([math.cos(b.yaw_rad) for b in boxes]),
            sin=column([math.sin(b.yaw_rad) for b in boxes]),
            half_x=column([b.size_m[0] / 2.0 for b in boxes]),
            half_y=column([b.size_m[1] / 2.0 for b in boxes]),
            base_m=column([s.base_m for s in solids]),
            top_m=column([s.top_m for s in solids]),
        )

    def distance_xy(self, x: float, y: float) -> Floats:
        """:func:`_distance_xy` from (x, y) to every solid, with the same arithmetic."""
        dx, dy = x - self.cx, y - self.cy
        u = self.cos * dx + self.sin * dy
        v = -self.sin * dx + self.cos * dy
        du = np.maximum(np.abs(u) - self.half_x, 0.0)
        dv = np.maximum(np.abs(v) - self.half_y, 0.0)
        result: Floats = np.hypot(du, dv)
        return result


def _distance_xy(box: Box, x: float, y: float) -> float:
    """Horizontal distance from (x, y) to the box's footprint; 0 inside."""
    return float(_distance_xy_grid(box, np.asarray(x, dtype=float), np.asarray(y, dtype=float)))


def _distance_xy_grid(box: Box, x: Floats, y: Floats) -> Floats:
    """Horizontal distance from each point to the box's footprint; 0 inside. Shapes broadcast."""
    u, v = _local_xy(box, x, y)
    du = np.maximum(np.abs(u) - box.size_m[0] / 2.0, 0.0)
    dv = np.maximum(np.abs(v) - box.size_m[1] / 2.0, 0.0)
    result: Floats = np.hypot(du, dv)
    return result


def _inside_xy_grid(box: Box, x: Floats, y: Floats, margin_m: float) -> Mask:
    """Whether each point is inside the box's footprint shrunk by ``margin_m`` on every side."""
    u, v = _local_xy(box, x, y)
    inside: Mask = (np.abs(u) <= box.size_m[0] / 2.0 - margin_m) & (
        np.abs(v) <= box.size_m[1] / 2.0 - margin_m
    )
    return inside


def _corners_xy(box: Box) -> Floats:
    hx, hy = box.size_m[0] / 2.0, box.size_m[1] / 2.0
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    rot = np.array([[c, -s], [s, c]])
    corners: Floats = local @ rot.T + np.array(box.center_m[:2])
    return corners


def _boxes_overlap_xy(a: Box, b: Box) -> bool:
    """Whether two footprints overlap with positive area (separating axis test)."""
    ca, cb = _corners_xy(a), _corners_xy(b)
    for box in (a, b):
        c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
        for axis in (np.array([c, s]), np.array([-s, c])):
            pa, pb = ca @ axis, cb @ axis
            if pa.max() <= pb.min() + _EPS or pb.max() <= pa.min() + _EPS:
                return False
    return True


def load_mission(
    name_or_path: str | Path,
    *,
    obstacles: bool | None = None,
    mobility: str | None = None,
) -> Mission:
    """Load and validate a mission by path or bundled name, with the CLI's overrides.

    Args:
        name_or_path: a YAML file, or a bundled name (``test_course``).
        obstacles: override the file's ``obstacles`` (removable obstacles in or out).
        mobility: override the file's ``mobility`` (``hybrid``, ``roll-only``, ``fly-only``).

    Raises:
        ConfigError: the file is missing, unparsable, or a field is invalid (one line, with the
            file and the field).
    """
    path = resolve(name_or_path, "missions")
    shown = str(name_or_path) if Path(name_or_path).is_file() else f"missions/{path.name}"
    data = dict(load_yaml_mapping(path, shown))
    if obstacles is not None:
        data["obstacles"] = obstacles
    if mobility is not None:
        data["mobility"] = mobility
    bounds.check_mission_data(data, shown)
    return build(Mission, data, shown)
