"""A tiny fake autopilot on loopback UDP, speaking MAVLink 2 with PX4 or ArduPilot semantics.

It is deliberately small: HEARTBEAT, streams on request (SET_MESSAGE_INTERVAL), PARAM_REQUEST_READ
and PARAM_SET (PX4 integers bytewise, ArduPilot as floats), COMMAND_LONG answered with
COMMAND_ACK, TIMESYNC, SET_GPS_GLOBAL_ORIGIN, and it records every SET_ATTITUDE_TARGET and
SET_POSITION_TARGET_LOCAL_NED. Switches make it go silent, change mode (a pilot), refuse arming or
carry mis-set parameters. Only 127.0.0.1, and it stops by itself after ``lifetime_s``.

The vehicle does not move: the link's job (frames, fields, failsafes) is what is under test, not
flight dynamics.
"""

from __future__ import annotations

import contextlib
import math
import select
import socket
import struct
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mav2

PX4_DEFAULTS: dict[str, tuple[float, int]] = {
    "COM_OBL_RC_ACT": (4, mav2.MAV_PARAM_TYPE_INT32),
    "COM_OF_LOSS_T": (0.5, mav2.MAV_PARAM_TYPE_REAL32),
    "MPC_THR_HOVER": (0.66, mav2.MAV_PARAM_TYPE_REAL32),
    "MPC_THR_MIN": (0.08, mav2.MAV_PARAM_TYPE_REAL32),
    "COM_DISARM_LAND": (-1.0, mav2.MAV_PARAM_TYPE_REAL32),
    "COM_DISARM_PRFLT": (-1.0, mav2.MAV_PARAM_TYPE_REAL32),
    "EKF2_EV_CTRL": (9, mav2.MAV_PARAM_TYPE_INT32),
}
ARDUPILOT_DEFAULTS: dict[str, tuple[float, int]] = {
    "GUID_OPTIONS": (8, mav2.MAV_PARAM_TYPE_INT32),
    "GUID_TIMEOUT": (1.0, mav2.MAV_PARAM_TYPE_REAL32),
    "FS_GCS_ENABLE": (5, mav2.MAV_PARAM_TYPE_INT8),
    "SYSID_MYGCS": (245, mav2.MAV_PARAM_TYPE_INT16),
    "MOT_THST_HOVER": (0.66, mav2.MAV_PARAM_TYPE_REAL32),
    "DISARM_DELAY": (10, mav2.MAV_PARAM_TYPE_INT8),
    "EK3_SRC1_POSXY": (6, mav2.MAV_PARAM_TYPE_INT8),
    "EK3_SRC1_YAW": (6, mav2.MAV_PARAM_TYPE_INT8),
}
PX4_OFFBOARD = 6 << 16
PX4_POSCTL = 3 << 16
PX4_LAND = (4 << 16) | (6 << 24)
APM_GUIDED, APM_LOITER, APM_LAND, APM_STABILIZE = 4, 5, 9, 0


@dataclass
class Received:
    """One message the fake got, with its arrival time (time.monotonic)."""

    t_s: float
    msg: Any


@dataclass
class FakeConfig:
    """What the fake is and how it behaves."""

    autopilot: str = "px4"  # or "ardupilot"
    sysid: int = 1
    rate_hz: float = 50.0  # the fastest stream
    heartbeat_hz: float = 10.0  # faster than the real 1 Hz keeps tests short
    stream_on_request: bool = True  # ArduPilot's default: only HEARTBEAT until asked
    extra_heartbeats: bool = False  # also a GCS (255/190) and a gimbal (1/154)
    autopilot_heartbeat: bool = True  # False: only the extra heartbeats
    refuse_arm: int | None = None  # a MAV_RESULT to answer arming with
    answer_timesync: bool = True
    boot_offset_s: float = 100.0  # the fake "booted" this long before it started
    position_ned_m: tuple[float, float, float] = (0.0, 0.0, -0.2)
    q_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    battery_remaining_pct: int = 80
    battery_current_ca: int = 1234
    battery_cells_mv: tuple[int, ...] = (4000, 4000, 4000, 4000, 4000, 4000)
    land_time_s: float = 0.3  # LAND mode reaches the ground after this
    disarm_on_land: bool = True
    distance_down_cm: int = 20
    distance_up_cm: int = 300
    obstacle_ring: bool = False
    signing_key: bytes | None = None
    params: dict[str, tuple[float, int]] = field(default_factory=dict)
    ignore_param_sets: tuple[str, ...] = ()  # PARAM_SETs of these are dropped (no echo)
    air_when_engaged: bool = True  # armed in OFFBOARD/GUIDED reports IN_AIR (else: as set)
    lifetime_s: float = 60.0


