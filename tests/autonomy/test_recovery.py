"""The stuck-vehicle recovery (rollocli/autonomy/recovery.py): its rule, and a wedge it frees.

The rule is tested on a scripted vehicle (the recovery sees only the Vehicle interface, so it
cannot tell this fake from the plant or a MAVLink link); the wedge on the pybullet plant.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from rollocli.autonomy.pipeline import Autonomy, Outcome
from rollocli.autonomy.recovery import (
    BACK_OUT_M,
    BACK_OUT_TIMEOUT_S,
    STUCK_AFTER_S,
    UNTURN_RAD,
    UNTURN_TIMEOUT_S,
    Recovery,
)
from rollocli.autonomy.runner import SimClock, run
from rollocli.config import load_mission, load_profile
from rollocli.control import HybridController, MotionSetpoint
from rollocli.geometry import quat_from_euler_xyzw
from rollocli.mapping import MapView, OccupancyMap
from rollocli.vehicle import AttitudeTarget, Mode, StateEstimate
from tests.support import SensorlessVehicle

# A hairpin's east end (the test course's corridor 1 and its turn north), walls 1.5 m high.
HAIRPIN = """\
schema: rollo.mission/1
name: hairpin_wedge
description: The east end of a hairpin; the vehicle starts pressed against its end wall.
mobility: hybrid
obstacles: false
known_map: true
time_limit_s: {limit}
tolerance_m: 0.3
world:
  x_m: [-0.3, 4.7]
  y_m: [-0.3, 3.0]
  height_m: 2.0
  walls:
    - {{from_m: [-0.05, -0.05], to_m: [4.45, -0.05], height_m: 1.5}}
    - {{from_m: [4.45, -0.05], to_m: [4.45, 2.6], height_m: 1.5}}
    - {{from_m: [1.25, 1.25], to_m: [3.15, 1.25], height_m: 1.5}}
start: {{x_m: {x}, y_m: {y}, yaw_deg: {yaw}}}
goals:
  - {{x_m: 3.8, y_m: 2.2}}
"""

RATE_HZ = 10.0  # the local planner's rate


def _mission_file(
    tmp_path: Path, x: float = 2.0, y: float = 0.6, yaw: float = 0.0, limit_s: float = 30.0
) -> Path:
    path = tmp_path / "hairpin.yaml"
    path.write_text(HAIRPIN.format(x=x, y=y, yaw=yaw, limit=limit_s), encoding="utf-8")
    return path


class Scripted(SensorlessVehicle):
    """A vehicle that is wherever the test puts it, whatever it is told."""

    def __init__(self) -> None:
        self.t_s = 0.0
        self.p = np.array([2.0, 0.6, 0.2])
        self.yaw = 0.0
        self.sent: list[AttitudeTarget] = []

    def time_s(self) -> float:
        return self.t_s

    def estimate(self) -> StateEstimate | None:
        q = quat_from_euler_xyzw(0.0, 0.0, self.yaw)
        return StateEstimate(self.t_s, self.p.copy(), np.zeros(3), q, np.zeros(3))

    def send_attitude_target(self, target: AttitudeTarget) -> None:
        self.sent.append(target)


def _autonomy(tmp_path: Path, vehicle: Scripted) -> Autonomy:
    profile = load_profile()
    mission = load_mission(str(_mission_file(tmp_path)))
    a = Autonomy(vehicle, profile, mission, HybridController(profile, Mode.ROLLING))
    grid = OccupancyMap.from_boxes(mission.boxes(), mission.bounds_m, 0.1)
    a._view = MapView.build(grid, 0.39, 0.45, 0.15, 0.225)
    return a


def _drive(
    a: Autonomy,
    v: Scripted,
    seconds: float,
    setpoint: Callable[[float, Scripted], MotionSetpoint],
    move: Callable[[Scripted], None] | None = None,
) -> list[str]:
    """Run the wrapped local step at 10 Hz for ``seconds``; return the recovery's events."""

    def local_step(t_s: float) -> None:
        a._setpoint = setpoint(t_s, v)

    step = a.recovery.wrap(local_step)
    start = len(a.progress.events)
    for _ in range(round(seconds * RATE_HZ)):
        v.t_s += 1.0 / RATE_HZ
        if move is not None:
            move(v)
        step(v.t_s)
    return [text for _, text in a.progress.events[start:]]


