"""Run a whole mission in the plant: ``rollo sim``'s core, and each run of ``rollo sweep``.

The plant, its recorder and the ground-truth trace are the simulation's; stepping the mission is
the one runner's (:func:`rollocli.autonomy.runner.run` on the simulated clock), the same loop that
``rollo fly`` paces to the wall clock.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rollocli.autonomy.estimate import estimate_mission
from rollocli.autonomy.pipeline import Autonomy, AutonomyOptions, Outcome
from rollocli.autonomy.runner import SimClock, run
from rollocli.config import Mission, Profile
from rollocli.errors import RolloError
from rollocli.simulation.session import SimSession
from rollocli.vehicle import Mode

__all__ = ["MissionResult", "ModeStats", "run_mission"]


@dataclass(frozen=True)
class ModeStats:
    """Time, distance and energy spent in one mode."""

    time_s: float
    distance_m: float
    energy_j: float

    @property
    def mean_power_w(self) -> float | None:
        """Mean electrical power, or None when no time was spent in the mode."""
        return self.energy_j / self.time_s if self.time_s > 0 else None

    def to_json(self) -> dict[str, float | None]:
        """The ``per_mode`` record of ``rollo sim --json``."""
        return {
            "time_s": self.time_s,
            "distance_m": self.distance_m,
            "energy_j": self.energy_j,
            "mean_power_w": self.mean_power_w,
        }


@dataclass(frozen=True)
class MissionResult:
    """The outcome and the numbers of one simulated mission."""

    outcome: Outcome
    time_s: float
    energy_j: float
    distance_m: float
    per_mode: dict[str, ModeStats]
    takeoffs: int
    collisions: int
    predicted_energy_j: float | None
    replans: int
    record_path: Path | None
    events: list[tuple[float, str]] = field(default_factory=list)

    @property
    def energy_per_metre_j_m(self) -> float | None:
        """Energy per metre travelled, or None without distance."""
        return self.energy_j / self.distance_m if self.distance_m > 0 else None

    def to_json(self) -> dict[str, Any]:
        """The ``rollo sim --json`` document."""
        return {
            "outcome": self.outcome.value,
            "time_s": self.time_s,
            "energy_j": self.energy_j,
            "distance_m": self.distance_m,
            "energy_per_metre_j_m": self.energy_per_metre_j_m,
            "per_mode": {k: v.to_json() for k, v in self.per_mode.items()},
            "takeoffs": self.takeoffs,
            "collisions": self.collisions,
            "predicted_energy_j": self.predicted_energy_j,
            "replans": self.replans,
            "log": None if self.record_path is None else str(self.record_path),
        }


def _stats(
    trace: dict[str, np.ndarray],
    modes: list[str],
    end_s: float,
    energy_j: float,
    first_mode: str,
) -> dict[str, ModeStats]:
    """Per-mode time, distance (path length of the truth) and energy, summing to the totals.

    Each controller-rate sample stands for the time until the next one (the first from 0, the
    last until the run's end ``end_s``), so the modes' times add up to the run's time exactly even
    when the run ends between two samples (a goal at the start ends it on the first tick). The
    plant's integrated energy ``energy_j`` is shared among the modes in proportion to ∑ P·Δt of
    their samples, so the modes' energies add up to the total too. With no sample at all the
    whole run is in ``first_mode``.
    """
    groups = {
        "rolling": ("rolling",),
        "flying": ("flying",),
        "transition": ("taking_off", "landing"),
    }
    t = np.asarray(trace["t_s"], dtype=float)
    p = trace["p_world_m"]
    power = trace["power_w"]
    mode_arr = np.asarray(modes)
    if len(t) == 0:
        t, p, power = np.zeros(1), np.zeros((1, 3)), np.zeros(1)
        mode_arr = np.asarray([first_mode])
    starts = t.copy()
    starts[0] = 0.0
    ends = np.append(t[1:], max(end_s, float(t[-1])))
    dt = np.clip(np.minimum(ends, end_s) - starts, 0.0, None)
    step = np.zeros(len(p))
    if len(p) > 1:
        step[1:] = np.linalg.norm(np.diff(p, axis=0), axis=1)
    sampled = power * dt
    total_sampled = float(sampled.sum())
    out = {}
    for name, members in groups.items():
        mask = np.isin(mode_arr, members)
        if total_sampled > 0:
            share = float(sampled[mask].sum()) / total_sampled
        else:
            share = float(dt[mask].sum()) / end_s if end_s > 0 else float(mask.all())
        out[name] = ModeStats(
            time_s=float(dt[mask].sum()),
            distance_m=float(step[mask].sum()),
            energy_j=energy_j * share,
        )
    return out


def _watch(
    session: SimSession,
    mission: Mission,
    autonomy: Callable[[], Autonomy],
    interrupted: Callable[[], str | None] | None,
) -> list[int]:
    """Register the watchdog: leaving the world's bounds, and an interruption, end the run.

    The vehicle's centre outside the world's x/y range or above ``height_m`` is a collision with
    the world's bounds (the plant has no walls there: a vehicle that climbs away would otherwise
    fly on unseen until the time limit). Returns a one-element counter of such exits.
    """
    (x0, y0, _), (x1, y1, z1) = mission.bounds_m
    exits = [0]

    def check(t_s: float) -> None:
        pipeline = autonomy()
        if pipeline.done:
            return
        reason = None if interrupted is None else interrupted()
        if reason is not None:
            pipeline.outcome = Outcome.INTERRUPTED
            if session.recorder is not None:
                session.recorder.event(t_s, "interrupted", reason)
            return
        x, y, z = session.plant.truth().p_world_m
        if x0 <= x <= x1 and y0 <= y <= y1 and z <= z1:
            return
        exits[0] += 1
        pipeline.outcome = Outcome.COLLISION
        if session.recorder is not None:
            text = f"left the world at ({x:.2f}, {y:.2f}, {z:.2f}) m"
            session.recorder.event(t_s, "collision", text)

    session.scheduler.add("world-bounds", session.profile.rates.controller_hz, check)
    return exits


def run_mission(
    profile: Profile,
    mission: Mission,
    *,
    seed: int = 0,
    record_path: Path | None = None,
    gui: bool = False,
    progress: Callable[[float], None] | None = None,
    command: str = "",
    profile_yaml: str | None = None,
    mission_yaml: str | None = None,
    options: AutonomyOptions | None = None,
    interrupted: Callable[[], str | None] | None = None,
) -> MissionResult:
    """Fly (and roll) a mission with the whole autonomy stack closed around the plant.

    Stops on the last goal reached, the first collision (leaving the world's bounds is one), the
    mission's time limit, or when ``interrupted()`` returns a reason (the CLI's SIGINT/SIGTERM
    flag): the run then ends at a tick boundary with outcome ``interrupted`` and an event saying
    why, and the recording closes cleanly.
    """
    try:
        predicted: float | None = estimate_mission(mission, profile, boxes_known=False).energy_j
    except RolloError:
        predicted = None
    x, y, z = mission.start_p_world_m
    session = SimSession(
        profile,
        mission.boxes(),
        seed=seed,
        record_path=record_path,
        gui=gui,
        start_p_world_m=(x, y, z + profile.wheels.radius_m),
        start_yaw_rad=mission.start_yaw_rad,
        lidar=True,
        initial_mode=Mode.ROLLING if profile.has_wheels else None,
        command=command,
        profile_yaml=profile_yaml,
        mission_name=mission.name,
        mission_yaml=mission_yaml,
    )
    for failure in mission.localization_failures:
        session.plant.inject_localization_failure(failure.start_s, failure.duration_s)
    left_world = _watch(session, mission, lambda: autonomy, interrupted)
    autonomy = Autonomy(
        session.plant, profile, mission, session.controller, session.recorder, options
    )
    collisions = 0

    def collided() -> bool:
        nonlocal collisions
        if not session.plant.collided():
            return False
        collisions += 1
        autonomy.outcome = Outcome.COLLISION
        if session.recorder is not None:
            session.recorder.event(session.scheduler.time_s, "collision", "collision")
        return True

    try:
        run(
            autonomy,
            session.plant,
            SimClock(),
            time_limit_s=mission.time_limit_s,
            scheduler=session.scheduler,
            control=session.control,
            stop=collided,
            progress=progress,
        )
    finally:
        session.close()
    trace = session.trace.arrays()
    end_s, total_j = session.scheduler.time_s, float(session.plant.energy_j())
    per_mode = _stats(trace, session.trace.mode, end_s, total_j, session.controller.mode.value)
    modes = session.trace.mode
    # Every take-off the run flew, the one it starts with too (a fly-only run's first mode is
    # taking_off: counting only changes into it reported 0 for a run that took off once).
    takeoffs = sum(1 for m, _ in itertools.groupby(modes) if m == "taking_off")
    return MissionResult(
        outcome=autonomy.outcome,
        time_s=end_s,
        energy_j=total_j,
        distance_m=sum(s.distance_m for s in per_mode.values()),
        per_mode=per_mode,
        takeoffs=takeoffs,
        collisions=collisions + left_world[0],
        predicted_energy_j=predicted,
        replans=autonomy.progress.replans,
        record_path=record_path,
        events=autonomy.progress.events,
    )
