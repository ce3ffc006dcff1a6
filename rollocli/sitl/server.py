"""The pybullet plant as a MAVLink 2 autopilot, paced to the wall clock.

:class:`MavlinkPlant` takes a :class:`rollocli.plant.Plant` (built by its caller, who closes
it), runs it on its own :class:`rollocli.timing.Scheduler`, puts an emulated flight stack on top
of it (:data:`STACKS`: :class:`~rollocli.sitl.px4.Px4Stack` or
:class:`~rollocli.sitl.ardupilot.ArduCopterStack`) and speaks MAVLink 2 as system 1, component
MAV_COMP_ID_AUTOPILOT1. What differs between the autopilots on the wire (default streams,
REQUEST_DATA_STREAM, SET_MODE's acknowledgement, AUTOPILOT_VERSION, DO_SET_MODE's parameters) is
read from the stack's class. Every NED/FRD ↔ ENU/FLU conversion goes through
:mod:`rollocli.geometry.frames`; every MAVLink number comes from :mod:`rollocli.mavlink`.

Time: the autopilot's clock (``time_boot_ms``, TIMESYNC ``tc1``) is the plant's simulated time,
which advances ``speed`` times as fast as the wall clock. If the host cannot keep up for more
than :data:`MAX_LAG_S` of simulated time, the pacing re-anchors (the simulation slows, it never
jumps) and counts a slip.

Telemetry: HEARTBEAT at 1 Hz always. PX4 streams its usual set by default (ATTITUDE,
ATTITUDE_QUATERNION, LOCAL_POSITION_NED, SYS_STATUS, BATTERY_STATUS, EXTENDED_SYS_STATE,
DISTANCE_SENSOR); ArduPilot streams nothing else until asked (REQUEST_DATA_STREAM or
MAV_CMD_SET_MESSAGE_INTERVAL). The local NED frame's origin is the world origin (the estimate's
odom frame, which drifts slowly from it as a VIO does).
"""

from __future__ import annotations

import contextlib
import math
import queue
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from rollocli.errors import LinkError
from rollocli.geometry.frames import (
    flu_to_frd,
    frd_to_flu,
    ned_to_enu,
    quat_ned_frd_wxyz_to_enu_flu,
    yaw_from_quat_xyzw,
)
from rollocli.mavlink import (
    FORCE_DISARM_MAGIC,
    Autopilot,
    MavResult,
    dialect,
    msg_id,
    open_mavlink,
)
from rollocli.mavlink.fields import NedState, quat_ned_frd_wxyz_from_euler
from rollocli.sitl.ardupilot import ArduCopterStack
from rollocli.sitl.modes import Behaviour
from rollocli.sitl.params import ParamTable
from rollocli.sitl.px4 import Px4Stack
from rollocli.sitl.stack import AttitudeCommand, FlightStack, Outcome, PositionCommand
from rollocli.timing import Scheduler
from rollocli.timing.service import ThreadedServer

if TYPE_CHECKING:
    from rollocli.plant import Plant

__all__ = ["MAX_LAG_S", "STACKS", "MavlinkPlant", "SitlStatus"]

#: Simulated seconds the pacing may fall behind the wall clock before it re-anchors.
MAX_LAG_S = 0.25
#: Physics steps run between two polls of the socket at most.
MAX_STEPS_PER_POLL = 25
#: Telemetry is checked at this rate (it must divide the physics rate).
TELEMETRY_RATE_HZ = 250.0

_mav: Any = dialect
_HEARTBEAT, _SYS_STATUS, _SYSTEM_TIME = (
    msg_id("HEARTBEAT"),
    msg_id("SYS_STATUS"),
    msg_id("SYSTEM_TIME"),
)
_ATTITUDE, _ATTITUDE_QUATERNION = msg_id("ATTITUDE"), msg_id("ATTITUDE_QUATERNION")
_LOCAL_POSITION_NED, _HIGHRES_IMU = msg_id("LOCAL_POSITION_NED"), msg_id("HIGHRES_IMU")
_BATTERY_STATUS, _AUTOPILOT_VERSION = msg_id("BATTERY_STATUS"), msg_id("AUTOPILOT_VERSION")
_DISTANCE_SENSOR, _EXTENDED_SYS_STATE = msg_id("DISTANCE_SENSOR"), msg_id("EXTENDED_SYS_STATE")
_ODOMETRY = msg_id("ODOMETRY")

