"""Run the autonomy on a real vehicle in real time (``rollo fly``).

The same pipeline and controller as ``rollo sim``, on the same deterministic scheduler — but its
ticks are paced to the wall clock, and the vehicle (a :class:`~rollocli.link.FlightSession` over
MAVLink) brings its own physics. Times handed to the tasks are the vehicle's clock.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from rollocli.autonomy.loop import ControlLoop
from rollocli.autonomy.pipeline import Autonomy, AutonomyOptions, Outcome
from rollocli.config import Mission, Profile
from rollocli.control import HybridController
from rollocli.recording import TOPIC_STATE_ESTIMATE, Recorder
from rollocli.timing import Scheduler
from rollocli.vehicle import Mode, Vehicle

__all__ = ["run_mission"]


def run_mission(
    vehicle: Vehicle,
    mission: Mission,
    profile: Profile,
    recorder: Recorder | None = None,
    supervisor: object | None = None,
    *,
    options: AutonomyOptions | None = None,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
) -> Outcome:
    """Fly (and roll) a mission on ``vehicle`` until its goals are reached or the vehicle stops.

    Args:
        vehicle: any :class:`Vehicle`; a flight session's ``active`` property (False once its
            supervisor has taken over or finished) ends the run as well.
        mission: the mission (its prior map is the perception a Pixhawk alone offers).
        profile: the vehicle profile.
        recorder: the flight's MCAP (set-points, mode, paths, estimate and battery are added).
        supervisor: unused here (the session applies it to every set-point); accepted so that
            ``rollo fly`` can hand over the same objects whatever runs the mission.
        options: the pipeline's rates.
        clock, sleep: the wall clock and how to wait (tests inject fakes).

    Returns:
        How the mission ended (``RUNNING`` when the vehicle stopped it first).
    """
    del supervisor
    controller = HybridController(profile, Mode.ROLLING if profile.has_wheels else None)
    autonomy = Autonomy(vehicle, profile, mission, controller, recorder, options)
    rate = profile.rates.controller_hz
    scheduler = Scheduler(rate)
    t0 = vehicle.time_s()

    def at(task: Callable[[float], None]) -> Callable[[float], None]:
        return lambda t_s: task(t0 + t_s)

    o = autonomy.options
    scheduler.add("autonomy.map", o.map_rate_hz, at(autonomy.map_step))
    scheduler.add("autonomy.global", o.global_rate_hz, at(autonomy.global_step))
    scheduler.add("autonomy.local", o.local_rate_hz, at(autonomy.local_step))
    scheduler.add("controller", rate, at(ControlLoop(vehicle, controller, autonomy, recorder)))
    if recorder is not None:
        scheduler.add("record", rate, at(_telemetry_recorder(vehicle, recorder)))
        scheduler.add("record_map", o.map_record_rate_hz, at(autonomy.record_map))

    start = clock()
    limit_ticks = round(mission.time_limit_s * rate)
    while scheduler.tick < limit_ticks and not autonomy.done:
        if not getattr(vehicle, "active", True):
            break
        scheduler.step()
        wait = start + scheduler.tick / rate - clock()
        if wait > 0:
            sleep(wait)
    if autonomy.outcome is Outcome.RUNNING and scheduler.tick >= limit_ticks:
        autonomy.outcome = Outcome.TIMEOUT
    return autonomy.outcome


def _telemetry_recorder(vehicle: Vehicle, recorder: Recorder) -> Callable[[float], None]:
    """What ``rollo analyse`` needs besides set-points and modes: the estimate and the battery."""
    last = {"battery": -1.0, "down": -1.0}

    def record(t_s: float) -> None:
        est = vehicle.estimate()
        if est is not None:
            recorder.state(TOPIC_STATE_ESTIMATE, t_s, est)
        battery = vehicle.battery()
        if battery is not None and battery.t_s != last["battery"]:
            last["battery"] = battery.t_s
            recorder.battery(
                t_s, battery.voltage_v, battery.current_a, battery.power_w, battery.remaining
            )
        down = vehicle.height_down()
        if down is not None and down.t_s != last["down"]:
            last["down"] = down.t_s
            recorder.height_down(down)

    return record
