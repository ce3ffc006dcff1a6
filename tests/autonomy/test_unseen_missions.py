"""Missions nobody here wrote (bench/unseen_missions.py): what must hold on any of them.

The generator writes missions as a stranger would; its oracle decides from the geometry alone
(its own raster search, not rollo's planner) where the decision is clear-cut: ``roll`` (a ground
route, not much longer: no take-off), ``fly`` (no ground route even for a vehicle smaller than
rollo's, a flight route for a larger one: at least one take-off) or ``refuse`` (no route even for
the smaller vehicle: one ``error:`` line, exit 2). Only those are asserted here; the bench runs
the sims over seeds and prints the rest.
"""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from bench.unseen_missions import Generated, generate
from rollocli.autonomy.estimate import estimate_mission
from rollocli.config import load_mission, load_profile
from rollocli.config.envelope import VehicleEnvelope
from rollocli.errors import ConfigError
from rollocli.planning import NoPathError

PROFILE = load_profile()
ROOT = Path(__file__).resolve().parents[2]

# The oracle's verdicts on generator seeds 0-39 (asserted first: a change to the generator that
# changes them must update these lists, not silently test other missions).
ROLL = [1, 2, 3, 4, 5, 8, 9, 10, 11, 13, 17, 20, 23, 27, 33, 34]
FLY = [0, 12, 15, 18, 19, 28, 29, 32, 35]
FLY_ONLY = [6, 7, 37, 38]
REFUSE = [16, 31]

# Generator seeds today's main fails for a real reason, each with its strict xfail (none known
# now; the open collision case is in test_unseen_collisions.py).
KNOWN_BUGS: dict[int, str] = {}


@functools.cache
def _generated(seed: int) -> Generated:
    return generate(seed)


def _cases(seeds: list[int]) -> list[object]:
    return [
        pytest.param(
            s, marks=pytest.mark.xfail(strict=True, raises=NoPathError, reason=KNOWN_BUGS[s])
        )
        if s in KNOWN_BUGS
        else s
        for s in seeds
    ]


def _load(seed: int, tmp_path: Path) -> tuple[Generated, object]:
    gen = _generated(seed)
    mission = load_mission(gen.write(tmp_path))  # a valid file is accepted
    return gen, mission


@pytest.mark.parametrize("seed", ROLL + FLY + FLY_ONLY + REFUSE)
def test_the_generator_is_stable_and_its_files_load(seed: int, tmp_path: Path) -> None:
    gen, _ = _load(seed, tmp_path)
    expected = "roll" if seed in ROLL else "refuse" if seed in REFUSE else "fly"  # FLY and FLY_ONLY
    assert gen.verdict.decision == expected, gen.verdict.why
    assert (gen.doc["mobility"] == "fly-only") == (seed in FLY_ONLY)


@pytest.mark.parametrize("seed", _cases(ROLL + FLY + FLY_ONLY))
def test_a_mission_with_a_route_is_accepted_and_planned_as_the_geometry_says(
    seed: int, tmp_path: Path
) -> None:
    gen = _generated(seed)
    mission = load_mission(gen.write(tmp_path))
    mission.check_against(PROFILE)  # raises ConfigError on a refusal
    estimate = estimate_mission(mission, PROFILE)  # raises NoPathError
    takeoffs = sum(leg.takeoffs for leg in estimate.legs)
    modes = {n[3].value for leg in estimate.legs for n in leg.nodes}
    if seed in ROLL:
        assert takeoffs == 0, gen.verdict.why
        assert modes == {"rolling"}
    elif seed in FLY:
        assert takeoffs >= 1, gen.verdict.why
    else:  # fly-only: the plan starts in the air and never rolls
        assert modes == {"flying"}


@pytest.mark.parametrize("seed", REFUSE)
def test_a_mission_without_a_route_is_refused_by_the_checks(seed: int, tmp_path: Path) -> None:
    gen = _generated(seed)
    mission = load_mission(gen.write(tmp_path))
    # A goal cut off, or a start with no room for the planner to start from (h6-envelope).
    with pytest.raises(ConfigError, match=r"not reachable|no room to start from"):
        mission.check_against(PROFILE)