def _carrot(t_s: float, v: Scripted) -> MotionSetpoint:
    """The rolling follower's set-point: a carrot 0.3 m ahead, no heading."""
    ahead = v.p + 0.3 * np.array([math.cos(v.yaw), math.sin(v.yaw), 0.0])
    z = np.zeros(3)
    return MotionSetpoint(t_s, ahead, z, z, None, None, False, Mode.ROLLING)


def _spot_turn(t_s: float, v: Scripted) -> MotionSetpoint:
    """A turn on the spot to north, where the vehicle is."""
    return MotionSetpoint.hold(t_s, v.p, Mode.ROLLING, yaw_rad=math.pi / 2)


def test_a_wedged_turn_on_the_spot_backs_out_after_the_stuck_time(tmp_path: Path) -> None:
    v = Scripted()
    a = _autonomy(tmp_path, v)
    before = _drive(a, v, STUCK_AFTER_S - 0.3, _spot_turn)
    assert before == []
    events = _drive(a, v, 0.6, _spot_turn)
    assert len(events) == 1
    assert events[0].startswith("stuck: no progress for 5.0 s of commanded a 90° turn")
    assert a.recovery.backing_out
    # First it turns back the other way (the turn asked was to the left), where it is.
    sp = a._setpoint
    assert sp is not None
    assert sp.yaw_rad == pytest.approx(-UNTURN_RAD)
    assert np.allclose(sp.p_world_m[:2], [2.0, 0.6])
    # This vehicle turns nowhere: after UNTURN_TIMEOUT_S the straight part starts, straight
    # backwards (west, the way it came: the corridor is clear there), its heading held.
    events = _drive(a, v, UNTURN_TIMEOUT_S, _spot_turn)
    assert events == ["backing out 0.35 m backwards to (1.65, 0.60)"]
    sp = a._setpoint
    assert sp is not None
    assert sp.yaw_rad == pytest.approx(0.0)
    assert sp.p_world_m[0] == pytest.approx(2.0 - BACK_OUT_M)
    assert sp.p_world_m[1] == pytest.approx(0.6)
    assert sp.mode is Mode.ROLLING


def test_slow_motion_and_slow_turns_are_progress(tmp_path: Path) -> None:
    v = Scripted()
    a = _autonomy(tmp_path, v)

    def creep(veh: Scripted) -> None:  # the speed planner's floor, 0.05 m/s
        veh.p = veh.p + np.array([0.05 / RATE_HZ, 0.0, 0.0])

    assert _drive(a, v, 20.0, _carrot, creep) == []

    def turn(veh: Scripted) -> None:  # PX4's slowest turns on the spot seen, 7°/s
        veh.yaw += math.radians(7.0) / RATE_HZ

    v2 = Scripted()
    a2 = _autonomy(tmp_path, v2)
    assert _drive(a2, v2, 10.0, _spot_turn, turn) == []


def test_a_hold_where_the_vehicle_is_commands_nothing(tmp_path: Path) -> None:
    v = Scripted()
    a = _autonomy(tmp_path, v)
    # Waiting at a take-off spot for the plan to be confirmed: a hold, heading kept.
    events = _drive(a, v, 20.0, lambda t, veh: MotionSetpoint.hold(t, veh.p, Mode.ROLLING, 0.0))
    assert events == []


def test_a_back_out_that_gets_nowhere_tries_the_other_way_next(tmp_path: Path) -> None:
    v = Scripted()
    a = _autonomy(tmp_path, v)
    events = _drive(a, v, STUCK_AFTER_S + UNTURN_TIMEOUT_S + BACK_OUT_TIMEOUT_S + 0.3, _spot_turn)
    assert any(e.startswith("back-out ended") for e in events)
    # Stuck again at the same place: this time forwards (east).
    events = _drive(a, v, STUCK_AFTER_S + UNTURN_TIMEOUT_S + 0.2, _spot_turn)
    assert events[-1] == "backing out 0.35 m forwards to (2.35, 0.60)"
    sp = a._setpoint
    assert sp is not None
    assert sp.p_world_m[0] == pytest.approx(2.0 + BACK_OUT_M)


