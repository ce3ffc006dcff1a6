"""The one mission runner: how a run ends and how it is paced, on a scripted vehicle.

The vehicle is scripted (no physics), so each test states exactly what the runner sees.
"""

from __future__ import annotations

import numpy as np
import pytest

from rollocli.autonomy import SimClock, WallClock, run
from rollocli.autonomy.pipeline import Autonomy, Outcome
from rollocli.config import load_mission, load_profile
from rollocli.control import HybridController
from rollocli.timing import Scheduler
from rollocli.vehicle import (
    AttitudeTarget,
    Mode,
    StateEstimate,
    Vehicle,
)
from tests.support import SensorlessVehicle

PROFILE = load_profile()
MISSION = load_mission("open_floor")


class ScriptedVehicle(SensorlessVehicle):
    """Sits still at the start; goes inactive after ``active_for`` set-points (a failsafe)."""

    def __init__(self, t0_s: float, active_for: int | None = None) -> None:
        self.t0_s = t0_s
        self.active_for = active_for
        self.sent: list[AttitudeTarget] = []
        self.now_s = t0_s

    @property
    def active(self) -> bool:
        return self.active_for is None or len(self.sent) < self.active_for

    def time_s(self) -> float:
        return self.now_s

    def estimate(self) -> StateEstimate | None:
        return StateEstimate(
            t_s=self.now_s,
            p_world_m=np.array([0.0, 0.0, PROFILE.wheels.radius_m]),
            v_world_m_s=np.zeros(3),
            q_wb_xyzw=np.array([0.0, 0.0, 0.0, 1.0]),
            w_body_rad_s=np.zeros(3),
        )

    def send_attitude_target(self, target: AttitudeTarget) -> None:
        self.sent.append(target)


class FakeWall:
    """A wall clock that only moves when slept on, or when a tick 'takes' ``work_s``."""

    def __init__(self, work_s: float = 0.0) -> None:
        self.now = 100.0
        self.work_s = work_s
        self.sleeps: list[float] = []

    def clock(self) -> float:
        self.now += self.work_s
        return self.now

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now += seconds


def _autonomy(vehicle: Vehicle) -> Autonomy:
    controller = HybridController(PROFILE, Mode.ROLLING)
    return Autonomy(vehicle, PROFILE, MISSION, controller)


def test_the_time_limit_makes_a_timeout_after_exactly_its_ticks() -> None:
    vehicle = ScriptedVehicle(t0_s=0.0)
    autonomy = _autonomy(vehicle)
    outcome = run(autonomy, vehicle, SimClock(), time_limit_s=0.5)
    assert outcome is Outcome.TIMEOUT
    # 0.5 s at the controller's 50 Hz: 25 cycles, each sending one set-point.
    assert len(vehicle.sent) == round(0.5 * PROFILE.rates.controller_hz)


def test_a_vehicle_that_stops_being_active_ends_the_run_without_an_outcome() -> None:
    vehicle = ScriptedVehicle(t0_s=0.0, active_for=7)
    outcome = run(_autonomy(vehicle), vehicle, SimClock(), time_limit_s=10.0)
    assert outcome is Outcome.RUNNING
    assert len(vehicle.sent) == 7


def test_tasks_see_the_vehicles_clock_and_the_wall_clock_paces_each_tick() -> None:
    vehicle = ScriptedVehicle(t0_s=1234.5)
    wall = FakeWall()
    run(_autonomy(vehicle), vehicle, WallClock(wall.clock, wall.sleep), time_limit_s=0.2)
    rate = PROFILE.rates.controller_hz
    # Set-points carry the task's time: the vehicle's clock at the start plus the tick count.
    times = [t.t_s for t in vehicle.sent]
    assert times == pytest.approx([1234.5 + i / rate for i in range(len(times))])
    # With free ticks, every tick waits one period and the run lasts its 0.2 s of wall time.
    assert wall.sleeps == pytest.approx([1 / rate] * round(0.2 * rate))
    assert wall.now == pytest.approx(100.2)


def test_late_ticks_are_not_skipped_the_schedule_catches_up() -> None:
    vehicle = ScriptedVehicle(t0_s=0.0)
    # Each clock reading costs 30 ms against a 20 ms period: the loop never sleeps and never
    # drops a controller cycle.
    wall = FakeWall(work_s=0.030)
    run(_autonomy(vehicle), vehicle, WallClock(wall.clock, wall.sleep), time_limit_s=0.2)
    assert wall.sleeps == []
    assert len(vehicle.sent) == round(0.2 * PROFILE.rates.controller_hz)


def test_the_scheduler_can_start_at_any_time() -> None:
    seen: list[float] = []
    scheduler = Scheduler(50.0, t0_s=10.0)
    scheduler.add("probe", 10.0, seen.append)
    scheduler.run_until(10.5)
    assert scheduler.tick == 25
    assert np.allclose(seen, [10.0, 10.1, 10.2, 10.3, 10.4])
