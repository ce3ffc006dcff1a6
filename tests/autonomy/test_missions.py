"""``rollo plan`` and ``rollo sim`` end to end: the decisions the missions force."""

from __future__ import annotations

import base64
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from rollocli.cli.main import cli
from rollocli.recording import read_run

SHORT_HOP = """\
schema: rollo.mission/1
name: short_hop
description: A 0.4 m box across a 1.6 m corridor, then the goal.
mobility: {mobility}
obstacles: {obstacles}
known_map: true
time_limit_s: 40.0
world:
  x_m: [-1.0, 4.0]
  y_m: [-0.8, 0.8]
  height_m: 2.0
  walls:
    - {{from_m: [-1.0, -0.85], to_m: [4.0, -0.85], height_m: 1.5, thickness_m: 0.1}}
    - {{from_m: [-1.0, 0.85], to_m: [4.0, 0.85], height_m: 1.5, thickness_m: 0.1}}
  obstacles:
    - {{center_m: [1.3, 0.0], size_m: [0.2, 1.6], height_m: 0.4}}
start: {{x_m: 0.0, y_m: 0.0, yaw_deg: 0.0}}
goals:
  - {{x_m: 2.7, y_m: 0.0}}
"""


def _mission(tmp_path: Path, mobility: str = "hybrid", obstacles: bool = True) -> Path:
    path = tmp_path / f"short_hop_{mobility}_{obstacles}.yaml"
    path.write_text(SHORT_HOP.format(mobility=mobility, obstacles=str(obstacles).lower()))
    return path


