"""Collisions found on missions nobody here wrote (bench/unseen_missions.py, issue 10 failure B).

Both open ones had one cause: on a known map, rays carved the prior's voxels that a solid only
partly fills, so the run's map became *less* than the truth it started from.

* Generated seed 20 (a room with a divider): rays passing the divider's end cleared the voxel
  its last 2.4 cm stand in; the plan then kept the 0.39 m radius from a face a voxel short of the
  real one, 0.036 m of true clearance, and the vehicle, 0.07 m off its path at 0.6 m/s, hit the
  end (sim seeds 1 and 2 at 4.9 s).
* Generated seed 86 (a room with a 0.2 m platform): grazing rays ending a centimetre low (range
  noise) ran on through the top voxel of the platform's rim; the support map read two 0.1 m
  steps, A* rolled up a ramp the wheels cannot climb, and the vehicle looped until the time-out
  (every sim seed) and then hit something.

The rule (``OccupancyMap.keep_known``, called by the Mapper on a prior): a known map's solids are
there, rays add to them and never carve them. The unit tests check it against the geometry's
own truth (the map's clearance never exceeds the true one; a platform's rim keeps its height),
with the same rays carving a map without the rule, so they can fail.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from bench.unseen_missions import generate
from rollocli.config import load_mission, load_profile
from rollocli.config.envelope import VehicleEnvelope
from rollocli.errors import ConfigError
from rollocli.geometry.shapes import Box
from rollocli.mapping import Mapper, OccupancyMap
from rollocli.mapping.support import SupportMap

PROFILE = load_profile()
ENVELOPE = VehicleEnvelope.from_profile(PROFILE)
BOUNDS = ((0.0, 0.0, 0.0), (6.0, 4.0, 2.0))
STEP_M = 0.15  # the pipeline's SUPPORT_STEP_M


def _support(m: OccupancyMap) -> SupportMap:
    return SupportMap.from_occupancy(
        m, ENVELOPE.rolling_radius_m, ENVELOPE.rolling_height_m, STEP_M
    )


def _clearance_m(s: SupportMap, xy_m: tuple[float, float]) -> float:
    i, j = s.cell_of(np.array(xy_m))
    return float(s.distance_m[i, j])


def _run_map(boxes: list[Box]) -> tuple[OccupancyMap, OccupancyMap]:
    """The Mapper's run map over a known prior, and a plain copy of the prior (no rule)."""
    prior = OccupancyMap.from_boxes(boxes, BOUNDS, 0.1, walled=True)
    return Mapper(BOUNDS, PROFILE, 0.1, prior=prior).global_map, prior.copy()


def _scan(maps: tuple[OccupancyMap, ...], origin: list[float], ends: np.ndarray) -> None:
    for _ in range(20):  # 2 s of scans at 10 Hz
        for m in maps:
            m.integrate_rays(np.array(origin), ends)


def _pass_by(maps: tuple[OccupancyMap, ...], y_m: float) -> None:
    """Level rays along x at every layer up to 0.6 m, at ``y_m``: a lidar's fan, rolled past."""
    for z in np.arange(0.05, 0.6, 0.1):
        _scan(maps, [0.5, y_m, z], np.array([[5.5, y_m, z]]))


def test_rays_passing_a_dividers_end_do_not_give_the_map_more_room_than_the_truth() -> None:
    # The divider's end is 2.4 cm into the voxel [2.0, 2.1) in y (seed 20's was 2.4 cm too).
    end_y = 2.024
    divider = Box(center_m=(3.0, end_y / 2.0, 0.5), size_m=(0.15, end_y, 1.0))
    kept, carved = _run_map([divider])
    # Rays 1-6 cm past the end, to returns on the far side.
    for y in np.linspace(2.034, 2.094, 4):
        _pass_by((kept, carved), float(y))
    probe = (3.05, 2.45)  # a cell centre 0.426 m from the end, as seed 20's path row
    truth = probe[1] - end_y
    assert _clearance_m(_support(kept), probe) <= truth
    # Without the rule the same rays clear the end's voxel: the map says 0.45 m.
    assert _clearance_m(_support(carved), probe) > truth


