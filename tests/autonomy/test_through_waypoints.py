"""A mission's intermediate goals are corners rolled through, not places to stop and turn."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from rollocli.autonomy.pipeline import WAYPOINT_MISS, _fillet
from rollocli.cli.main import cli
from rollocli.recording import read_run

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