def test_rollo_plan_refuses_a_mission_without_a_route_in_one_line(tmp_path: Path) -> None:
    path = _generated(REFUSE[0]).write(tmp_path)
    p = subprocess.run(
        [sys.executable, "-m", "rollocli", "plan", str(path), "--out", str(tmp_path / "p.png")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        check=False,
        timeout=120,
    )
    lines = [s for s in p.stderr.splitlines() if s.strip() and not s.startswith("warning:")]
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("error: ")
    assert "not reachable" in lines[0]
    assert "Traceback" not in p.stderr


def test_a_corridor_the_checks_accept_is_one_the_planner_can_roll(tmp_path: Path) -> None:
    # A stranger's 0.9 m corridor, roll-only: the README promises exit 2 for a corridor
    # narrower than the vehicle and its buffer. Either the checks refuse it, or it is planned.
    path = tmp_path / "narrow.yaml"
    path.write_text(
        "schema: rollo.mission/1\nname: narrow\nmobility: roll-only\nsafety_buffer_m: 0.1\n"
        "world:\n  x_m: [-0.3, 8.3]\n  y_m: [-0.3, 1.2]\n  height_m: 2.0\n"
        "  walls:\n"
        "    - {from_m: [-0.05, -0.05], to_m: [8.05, -0.05], height_m: 1.5}\n"
        "    - {from_m: [-0.05, 0.95], to_m: [8.05, 0.95], height_m: 1.5}\n"
        "start: {x_m: 1.0, y_m: 0.45}\ngoals: [{x_m: 7.0, y_m: 0.45}]\n",
        encoding="utf-8",
    )
    mission = load_mission(path)
    try:
        mission.check_against(PROFILE)
    except ConfigError:
        return  # refused at load: the promise kept
    estimate = estimate_mission(mission, PROFILE)
    assert sum(leg.takeoffs for leg in estimate.legs) == 0


# Fixed by h7-climb (planning/primitives.py climb_in_place; pipeline.py _flight_stop_m over the
# landing spot):
# the global plan climbs vertically in front of the wall, and the primitives now can too.
@pytest.mark.slow
def test_the_sim_hops_a_wall_it_cannot_roll_round(tmp_path: Path) -> None:
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415 (pybullet)

    path = tmp_path / "wall.yaml"
    path.write_text(
        "schema: rollo.mission/1\nname: hop_a_wall\ntime_limit_s: 45.0\n"
        "world:\n  x_m: [-0.3, 8.3]\n  y_m: [-0.3, 1.9]\n  height_m: 2.5\n"
        "  walls:\n"
        "    - {from_m: [-0.05, -0.05], to_m: [8.05, -0.05], height_m: 1.5}\n"
        "    - {from_m: [-0.05, 1.65], to_m: [8.05, 1.65], height_m: 1.5}\n"
        "    - {from_m: [4.0, -0.05], to_m: [4.0, 1.65], height_m: 1.5}\n"
        "start: {x_m: 1.5, y_m: 0.8}\ngoals: [{x_m: 6.5, y_m: 0.8}]\n",
        encoding="utf-8",
    )
    mission = load_mission(path)
    mission.check_against(PROFILE)
    result = run_mission(PROFILE, mission, seed=0)
    assert result.outcome.value == "goal_reached"
    assert result.collisions == 0
    assert result.takeoffs >= 1
    # The descent in place on the far side is flown, not braked against: braking on the
    # horizontal distance to the landing spot (none left above it), the vehicle rose to 2.3 m
    # and spent 16.8 kJ on a 5.7 kJ plan (6.8 kJ now).
    assert result.predicted_energy_j is not None
    assert result.energy_j < 1.3 * result.predicted_energy_j


# Fixed by h2-energy (planning/speed.py rolling_speed_plan start_heading_rad): the plan turns
# on the spot from the mission's start heading.
def test_a_start_facing_away_from_the_route_costs_its_turn_in_the_plan(tmp_path: Path) -> None:
    text = (ROOT / "missions" / "open_floor.yaml").read_text(encoding="utf-8")
    assert "yaw_deg: 0.0}" in text
    plans = {}
    for yaw in (0, 180):
        path = tmp_path / f"facing_{yaw}.yaml"
        path.write_text(text.replace("yaw_deg: 0.0}", f"yaw_deg: {yaw}.0}}"), encoding="utf-8")
        plans[yaw] = estimate_mission(load_mission(path), PROFILE)
    assert plans[180].turn_rad > plans[0].turn_rad + 3.0
    assert plans[180].energy_j > plans[0].energy_j


# Fixed by h8-border (mapping: a mission's map is walled at its x/y bounds, OccupancyMap.walls_m):
# the 0.6 m gap between the box and the edge is too narrow, the plan flies over the box.
def test_a_plan_keeps_the_vehicle_inside_an_open_world(tmp_path: Path) -> None:
    path = tmp_path / "edge.yaml"
    path.write_text(
        "schema: rollo.mission/1\nname: box_near_the_edge\n"
        "world:\n  x_m: [0, 8]\n  y_m: [0, 4]\n  height_m: 3.0\n"
        "  boxes: [{center_m: [4, 1.7], size_m: [1, 3.4], height_m: 1.5}]\n"
        "start: {x_m: 1, y_m: 2}\ngoals: [{x_m: 7, y_m: 2}]\n",
        encoding="utf-8",
    )
    mission = load_mission(path)
    mission.check_against(PROFILE)
    nodes = [n for leg in estimate_mission(mission, PROFILE).legs for n in leg.nodes]
    radius = VehicleEnvelope.from_profile(PROFILE).radius_m
    assert all(0.0 + radius <= x <= 8.0 - radius for x, *_ in nodes)
    assert all(0.0 + radius <= y <= 4.0 - radius for _, y, *_ in nodes)


# Fixed by h1-ceiling (issue 10, J): the take-off and every climb are braked by the room the map
# measures above (control/takeoff.py stopping_speed_m_s, pipeline.py _top_z_at); flight layers
# every 0.1 m fly the gap at 0.85 m, a voxel under the ceiling (planning/lattice.py); the flight
# heads along the path where its line is clear (pipeline.py _flight_aim). It used to hit the
# ceiling after the take-off (0.025 m of envelope to spare at 0.95 m, 1 m/s at the take-off's end).
@pytest.mark.slow
@pytest.mark.parametrize("sim_seed", [0, 1])
def test_the_sim_flies_a_low_gap_under_a_ceiling_without_hitting_it(
    tmp_path: Path, sim_seed: int
) -> None:
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415 (pybullet)

    mission = load_mission(_generated(51).write(tmp_path))
    mission.check_against(PROFILE)
    result = run_mission(PROFILE, mission, seed=sim_seed)
    assert result.collisions == 0
    assert result.outcome.value == "goal_reached"
    assert result.takeoffs == 1


# Issue 10: the mission checks accepted these generated missions and the planner found no path
# (``rollo plan`` passed the checks, then failed with "no path"). Each seed is one class; the
# checks now refuse where the planner does, with the planner's own rule.
ACCEPTED_WITHOUT_A_PATH = {
    # A platform goal 0.64-0.68 m under the ceiling: the flight band fits above the platform's
    # top, no take-off column does, so there is no landing. The checks joined the flying cells
    # to the platform's rolling cells where they touched; they now meet only at a column's base.
    166: ("hybrid", r"goals\[1\]: not reachable rolling or flying"),
    245: ("hybrid", r"goals\[1\]: not reachable rolling or flying"),
    # A roof 0.475 m over the floor (buffer 0.05 m): 0.4 m of free voxels, under the 0.45 m
    # the support map rolls under. The checks read the exact underside.
    359: ("hybrid", r"goals\[3\]: not reachable rolling or flying"),
}


@pytest.mark.parametrize("seed", sorted(ACCEPTED_WITHOUT_A_PATH))
def test_the_checks_refuse_where_the_planner_finds_no_path(seed: int, tmp_path: Path) -> None:
    from rollocli.autonomy.pipeline import plan_mission  # noqa: PLC0415

    mobility, message = ACCEPTED_WITHOUT_A_PATH[seed]
    gen = _generated(seed)
    assert gen.doc["mobility"] == mobility
    mission = load_mission(gen.write(tmp_path))
    with pytest.raises(NoPathError):
        plan_mission(mission, PROFILE)
    with pytest.raises(ConfigError, match=message):
        mission.check_against(PROFILE)


def test_a_platform_under_a_ceiling_is_landed_on_where_a_take_off_column_fits(
    tmp_path: Path,
) -> None:
    # Seed 166 with the ceiling raised until a take-off from the platform's top fits under it:
    # accepted, and planned (the check above is not a blanket refusal of platforms).
    from rollocli.autonomy.pipeline import plan_mission  # noqa: PLC0415

    gen = _generated(166)
    doc = {**gen.doc, "world": {**gen.doc["world"], "ceiling_m": 1.9}}
    path = tmp_path / "raised.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    mission = load_mission(path)
    mission.check_against(PROFILE)
    legs = plan_mission(mission, PROFILE)
    assert legs[-1].nodes[-1][3].value == "rolling"  # landed on the platform


def test_a_roof_is_rolled_under_where_the_planner_rolls(tmp_path: Path) -> None:
    # Seed 359's roof raised to 0.5 m: 0.5 m of free voxels, rolled under (checked and planned).
    from rollocli.autonomy.pipeline import plan_mission  # noqa: PLC0415

    gen = _generated(359)
    world = gen.doc["world"]
    roof = {**world["obstacles"][0], "base_m": 0.5}
    doc = {**gen.doc, "mobility": "roll-only", "world": {**world, "obstacles": [roof]}}
    path = tmp_path / "raised.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")
    mission = load_mission(path)
    mission.check_against(PROFILE)
    plan_mission(mission, PROFILE)