def test_rays_grazing_a_platform_do_not_turn_its_rim_into_a_ramp() -> None:
    top = 0.2  # over the wheels' 0.15 m step: the rim is an edge
    platform = Box(center_m=(3.5, 2.0, top / 2.0), size_m=(2.0, 2.0, top))
    kept, carved = _run_map([platform])
    # Returns on the top, a centimetre low (range noise), from the lidar 0.35 m up, 2 m away.
    xs = np.linspace(2.6, 4.4, 10)
    ends = np.array([[x, y, top - 0.01] for x in xs for y in (1.8, 2.0, 2.2)])
    _scan((kept, carved), [0.6, 2.0, 0.35], ends)
    rim = [np.array([2.55, y]) for y in (1.85, 2.05, 2.15)]
    s = _support(kept)
    for p in rim:
        i, j = s.cell_of(p)
        assert s.height_m[i, j] == pytest.approx(top)
        assert s.edge[i, j]
    # Without the rule the rim's top voxel is carved: a 0.1 m step the planner would roll up.
    c = _support(carved)
    assert any(float(c.height_at(p)) < top - 0.05 for p in rim)


def test_rays_still_add_what_a_known_map_does_not_hold() -> None:
    kept, _ = _run_map([Box(center_m=(1.0, 1.0, 0.5), size_m=(0.2, 0.2, 1.0))])
    hidden = np.array([[4.55, y, z] for y in np.linspace(1.5, 2.5, 11) for z in (0.25, 0.35)])
    _scan((kept,), [1.5, 2.0, 0.3], hidden)
    assert kept.occupied[tuple(kept.index_of(np.array([4.55, 2.0, 0.3])))]
    assert _clearance_m(_support(kept), (4.25, 2.05)) < ENVELOPE.rolling_radius_m


def test_a_copy_of_the_run_map_keeps_the_rule() -> None:
    kept, _ = _run_map([Box(center_m=(3.0, 1.012, 0.5), size_m=(0.15, 2.024, 1.0))])
    other = kept.copy()
    assert other.known is not None
    assert kept.known is not None
    assert np.array_equal(other.known, kept.known)
    _pass_by((other,), 2.06)
    assert other.occupied[tuple(other.index_of(np.array([3.0, 2.05, 0.3])))]


def test_the_sim_rolls_past_a_dividers_end_without_cutting_into_it(tmp_path: Path) -> None:
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415 (pybullet)

    mission = load_mission(generate(20).write(tmp_path))
    mission.check_against(PROFILE)
    result = run_mission(PROFILE, mission, seed=1)  # collided at 4.9 s before the rule
    assert result.collisions == 0
    assert result.outcome.value == "goal_reached"
    assert result.takeoffs == 0