def test_a_back_out_that_moves_ends_and_replans(tmp_path: Path) -> None:
    v = Scripted()
    a = _autonomy(tmp_path, v)
    _drive(a, v, STUCK_AFTER_S + 0.2, _spot_turn)
    assert a.recovery.backing_out
    replans = a.progress.replans

    def obey(veh: Scripted) -> None:  # turn at 60°/s, roll towards the set-point at 0.2 m/s
        sp = a._setpoint
        assert sp is not None
        if sp.yaw_rad is not None:
            e = math.atan2(math.sin(sp.yaw_rad - veh.yaw), math.cos(sp.yaw_rad - veh.yaw))
            veh.yaw += max(-1.0, min(1.0, e)) / RATE_HZ
        d = np.asarray(sp.p_world_m) - veh.p
        d[2] = 0.0
        n = float(np.linalg.norm(d))
        if n > 1e-6:
            veh.p = veh.p + d / n * min(n, 0.2 / RATE_HZ)

    events = _drive(a, v, 3.0, _spot_turn, obey)
    assert any(e.startswith("back-out done") for e in events), events
    assert not a.recovery.backing_out
    assert a.progress.replans == replans + 1  # replanned from where it backed out to
    # Turned back 40° to the right, then straight backwards from there.
    assert v.yaw == pytest.approx(-UNTURN_RAD, abs=math.radians(10.0))
    back = np.array([math.cos(v.yaw), math.sin(v.yaw)])
    assert float((v.p[:2] - [2.0, 0.6]) @ back) < -0.7 * BACK_OUT_M


def _wedge_run(tmp_path: Path, limit_s: float) -> tuple[Outcome, list[str]]:
    """The hairpin mission on the pybullet plant, the vehicle starting pressed against the end
    wall, turned 30° off the corridor: the way PX4 left it after braking late.

    The run has no collision stop: ``rollo fly`` has none either (a real vehicle touching a wall
    goes on), and the wedge is exactly a vehicle touching a wall that cannot turn free.
    """
    from rollocli.simulation.session import SimSession  # noqa: PLC0415  (pybullet)

    profile = load_profile()
    mission = load_mission(str(_mission_file(tmp_path, x=4.1, y=0.6, yaw=-30.0, limit_s=limit_s)))
    x, y, z = mission.start_p_world_m
    session = SimSession(
        profile,
        mission.boxes(),
        seed=0,
        start_p_world_m=(x, y, z + profile.wheels.radius_m),
        start_yaw_rad=mission.start_yaw_rad,
        lidar=True,
        initial_mode=Mode.ROLLING,
    )
    try:
        a = Autonomy(session.plant, profile, mission, session.controller)
        outcome = run(
            a,
            session.plant,
            SimClock(),
            time_limit_s=mission.time_limit_s,
            scheduler=session.scheduler,
            control=session.control,
        )
    finally:
        session.close()
    return outcome, [text for _, text in a.progress.events]


def test_the_plant_wedged_at_a_wall_end_backs_out_and_reaches_the_goal(tmp_path: Path) -> None:
    outcome, events = _wedge_run(tmp_path, 30.0)
    stuck = [e for e in events if e.startswith("stuck:")]
    assert stuck, events
    assert any(e.startswith("back-out") for e in events), events
    assert outcome is Outcome.GOAL_REACHED, events


def test_without_the_recovery_the_same_start_stays_wedged(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The control for the test above: the scenario really wedges (free, the goal is 8 s away)."""
    monkeypatch.setattr(Recovery, "wrap", lambda self, step: step)
    outcome, events = _wedge_run(tmp_path, 20.0)
    assert outcome is Outcome.TIMEOUT, events