#: Messages a client can ask to have streamed.
_STREAMABLE = frozenset(
    {
        _SYS_STATUS,
        _SYSTEM_TIME,
        _ATTITUDE,
        _ATTITUDE_QUATERNION,
        _LOCAL_POSITION_NED,
        _HIGHRES_IMU,
        _BATTERY_STATUS,
        _DISTANCE_SENSOR,
        _EXTENDED_SYS_STATE,
        _ODOMETRY,
    }
)
_UINT16_MAX = 65535
_INT16_MAX = 32767

# SYS_STATUS sensors present, enabled and healthy: gyro, accel, angular rate / attitude / yaw /
# z / xy control, motors, vision position, laser position (the height sensors), battery.
_SENSORS = 0
for _name in (
    "3D_GYRO",
    "3D_ACCEL",
    "ANGULAR_RATE_CONTROL",
    "ATTITUDE_STABILIZATION",
    "YAW_POSITION",
    "Z_ALTITUDE_CONTROL",
    "XY_POSITION_CONTROL",
    "MOTOR_OUTPUTS",
    "VISION_POSITION",
    "LASER_POSITION",
    "BATTERY",
):
    _SENSORS |= int(getattr(dialect, f"MAV_SYS_STATUS_SENSOR_{_name}"))

# Capabilities both stacks have (each adds its parameter encoding): COMMAND_INT,
# SET_ATTITUDE_TARGET, SET_POSITION_TARGET_LOCAL_NED, MAVLINK2.
_CAPABILITIES = (
    dialect.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | dialect.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET
    | dialect.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
    | dialect.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)

#: The emulated autopilots.
STACKS: dict[Autopilot, type[FlightStack]] = {
    Autopilot.PX4: Px4Stack,
    Autopilot.ARDUPILOT: ArduCopterStack,
}


@dataclass(frozen=True)
class SitlStatus:
    """A snapshot of the MAVLink plant for status lines and tests.

    Attributes:
        t_s: autopilot (simulated) time.
        wall_s: wall-clock seconds since :meth:`MavlinkPlant.run` started.
        autopilot: ``px4`` or ``ardupilot``.
        mode: the autopilot's mode name.
        armed: motors armed.
        landed_state: MAV_LANDED_STATE name (``ON_GROUND``, ``IN_AIR``, …).
        p_world_m: true position (3,), ENU.
        throttle: collective throttle sent to the plant.
        power_w: electrical power drawn now.
        voltage_v: battery terminal voltage.
        failsafe: the last failsafe that fired ("" for none).
        client: whether a client has spoken in the last 3 s of wall time.
        setpoints: set-point messages received so far.
        slips: times the pacing fell behind and re-anchored.
    """

    t_s: float
    wall_s: float
    autopilot: str
    mode: str
    armed: bool
    landed_state: str
    p_world_m: tuple[float, float, float]
    throttle: float
    power_w: float
    voltage_v: float
    failsafe: str
    client: bool
    setpoints: int
    slips: int

    def line(self) -> str:
        """Return a one-line human summary."""
        x, y, z = self.p_world_m
        arm = "ARMED" if self.armed else "disarmed"
        link = "client" if self.client else "no client"
        fs = f" failsafe={self.failsafe}" if self.failsafe else ""
        return (
            f"t={self.t_s:7.1f}s {self.autopilot} {self.mode} {arm} {self.landed_state} "
            f"p=({x:+.2f},{y:+.2f},{z:+.2f}) thr={self.throttle:.2f} {self.power_w:.0f}W "
            f"{self.voltage_v:.1f}V {link} sp={self.setpoints}{fs}"
        )


