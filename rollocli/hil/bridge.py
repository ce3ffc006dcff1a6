"""What both physics bridges share: the plant stepped on an autopilot's motor outputs.

The autopilot's firmware (PX4 or ArduCopter SITL) runs its own estimator, attitude and rate
controllers, mixer, land detector and failsafes; rollo's plant replaces only the physics and the
sensors. Each physics step the bridge samples the plant's IMU (and, at their profile rates, the
two height sensors and the power module), hands the readings to the autopilot in its own
protocol, takes its four motor outputs, maps them onto the plant's rotors
(:mod:`rollocli.hil.motors`) and steps the plant. The plant's emulated autopilot is bypassed
(:meth:`rollocli.plant.Plant.command_motors`).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from rollocli.config.profile import Profile
from rollocli.geometry.shapes import Box
from rollocli.hil.frames import Home, NedState, ned_state
from rollocli.hil.motors import ARDUCOPTER_QUAD_X, PX4_QUAD_X, MotorLayout
from rollocli.timing.service import ThreadedServer

if TYPE_CHECKING:
    from rollocli.plant import Plant
    from rollocli.vehicle import BatteryReading

__all__ = ["LAYOUTS", "BridgeStatus", "PhysicsBridge", "build_plant", "open_bridge"]

#: The motor layout each autopilot's default quadrotor airframe uses.
LAYOUTS: dict[str, MotorLayout] = {"px4": PX4_QUAD_X, "ardupilot": ARDUCOPTER_QUAD_X}
#: Power-module sample rate (as the plant's own scheduler samples it).
BATTERY_RATE_HZ = 50.0
#: How often the plant's battery goes to the firmware (a Pixhawk power module reports at 10 Hz).
BATTERY_OUT_HZ = 10.0


def build_plant(
    autopilot: str,
    profile: Profile,
    boxes: Sequence[Box] = (),
    *,
    seed: int = 0,
    start_p_world_m: Sequence[float] | None = None,
    start_yaw_rad: float = 0.0,
) -> Plant:
    """A plant for a real autopilot: its propellers spin as the autopilot's frame says, no lidar.

    Raises:
        ValueError: ``autopilot`` is not ``"px4"`` or ``"ardupilot"``.
    """
    from rollocli.plant import Plant  # noqa: PLC0415  (pybullet only when simulating)

    if autopilot not in LAYOUTS:
        msg = f"autopilot must be px4 or ardupilot, got {autopilot!r}"
        raise ValueError(msg)
    spins = LAYOUTS[autopilot].plant_spins(profile.rotor_positions_m)
    return Plant(
        profile,
        boxes,
        seed=seed,
        start_p_world_m=start_p_world_m,
        start_yaw_rad=start_yaw_rad,
        lidar=False,
        airborne_trim=False,
        rotor_spin=spins,
    )


@dataclass(frozen=True)
class BridgeStatus:
    """A snapshot for status lines and tests.

    Attributes:
        connected: the autopilot has spoken.
        t_s: plant time.
        steps: physics steps taken.
        frames: motor-output messages received.
        armed: the autopilot says it is armed (PX4's mode flag; ArduPilot: any motor above idle).
        p_world_m: true position (ENU).
        thrust_n: motor thrusts (plant rotor order).
        stalls: waits for the autopilot that timed out (PX4 lockstep).
        endpoint: where the bridge listens.
        energy_j: the plant's battery energy drawn so far (the truth the firmware's log and
            ``rollo fly``'s MCAP are checked against).
    """

    connected: bool
    t_s: float
    steps: int
    frames: int
    armed: bool
    p_world_m: tuple[float, float, float]
    thrust_n: tuple[float, ...]
    stalls: int
    endpoint: str = ""
    energy_j: float = 0.0

    @property
    def slips(self) -> int:
        """Times the autopilot kept the physics waiting past the timeout (``rollo sitl`` warns)."""
        return self.stalls

    def line(self) -> str:
        """One status line."""
        x, y, z = self.p_world_m
        state = "armed" if self.armed else "disarmed"
        link = "connected" if self.connected else "waiting for the autopilot"
        return (
            f"t={self.t_s:7.2f} s  {link}, {state}  pos=({x:+.2f}, {y:+.2f}, {z:+.2f}) m  "
            f"thrust={sum(self.thrust_n):5.1f} N  frames={self.frames}  stalls={self.stalls}  "
            f"energy={self.energy_j / 1000.0:.2f} kJ"
        )


class PhysicsBridge(ThreadedServer):
    """The plant, stepped one physics step at a time on motor outputs (protocol-free part).

    Args:
        plant: built by :func:`build_plant` (or with the layout's spins); the caller closes it.
        layout: how the autopilot numbers its motors.
        home: where the world origin is on Earth.
    """

    #: Where the bridge listens (set by the protocol class).
    endpoint = ""

    def __init__(self, plant: Plant, layout: MotorLayout, home: Home) -> None:
        self.plant = plant
        self.profile = plant.profile
        self.layout = layout
        self.home = home
        self.rotor_of_motor = layout.rotor_of_motor(self.profile.rotor_positions_m)
        self.max_thrust_per_rotor_n = self.profile.rotors.max_thrust_total_n / 4.0
        hz = self.profile.rates.physics_hz
        s = self.profile.sensors
        self._every_down = max(1, round(hz / s.height_down.rate_hz))
        self._every_up = max(1, round(hz / s.height_up.rate_hz))
        self._every_battery = max(1, round(hz / BATTERY_RATE_HZ))
        self._every_battery_out = max(1, round(hz / BATTERY_OUT_HZ))
        #: Battery reports handed to the firmware.
        self.battery_reports = 0
        self.steps = 0
        self.frames = 0
        self.stalls = 0
        self.armed = False
        self.connected = False
        self._status_snapshot = self._snapshot()

    # ------------------------------------------------------------------ physics
    def sample(self) -> NedState:
        """Sample the plant's sensors due at this step; return the state in NED/FRD."""
        plant = self.plant
        plant.sample_imu()
        if self.steps % self._every_down == 0:
            plant.sample_height_down()
        if self.steps % self._every_up == 0:
            plant.sample_height_up()
        if self.steps % self._every_battery == 0:
            plant.sample_battery()
        imu = plant.imu()
        truth = plant.truth()
        assert imu is not None  # sampled just above
        return ned_state(
            self.home,
            truth.p_world_m,
            truth.v_world_m_s,
            truth.q_wb_xyzw,
            imu.gyro_body_rad_s,
            imu.accel_body_m_s2,
        )

    def battery_due(self) -> BatteryReading | None:
        """The plant's power-module reading when a report to the firmware is due, else None.

        The firmware logs what it is told (PX4 ``battery_status``, ArduPilot ``BAT``), so its own
        log carries the plant's energy: voltage and current of rollo's battery model.
        """
        if self.steps % self._every_battery_out != 0:
            return None
        reading = self.plant.battery()
        if reading is None or reading.current_a is None:
            return None
        self.battery_reports += 1
        return reading

    def command(self, fractions_by_motor: Sequence[float]) -> None:
        """Set the rotors from the autopilot's motor outputs, as thrust fractions (motor order)."""
        thrust = [0.0] * 4
        for motor, rotor in enumerate(self.rotor_of_motor):
            thrust[rotor] = self.max_thrust_per_rotor_n * float(fractions_by_motor[motor])
        self.plant.command_motors(thrust)

    def step(self) -> None:
        """Advance the plant one physics step."""
        self.plant.step()
        self.steps += 1
        self._status_snapshot = self._snapshot()

    def _snapshot(self) -> BridgeStatus:
        p = self.plant.truth().p_world_m
        return BridgeStatus(
            connected=self.connected,
            t_s=self.plant.time_s(),
            steps=self.steps,
            frames=self.frames,
            armed=self.armed,
            p_world_m=(float(p[0]), float(p[1]), float(p[2])),
            thrust_n=tuple(float(t) for t in self.plant.rotor_thrusts_n()),
            stalls=self.stalls,
            endpoint=self.endpoint,
            energy_j=float(self.plant.energy_j()),
        )

    def status(self) -> BridgeStatus:
        """The latest snapshot (safe to read from another thread)."""
        return self._status_snapshot


class Pacer:
    """Sleeps so simulated time runs ``speed`` times as fast as the wall clock."""

    def __init__(self, speed: float, clock: Callable[[], float] = time.monotonic) -> None:
        if not speed > 0.0:
            msg = f"speed must be positive, got {speed}"
            raise ValueError(msg)
        self.speed = speed
        self._clock = clock
        self._wall0: float | None = None
        self._sim0 = 0.0

    def wait(self, sim_t_s: float) -> None:
        """Block until the wall clock has caught up with ``sim_t_s``; re-anchor when far behind."""
        now = self._clock()
        if self._wall0 is None:
            self._wall0, self._sim0 = now, sim_t_s
            return
        due = self._wall0 + (sim_t_s - self._sim0) / self.speed
        if now - due > 0.25:  # the host fell behind: slow down, never jump
            self._wall0, self._sim0 = now, sim_t_s
        elif due > now:
            time.sleep(due - now)


def as_floats(values: Any) -> list[float]:
    """A list of floats from a message field."""
    return [float(v) for v in np.asarray(values, dtype=float).ravel()]


def open_bridge(
    autopilot: str,
    profile: Profile,
    boxes: Sequence[Box] = (),
    *,
    seed: int = 0,
    start_p_world_m: Sequence[float] | None = None,
    start_yaw_rad: float = 0.0,
    speed: float = 1.0,
    endpoint: str | None = None,
) -> tuple[Plant, Any]:
    """Build the plant and the bridge for ``autopilot``; close the bridge first, then the plant.

    Args:
        endpoint: PX4: ``tcpin:HOST:PORT`` (default ``tcpin:127.0.0.1:4560``); ArduPilot:
            ``HOST:PORT`` for the servo packets (default ``127.0.0.1:9002``).
        speed: PX4 only (ArduPilot paces itself with ``--speedup``).

    Raises:
        LinkError: the endpoint cannot be opened, or ``autopilot`` is unknown.
    """
    from rollocli.errors import LinkError  # noqa: PLC0415

    if autopilot not in LAYOUTS:
        msg = f"--physics-for must be px4 or ardupilot, got {autopilot!r}"
        raise LinkError(msg)
    plant = build_plant(
        autopilot,
        profile,
        boxes,
        seed=seed,
        start_p_world_m=start_p_world_m,
        start_yaw_rad=start_yaw_rad,
    )
    try:
        bridge: Any
        if autopilot == "px4":
            from rollocli.hil.px4 import PX4_SIM_PORT, Px4SimulatorBridge  # noqa: PLC0415

            url = endpoint or f"tcpin:127.0.0.1:{PX4_SIM_PORT}"
            bridge = Px4SimulatorBridge(plant, url=url, speed=speed, seed=seed)
        else:
            from rollocli.hil.ardupilot import (  # noqa: PLC0415
                ARDUPILOT_JSON_PORT,
                ArduPilotJsonBridge,
            )

            host, _, port = (endpoint or f"127.0.0.1:{ARDUPILOT_JSON_PORT}").rpartition(":")
            if not port.isdigit():
                msg = f"cannot listen on {endpoint!r}: expected HOST:PORT"
                raise LinkError(msg)
            bridge = ArduPilotJsonBridge(plant, host=host or "127.0.0.1", port=int(port))
    except BaseException:
        plant.close()
        raise
    return plant, bridge