class FakeAutopilot:
    """Run a fake autopilot on 127.0.0.1.

    Two ways to meet the link: as a UDP server on an OS-chosen port (``url`` is then what the
    link connects to with ``udpout:``), or sending to a port the link listens on
    (``target_port``: the link uses ``udpin:``).
    """

    def __init__(self, config: FakeConfig | None = None, target_port: int | None = None) -> None:
        self.cfg = config or FakeConfig()
        cfg = self.cfg
        defaults = PX4_DEFAULTS if cfg.autopilot == "px4" else ARDUPILOT_DEFAULTS
        self.params: dict[str, tuple[float, int]] = {**defaults, **cfg.params}
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.port = self.sock.getsockname()[1]
        self.peer: tuple[str, int] | None = None
        self._serve = target_port is None
        if target_port is not None:
            self.peer = ("127.0.0.1", target_port)
        self._out = _Writer(self)
        self.mav = mav2.MAVLink(self._out, srcSystem=cfg.sysid, srcComponent=1)
        self.mav.robust_parsing = True
        if cfg.signing_key is not None:
            self.mav.signing.secret_key = cfg.signing_key
            self.mav.signing.sign_outgoing = True
            self.mav.signing.link_id = 1
            self.mav.signing.timestamp = int((time.time() - 1420070400) * 1e5)
        self.gcs = mav2.MAVLink(self._out, srcSystem=255, srcComponent=190)
        self.gimbal = mav2.MAVLink(self._out, srcSystem=cfg.sysid, srcComponent=154)
        self.silent = threading.Event()
        self.no_position = threading.Event()  # the EKF lost its position: no LOCAL_POSITION_NED
        self.lock = threading.Lock()
        self.received: list[Received] = []
        self.commands: list[Received] = []
        self.intervals: dict[int, float] = {}
        self.armed = False
        self.custom_mode = PX4_POSCTL if cfg.autopilot == "px4" else APM_LOITER
        self.landed_state = mav2.MAV_LANDED_STATE_ON_GROUND
        self.land_started_s: float | None = None
        self.origin: tuple[int, int, int] | None = None
        self.last_setpoint_s = -math.inf
        self.telemetry_sent: list[tuple[float, int]] = []  # (time, time_boot_ms)
        self._t_start = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="fake-autopilot", daemon=True)

    # ------------------------------------------------------------------ control

    @property
    def url(self) -> str:
        """What the link connects to (``udpout:`` to this fake's port)."""
        return f"udpout:127.0.0.1:{self.port}"

    def start(self) -> FakeAutopilot:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.sock.close()

    def __enter__(self) -> FakeAutopilot:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def set_mode(self, custom_mode: int) -> None:
        """Change the mode as a pilot would (RC switch)."""
        with self.lock:
            self.custom_mode = custom_mode

    def boot_ms(self) -> int:
        return int((time.monotonic() - self._t_start + self.cfg.boot_offset_s) * 1000)

    def of_type(self, kind: str) -> list[Received]:
        with self.lock:
            return [r for r in self.received if r.msg.get_type() == kind]

    def param_sets(self) -> list[tuple[float, str, float]]:
        """Every PARAM_SET received: (time, name, value as sent on the wire, decoded)."""
        out = []
        for r in self.of_type("PARAM_SET"):
            name = r.msg.param_id if isinstance(r.msg.param_id, str) else r.msg.param_id.decode()
            value = r.msg.param_value
            if self.cfg.autopilot == "px4" and r.msg.param_type == mav2.MAV_PARAM_TYPE_INT32:
                value = struct.unpack("<i", struct.pack("<f", value))[0]
            out.append((r.t_s, name, float(value)))
        return out

    def command_ids(self) -> list[int]:
        with self.lock:
            return [r.msg.command for r in self.commands]

    # ------------------------------------------------------------------ loop

    def _run(self) -> None:
        cfg = self.cfg
        next_hb = next_stream = 0.0
        slow_every = max(1, round(cfg.rate_hz / 5.0))
        tick = 0
        while not self._stop.is_set() and time.monotonic() - self._t_start < cfg.lifetime_s:
            now = time.monotonic()
            ready, _, _ = select.select([self.sock], [], [], 0.002)
            if ready:
                self._receive()
            self._advance(now)
            if self.silent.is_set() or self.peer is None:
                continue
            if now >= next_hb:
                next_hb = now + 1.0 / cfg.heartbeat_hz
                self._heartbeat()
            if now >= next_stream:
                # Fixed schedule (no drift): the stream keeps its rate on average.
                next_stream = max(next_stream + 1.0 / cfg.rate_hz, now - 1.0 / cfg.rate_hz)
                self._stream(slow=tick % slow_every == 0)
                tick += 1

    def _advance(self, now: float) -> None:
        rollo_mode = PX4_OFFBOARD if self.cfg.autopilot == "px4" else APM_GUIDED
        with self.lock:
            if self.armed and self.custom_mode == rollo_mode and self.cfg.air_when_engaged:
                self.landed_state = mav2.MAV_LANDED_STATE_IN_AIR
            if self.land_started_s is not None and now - self.land_started_s > self.cfg.land_time_s:
                self.landed_state = mav2.MAV_LANDED_STATE_ON_GROUND
                if self.cfg.disarm_on_land:
                    self.armed = False
                self.land_started_s = None

    def _receive(self) -> None:
        while True:
            try:
                data, addr = self.sock.recvfrom(65535)
            except BlockingIOError:
                return
            if self._serve:
                self.peer = addr  # answer whoever spoke last (a new link replaces an old one)
            for msg in self.mav.parse_buffer(data) or []:
                if msg.get_type() != "BAD_DATA":
                    self._handle(msg)

    def _wanted(self, msg_id: int) -> bool:
        return not self.cfg.stream_on_request or self.intervals.get(msg_id, -1.0) > 0

    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        now = time.monotonic()
        with self.lock:
            self.received.append(Received(now, msg))
        px4 = self.cfg.autopilot == "px4"
        if kind == "COMMAND_LONG":
            with self.lock:
                self.commands.append(Received(now, msg))
            self._command(msg, now, px4)
        elif kind == "PARAM_REQUEST_READ":
            name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
            if name in self.params:
                self._param_value(name)
        elif kind == "PARAM_SET":
            name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
            if name in self.cfg.ignore_param_sets:
                return
            _, ptype = self.params.get(name, (0.0, msg.param_type))
            value = msg.param_value
            if px4 and ptype == mav2.MAV_PARAM_TYPE_INT32:
                value = struct.unpack("<i", struct.pack("<f", value))[0]
            self.params[name] = (value, ptype)
            self._param_value(name)
        elif kind == "TIMESYNC" and msg.tc1 == 0 and self.cfg.answer_timesync:
            if not self.silent.is_set():
                self.mav.timesync_send(self.boot_ms() * 1_000_000, msg.ts1)
        elif kind == "SET_ATTITUDE_TARGET":
            self.last_setpoint_s = now
        elif kind == "SET_GPS_GLOBAL_ORIGIN":
            self.origin = (msg.latitude, msg.longitude, msg.altitude)
            self.mav.gps_global_origin_send(msg.latitude, msg.longitude, msg.altitude, 0)

    def _command(self, msg: Any, now: float, px4: bool) -> None:
        result = mav2.MAV_RESULT_ACCEPTED
        cmd = msg.command
        if cmd == mav2.MAV_CMD_SET_MESSAGE_INTERVAL:
            self.intervals[int(msg.param1)] = msg.param2
        elif cmd == mav2.MAV_CMD_COMPONENT_ARM_DISARM:
            if msg.param1 == 1.0:
                if self.cfg.refuse_arm is not None:
                    result = self.cfg.refuse_arm
                else:
                    self.armed = True
            else:
                self.armed = False
        elif cmd == mav2.MAV_CMD_DO_SET_MODE:
            if px4:
                mode = (int(msg.param2) << 16) | (int(msg.param3) << 24)
                if mode == PX4_OFFBOARD and now - self.last_setpoint_s > 0.5:
                    result = mav2.MAV_RESULT_TEMPORARILY_REJECTED  # no set-point stream yet
            else:
                mode = int(msg.param2)
            if result == mav2.MAV_RESULT_ACCEPTED:
                with self.lock:
                    self.custom_mode = mode
                    if mode == (PX4_LAND if px4 else APM_LAND):
                        self.landed_state = mav2.MAV_LANDED_STATE_LANDING
                        self.land_started_s = now
        elif (
            cmd == mav2.MAV_CMD_REQUEST_MESSAGE
            and int(msg.param1) == mav2.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN
            and self.origin
        ):
            self.mav.gps_global_origin_send(*self.origin, 0)
        if not self.silent.is_set():
            self.mav.command_ack_send(cmd, result)

    def _param_value(self, name: str) -> None:
        value, ptype = self.params[name]
        wire = float(value)
        if self.cfg.autopilot == "px4" and ptype == mav2.MAV_PARAM_TYPE_INT32:
            wire = struct.unpack("<f", struct.pack("<i", int(value)))[0]
        index = sorted(self.params).index(name)
        self.mav.param_value_send(name.encode(), wire, ptype, len(self.params), index)

    def _heartbeat(self) -> None:
        cfg = self.cfg
        autopilot = (
            mav2.MAV_AUTOPILOT_PX4 if cfg.autopilot == "px4" else mav2.MAV_AUTOPILOT_ARDUPILOTMEGA
        )
        base = mav2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        with self.lock:
            if self.armed:
                base |= mav2.MAV_MODE_FLAG_SAFETY_ARMED
            mode = self.custom_mode
        if cfg.extra_heartbeats or not cfg.autopilot_heartbeat:
            self.gcs.heartbeat_send(mav2.MAV_TYPE_GCS, mav2.MAV_AUTOPILOT_INVALID, 0, 0, 4)
            self.gimbal.heartbeat_send(mav2.MAV_TYPE_GIMBAL, mav2.MAV_AUTOPILOT_INVALID, 0, 0, 4)
        if cfg.autopilot_heartbeat:
            self.mav.heartbeat_send(mav2.MAV_TYPE_QUADROTOR, autopilot, base, mode, 4)

    def _stream(self, *, slow: bool) -> None:
        cfg = self.cfg
        t_ms = self.boot_ms()
        x, y, z = cfg.position_ned_m
        if self._wanted(mav2.MAVLINK_MSG_ID_LOCAL_POSITION_NED) and not self.no_position.is_set():
            self.mav.local_position_ned_send(t_ms, x, y, z, 0.0, 0.0, 0.0)
            with self.lock:
                self.telemetry_sent.append((time.monotonic(), t_ms))
        if self._wanted(mav2.MAVLINK_MSG_ID_ATTITUDE_QUATERNION):
            self.mav.attitude_quaternion_send(t_ms, *cfg.q_wxyz, 0.0, 0.0, 0.0)
        if self._wanted(mav2.MAVLINK_MSG_ID_DISTANCE_SENSOR):
            self.mav.distance_sensor_send(
                t_ms, 10, 500, cfg.distance_down_cm, 0, 0, mav2.MAV_SENSOR_ROTATION_PITCH_270, 0
            )
            self.mav.distance_sensor_send(
                t_ms, 10, 500, cfg.distance_up_cm, 0, 1, mav2.MAV_SENSOR_ROTATION_PITCH_90, 0
            )
        if not slow:
            return
        if self._wanted(mav2.MAVLINK_MSG_ID_SYS_STATUS):
            volts = sum(cfg.battery_cells_mv)
            self.mav.sys_status_send(
                0,
                0,
                0,
                500,
                volts,
                cfg.battery_current_ca,
                cfg.battery_remaining_pct,
                0,
                0,
                0,
                0,
                0,
                0,
            )
        if self._wanted(mav2.MAVLINK_MSG_ID_BATTERY_STATUS):
            cells = list(cfg.battery_cells_mv) + [65535] * (10 - len(cfg.battery_cells_mv))
            self.mav.battery_status_send(
                0, 0, 0, 2500, cells, cfg.battery_current_ca, -1, -1, cfg.battery_remaining_pct
            )
        if self._wanted(mav2.MAVLINK_MSG_ID_EXTENDED_SYS_STATE):
            with self.lock:
                landed = self.landed_state
            self.mav.extended_sys_state_send(0, landed)
        if cfg.obstacle_ring and self._wanted(mav2.MAVLINK_MSG_ID_OBSTACLE_DISTANCE):
            distances = [65535] * 72
            distances[0] = 150  # 1.5 m dead ahead
            distances[18] = 250  # 2.5 m to the right (90° clockwise)
            self.mav.obstacle_distance_send(
                t_ms * 1000, 0, distances, 5, 20, 1000, 0.0, 0.0, mav2.MAV_FRAME_BODY_FRD
            )


class _Writer:
    """The file-like object pymavlink writes packets to: one UDP datagram per packet."""

    def __init__(self, fake: FakeAutopilot) -> None:
        self.fake = fake

    def write(self, buf: bytes) -> None:
        peer = self.fake.peer
        if peer is None or self.fake.silent.is_set():
            return
        with contextlib.suppress(OSError):
            self.fake.sock.sendto(bytes(buf), peer)


def free_udp_port() -> int:
    """A port nobody listens on right now (for the link's ``udpin:``)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])