# Generated seed 79 (issue 10, B), its start corridor widened from 1.10 m (refused by the
# checks since the passage rule: a route needs 1.10 m plus, here, nothing of the 0.15 m buffer)
# to 1.15 m, so the mission is accepted. The plan hops the 0.25 m obstacle in the 1.075 m
# corridor east of the 2 m box (x 2.415-3.49; 1.0 m of free voxels on the map). It collided on
# sim seeds 0-2 three ways: a take-off requested 0.15 m off its spot, 0.35 m from the box's
# corner, sat 3.4 s on its wheels under a lidar voxel beside the corner (0.175 m of room) and
# lifted off towards the box; the flight swung 0.29 m across the corridor at 1.4 m/s into the
# box's face; its nodes sat 0.45 m from the box (6 cm of spare). Now the take-off waits for a
# column the lattice's rule clears (autonomy/flight_track.takeoff_column_clear) and flying nodes
# are centred in their free band (planning/global_planner.centred_flight_nodes, 11 cm each
# side): sim seeds 1-5 reach the goal (2 is run here). Seed 0 still hits the box's face 0.7 s
# after its take-off: the flight follows the chosen primitive where the straight line to the
# local goal is not clear on the map (a noisy voxel beside the face), and the primitive swung
# it 0.1 m towards the box (xfail, strict: it turns XPASS when fixed). Tracking the path
# instead (branch hA-track) did not clear seed 0 and cost a wall hit on the test course.
CORNER_79 = """\
schema: rollo.mission/1
name: unseen_79_wider
mobility: hybrid
known_map: true
safety_buffer_m: 0.15
time_limit_s: 100.0
world:
  x_m: [-2.585, 3.79]
  y_m: [-3.475, 2.037]
  height_m: 3.0
  walls:
    - {from_m: [-2.335, -3.225], to_m: [3.54, -3.225], height_m: 2.0}
    - {from_m: [3.54, -3.225], to_m: [3.54, 1.787], height_m: 2.0}
    - {from_m: [3.54, 1.787], to_m: [-2.335, 1.787], height_m: 2.0}
    - {from_m: [-2.335, 1.787], to_m: [-2.335, -3.225], height_m: 2.0}
  boxes:
    - {center_m: [-1.435, -1.275], size_m: [1.7, 3.8], height_m: 2.0}
    - {center_m: [0.915, 0.575], size_m: [3.0, 0.1], height_m: 2.0}
    - {center_m: [1.515, -0.775], size_m: [1.8, 2.6], height_m: 2.0}
  obstacles:
    - {center_m: [3.331, -1.292], size_m: [0.319, 0.233], height_m: 0.25, removable: false}
start: {x_m: 0.0, y_m: 0.0, yaw_deg: -138.069}
goals: [{x_m: -1.735, y_m: 1.187}]
"""


def test_seed_79s_start_corridor_is_refused_by_the_checks(tmp_path: Path) -> None:
    # As generated (1.10 m between the boxes at the start): the plan rolls it, and a sim without
    # the checks hit the east box's corner (0.515, -2.075) on 3 of 3 seeds, the centre 0.37 m
    # from it on a path 0.42 m off. The checks keep the start's passage: refused.
    path = generate(79).write(tmp_path)
    with pytest.raises(ConfigError, match="no room to start from"):
        load_mission(path).check_against(PROFILE)


@pytest.mark.slow
@pytest.mark.parametrize(
    "sim_seed",
    [
        pytest.param(
            0,
            marks=pytest.mark.xfail(
                strict=True, raises=AssertionError, reason="issue 10 B: the follower, see above"
            ),
        ),
        2,
    ],
)
def test_a_hop_along_a_corridor_a_little_wider_than_the_vehicle_does_not_hit_it(
    tmp_path: Path, sim_seed: int
) -> None:
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415 (pybullet)

    path = tmp_path / "corner.yaml"
    path.write_text(CORNER_79, encoding="utf-8")
    mission = load_mission(path)
    mission.check_against(PROFILE)
    result = run_mission(PROFILE, mission, seed=sim_seed)
    assert result.collisions == 0
    assert result.outcome.value == "goal_reached"


# Generated seed 42 (issue 10, B: "a descent after a 1.4 m hop" collided on 2026-12-16): it
# reaches the goal on sim seeds 0-6 on main and 0-2 on b436aad (before issue 10 J), the
# envelope never within 0.15 m of a solid on seeds 0-2. Kept as a regression test.
@pytest.mark.slow
def test_the_hop_over_seed_42s_tall_box_lands_without_hitting_it(tmp_path: Path) -> None:
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415 (pybullet)

    mission = load_mission(generate(42).write(tmp_path))
    mission.check_against(PROFILE)
    result = run_mission(PROFILE, mission, seed=0)
    assert result.collisions == 0
    assert result.outcome.value == "goal_reached"
    assert result.takeoffs == 1
