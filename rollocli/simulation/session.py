"""Build and run one simulated session: plant, scheduler, recorder and control loop."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rollocli.autonomy import ControlLoop, SetpointSource
from rollocli.config import Profile
from rollocli.control import HybridController
from rollocli.geometry import Box
from rollocli.recording import Recorder, VehicleShape
from rollocli.timing import Scheduler
from rollocli.vehicle import Mode

if TYPE_CHECKING:
    from rollocli.plant import Plant

__all__ = ["SimSession", "Trace"]


@dataclass
class Trace:
    """Ground truth and set-points sampled at the controller rate, for metrics without re-reading.

    Arrays grow during the run; :meth:`arrays` returns them stacked.
    """

    t_s: list[float] = field(default_factory=list)
    p_world_m: list[NDArray[np.float64]] = field(default_factory=list)
    v_world_m_s: list[NDArray[np.float64]] = field(default_factory=list)
    q_wb_xyzw: list[NDArray[np.float64]] = field(default_factory=list)
    power_w: list[float] = field(default_factory=list)
    mode: list[str] = field(default_factory=list)
    in_contact: list[bool] = field(default_factory=list)
    thrust_n: list[NDArray[np.float64]] = field(default_factory=list)

    def arrays(self) -> dict[str, NDArray[np.float64]]:
        """Stack the samples: ``t_s`` (N,), ``p_world_m`` (N, 3), ``q_wb_xyzw`` (N, 4), …"""
        return {
            "t_s": np.asarray(self.t_s),
            "p_world_m": np.asarray(self.p_world_m).reshape(-1, 3),
            "v_world_m_s": np.asarray(self.v_world_m_s).reshape(-1, 3),
            "q_wb_xyzw": np.asarray(self.q_wb_xyzw).reshape(-1, 4),
            "power_w": np.asarray(self.power_w),
            "in_contact": np.asarray(self.in_contact, dtype=float),
            "thrust_n": np.asarray(self.thrust_n).reshape(-1, 4),
        }


class SimSession:
    """One simulated run.

    Args:
        profile: the vehicle profile.
        boxes: the world's solid boxes (the floor is always there).
        seed: seed of every random generator of the run.
        record_path: MCAP file to write, or None for no recording.
        gui: open pybullet's GUI instead of DIRECT.
        pin_axle: hold the axle fixed in the world (the paper's pitch stand test).
        start_p_world_m: start position of the centre of mass (None: wheels on the floor at 0, 0).
        start_yaw_rad: start heading.
        lidar: simulate the lidar (costly: off for pure control experiments).
        initial_mode: the mode manager's first mode (None: rolling on the ground, flying if the
            vehicle cannot roll).
        command, profile_yaml, mission_name, mission_yaml: recording metadata.
    """

    def __init__(
        self,
        profile: Profile,
        boxes: Sequence[Box] = (),
        *,
        seed: int = 0,
        record_path: Path | None = None,
        gui: bool = False,
        pin_axle: bool = False,
        start_p_world_m: Sequence[float] | None = None,
        start_yaw_rad: float = 0.0,
        lidar: bool = False,
        initial_mode: Mode | None = None,
        rolling_thrust_mode: str | None = None,
        command: str = "",
        profile_yaml: str | None = None,
        mission_name: str = "",
        mission_yaml: str | None = None,
    ) -> None:
        from rollocli.plant import Plant  # noqa: PLC0415  (pybullet only when simulating)

        self.profile = profile
        self.boxes = tuple(boxes)
        self.scheduler = Scheduler(profile.rates.physics_hz)
        self.plant: Plant = Plant(
            profile,
            self.boxes,
            seed=seed,
            gui=gui,
            pin_axle=pin_axle,
            start_p_world_m=start_p_world_m,
            start_yaw_rad=start_yaw_rad,
            lidar=lidar,
        )
        self.plant.register(self.scheduler)
        self.recorder: Recorder | None = None
        if record_path is not None:
            record_path.parent.mkdir(parents=True, exist_ok=True)
            self.recorder = Recorder(
                record_path,
                vehicle_shape=VehicleShape.from_profile(profile),
                seed=seed,
                command=command,
                profile_name=profile.name,
                mission_name=mission_name,
                profile_yaml=profile_yaml,
                mission_yaml=mission_yaml,
            )
            self.recorder.world(0.0, self.boxes)
        thrust_mode = rolling_thrust_mode
        self.controller = HybridController(
            profile,
            initial_mode,
            rolling_thrust_mode=thrust_mode,  # type: ignore[arg-type]
        )
        self.trace = Trace()
        self.loop: ControlLoop | None = None
        self._lidar = lidar

    def control(self, source: SetpointSource) -> ControlLoop:
        """Close the loop with ``source`` at the controller rate and register the recorders."""
        self.loop = ControlLoop(
            self.plant, self.controller, source, self.recorder, on_cycle=self._sample
        )
        rate = self.profile.rates.controller_hz
        self.scheduler.add("controller", rate, self.loop)
        if self.recorder is not None:
            self.scheduler.add("record-state", rate, self._record_state)
            self.scheduler.add("record-scene", 10.0, self._record_scene)
            if self._lidar:
                self.scheduler.add(
                    "record-lidar", self.profile.sensors.lidar.rate_hz, self._record_lidar
                )
        return self.loop

    def run(
        self,
        duration_s: float,
        stop: Callable[[], bool] | None = None,
        progress: Callable[[float], None] | None = None,
    ) -> None:
        """Advance the simulation by ``duration_s`` (or until ``stop()``), calling ``progress``."""
        end = self.scheduler.time_s + duration_s
        if progress is None:
            self.scheduler.run_until(end, stop)
            return
        step = 1.0
        while self.scheduler.time_s < end - 1e-9:
            self.scheduler.run_until(min(end, self.scheduler.time_s + step), stop)
            progress(self.scheduler.time_s)
            if stop is not None and stop():
                return

    def close(self) -> None:
        """Close the recording and the physics client."""
        if self.recorder is not None:
            self.recorder.close()
        self.plant.close()

    def __enter__(self) -> SimSession:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # --- samplers ---------------------------------------------------------------------------

    def _sample(self, t_s: float) -> None:
        truth = self.plant.truth()
        tr = self.trace
        tr.t_s.append(t_s)
        tr.p_world_m.append(np.array(truth.p_world_m))
        tr.v_world_m_s.append(np.array(truth.v_world_m_s))
        tr.q_wb_xyzw.append(np.array(truth.q_wb_xyzw))
        tr.power_w.append(self.plant.electrical_power_w())
        tr.mode.append(self.controller.mode.value)
        tr.in_contact.append(self.plant.in_contact())
        tr.thrust_n.append(np.array(self.plant.rotor_thrusts_n()))

    def _record_state(self, t_s: float) -> None:
        rec = self.recorder
        assert rec is not None
        truth = self.plant.truth()
        estimate = self.plant.estimate()
        rec.state("/rollo/state/truth", t_s, truth)
        if estimate is not None:
            rec.state("/rollo/state/estimate", t_s, estimate)
            rec.poses(t_s, estimate, truth)
        battery = self.plant.battery()
        if battery is not None:
            rec.battery(
                t_s,
                voltage_v=battery.voltage_v,
                current_a=battery.current_a,
                power_w=battery.power_w,
                soc=battery.remaining,
            )
        thrusts = self.plant.rotor_thrusts_n()
        rec.motors(t_s, thrusts, self.plant.rotor_commands_n())

    def _record_scene(self, t_s: float) -> None:
        assert self.recorder is not None
        self.recorder.vehicle_scene(t_s)

    def _record_lidar(self, t_s: float) -> None:
        assert self.recorder is not None
        cloud = self.plant.point_cloud()
        if cloud is not None and abs(cloud.t_s - t_s) < 1e-6:
            self.recorder.lidar(cloud)