class MavlinkPlant(ThreadedServer):
    """The plant as a MAVLink vehicle (PX4 or ArduPilot semantics), in real time.

    Args:
        plant: the simulated vehicle, already in its world at its start (the caller builds it,
            with its seed, and closes it after :meth:`close`).
        url: pymavlink connection string: ``udpout:HOST:PORT`` (send to a client listening
            there), ``udpin:HOST:PORT`` (listen; reply to whoever speaks) or ``tcpin:HOST:PORT``.
        autopilot: ``"px4"`` or ``"ardupilot"``.
        speed: simulated seconds per wall second (1.0 = real time; > 1 for tests: every MAVLink
            timeout then elapses ``speed`` times faster in wall time).
        px4_sih_current: report the battery current as −1 (unknown), as PX4's SIH does.
        system_id: MAVLink system id.

    Raises:
        LinkError: the URL cannot be opened, or the autopilot or speed is not one of these.
    """

    def __init__(
        self,
        plant: Plant,
        *,
        url: str = "udpout:127.0.0.1:14550",
        autopilot: str = "px4",
        speed: float = 1.0,
        px4_sih_current: bool = False,
        system_id: int = 1,
    ) -> None:
        try:
            self.autopilot = Autopilot(autopilot)
        except ValueError:
            msg = f"autopilot must be px4 or ardupilot, got {autopilot!r}"
            raise LinkError(msg) from None
        if not speed > 0.0:
            msg = f"speed must be positive, got {speed}"
            raise LinkError(msg)
        profile = plant.profile
        self.profile = profile
        self.speed = float(speed)
        self.url = url
        self.system_id = system_id
        self.px4_sih_current = px4_sih_current
        self._conn: Any = open_mavlink(
            url,
            source_system=system_id,
            source_component=dialect.MAV_COMP_ID_AUTOPILOT1,
        )
        self._mav: Any = self._conn.mav

        self.scheduler = Scheduler(profile.rates.physics_hz)
        self.plant = plant
        plant.register(self.scheduler)
        # Home is the ground under the start: take-off altitudes are above it.
        home_z = max(0.0, float(plant.truth().p_world_m[2]) - profile.wheels.radius_m)
        stack_type = STACKS[self.autopilot]
        self.params: ParamTable = stack_type.default_params(profile)
        self.stack: FlightStack = stack_type(
            profile,
            plant,
            self.params,
            in_contact=plant.in_contact,
            notify=self._statustext,
            home_z_m=home_z,
        )
        self.scheduler.add("sitl.flight_stack", profile.rates.physics_hz, self.stack.update)
        self.scheduler.add("sitl.telemetry", TELEMETRY_RATE_HZ, self._telemetry)
        self._streams: dict[int, float] = {}
        self._next_due: dict[int, float] = {}
        for message_id, rate in self.stack.default_streams_hz.items():
            self._set_interval(message_id, 1.0 / rate)
        self._next_heartbeat_s = 0.0
        self._jobs: queue.SimpleQueue[Callable[[], None]] = queue.SimpleQueue()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._wall0 = time.monotonic()
        self._last_rx_wall: float | None = None
        self._mute_until_wall = 0.0
        self._setpoints = 0
        self._slips = 0
        self._status = self._snapshot()
        self._closed = False
        self.external_poses = 0

    # ------------------------------------------------------------------ running
    def run(self, duration_s: float | None = None) -> None:
        """Serve in this thread until :meth:`stop` (or ``duration_s`` simulated seconds)."""
        sched = self.scheduler
        dt = sched.dt_s
        end_s = None if duration_s is None else sched.time_s + duration_s
        self._wall0 = wall0 = time.monotonic()
        sim0 = sched.time_s
        while not self._stop.is_set():
            self._run_jobs()
            self._receive()
            now = time.monotonic()
            target = sim0 + (now - wall0) * self.speed
            if end_s is not None:
                target = min(target, end_s)
            steps = 0
            while sched.time_s + dt <= target + 1e-9 and steps < MAX_STEPS_PER_POLL:
                sched.step()
                steps += 1
            if target - sched.time_s > MAX_LAG_S:
                wall0, sim0 = now, sched.time_s
                self._slips += 1
            self._status = self._snapshot()
            if end_s is not None and sched.time_s >= end_s - 1e-9:
                break
            if steps < MAX_STEPS_PER_POLL:
                wake = wall0 + (sched.time_s + dt - sim0) / self.speed
                pause = wake - time.monotonic()
                if pause > 0.0:
                    time.sleep(min(pause, 0.005))

    _thread_name = "rollo-sitl"

    def _serve(self) -> None:
        self.run()

    def _release(self) -> None:
        self._conn.close()

    # ------------------------------------------------------------------ control from Python
    def status(self) -> SitlStatus:
        """Return the latest snapshot (safe from any thread)."""
        return self._status

    def call(self, job: Callable[[], None]) -> None:
        """Run ``job()`` in the serving thread before its next step (from any thread)."""
        if self._thread is None:
            job()
        else:
            self._jobs.put(job)

    def pilot_mode_change(self, name: str) -> None:
        """Switch mode as a pilot's RC switch would (``AUTO.LOITER``, ``LOITER``, …)."""
        self.call(lambda: self.stack.pilot_mode_change(self.scheduler.time_s, name))

    def deny_arming(self, reason: str | None) -> None:
        """Refuse every arming request with ``reason`` (None: arm normally)."""

        def job() -> None:
            self.stack.deny_arming = reason

        self.call(job)

    def mute_link(self, wall_s: float) -> None:
        """Drop everything sent and received for ``wall_s`` wall seconds (a dead radio)."""
        self._mute_until_wall = time.monotonic() + wall_s

    def _run_jobs(self) -> None:
        while True:
            try:
                job = self._jobs.get_nowait()
            except queue.Empty:
                return
            job()

    def _snapshot(self) -> SitlStatus:
        truth = self.plant.truth()
        battery = self.plant.battery()
        now = time.monotonic()
        p = truth.p_world_m
        return SitlStatus(
            t_s=self.scheduler.time_s,
            wall_s=now - self._wall0,
            autopilot=self.autopilot.value,
            mode=self.stack.mode.name,
            armed=self.stack.armed,
            landed_state=self.stack.landed_state.name,
            p_world_m=_vec3(p),
            throttle=self.stack.last_throttle,
            power_w=self.plant.electrical_power_w(),
            voltage_v=battery.voltage_v if battery is not None else math.nan,
            failsafe=self.stack.failsafe,
            client=self._last_rx_wall is not None and now - self._last_rx_wall < 3.0,
            setpoints=self._setpoints,
            slips=self._slips,
        )

    # ------------------------------------------------------------------ sending
    def _send(self, msg: Any) -> None:
        if time.monotonic() < self._mute_until_wall:
            return
        with contextlib.suppress(OSError):  # a client that went away: no one to tell
            self._mav.send(msg)

    def _statustext(self, severity: int, text: str) -> None:
        self._send(self._mav.statustext_encode(severity, text[:50].encode()))

    def _time_boot_ms(self) -> int:
        return int(self.scheduler.time_s * 1000.0) & 0xFFFFFFFF

    def _telemetry(self, t_s: float) -> None:
        if t_s >= self._next_heartbeat_s - 1e-9:
            self._next_heartbeat_s = t_s + 1.0
            self._send_heartbeat()
        for message_id, interval in self._streams.items():
            if t_s >= self._next_due[message_id] - 1e-9:
                self._next_due[message_id] = t_s + interval
                self._send_message(message_id)

    def _set_interval(self, msg_id: int, interval_s: float | None) -> None:
        if interval_s is None or interval_s <= 0.0:
            self._streams.pop(msg_id, None)
            self._next_due.pop(msg_id, None)
            return
        self._streams[msg_id] = interval_s
        self._next_due[msg_id] = self.scheduler.time_s

    def _send_heartbeat(self) -> None:
        stack = self.stack
        base = _mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | _mav.MAV_MODE_FLAG_STABILIZE_ENABLED
        if stack.armed:
            base |= _mav.MAV_MODE_FLAG_SAFETY_ARMED
        if stack.mode.behaviour is Behaviour.MANUAL:
            base |= _mav.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        else:
            base |= _mav.MAV_MODE_FLAG_GUIDED_ENABLED
        base |= stack.heartbeat_flags()
        if stack.failsafe and stack.armed:
            state = _mav.MAV_STATE_CRITICAL
        else:
            state = _mav.MAV_STATE_ACTIVE if stack.armed else _mav.MAV_STATE_STANDBY
        self._send(
            self._mav.heartbeat_encode(
                _mav.MAV_TYPE_QUADROTOR,
                self.autopilot.mav_autopilot,
                base,
                stack.mode.custom_mode,
                state,
                3,
            )
        )

    def _send_message(self, message_id: int) -> bool:
        """Send one message by id; False when the SITL cannot produce it."""
        builder = {
            _HEARTBEAT: self._send_heartbeat,
            _SYS_STATUS: self._send_sys_status,
            _SYSTEM_TIME: self._send_system_time,
            _ATTITUDE: self._send_attitude,
            _ATTITUDE_QUATERNION: self._send_attitude_quaternion,
            _LOCAL_POSITION_NED: self._send_local_position,
            _HIGHRES_IMU: self._send_highres_imu,
            _BATTERY_STATUS: self._send_battery_status,
            _DISTANCE_SENSOR: self._send_distance_sensors,
            _EXTENDED_SYS_STATE: self._send_extended_sys_state,
            _ODOMETRY: self._send_odometry,
            _AUTOPILOT_VERSION: self._send_autopilot_version,
        }.get(message_id)
        if builder is None:
            return False
        builder()
        return True

    def _battery_fields(self) -> tuple[int, int, int]:
        """(voltage mV, current cA or −1, remaining % or −1) of the latest battery sample."""
        battery = self.plant.battery()
        if battery is None:
            return _UINT16_MAX, -1, -1
        mv = min(round(battery.voltage_v * 1000.0), _UINT16_MAX - 1)
        ca = -1
        if battery.current_a is not None and not self.px4_sih_current:
            ca = max(-_INT16_MAX, min(round(battery.current_a * 100.0), _INT16_MAX))
        pct = -1 if battery.remaining is None else round(100.0 * battery.remaining)
        return mv, ca, pct

    def _send_sys_status(self) -> None:
        mv, ca, pct = self._battery_fields()
        self._send(
            self._mav.sys_status_encode(
                _SENSORS, _SENSORS, _SENSORS, 200, mv, ca, pct, 0, 0, 0, 0, 0, 0
            )
        )

    def _send_system_time(self) -> None:
        self._send(self._mav.system_time_encode(int(time.time() * 1e6), self._time_boot_ms()))

    def _send_battery_status(self) -> None:
        mv, ca, pct = self._battery_fields()
        voltages = [mv] + [_UINT16_MAX] * 9
        energy_hj = int(self.plant.energy_j() / 100.0)
        cfg = self.profile.battery
        drawn = max(0.0, cfg.initial_soc - self.plant.battery_model.soc) * cfg.capacity_ah
        consumed_mah = -1 if ca < 0 else round(drawn * 1000.0)
        if ca < 0:
            energy_hj = -1
        self._send(
            self._mav.battery_status_encode(
                0,
                _mav.MAV_BATTERY_FUNCTION_ALL,
                _mav.MAV_BATTERY_TYPE_LIPO,
                _INT16_MAX,
                voltages,
                ca,
                consumed_mah,
                energy_hj,
                pct,
            )
        )

    def _attitude_ned(self) -> NedState:
        """The estimate (the truth before there is one) in MAVLink's frames: the attitude is
        streamed from boot, as an autopilot's own AHRS does."""
        est = self.plant.estimate()
        return NedState.of(self.plant.truth() if est is None else est)

    def _send_attitude(self) -> None:
        ned = self._attitude_ned()
        roll, pitch, yaw = ned.euler_ned_frd_rad
        w = _vec3(ned.w_frd_rad_s)
        self._send(self._mav.attitude_encode(self._time_boot_ms(), roll, pitch, yaw, *w))

    def _send_attitude_quaternion(self) -> None:
        ned = self._attitude_ned()
        q, w = _vec4(ned.q_ned_frd_wxyz), _vec3(ned.w_frd_rad_s)
        self._send(self._mav.attitude_quaternion_encode(self._time_boot_ms(), *q, *w))

    def _estimate_ned(self) -> NedState | None:
        """The navigation estimate in MAVLink's frames; None before the first one."""
        est = self.plant.estimate()
        return None if est is None else NedState.of(est)

    def _send_local_position(self) -> None:
        ned = self._estimate_ned()
        if ned is None:
            return
        p, v = _vec3(ned.p_ned_m), _vec3(ned.v_ned_m_s)
        self._send(self._mav.local_position_ned_encode(self._time_boot_ms(), *p, *v))

    def _send_odometry(self) -> None:
        ned = self._estimate_ned()
        if ned is None:
            return
        unknown = [math.nan] + [0.0] * 20
        quality = 100 if ned.valid else 0
        self._send(
            self._mav.odometry_encode(
                int(self.scheduler.time_s * 1e6),
                _mav.MAV_FRAME_LOCAL_NED,
                _mav.MAV_FRAME_BODY_FRD,  # ODOMETRY's velocity is in the child (body) frame
                *_vec3(ned.p_ned_m),
                [float(c) for c in ned.q_ned_frd_wxyz],
                *_vec3(ned.v_body_frd_m_s),
                *_vec3(ned.w_frd_rad_s),
                unknown,
                unknown,
                0,
                _mav.MAV_ESTIMATOR_TYPE_VIO,
                quality,
            )
        )

    def _send_highres_imu(self) -> None:
        imu = self.plant.imu()
        if imu is None:
            return
        a = flu_to_frd(imu.accel_body_m_s2)
        g = flu_to_frd(imu.gyro_body_rad_s)
        self._send(
            self._mav.highres_imu_encode(
                int(self.scheduler.time_s * 1e6),
                *_vec3(a),
                *_vec3(g),
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                20.0,
                0x3F,
            )
        )

    def _send_distance_sensors(self) -> None:
        sensors = self.profile.sensors
        for sensor_id, reading, config, orientation in (
            (0, self.plant.height_down(), sensors.height_down, _mav.MAV_SENSOR_ROTATION_PITCH_270),
            (1, self.plant.height_up(), sensors.height_up, _mav.MAV_SENSOR_ROTATION_PITCH_90),
        ):
            lo = round(config.min_range_m * 100.0)
            hi = round(config.max_range_m * 100.0)
            if reading is None or reading.range_m is None:
                cm = hi + 1  # out of range, as PX4 and ArduPilot report it
            else:
                cm = round(reading.range_m * 100.0)
            self._send(
                self._mav.distance_sensor_encode(
                    self._time_boot_ms(),
                    lo,
                    hi,
                    cm,
                    _mav.MAV_DISTANCE_SENSOR_LASER,
                    sensor_id,
                    orientation,
                    255,
                )
            )

    def _send_extended_sys_state(self) -> None:
        self._send(self._mav.extended_sys_state_encode(0, int(self.stack.landed_state)))

    def _send_autopilot_version(self) -> None:
        stack = self.stack
        self._send(
            self._mav.autopilot_version_encode(
                _CAPABILITIES | stack.capabilities,
                stack.flight_sw_version,
                0,
                0,
                0,
                [0] * 8,
                [0] * 8,
                [0] * 8,
                0,
                0,
                0x5011_0000 + 1,
            )
        )

    def _send_param(self, index: int) -> None:
        param = self.params.at(index)
        if param is None:
            return
        self._send(
            self._mav.param_value_encode(
                param.name.encode(),
                self.params.encode(param),
                int(param.kind),
                len(self.params),
                index,
            )
        )

    def _ack(self, command: int, outcome: Outcome, to: Any) -> None:
        self._send(
            self._mav.command_ack_encode(
                command, int(outcome.result), 0, 0, to.get_srcSystem(), to.get_srcComponent()
            )
        )
        if outcome.text:
            self._statustext(6 if outcome.accepted else 4, outcome.text)

    # ------------------------------------------------------------------ receiving
    def _receive(self) -> None:
        for _ in range(200):  # bounded: a flood cannot starve the physics
            try:
                data = self._conn.recv(4096)
            except OSError:
                return
            if not data:
                return
            if time.monotonic() < self._mute_until_wall:
                continue
            try:
                msgs = self._mav.parse_buffer(bytes(data))
            except Exception:  # a corrupt packet must not kill the vehicle
                continue
            for msg in msgs or ():
                self._run_jobs()  # a job queued before a message was sent acts before it
                self._handle(msg)

    def _for_us(self, msg: Any) -> bool:
        target = getattr(msg, "target_system", 0)
        component = getattr(msg, "target_component", 0)
        return target in (0, self.system_id) and component in (0, _mav.MAV_COMP_ID_AUTOPILOT1)

    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return
        if msg.get_srcSystem() == self.system_id and msg.get_srcComponent() == 1:
            return  # our own echo
        self._last_rx_wall = time.monotonic()
        t = self.scheduler.time_s
        if kind == "HEARTBEAT":
            self.stack.on_gcs_heartbeat(t, msg.get_srcSystem())
            return
        if not self._for_us(msg):
            return
        handler = {
            "COMMAND_LONG": self._on_command_long,
            "COMMAND_INT": self._on_command_int,
            "SET_ATTITUDE_TARGET": self._on_set_attitude_target,
            "SET_POSITION_TARGET_LOCAL_NED": self._on_set_position_target,
            "SET_MODE": self._on_set_mode,
            "PARAM_REQUEST_LIST": self._on_param_request_list,
            "PARAM_REQUEST_READ": self._on_param_request_read,
            "PARAM_SET": self._on_param_set,
            "REQUEST_DATA_STREAM": self._on_request_data_stream,
            "TIMESYNC": self._on_timesync,
            "VISION_POSITION_ESTIMATE": self._on_external_pose,
            "ODOMETRY": self._on_external_pose,
            "SET_GPS_GLOBAL_ORIGIN": self._on_set_gps_global_origin,
        }.get(kind)
        if handler is not None:
            handler(msg)

    def _on_command_long(self, msg: Any) -> None:
        params = (
            msg.param1,
            msg.param2,
            msg.param3,
            msg.param4,
            msg.param5,
            msg.param6,
            msg.param7,
        )
        self._ack(msg.command, self._command(msg.command, params), msg)

    def _on_command_int(self, msg: Any) -> None:
        params = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
        self._ack(msg.command, self._command(msg.command, params), msg)

    def _command(self, command: int, p: tuple[float, ...]) -> Outcome:
        t = self.scheduler.time_s
        stack = self.stack
        if command == _mav.MAV_CMD_COMPONENT_ARM_DISARM:
            force = abs(p[1] - FORCE_DISARM_MAGIC) < 0.5
            return stack.arm(t, force) if p[0] >= 0.5 else stack.disarm(t, force)
        if command == _mav.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & _mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                return Outcome(MavResult.UNSUPPORTED, "only custom modes are supported")
            return stack.set_mode(t, stack.find_mode(stack.custom_mode_from_command(p[1], p[2])))
        if command == _mav.MAV_CMD_NAV_TAKEOFF:
            return stack.takeoff(t, p[6])
        if command == _mav.MAV_CMD_NAV_LAND:
            return stack.land(t)
        if command == _mav.MAV_CMD_SET_MESSAGE_INTERVAL:
            return self._message_interval(int(p[0]), p[1])
        if command == _mav.MAV_CMD_GET_MESSAGE_INTERVAL:
            msg_id = int(p[0])
            interval = self._streams.get(msg_id)
            us = 0 if interval is None else int(interval * 1e6)
            self._send(self._mav.message_interval_encode(msg_id, us))
            return Outcome(MavResult.ACCEPTED)
        if command == _mav.MAV_CMD_REQUEST_MESSAGE:
            ok = self._send_message(int(p[0]))
            return Outcome(MavResult.ACCEPTED if ok else MavResult.UNSUPPORTED)
        if command == _mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self._send_autopilot_version()
            return Outcome(MavResult.ACCEPTED)
        return Outcome(MavResult.UNSUPPORTED)

    def _message_interval(self, msg_id: int, interval_us: float) -> Outcome:
        """MAV_CMD_SET_MESSAGE_INTERVAL: −1 stops, 0 restores the default, > 0 sets µs."""
        if msg_id not in _STREAMABLE:
            return Outcome(MavResult.UNSUPPORTED)
        if interval_us < -0.5:
            self._set_interval(msg_id, None)
        elif interval_us < 0.5:
            default = self.stack.default_streams_hz.get(msg_id)
            self._set_interval(msg_id, None if default is None else 1.0 / default)
        else:
            self._set_interval(msg_id, interval_us * 1e-6)
        return Outcome(MavResult.ACCEPTED)

    def _on_request_data_stream(self, msg: Any) -> None:
        """ArduPilot's legacy stream request (PX4 ignores it: its stack has no groups)."""
        table = self.stack.stream_groups
        groups = (
            list(table.values()) if msg.req_stream_id == 0 else [table.get(msg.req_stream_id, ())]
        )
        rate = float(msg.req_message_rate)
        for group in groups:
            for message_id in group:
                on = msg.start_stop != 0 and rate > 0.0
                self._set_interval(message_id, 1.0 / rate if on else None)

    def _on_set_mode(self, msg: Any) -> None:
        """SET_MODE; acknowledged as PX4 (COMMAND_ACK for DO_SET_MODE) and ArduPilot (COMMAND_ACK
        whose ``command`` is the SET_MODE message id, 11) do."""
        t = self.scheduler.time_s
        if not msg.base_mode & _mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            outcome = Outcome(MavResult.UNSUPPORTED)
        else:
            outcome = self.stack.set_mode(t, self.stack.find_mode(int(msg.custom_mode)))
        self._ack(self.stack.set_mode_ack_command, outcome, msg)

    def _on_set_attitude_target(self, msg: Any) -> None:
        mask = int(msg.type_mask)
        q_xyzw: tuple[float, float, float, float] | None = None
        if not mask & 128:
            q = np.asarray(msg.q, dtype=float)
            if not np.all(np.isfinite(q)) or not 0.5 < float(np.linalg.norm(q)) < 1.5:
                return
            e = quat_ned_frd_wxyz_to_enu_flu(q)
            q_xyzw = _vec4(e)
        thrust = None if mask & 64 else float(msg.thrust)
        if thrust is not None and not math.isfinite(thrust):
            return
        yaw_rate = None
        if not mask & 4 and math.isfinite(msg.body_yaw_rate):
            rates_flu = frd_to_flu([msg.body_roll_rate, msg.body_pitch_rate, msg.body_yaw_rate])
            yaw_rate = float(rates_flu[2])
        if q_xyzw is None and thrust is None:
            return
        self._setpoints += 1
        cmd = AttitudeCommand(self.scheduler.time_s, q_xyzw, thrust, yaw_rate)
        self.stack.on_attitude(cmd)

    def _on_set_position_target(self, msg: Any) -> None:
        if msg.coordinate_frame != _mav.MAV_FRAME_LOCAL_NED:
            return
        mask = int(msg.type_mask)
        ned_p = [math.nan if mask & bit else v for bit, v in ((1, msg.x), (2, msg.y), (4, msg.z))]
        ned_v = [0.0 if mask & bit else v for bit, v in ((8, msg.vx), (16, msg.vy), (32, msg.vz))]
        ned_a = [
            0.0 if mask & (bit | 512) else v
            for bit, v in ((64, msg.afx), (128, msg.afy), (256, msg.afz))
        ]
        if not all(math.isfinite(v) for v in ned_v + ned_a):
            return
        p, v, a = ned_to_enu(ned_p), ned_to_enu(ned_v), ned_to_enu(ned_a)
        yaw = None
        if not mask & 1024 and math.isfinite(msg.yaw):
            q_ned = quat_ned_frd_wxyz_from_euler(0.0, 0.0, float(msg.yaw))
            yaw = yaw_from_quat_xyzw(quat_ned_frd_wxyz_to_enu_flu(q_ned))
        yaw_rate = None
        if not mask & 2048 and math.isfinite(msg.yaw_rate):
            yaw_rate = float(frd_to_flu([0.0, 0.0, msg.yaw_rate])[2])
        self._setpoints += 1
        cmd = PositionCommand(
            self.scheduler.time_s,
            _vec3(p),
            _vec3(v),
            _vec3(a),
            yaw,
            yaw_rate,
        )
        self.stack.on_position(cmd)

    def _on_param_request_list(self, msg: Any) -> None:
        del msg
        for index in range(len(self.params)):
            self._send_param(index)

    def _on_param_request_read(self, msg: Any) -> None:
        if msg.param_index >= 0:
            self._send_param(int(msg.param_index))
            return
        self._send_param(self.params.index_of(_param_id(msg.param_id)))

    def _on_param_set(self, msg: Any) -> None:
        name = _param_id(msg.param_id)
        param = self.params.lookup(name)
        if param is None:
            self._statustext(4, f"unknown parameter {name}")
            return
        self.params.set(name, self.params.decode(param, float(msg.param_value), msg.param_type))
        self._send_param(self.params.index_of(name))

    def _on_timesync(self, msg: Any) -> None:
        """Answer a TIMESYNC request (tc1 = 0) with our time in ns (PX4/ArduPilot do the same)."""
        if msg.tc1 != 0:
            return
        now_ns = int(self.scheduler.time_s * 1e9)
        self._send(self._mav.timesync_encode(now_ns, msg.ts1))

    def _on_external_pose(self, msg: Any) -> None:
        """An external pose (VIO, motion capture): counted; the SITL's estimate is the plant's."""
        del msg
        self.external_poses += 1

    def _on_set_gps_global_origin(self, msg: Any) -> None:
        self._send(self._mav.gps_global_origin_encode(msg.latitude, msg.longitude, msg.altitude, 0))


def _param_id(raw: Any) -> str:
    text = raw.decode(errors="ignore") if isinstance(raw, bytes) else str(raw)
    return text.split("\x00", 1)[0]


def _vec3(v: Any) -> tuple[float, float, float]:
    """The first three components of ``v`` as Python floats (MAVLink fields, commands)."""
    return float(v[0]), float(v[1]), float(v[2])


def _vec4(v: Any) -> tuple[float, float, float, float]:
    """The four components of a quaternion ``v`` as Python floats."""
    return float(v[0]), float(v[1]), float(v[2]), float(v[3])
