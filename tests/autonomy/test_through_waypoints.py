"""A mission's intermediate goals are corners rolled through, not places to stop and turn; a path
that turns back on the vehicle is turned onto on the spot, once."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from rollocli.autonomy.pipeline import WAYPOINT_MISS, Outcome, _fillet
from rollocli.cli.main import cli
from rollocli.config import load_mission, load_profile
from rollocli.geometry import yaw_from_quat_xyzw
from rollocli.recording import TOPIC_STATE_TRUTH, read_run
from rollocli.simulation.mission import run_mission

ELL = """\
schema: rollo.mission/1
name: ell
description: Two legs at right angles on an open floor.
mobility: hybrid
known_map: true
time_limit_s: 40.0
tolerance_m: 0.3
world:
  x_m: [-1.5, 4.5]
  y_m: [-1.5, 4.5]
  height_m: 3.0
start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0}
goals:
  - {x_m: 2.5, y_m: 0.0}
  - {x_m: 2.5, y_m: 2.5}
"""


def test_a_right_angle_at_a_waypoint_is_rounded_within_the_tolerance() -> None:
    pts = np.array(
        [[x, 0.0, 0.2] for x in np.arange(0.0, 2.51, 0.25)]
        + [[2.5, y, 0.2] for y in np.arange(0.25, 2.01, 0.25)]
    )
    w = 10  # (2.5, 0): the lattice's node, 4 cm off the goal
    goal = np.array([2.54, 0.0, 0.2])
    rounded = _fillet(pts, w, goal, 0.3)
    miss = np.min(np.linalg.norm(rounded[:, :2] - goal[:2], axis=1))
    assert 0.05 < miss <= WAYPOINT_MISS * 0.3 + 1e-9
    assert len(rounded) > len(pts)  # the arc's points replace the corner's nodes
    # The arc leaves the first leg tangentially and joins the second: headings turn smoothly.
    heading = np.unwrap(np.arctan2(*np.diff(rounded[:, :2], axis=0).T[::-1]))
    assert heading[0] == pytest.approx(0.0, abs=1e-6)
    assert heading[-1] == pytest.approx(np.pi / 2, abs=1e-6)
    # No step sharper than 20° (the arc is drawn about the goal, the legs are the lattice's).
    assert np.max(np.abs(np.diff(heading))) < np.radians(20.0)
    # A hairpin is left as it is (the follower turns it on the spot).
    back = np.array([[x, 0.0, 0.2] for x in (0.0, 0.2, 0.4, 0.6, 0.4, 0.2, 0.0)])
    assert _fillet(back, 3, back[3], 0.3) is back


def test_sim_rolls_through_a_waypoint_without_stopping(tmp_path: Path) -> None:
    mission = tmp_path / "ell.yaml"
    mission.write_text(ELL)
    log = tmp_path / "ell.mcap"
    result = CliRunner().invoke(cli, ["sim", str(mission), "--out", str(log), "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["outcome"] == "goal_reached"
    assert doc["takeoffs"] == 0
    run = read_run(log, topics=["/rollo/state/truth"])
    truth = run.messages("/rollo/state/truth")
    p = np.array([m["p_world_m"] for m in truth])
    v = np.hypot(*np.array([m["v_world_m_s"] for m in truth])[:, :2].T)
    near = np.hypot(p[:, 0] - 2.5, p[:, 1]) < 0.6
    # Planned to the goal only, the vehicle braked there to 0.02 m/s and turned on the spot.
    assert v[near].min() > 0.1
    assert np.hypot(p[:, 0] - 2.5, p[:, 1]).min() < 0.3  # the goal was reached, not cut
    assert doc["energy_j"] == pytest.approx(doc["predicted_energy_j"], rel=0.10)


# The start faces the closed end of a 1.3 m corridor, 60° off its axis; the goal is 3.8 m behind.
ABOUT_TURN = """\
schema: rollo.mission/1
name: about_turn
description: Start facing the closed end of a 1.3 m corridor; the goal is behind.
mobility: roll-only
known_map: true
time_limit_s: 60.0
tolerance_m: 0.3
world:
  x_m: [-0.3, 1.6]
  y_m: [-0.3, 6.3]
  height_m: 2.0
  walls:
    - {from_m: [-0.05, -0.05], to_m: [1.25, -0.05], height_m: 1.5}
    - {from_m: [1.25, -0.05], to_m: [1.25, 6.05], height_m: 1.5}
    - {from_m: [1.25, 6.05], to_m: [-0.05, 6.05], height_m: 1.5}
    - {from_m: [-0.05, 6.05], to_m: [-0.05, -0.05], height_m: 1.5}
start: {x_m: 0.75, y_m: 4.8, yaw_deg: 60.0}
goals:
  - {x_m: 0.6, y_m: 1.0}
"""


@pytest.mark.slow
def test_a_path_that_turns_back_is_turned_onto_once(tmp_path: Path) -> None:
    # The follower used to turn towards its carrot and roll on 25° short of it, still turning at
    # about 70°/s: it swung 42-43° past the corridor's direction (seeds 0, 1), weaved back and
    # used 2.29 / 2.12 kJ. Turning on the spot onto the path's direction until within 10° of it,
    # it swings 25-29° past (the turn's own overshoot) and uses 1.95 / 1.91 kJ.
    path = tmp_path / "about_turn.yaml"
    path.write_text(ABOUT_TURN)
    log = tmp_path / "run.mcap"
    result = run_mission(load_profile(), load_mission(path), seed=0, record_path=log)
    assert result.outcome is Outcome.GOAL_REACHED
    assert result.collisions == 0
    truth = read_run(log, topics=[TOPIC_STATE_TRUTH]).messages(TOPIC_STATE_TRUTH)
    yaw_deg = np.degrees(np.unwrap([yaw_from_quat_xyzw(m["q_wb_xyzw"]) for m in truth]))
    # The turn is clockwise from 60° onto the corridor's -90°: how far past it the heading goes.
    swing_past_deg = -90.0 - float(yaw_deg.min())
    assert swing_past_deg < 35.0