def _plan(*args: str) -> dict[str, Any]:
    result = CliRunner().invoke(cli, ["plan", *args, "--json", "--out", "/dev/null"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert isinstance(doc, dict)
    return doc


def test_plan_test_course_hops_the_three_obstacles() -> None:
    hybrid = _plan("test_course")
    clear = _plan("test_course", "--no-obstacles")
    fly = _plan("test_course", "--mobility", "fly-only")
    assert hybrid["takeoffs"] == 3
    assert clear["takeoffs"] == 0
    assert clear["flying_distance_m"] == 0.0
    assert fly["rolling_distance_m"] == 0.0
    energies = [d["estimated_energy_j"] for d in (clear, hybrid, fly)]
    assert energies == sorted(energies)  # rolling < hybrid < flying
    modes = {p[3] for p in hybrid["path"]}
    assert modes == {"rolling", "flying"}
    # A lap of the paper's course is about 18 m.
    assert 15.0 < float(clear["length_m"]) < 24.0


def test_a_fly_only_plan_and_its_run_both_count_the_take_off_they_start_with(
    tmp_path: Path,
) -> None:
    # A fly-only mission starts on the ground and takes off there: one take-off, in the plan
    # (whose path starts in the air) and in the run (whose first mode is taking_off).
    path = _mission(tmp_path, mobility="fly-only")
    plan = _plan(str(path))
    assert {p[3] for p in plan["path"]} == {"flying"}
    assert plan["takeoffs"] == 1
    result = CliRunner().invoke(
        cli, ["sim", str(path), "--out", str(tmp_path / "fly.mcap"), "--json"]
    )
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["outcome"] == "goal_reached"
    assert doc["per_mode"]["rolling"]["distance_m"] < 0.05
    assert doc["takeoffs"] == plan["takeoffs"]


def test_plan_roll_only_with_obstacles_has_no_path() -> None:
    result = CliRunner().invoke(
        cli, ["plan", "test_course", "--mobility", "roll-only", "--out", "/dev/null"]
    )
    assert result.exit_code != 0
    assert result.output.strip().splitlines()[-1].startswith("error: ")


def test_plan_writes_a_picture(tmp_path: Path) -> None:
    out = tmp_path / "plan.png"
    result = CliRunner().invoke(cli, ["plan", "hop_obstacle", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 20_000


def test_sim_rolls_when_it_can(tmp_path: Path) -> None:
    log = tmp_path / "roll.mcap"
    result = CliRunner().invoke(
        cli,
        ["sim", str(_mission(tmp_path, obstacles=False)), "--out", str(log), "--json"],
    )
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["outcome"] == "goal_reached"
    assert doc["takeoffs"] == 0
    assert doc["per_mode"]["flying"]["time_s"] == 0.0
    # Adaptive rolling thrust (the profile's default) rolls well below the paper's fixed-thrust
    # 194.5 W (67 W straight, more while steering).
    assert doc["per_mode"]["rolling"]["mean_power_w"] < 0.7 * 194.5
    # The plan's prediction is close for a straight roll.
    assert doc["energy_j"] == pytest.approx(doc["predicted_energy_j"], rel=0.25)
    run = read_run(log)
    for topic in ("/rollo/plan/global", "/rollo/plan/local", "/rollo/lidar", "/rollo/battery"):
        assert topic in run.topics
    # rollo analyse reads the run back to the same energy.
    analysed = CliRunner().invoke(cli, ["analyse", str(log), "--json"])
    assert analysed.exit_code == 0, analysed.output
    assert json.loads(analysed.stdout)["energy_j"] == pytest.approx(doc["energy_j"], rel=0.02)


def test_sim_hops_an_obstacle_and_lands(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        cli, ["sim", str(_mission(tmp_path)), "--out", str(tmp_path / "hop.mcap"), "--json"]
    )
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["outcome"] == "goal_reached"
    assert doc["takeoffs"] == 1
    assert doc["collisions"] == 0
    assert doc["per_mode"]["flying"]["distance_m"] > 0.3
    # It rolls before the hop and after it. Where the take-off begins is the planner's choice:
    # with flight layers every 0.1 m and the vertical buffer (issue 10, J) the hop keeps a voxel
    # over the box as sensed and takes off 0.2 m sooner (0.86 m rolled in all, was 1.06 m).
    modes = read_run(tmp_path / "hop.mcap", topics=["/rollo/mode", "/rollo/state/truth"])
    t_mode = np.asarray(modes.times_s("/rollo/mode"))
    rolling = np.array([m["mode"] == "rolling" for m in modes.messages("/rollo/mode")])
    t_truth = np.asarray(modes.times_s("/rollo/state/truth"))
    x_m = np.array([m["p_world_m"][0] for m in modes.messages("/rollo/state/truth")])
    t_takeoff = t_mode[np.argmin(rolling)]
    t_landed = t_mode[len(rolling) - np.argmin(rolling[::-1])]
    assert x_m[np.searchsorted(t_truth, t_takeoff)] > 0.15  # from x = 0; the box at 1.2–1.4 m
    assert x_m[-1] - x_m[np.searchsorted(t_truth, t_landed)] > 0.4
    # The map is recorded about once a second as a foxglove.VoxelGrid; the box is in it.
    run = read_run(tmp_path / "hop.mcap", topics=["/rollo/map"])
    maps = run.messages("/rollo/map")
    assert len(maps) >= int(doc["time_s"]) - 1
    grid = maps[-1]
    cells = np.frombuffer(base64.b64decode(grid["data"]), dtype=np.uint8)
    assert cells.size == grid["slice_stride"] * (cells.size // grid["slice_stride"])
    assert grid["slice_stride"] == grid["row_count"] * grid["column_count"]
    occupied = np.argwhere(cells.reshape(-1, grid["row_count"], grid["column_count"]) == 255)
    res = grid["cell_size"]["x"]
    x_m = grid["pose"]["position"]["x"] + (occupied[:, 2] + 0.5) * res
    z_m = grid["pose"]["position"]["z"] + (occupied[:, 0] + 0.5) * res
    in_box = (abs(x_m - 1.3) < 0.15) & (z_m < 0.45)
    assert in_box.sum() > 10
    # The paper's planning figure in Foxglove: the path with its modes, the scored primitives.
    scene = read_run(tmp_path / "hop.mcap", topics=["/rollo/scene"]).messages("/rollo/scene")
    entities = {e["id"]: e for m in scene for e in m["entities"]}
    assert {"world", "vehicle", "global_path", "local_plan"} <= set(entities)
    paths = [e["lines"][0] for m in scene for e in m["entities"] if e["id"] == "global_path"]
    mixed = [p for p in paths if 0 < sum(c["r"] > 0.5 for c in p["colors"]) < len(p["colors"])]
    assert mixed  # before the hop the path is part flown (red), part rolled (blue)
    assert entities["local_plan"]["spheres"][0]["pose"]["position"]["x"] > 0.0


def test_sim_bad_mission_is_one_line_exit_2(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(SHORT_HOP.format(mobility="sideways", obstacles="true"))
    out = subprocess.run(
        [sys.executable, "-m", "rollocli", "sim", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0
    assert "mobility" in out.stderr
    assert "Traceback" not in out.stderr


def test_sim_stops_while_localization_is_lost_then_goes_on(tmp_path: Path) -> None:
    text = SHORT_HOP.format(mobility="hybrid", obstacles="false").replace(
        "time_limit_s: 40.0",
        "time_limit_s: 40.0\nlocalization_failures: [{start_s: 3.0, duration_s: 3.0}]",
    )
    mission = tmp_path / "lost.yaml"
    mission.write_text(text)
    log = tmp_path / "lost.mcap"
    result = CliRunner().invoke(cli, ["sim", str(mission), "--out", str(log), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["outcome"] == "goal_reached"
    run = read_run(log, topics=["/rollo/events", "/rollo/state/truth", "/rollo/state/estimate"])
    texts = [e["text"] for e in run.messages("/rollo/events")]
    assert any("localization lost" in t for t in texts)
    assert any("localization back" in t for t in texts)
    est = run.channel("/rollo/state/estimate")
    assert not est["valid"][(est["t_s"] > 3.5) & (est["t_s"] < 5.5)].any()
    truth = run.channel("/rollo/state/truth")
    # Rolling stops without an estimate: it moves under 10 cm in the last 1.5 s of the outage.
    lost = (truth["t_s"] > 4.5) & (truth["t_s"] < 6.0)
    moved = np.linalg.norm(truth["p_world_m"][lost][-1] - truth["p_world_m"][lost][0])
    assert moved < 0.10
