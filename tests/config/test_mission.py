"""Missions: bundled ones load and fit the vehicle; the test course is the paper's; bad ones fail.

Geometry truths here come from the raw YAML and hand arithmetic, not from the loader's boxes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from rollocli.config import load_profile
from rollocli.config import mission as mission_module
from rollocli.config.loader import bundled_dir
from rollocli.config.mission import (
    CEILING_THICKNESS_M,
    Envelope,
    Mission,
    Mobility,
    load_mission,
)
from rollocli.errors import ConfigError
from rollocli.planning import GlobalPlannerOptions

MISSIONS = sorted(p.stem for p in bundled_dir("missions").glob("*.yaml"))
# What the routes need (config/envelope.py passage_width_m: the 0.78 m turning circle + rounding).
PASSAGE = (
    "through passages at least 1.10 m wide (the vehicle's turning circle, as the planner has no "
    "heading, plus the map's rounding)"
)
PROFILE = load_profile()
# Vehicle half-width (track/2 + wheel width/2) + the default 0.1 m buffer.
CLEARANCE_M = 0.62 / 2 + 0.03 / 2 + 0.1


def _raw(name: str) -> dict[str, Any]:
    data: dict[str, Any] = yaml.safe_load((bundled_dir("missions") / f"{name}.yaml").read_text())
    return data


def _corridor(width_m: float = 1.2, **top: Any) -> dict[str, Any]:
    """An 8 m corridor along x between faces y = 0 and y = width, open top, 3 m world."""
    w = width_m
    data: dict[str, Any] = {
        "name": "corridor",
        "world": {
            "x_m": [-0.3, 8.3],
            "y_m": [-0.4, w + 0.4],
            "height_m": 3.0,
            "walls": [
                {"from_m": [-0.05, -0.05], "to_m": [8.05, -0.05], "height_m": 1.5},
                {"from_m": [-0.05, w + 0.05], "to_m": [8.05, w + 0.05], "height_m": 1.5},
            ],
        },
        "start": {"x_m": 0.6, "y_m": w / 2, "yaw_deg": 0.0},
        "goals": [{"x_m": 7.4, "y_m": w / 2}],
    }
    data.update(top)
    return data


def _load(tmp_path: Path, data: dict[str, Any], **overrides: Any) -> Mission:
    path = tmp_path / "x.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_mission(path, **overrides)


def _error(tmp_path: Path, data: dict[str, Any], *, check: bool = False) -> ConfigError:
    def run() -> None:
        mission = _load(tmp_path, data)
        if check:
            mission.check_against(PROFILE)

    with pytest.raises(ConfigError) as info:
        run()
    assert info.value.path == str(tmp_path / "x.yaml")
    return info.value


# ------------------------------------------------------------------------------ bundled missions


def test_the_bundled_missions_are_there() -> None:
    assert set(MISSIONS) >= {
        "dead_end",
        "hop_obstacle",
        "low_tunnel",
        "open_floor",
        "platform",
        "test_course",
    }


@pytest.mark.parametrize("name", MISSIONS)
def test_bundled_mission_loads_and_fits_the_vehicle(name: str) -> None:
    mission = load_mission(name)
    assert mission.source == f"missions/{name}.yaml"
    warnings = mission.check_against(PROFILE)
    assert all(w.startswith(f"missions/{name}.yaml: ") for w in warnings)


def test_envelope_of_the_rollocopter_by_hand() -> None:
    e = Envelope.from_profile(PROFILE)
    assert e.half_width_m == pytest.approx(0.62 / 2 + 0.03 / 2, abs=1e-12)
    assert e.height_m == pytest.approx(2 * 0.20, abs=1e-12)  # the wheels' diameter
    assert e.centre_height_m == pytest.approx(0.20, abs=1e-12)
    # Take-off room: 0.5 m clearance + 0.2 m of wheel above the axle + 0.1 m buffer.
    assert e.takeoff_room_m(0.1) == pytest.approx(0.8, abs=1e-12)


# ---------------------------------------------------------------------------- the test course


def _wall_rects(raw: dict[str, Any]) -> list[tuple[float, float, float, float]]:
    """Axis-aligned wall rectangles (xmin, xmax, ymin, ymax) straight from the YAML."""
    rects = []
    for wall in raw["world"]["walls"]:
        (x0, y0), (x1, y1) = wall["from_m"], wall["to_m"]
        half = wall.get("thickness_m", 0.1) / 2
        assert x0 == x1 or y0 == y1, "the test course's walls are axis-aligned"
        rects.append(
            (min(x0, x1) - half, max(x0, x1) + half, min(y0, y1) - half, max(y0, y1) + half)
        )
    return rects


def _distance_to_rect(x: float, y: float, r: tuple[float, float, float, float]) -> float:
    dx = max(r[0] - x, 0.0, x - r[1])
    dy = max(r[2] - y, 0.0, y - r[3])
    return math.hypot(dx, dy)


def _ray_to_face(x: float, y: float, ux: float, uy: float, rects: list[Any]) -> float:
    """Distance along the unit axis direction (ux, uy) to the first wall face (slab method)."""
    best = math.inf
    for xmin, xmax, ymin, ymax in rects:
        if ux != 0 and ymin <= y <= ymax:
            t = (xmin - x) / ux if ux > 0 else (xmax - x) / ux
            best = min(best, t) if t >= 0 else best
        if uy != 0 and xmin <= x <= xmax:
            t = (ymin - y) / uy if uy > 0 else (ymax - y) / uy
            best = min(best, t) if t >= 0 else best
    return best


def test_test_course_is_the_papers() -> None:
    raw = _raw("test_course")
    world = raw["world"]
    assert all(w["height_m"] == 1.5 for w in world["walls"])
    assert world["ceiling_m"] == 1.5  # covered top: the cover rests on the walls
    assert len(world["obstacles"]) == 3
    assert all(o["height_m"] == 0.4 for o in world["obstacles"])
    assert all(o.get("removable", True) for o in world["obstacles"])
    # Lap length: the closed centre-line loop of the waypoints.
    points = [(p["x_m"], p["y_m"]) for p in raw["laps"]["waypoints"]]
    lap_m = sum(math.dist(a, b) for a, b in zip(points, points[1:] + points[:1], strict=True))
    assert lap_m == pytest.approx(18.0, rel=0.15)
    assert raw["laps"]["count"] == 1
    # The start is on the loop (the last waypoint), facing along the first leg.
    assert (raw["start"]["x_m"], raw["start"]["y_m"]) == points[-1]
    first = (points[0][0] - points[-1][0], points[0][1] - points[-1][1])
    assert math.radians(raw["start"]["yaw_deg"]) == pytest.approx(math.atan2(first[1], first[0]))
    # Three 180° hairpins: a leg, a 1.3 m leg (one corridor pitch: 1.2 m + a 0.1 m wall), then
    # the reverse direction.
    legs = [
        (b[0] - a[0], b[1] - a[1]) for a, b in zip(points, points[1:] + points[:1], strict=True)
    ]
    hairpins = sum(
        1
        for a, mid, b in zip(legs, legs[1:] + legs[:1], legs[2:] + legs[:2], strict=True)
        if a[0] * b[0] + a[1] * b[1] < 0 and math.hypot(*mid) == pytest.approx(1.3)
    )
    assert hairpins == 3


def test_test_course_corridors_are_1_2_m_and_waypoints_clear_the_walls() -> None:
    raw = _raw("test_course")
    rects = _wall_rects(raw)
    points = [(p["x_m"], p["y_m"]) for p in raw["laps"]["waypoints"]]
    for a, b in zip(points, points[1:] + points[:1], strict=True):
        # Every point along each leg keeps at least 0.45 m from every wall face.
        for s in (i / 20 for i in range(21)):
            x, y = a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])
            assert min(_distance_to_rect(x, y, r) for r in rects) >= 0.45 - 1e-9, (x, y)
        # Free width across the leg at its midpoint, between wall faces.
        mx, my = (a[0] + b[0]) / 2, (a[1] + b[1]) / 2
        ux, uy = (0.0, 1.0) if a[1] == b[1] else (1.0, 0.0)
        width = _ray_to_face(mx, my, ux, uy, rects) + _ray_to_face(mx, my, -ux, -uy, rects)
        assert width == pytest.approx(1.2, abs=1e-9), (mx, my)


def test_test_course_boxes_names_ceiling_and_obstacle_override() -> None:
    mission = load_mission("test_course")
    names = [b.name for b in mission.boxes()]
    assert names == [f"wall-{i}" for i in range(1, 9)] + [
        "obstacle-1",
        "obstacle-2",
        "obstacle-3",
        "ceiling",
    ]
    ceiling = mission.boxes()[-1]
    assert ceiling.center_m[2] - ceiling.size_m[2] / 2 == pytest.approx(1.5)
    assert ceiling.size_m == pytest.approx((5.0, 5.7, CEILING_THICKNESS_M))
    assert mission.bounds_m == ((-0.3, -0.3, 0.0), (4.7, 5.4, 2.0))
    # The south wall from (-0.05, -0.05) to (4.45, -0.05), 0.1 m thick, extended 0.05 m each end.
    south = mission.boxes()[0]
    assert south.center_m == pytest.approx((2.2, -0.05, 0.75))
    assert south.size_m == pytest.approx((4.6, 0.1, 1.5))
    assert south.yaw_rad == pytest.approx(0.0)
    east = mission.boxes()[1]
    assert east.yaw_rad == pytest.approx(math.pi / 2)
    without = load_mission("test_course", obstacles=False)
    assert [b.name for b in without.boxes()] == [f"wall-{i}" for i in range(1, 9)] + ["ceiling"]
    assert without.check_against(PROFILE) == []  # nothing in the way: rolling reaches every corner


def test_test_course_rolling_only_needs_the_obstacles_out() -> None:
    with pytest.raises(ConfigError) as info:
        load_mission("test_course", mobility="roll-only").check_against(PROFILE)
    assert info.value.field == "laps.waypoints[0]"
    assert info.value.message == f"not reachable on the ground {PASSAGE}"
    load_mission("test_course", mobility="fly-only").check_against(PROFILE)


def test_waypoints_expand_over_laps_and_start_pose(tmp_path: Path) -> None:
    raw = _raw("test_course")
    raw["laps"]["count"] = 2
    mission = _load(tmp_path, raw)
    lap = [(p["x_m"], p["y_m"], None) for p in raw["laps"]["waypoints"]]
    assert mission.waypoints() == lap + lap
    assert mission.start_p_world_m == (0.6, 0.6, 0.0)
    assert mission.start_yaw_rad == 0.0
    dead_end = load_mission("dead_end")
    assert dead_end.start_yaw_rad == pytest.approx(math.pi / 2)


# ------------------------------------------------------------------------ the forcing missions


def test_dead_end_hides_one_wall_from_the_prior_map(tmp_path: Path) -> None:
    mission = load_mission("dead_end")
    assert [b.name for b in mission.boxes()] == [
        *(f"wall-{i}" for i in range(1, 6)),
        "box-1",
        "ceiling",
    ]
    assert [b.name for b in mission.prior_boxes()] == [
        *(f"wall-{i}" for i in range(1, 5)),
        "box-1",
        "ceiling",
    ]
    raw = _raw("dead_end")
    raw["known_map"] = False
    assert _load(tmp_path, raw).prior_boxes() == []


def test_platform_goal_is_on_the_platform_and_forces_hybrid() -> None:
    mission = load_mission("platform")
    assert mission.waypoints() == [(6.2, 2.0, 0.5)]
    with pytest.raises(ConfigError) as info:
        load_mission("platform", mobility="roll-only").check_against(PROFILE)
    assert info.value.field == "goals[0]"
    # Fly-only flies under the roof at 0.75 m, as the planner does (its layers are heights
    # above the floor; the platform's top is 0.5 m): `rollo sim platform --mobility fly-only`
    # reached the goal, 0 collisions. The checks used to refuse it (issue 10, I).
    warnings = load_mission("platform", mobility="fly-only").check_against(PROFILE)
    # The roof's warning says so: under it the flight's band (0.5 m of voxels) fits at 0.75 m.
    assert warnings[0].endswith(
        "it can be rolled or flown under (flying at 0.75 m), not taken off under"
    )


def test_start_on_a_platform_stands_on_its_top(tmp_path: Path) -> None:
    raw = _raw("platform")
    raw["start"] = {"x_m": 3.6, "y_m": 2.0}
    mission = _load(tmp_path, raw)
    assert mission.start_p_world_m == (3.6, 2.0, 0.5)
    mission.check_against(PROFILE)  # rolls from the open end to the goal under the roof


def test_hop_obstacle_and_low_tunnel_decisions() -> None:
    with pytest.raises(ConfigError):
        load_mission("hop_obstacle", mobility="roll-only").check_against(PROFILE)
    load_mission("hop_obstacle", obstacles=False, mobility="roll-only").check_against(PROFILE)
    # Fly-only flies over the tunnel's roof (top 1.5 m, the world 3.0 m tall), as the planner
    # does: the checks accept it, with the roof's warning (issue 10, I: they used to take the
    # roof's footprint out of every flying layer and refuse it).
    warnings = load_mission("low_tunnel", mobility="fly-only").check_against(PROFILE)
    assert [w.split(": ")[1] for w in warnings] == ["world.boxes[0]"]


def test_a_fly_only_start_at_a_roofs_edge_takes_off_where_the_planner_does(
    tmp_path: Path,
) -> None:
    # A roof 0.69 m up (too low to take off under) ends right over the start: the nearest
    # take-off column is 0.55 m off (the passage's radius), beyond the 0.25 m a point may be
    # from its free cells, within the 0.6 m the planner moves its start to a usable node (it
    # plans this mission). With the roof 0.5 m further on, nothing within reach: refused.
    for edge_m, accepted in ((0.0, True), (0.5, False)):
        x1 = 0.6 + edge_m
        roof = {"center_m": [(x1 - 0.3) / 2, 0.6], "size_m": [x1 + 0.3, 1.4], "base_m": 0.69}
        data = _corridor(mobility="fly-only")
        data["world"]["boxes"] = [{**roof, "height_m": 0.5}]
        if accepted:
            _load(tmp_path, data).check_against(PROFILE)
        else:
            assert _error(tmp_path, data, check=True).field == "start"


def test_a_roof_up_to_the_map_top_is_refused_in_flight(tmp_path: Path) -> None:
    # The tunnel's roof raised to the world's top: nothing can fly over it, nor under it.
    data = _raw("low_tunnel")
    data["world"]["boxes"][0]["height_m"] = data["world"]["height_m"] - 0.6
    data["mobility"] = "fly-only"
    err = _error(tmp_path, data, check=True)
    assert err.field == "goals[0]"
    assert err.message.startswith(
        f"not reachable in flight {PASSAGE} "
        "(too low to take off or fly under: box-1 (world.boxes[0]) leaves 0.60 m < 0.80 m)"
    )
    # Hybrid still rolls through it.
    data["mobility"] = "hybrid"
    _load(tmp_path, data).check_against(PROFILE)


# ------------------------------------------------------------------------------ bad missions


def test_unknown_key_names_the_field(tmp_path: Path) -> None:
    data = _corridor()
    data["goals"] = [{"x_m": 7.4, "y_m": 0.6}, {"x_m": 5.0, "y_m": 0.6, "zz": 1}]
    err = _error(tmp_path, data)
    assert err.field == "goals[1].zz"
    assert err.message == "unknown key (expected one of: x_m, y_m, z_m)"
    assert str(err) == f"{tmp_path / 'x.yaml'}: goals[1].zz: {err.message}"


def test_goal_inside_a_wall(tmp_path: Path) -> None:
    err = _error(tmp_path, _corridor(goals=[{"x_m": 4.0, "y_m": -0.05}]))
    assert (err.field, err.message) == ("goals[0]", "inside wall-1")


def test_goal_too_close_to_a_wall_for_the_vehicle(tmp_path: Path) -> None:
    # 0.3 m from the south face: fine for a point, not for a 0.65 m vehicle + 0.1 m buffer.
    err = _error(tmp_path, _corridor(goals=[{"x_m": 4.0, "y_m": 0.3}]), check=True)
    assert err.field == "goals[0]"
    assert err.message == (
        "too close to wall-1: 0.30 m from its face, "
        f"the vehicle needs {CLEARANCE_M:.3g} m (half its 0.65 m width + 0.1 m buffer)"
    )


def test_start_outside_the_world(tmp_path: Path) -> None:
    err = _error(tmp_path, _corridor(start={"x_m": 12.0, "y_m": 0.6}))
    assert (err.field, err.message) == (
        "start",
        "outside the world: (12, 0.6) is not within x -0.3..8.3 m, y -0.4..1.6 m",
    )


@pytest.mark.parametrize(("width_m", "passes"), [(0.8, False), (0.95, False), (1.15, True)])
def test_narrow_corridor_for_roll_only(tmp_path: Path, width_m: float, passes: bool) -> None:
    # A 2 m stretch of the corridor narrowed to width_m; the planner needs 1.10 m (the check's
    # 0.05 m raster may ask up to 0.05 m more), though the vehicle is 0.65 m across.
    data = _corridor(mobility="roll-only")
    narrow = 1.2 - width_m
    data["world"]["boxes"] = [
        {"center_m": [4.0, narrow / 2], "size_m": [2.0, narrow], "height_m": 1.5}
    ]
    if passes:
        assert _load(tmp_path, data).check_against(PROFILE) == []
        return
    err = _error(tmp_path, data, check=True)
    assert (err.field, err.message) == (
        "goals[0]",
        f"not reachable on the ground {PASSAGE}",
    )
    # Hybrid: the corridor's top is open, so the goal can be flown to; a warning, not an error.
    data["mobility"] = "hybrid"
    assert _load(tmp_path, data).check_against(PROFILE) == [
        f"{tmp_path / 'x.yaml'}: goals[0]: not reachable on the ground {PASSAGE}: "
        "the vehicle must fly part of the way"
    ]


def test_narrow_corridor_under_a_cover_cannot_be_flown_either(tmp_path: Path) -> None:
    data = _corridor()
    data["world"]["ceiling_m"] = 1.5
    data["world"]["boxes"] = [{"center_m": [4.0, 0.2], "size_m": [2.0, 0.4], "height_m": 1.5}]
    err = _error(tmp_path, data, check=True)
    assert (err.field, err.message) == (
        "goals[0]",
        f"not reachable rolling or flying {PASSAGE}",
    )


def test_low_tunnel_warns_naming_the_box(tmp_path: Path) -> None:
    data = _corridor()
    data["world"]["boxes"] = [
        {"center_m": [4.0, 0.6], "size_m": [2.0, 1.4], "base_m": 0.6, "height_m": 0.9}
    ]
    mission = _load(tmp_path, data)
    assert mission.warnings(PROFILE) == [
        f"{tmp_path / 'x.yaml'}: world.boxes[0]: box-1 leaves 0.60 m above the floor, less than "
        "the 0.80 m a take-off needs (takeoff_clearance_m 0.5 + 0.2 m of vehicle above its "
        "centre + 0.1 m buffer): it can only be rolled under"
    ]
    assert mission.check_against(PROFILE) == mission.warnings(PROFILE)
    # Fly-only flies over the roof (top 1.5 m in a 3 m world); with no way round, the roof up
    # to the world's top, an error at the goal instead.
    data["mobility"] = "fly-only"
    _load(tmp_path, data).check_against(PROFILE)
    data["world"]["boxes"][0]["height_m"] = 2.4
    err = _error(tmp_path, data, check=True)
    assert err.field == "goals[0]"
    data["world"]["boxes"][0]["height_m"] = 0.9
    # A roof high enough to take off under gives no warning.
    data["mobility"] = "hybrid"
    data["world"]["boxes"][0]["base_m"] = 0.8
    data["world"]["boxes"][0]["height_m"] = 0.7
    assert _load(tmp_path, data).warnings(PROFILE) == []


def test_low_ceiling_warns(tmp_path: Path) -> None:
    data = _corridor()
    data["world"]["ceiling_m"] = 0.7
    assert _load(tmp_path, data).warnings(PROFILE) == [
        f"{tmp_path / 'x.yaml'}: world.ceiling_m: ceiling leaves 0.70 m above the floor, less "
        "than the 0.80 m a take-off needs (takeoff_clearance_m 0.5 + 0.2 m of vehicle above its "
        "centre + 0.1 m buffer): it can only be rolled under"
    ]


@pytest.mark.parametrize(
    ("change", "field", "message"),
    [
        (
            {"mobility": "flying"},
            "mobility",
            "expected one of hybrid | roll-only | fly-only, got 'flying'",
        ),
        (
            {"laps": {"waypoints": [{"x_m": 1, "y_m": 0.6}, {"x_m": 2, "y_m": 0.6}]}},
            "laps",
            "expected goals or laps, not both",
        ),
        ({"goals": []}, "goals", "missing (required): give goals or laps"),
        (
            {"goals": [{"x_m": 4.0, "y_m": 0.6, "z_m": 0.5}]},
            "goals[0].z_m",
            "expected a platform under (4, 0.6), found none",
        ),
        (
            {
                "localization_failures": [
                    {"start_s": 10, "duration_s": 5},
                    {"start_s": 12, "duration_s": 5},
                ]
            },
            "localization_failures[1].start_s",
            "expected at least the end of the one before (15 s), got 12",
        ),
        ({"tolerance_m": -1}, "tolerance_m", "expected a positive number, got -1"),
        (
            {"schema": "rollo.mission/9"},
            "schema",
            "expected rollo.mission/1, got 'rollo.mission/9'",
        ),
    ],
)
def test_bad_fields(tmp_path: Path, change: dict[str, Any], field: str, message: str) -> None:
    err = _error(tmp_path, _corridor(**change))
    assert (err.field, err.message) == (field, message)


def test_bad_solids(tmp_path: Path) -> None:
    data = _corridor()
    data["world"]["walls"][0]["center_m"] = [1.0, 1.0]
    err = _error(tmp_path, data)
    assert (err.field, err.message) == (
        "world.walls[0]",
        "expected center_m and size_m, or from_m and to_m",
    )
    data = _corridor()
    data["world"]["boxes"] = [{"center_m": [4.0, 0.6], "height_m": 1.0}]
    err = _error(tmp_path, data)
    assert (err.field, err.message) == ("world.boxes[0].size_m", "missing (required)")
    data = _corridor()
    data["world"]["ceiling_m"] = 2.95
    err = _error(tmp_path, data)
    assert (err.field, err.message) == (
        "world.ceiling_m",
        "expected at most height_m - 0.1 = 2.9 (room for the ceiling slab), got 2.95",
    )


def test_overrides_replace_the_file(tmp_path: Path) -> None:
    data = _corridor(obstacles=True, mobility="hybrid")
    mission = _load(tmp_path, data, obstacles=False, mobility="fly-only")
    assert mission.obstacles is False
    assert mission.mobility is Mobility.FLY_ONLY


def test_the_checks_snap_a_start_as_far_as_the_planner_does() -> None:
    # config/ cannot import planning/ (planning reads config), so the checks keep a copy of the
    # planner's snap radius: this keeps the two from drifting apart.
    assert GlobalPlannerOptions().snap_radius_m == mission_module._SNAP_RADIUS_M
