"""Stated bounds on every size a user can type, checked before anything is allocated.

A mission or profile is a few numbers, but some of them set how much memory and time a run takes:
the world's extent sets the voxels of every map (a 2 km world is 24 GiB of rasters), the number of
solids sets the cost of the mission checks, laps multiply the legs to plan, the lidar's beams and
azimuth steps set the rays cast ten times a second. Each such number has a bound here, checked when
the file is validated, so a typo fails in one line instead of swapping, hanging or raising
``MemoryError`` minutes later. The bounds are far above anything the bundled files use (the
largest bundled world is 10.6 × 4.3 × 3 m, 0.14 M voxels; the lidar casts 5 760 rays).

The same module holds the checks of values that contradict each other across a file (a rate
that does not divide the physics rate, a minimum above its maximum) and the mission checks that
need a profile (a world lower than the vehicle).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from rollocli.errors import ConfigError

if TYPE_CHECKING:
    from rollocli.config.mission import Envelope, Mission
    from rollocli.config.profile import Profile

__all__ = [
    "BYTES_PER_MAP_VOXEL",
    "MAP_RESOLUTION_M",
    "MAX_COORDINATE_M",
    "MAX_LIDAR_RAYS",
    "MAX_LOCALIZATION_FAILURES",
    "MAX_MAP_VOXELS",
    "MAX_OCV_POINTS",
    "MAX_SOLIDS",
    "MAX_SWEEP_RUNS",
    "MAX_TIME_LIMIT_S",
    "MAX_WAYPOINTS",
    "MIN_ROLLING_SPEED_M_S",
    "SCHEDULER_RATES_HZ",
    "check_mission",
    "check_mission_against",
    "check_mission_data",
    "check_profile",
    "check_sweep_count",
    "check_sweep_runs",
    "map_voxels",
]

#: The occupancy maps' voxel edge (autonomy/pipeline.py builds every map at 0.1 m).
MAP_RESOLUTION_M = 0.1
#: Most voxels a world may have at :data:`MAP_RESOLUTION_M` (e.g. 80 × 80 × 3 m).
MAX_MAP_VOXELS = 20_000_000
#: Peak memory per map voxel of ``rollo plan`` (maps, EDT, lattice, the mission checks' 0.05 m
#: rasters): 66 B, the slope from 10 × 10 to 40 × 40 m measured by ``python bench/fuzz.py
#: --memory`` (``rollo sim`` measured about the same by hand: 60 B).
BYTES_PER_MAP_VOXEL = 66
#: Largest |coordinate| or length in a mission, metres (floats keep 0.05 m cells exact far beyond).
MAX_COORDINATE_M = 10_000.0
#: Most solids (walls + boxes + obstacles + platforms): the mission checks compare them in pairs.
MAX_SOLIDS = 1000
#: Most waypoints after laps are expanded (goals, or lap waypoints × count): one plan per leg.
MAX_WAYPOINTS = 200
#: Most localization failures to inject.
MAX_LOCALIZATION_FAILURES = 100
#: Longest mission, simulated seconds (the run's trace grows at the controller rate).
MAX_TIME_LIMIT_S = 6 * 3600.0
#: Slowest rolling speed a mission may fix (the speed planner's lowest candidate).
MIN_ROLLING_SPEED_M_S = 0.05
#: Most lidar rays per scan (beams × azimuth steps; a VLP-16 at 0.2° is 28 800).
MAX_LIDAR_RAYS = 100_000
#: Most points of the battery's open-circuit-voltage curve.
MAX_OCV_POINTS = 1000
#: Most runs a sweep file may expand to (seeds × missions × cases × grid points or draws); each
#: run is a whole simulated mission, about a minute of CPU.
MAX_SWEEP_RUNS = 100_000
#: Rates the scheduler runs besides the profile's (planners 10 and 2 Hz, scene 10 Hz, map 1 Hz):
#: the physics rate must be a multiple of each.
SCHEDULER_RATES_HZ = (10.0, 2.0, 1.0)


def map_voxels(x_m: tuple[float, float], y_m: tuple[float, float], height_m: float) -> float:
    """Voxels of a world's occupancy map at :data:`MAP_RESOLUTION_M` (a float: it may be huge).

    As :class:`rollocli.mapping.OccupancyMap` lays them out: the extent over the resolution per
    axis, plus one layer below the floor.
    """
    r = MAP_RESOLUTION_M
    nx = max(1.0, math.ceil((x_m[1] - x_m[0]) / r - 1e-9))
    ny = max(1.0, math.ceil((y_m[1] - y_m[0]) / r - 1e-9))
    nz = max(1.0, math.ceil((height_m + r) / r - 1e-9))
    return nx * ny * nz


def _too_big(path: str, field: str, what: str, value: float, bound: float) -> ConfigError:
    def show(v: float) -> str:
        return str(v) if isinstance(v, int) else f"{v:g}"

    return ConfigError(path, field, f"expected at most {show(bound)} {what}, got {show(value)}")


def _check_solid_count(path: str, count: int) -> None:
    if count > MAX_SOLIDS:
        raise ConfigError(
            path,
            "world",
            f"expected at most {MAX_SOLIDS} solids (walls, boxes, obstacles and platforms), "
            f"got {count}",
        )


def check_mission_data(data: Mapping[str, Any], path: str) -> None:
    """Count the solids of a parsed mission file before any of them is built.

    The same bound as :func:`check_mission`, on the raw lists, so that 10 000 walls are refused
    without building 10 000 validated solids first.
    """
    world = data.get("world")
    if not isinstance(world, Mapping):
        return  # build() says what is wrong with it
    count = sum(
        len(v)
        for k in ("walls", "boxes", "obstacles", "platforms")
        if isinstance(v := world.get(k), list)
    )
    _check_solid_count(path, count)


def check_mission(mission: Mission, path: str) -> None:
    """Check the sizes of a mission file against the bounds above (before any raster exists).

    Raises:
        ConfigError: naming the field, the bound and the value.
    """
    world = mission.world
    for axis in ("x_m", "y_m"):
        for i, v in enumerate(getattr(world, axis)):
            if abs(v) > MAX_COORDINATE_M:
                raise ConfigError(
                    path,
                    f"world.{axis}[{i}]",
                    f"expected a coordinate within ±{MAX_COORDINATE_M:g} m, got {v:g}",
                )
    if world.height_m > MAX_COORDINATE_M:
        raise _too_big(path, "world.height_m", "m", world.height_m, MAX_COORDINATE_M)
    (x0, x1), (y0, y1) = world.x_m, world.y_m
    if x1 > x0 and y1 > y0:
        voxels = map_voxels(world.x_m, world.y_m, world.height_m)
        if voxels > MAX_MAP_VOXELS:
            gib = voxels * BYTES_PER_MAP_VOXEL / 2**30
            limit_gib = MAX_MAP_VOXELS * BYTES_PER_MAP_VOXEL / 2**30
            raise ConfigError(
                path,
                "world",
                f"a {x1 - x0:g} × {y1 - y0:g} × {world.height_m:g} m world is {voxels / 1e6:.3g} M "
                f"voxels at {MAP_RESOLUTION_M:g} m (about {gib:.3g} GiB of maps); rollo's limit "
                f"is {MAX_MAP_VOXELS / 1e6:g} M voxels (about {limit_gib:.1f} GiB): "
                "make the world smaller",
            )
    groups = {
        "walls": world.walls,
        "boxes": world.boxes,
        "obstacles": world.obstacles,
        "platforms": world.platforms,
    }
    count = sum(len(g) for g in groups.values())
    _check_solid_count(path, count)
    for key, solids in groups.items():
        for i, solid in enumerate(solids):
            numbers: dict[str, float] = {"height_m": solid.height_m, "base_m": solid.base_m}
            for name in ("center_m", "size_m", "from_m", "to_m"):
                pair = getattr(solid, name)
                if pair is not None:
                    numbers.update({f"{name}[0]": pair[0], f"{name}[1]": pair[1]})
            if solid.thickness_m is not None:
                numbers["thickness_m"] = solid.thickness_m
            for name, v in numbers.items():
                if abs(v) > MAX_COORDINATE_M:
                    raise ConfigError(
                        path,
                        f"world.{key}[{i}].{name}",
                        f"expected within ±{MAX_COORDINATE_M:g} m, got {v:g}",
                    )
    if mission.laps is not None:
        total = len(mission.laps.waypoints) * mission.laps.count
        if total > MAX_WAYPOINTS:
            raise ConfigError(
                path,
                "laps.count",
                f"expected at most {MAX_WAYPOINTS} waypoints in all, got "
                f"{len(mission.laps.waypoints)} waypoints × {mission.laps.count} laps = {total}",
            )
    elif len(mission.goals) > MAX_WAYPOINTS:
        raise _too_big(path, "goals", "goals", len(mission.goals), MAX_WAYPOINTS)
    if len(mission.localization_failures) > MAX_LOCALIZATION_FAILURES:
        raise _too_big(
            path,
            "localization_failures",
            "entries",
            len(mission.localization_failures),
            MAX_LOCALIZATION_FAILURES,
        )
    if mission.time_limit_s > MAX_TIME_LIMIT_S:
        raise _too_big(path, "time_limit_s", "s", mission.time_limit_s, MAX_TIME_LIMIT_S)


def check_mission_against(mission: Mission, envelope: Envelope, profile: Profile) -> None:
    """Check that the vehicle fits in the world at all, and that the speeds asked are its own.

    Raises:
        ConfigError: ``world.height_m`` or ``world.ceiling_m`` leaves less room than the vehicle's
            resting height plus the safety buffer; ``rolling_speed_m_s`` or
            ``max_rolling_speed_m_s`` outside [:data:`MIN_ROLLING_SPEED_M_S`, the profile's
            ``controller.rolling.max_velocity_m_s``] (the planner would clip it silently).
    """
    top_m_s = profile.controller.rolling.max_velocity_m_s
    for name in ("rolling_speed_m_s", "max_rolling_speed_m_s"):
        speed = getattr(mission, name, None)
        if speed is not None and not MIN_ROLLING_SPEED_M_S <= speed <= top_m_s:
            raise ConfigError(
                mission.source,
                name,
                f"expected between {MIN_ROLLING_SPEED_M_S:g} m/s and the profile's "
                f"controller.rolling.max_velocity_m_s ({top_m_s:g} m/s), got {speed:g}",
            )
    need_m = envelope.height_m + mission.safety_buffer_m
    support_m = mission.start_p_world_m[2]
    world = mission.world
    over = "the floor" if support_m == 0.0 else f"the start's platform top ({support_m:g} m)"
    for field, top_m in (("world.height_m", world.height_m), ("world.ceiling_m", world.ceiling_m)):
        if top_m is not None and top_m - support_m < need_m:
            raise ConfigError(
                mission.source,
                field,
                f"expected at least {support_m + need_m:.2f} m: the vehicle is "
                f"{envelope.height_m:.2f} m tall + {mission.safety_buffer_m:g} m buffer above "
                f"{over}, got {top_m:g}",
            )


def check_profile(profile: Profile, path: str) -> None:
    """Check a profile's sizes and the values that must agree with each other.

    * every sensor and loop rate divides ``rates.physics_hz`` (the scheduler runs each task every
      whole number of physics ticks), and so do the autonomy's own rates (10, 2 and 1 Hz);
    * the autopilot is not faster than the physics it runs in;
    * the rotors' idle thrust is below the weight (else the vehicle can only climb);
    * lidar ``elevation_min_deg`` below ``elevation_max_deg``, each range sensor's minimum below
      its maximum;
    * the OCV curve does not fall as the state of charge rises;
    * lidar rays per scan within :data:`MAX_LIDAR_RAYS`, OCV points within :data:`MAX_OCV_POINTS`.

    Raises:
        ConfigError: naming the field.
    """
    physics = profile.rates.physics_hz
    s = profile.sensors
    rates: list[tuple[str, float]] = [
        ("rates.autopilot_hz", profile.rates.autopilot_hz),
        ("rates.controller_hz", profile.rates.controller_hz),
        ("sensors.imu.rate_hz", s.imu.rate_hz),
        ("sensors.estimator.rate_hz", s.estimator.rate_hz),
        ("sensors.height_down.rate_hz", s.height_down.rate_hz),
        ("sensors.height_up.rate_hz", s.height_up.rate_hz),
        ("sensors.wheel_encoder_rate_hz", s.wheel_encoder_rate_hz),
        ("sensors.lidar.rate_hz", s.lidar.rate_hz),
    ]
    for field, rate in rates:
        if rate > physics:
            raise ConfigError(
                path, field, f"expected at most rates.physics_hz ({physics:g}), got {rate:g}"
            )
        if not _divides(rate, physics):
            raise ConfigError(
                path,
                field,
                f"expected a rate that divides rates.physics_hz ({physics:g} Hz) exactly, "
                f"got {rate:g}",
            )
    for rate in SCHEDULER_RATES_HZ:
        if not _divides(rate, physics):
            raise ConfigError(
                path,
                "rates.physics_hz",
                f"expected a multiple of {rate:g} Hz (the planners' and recorder's rates), "
                f"got {physics:g}",
            )
    rotors = profile.rotors
    idle_n = rotors.min_thrust_fraction * rotors.max_thrust_total_n
    if idle_n >= profile.weight_n:
        most = profile.weight_n / rotors.max_thrust_total_n
        raise ConfigError(
            path,
            "rotors.min_thrust_fraction",
            f"expected less than weight / max_thrust_total_n ({most:.3f}): an idle thrust of "
            f"{idle_n:.1f} N lifts the {profile.weight_n:.1f} N vehicle, so it could never "
            f"descend or roll, got {rotors.min_thrust_fraction:g}",
        )
    lidar = s.lidar
    if lidar.elevation_min_deg > lidar.elevation_max_deg:
        raise ConfigError(
            path,
            "sensors.lidar.elevation_min_deg",
            f"expected at most elevation_max_deg ({lidar.elevation_max_deg:g}), "
            f"got {lidar.elevation_min_deg:g}",
        )
    ranges = (
        ("sensors.lidar", lidar.min_range_m, lidar.max_range_m),
        ("sensors.height_down", s.height_down.min_range_m, s.height_down.max_range_m),
        ("sensors.height_up", s.height_up.min_range_m, s.height_up.max_range_m),
    )
    for prefix, lo, hi in ranges:
        if lo >= hi:
            raise ConfigError(
                path,
                f"{prefix}.min_range_m",
                f"expected less than max_range_m ({hi:g}), got {lo:g}",
            )
    rays = lidar.beams * lidar.azimuth_steps
    if rays > MAX_LIDAR_RAYS:
        raise ConfigError(
            path,
            "sensors.lidar.azimuth_steps",
            f"expected beams × azimuth_steps at most {MAX_LIDAR_RAYS}, got "
            f"{lidar.beams} × {lidar.azimuth_steps} = {rays}",
        )
    battery = profile.battery
    if len(battery.ocv_soc) > MAX_OCV_POINTS:
        raise _too_big(path, "battery.ocv_soc", "points", len(battery.ocv_soc), MAX_OCV_POINTS)
    volts = battery.ocv_cell_v
    for i in range(1, len(volts)):
        if volts[i] < volts[i - 1]:
            raise ConfigError(
                path,
                f"battery.ocv_cell_v[{i}]",
                f"expected at least the value before ({volts[i - 1]:g} V): the open-circuit "
                f"voltage rises with the state of charge, got {volts[i]:g}",
            )


def _divides(rate_hz: float, base_hz: float) -> bool:
    ratio = base_hz / rate_hz
    return round(ratio) >= 1 and abs(ratio - round(ratio)) <= 1e-9


def check_sweep_count(path: str, field: str, count: int) -> None:
    """Refuse a seed count or a number of random draws above :data:`MAX_SWEEP_RUNS`.

    Checked before the seeds or draws are generated (``seeds: 1000000000`` would otherwise build
    a billion-element tuple before anything else is said).
    """
    if count > MAX_SWEEP_RUNS:
        raise _too_big(path, field, "runs", count, MAX_SWEEP_RUNS)


def check_sweep_runs(path: str, missions: int, cases: int, points: int, seeds: int) -> None:
    """Refuse a sweep whose runs (missions × cases × grid points or draws × seeds) exceed the bound.

    The product is computed from the counts, before :func:`rollocli.sweep.spec.expand` builds a
    single run.
    """
    runs = missions * cases * points * seeds
    if runs > MAX_SWEEP_RUNS:
        raise ConfigError(
            path,
            "",
            f"expected at most {MAX_SWEEP_RUNS} runs, got {missions} missions × {cases} cases × "
            f"{points} grid points or draws × {seeds} seeds = {runs}",
        )