# Generated seeds 0-59 (and 79, 89) x every mobility: what the checks accept, the planner plans
# (none is accepted without a path), and what they refuse it has no path for, but for these:
# passages of 0.9-1.10 m that the lattice plans when its voxels fall well (a node 0.39 m from
# the faces: a few cm to spare), under the 1.10 m it surely plans. Run without the checks, the
# sim hits the corridor on 5 of 6 such missions (43, 123, 142, 289, 316; 343 reaches its goal),
# and 79 is issue 10 B's (test_unseen_collisions.py): the refusal stands until the planner
# keeps a margin it can track.
REFUSED_WITH_A_PATH = {
    (30, "roll-only"),
    (43, "fly-only"),
    (43, "hybrid"),
    (46, "fly-only"),
    (46, "hybrid"),
    (79, "fly-only"),
    (79, "hybrid"),
    (89, "roll-only"),
}


@pytest.mark.parametrize("seed", [*range(60), 79, 89])
def test_the_checks_accept_exactly_what_the_planner_plans(seed: int, tmp_path: Path) -> None:
    from rollocli.autonomy.pipeline import plan_mission  # noqa: PLC0415

    path = _generated(seed).write(tmp_path)
    for mobility in ("hybrid", "roll-only", "fly-only"):
        try:
            load_mission(path, mobility=mobility).check_against(PROFILE)
            accepted = True
        except ConfigError:
            accepted = False
        try:
            plan_mission(load_mission(path, mobility=mobility), PROFILE)
            planned = True
        except NoPathError:
            planned = False
        expected = planned and (seed, mobility) not in REFUSED_WITH_A_PATH
        assert accepted == expected, (mobility, accepted, planned)
