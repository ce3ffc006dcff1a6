"""A plain pymavlink client against a MavlinkPlant on loopback, with bounded waits."""

from __future__ import annotations

import contextlib
import math
import socket
import threading
import time
from collections.abc import Callable, Iterator, Mapping
from typing import Any

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mav2

from rollocli.config import Profile, load_profile
from rollocli.mavlink import Autopilot, mode_by_name
from rollocli.plant import Plant
from rollocli.sitl import MavlinkPlant

#: Simulated seconds per wall second in these tests (every timeout scales with it).
SPEED = 4.0
PROFILE: Profile = load_profile()

MAV_CMD_DO_SET_MODE = mav2.MAV_CMD_DO_SET_MODE
MAV_CMD_COMPONENT_ARM_DISARM = mav2.MAV_CMD_COMPONENT_ARM_DISARM
MAV_CMD_SET_MESSAGE_INTERVAL = mav2.MAV_CMD_SET_MESSAGE_INTERVAL
MAV_CMD_NAV_TAKEOFF = mav2.MAV_CMD_NAV_TAKEOFF
PX4_OFFBOARD = mode_by_name(Autopilot.PX4, "OFFBOARD").main
PX4_AUTO_LAND = mode_by_name(Autopilot.PX4, "AUTO.LAND").custom_mode
AP_GUIDED = mode_by_name(Autopilot.ARDUPILOT, "GUIDED").main
AP_LAND = mode_by_name(Autopilot.ARDUPILOT, "LAND").main
#: SET_ATTITUDE_TARGET type_mask: ignore the three body rates.
IGNORE_RATES = (
    mav2.ATTITUDE_TARGET_TYPEMASK_BODY_ROLL_RATE_IGNORE
    | mav2.ATTITUDE_TARGET_TYPEMASK_BODY_PITCH_RATE_IGNORE
    | mav2.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
)
#: Keyword arguments of :class:`~rollocli.plant.Plant` that :func:`sitl_session` passes on.
PLANT_KEYS = ("seed", "start_p_world_m", "start_yaw_rad", "boxes")


def serve(plant_kw: dict[str, Any], **sitl_kw: Any) -> tuple[Plant, MavlinkPlant]:
    """Build a plant (no lidar) and serve it; the caller closes both, the server first."""
    boxes = plant_kw.pop("boxes", ())
    plant = Plant(PROFILE, boxes, lidar=False, **plant_kw)
    try:
        return plant, MavlinkPlant(plant, **sitl_kw)
    except BaseException:
        plant.close()
        raise


def free_udp_port() -> int:
    """Return a UDP port on 127.0.0.1 that is free now."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def free_tcp_port() -> int:
    """Return a TCP port on 127.0.0.1 that is free now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class Client:
    """A ground station / companion: listens where the SITL sends, speaks MAVLink 2."""

    def __init__(self, port: int) -> None:
        self.conn: Any = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{port}", source_system=255, source_component=190
        )
        self.mav: Any = mav2.MAVLink(self.conn, srcSystem=255, srcComponent=190)
        self.conn.mav = self.mav
        self.conn.WIRE_PROTOCOL_VERSION = "2.0"
        self.conn.first_byte = False
        self.lock = threading.Lock()
        self.thrust = 0.0
        self.q_wxyz = (1.0, 0.0, 0.0, 0.0)
        self._streaming = threading.Event()
        self._quit = threading.Event()
        self._thread: threading.Thread | None = None

    def close(self) -> None:
        self.stop_stream()
        self._quit.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.conn.close()

    def send(self, build: Callable[[Any], Any]) -> None:
        with self.lock:
            self.mav.send(build(self.mav))

    def recv(self, types: str | list[str] | None, timeout_s: float) -> Any:
        """Return the next message of ``types`` within ``timeout_s`` wall seconds, or None."""
        end = time.monotonic() + timeout_s
        wanted = [types] if isinstance(types, str) else types
        while time.monotonic() < end:
            data = self.conn.recv()
            if not data:
                time.sleep(0.001)
                continue
            for msg in self.mav.parse_buffer(bytes(data)) or ():
                if wanted is None or msg.get_type() in wanted:
                    return msg
        return None

    def wait_for(
        self, types: str | list[str], cond: Callable[[Any], bool], timeout_s: float
    ) -> Any:
        """Return the first message of ``types`` for which ``cond`` holds, or None."""
        end = time.monotonic() + timeout_s
        while (left := end - time.monotonic()) > 0:
            msg = self.recv(types, left)
            if msg is not None and cond(msg):
                return msg
        return None

    def command(self, command: int, *params: float, timeout_s: float = 10.0) -> int | None:
        """Send COMMAND_LONG and return the ACK's result (None: no ACK).

        The waits here (ACK, PARAM_VALUE echo, first HEARTBEAT) are for "eventually", not timings:
        their bounds are generous for CI's loaded 2 cores and cost nothing when the reply comes.
        """
        p = [*params, *([0.0] * (7 - len(params)))]
        self.send(lambda m: m.command_long_encode(1, 1, command, 0, *p))
        ack = self.wait_for("COMMAND_ACK", lambda a: a.command == command, timeout_s)
        return None if ack is None else int(ack.result)

    def param_set(self, name: str, value: float, kind: int) -> Any:
        """PARAM_SET and return the PARAM_VALUE echo."""
        self.send(lambda m: m.param_set_encode(1, 1, name.encode(), value, kind))
        return self.wait_for("PARAM_VALUE", lambda p: p.param_id == name, 10.0)

    # --- a set-point stream at 50 Hz wall -----------------------------------------------
    def start_stream(self, thrust: float) -> None:
        self.thrust = thrust
        self._streaming.set()
        if self._thread is None:
            self._thread = threading.Thread(target=self._stream, daemon=True)
            self._thread.start()

    def stop_stream(self) -> None:
        self._streaming.clear()

    def _stream(self) -> None:
        while not self._quit.is_set():
            if self._streaming.is_set():
                thrust, q = self.thrust, list(self.q_wxyz)
                with self.lock:
                    self.mav.send(
                        self.mav.set_attitude_target_encode(
                            0, 1, 1, IGNORE_RATES, q, 0.0, 0.0, 0.0, thrust
                        )
                    )
                self.send(lambda m: m.heartbeat_encode(18, 8, 0, 0, 4))
            time.sleep(0.02)


@contextlib.contextmanager
def sitl_session(autopilot: str, **kwargs: Any) -> Iterator[tuple[MavlinkPlant, Client]]:
    """A MavlinkPlant serving in the background and a client that has seen its heartbeat."""
    port = free_udp_port()
    client = Client(port)
    kwargs.setdefault("speed", SPEED)
    plant_kw = {k: kwargs.pop(k) for k in PLANT_KEYS if k in kwargs}
    plant, sitl = serve(plant_kw, url=f"udpout:127.0.0.1:{port}", autopilot=autopilot, **kwargs)
    try:
        sitl.start()
        assert client.recv("HEARTBEAT", 10.0) is not None, "the SITL sent no heartbeat"
        yield sitl, client
    finally:
        client.close()
        sitl.close()
        plant.close()


def wait_until(cond: Callable[[], bool], timeout_s: float) -> bool:
    """Poll ``cond`` every 10 ms for ``timeout_s`` wall seconds."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.01)
    return cond()


#: Wall-clock cap on a wait bounded in simulated time: only a SITL that has stopped stepping
#: (a hang, a dead thread) meets it. CI's 2 cores under the suite's load ran the plant at well
#: under ``SPEED`` (the pacing slips and re-anchors), so a wall bound of ``sim_s / SPEED`` failed
#: runs whose simulated behaviour was right.
STALL_WALL_S = 60.0


def wait_sim(sitl: MavlinkPlant, cond: Callable[[], bool], sim_s: float) -> bool:
    """Poll ``cond`` until it holds or ``sim_s`` of the SITL's simulated time have passed.

    The bound is on the autopilot's clock, which is what the tests' timeouts are about (``COM_*``
    and ``DISARM_DELAY`` are simulated seconds); the wall clock bounds only a stall.
    """
    t_end = sitl.status().t_s + sim_s
    wall_end = time.monotonic() + STALL_WALL_S + 2.0 * sim_s / SPEED
    while time.monotonic() < wall_end:
        done = sitl.status().t_s >= t_end  # read before cond: a late cond still counts
        if cond():
            return True
        if done:
            return False
        time.sleep(0.01)
    return cond()


_UNSET = object()


class Timeline:
    """The autopilot's state changes stamped with the tick they happened at, in the SITL's thread.

    A test that reads ``sitl.status().t_s`` after ``wait_until`` saw a change gets a time late by
    however long the test thread waited for a core, times ``SPEED`` (100 ms of load is 0.4 s
    simulated), which broke 0.15 s bounds under load. This records, after the flight stack's
    update of every tick, each change of the mode, arming, landed state, failsafe, the time and
    thrust of the latest set-point (and of any ``extra`` reading); the times are the
    simulation's own, whatever the host's load.
    """

    def __init__(
        self, sitl: MavlinkPlant, extra: Mapping[str, Callable[[], object]] | None = None
    ) -> None:
        self.sitl = sitl
        #: More keys: name → a reading taken in the SITL's thread every tick (cheap, hashable).
        self.extra = dict(extra or {})
        self._lock = threading.Lock()
        self._changes: list[tuple[float, str, object]] = []
        self._last: dict[str, object] = {}
        installed = threading.Event()

        def install() -> None:
            sched = sitl.scheduler
            sched.add("test.timeline", sched.base_rate_hz, self._record)  # after the stack's
            installed.set()

        sitl.call(install)
        assert installed.wait(STALL_WALL_S), "the SITL never ran the timeline's install job"

    def _record(self, t_s: float) -> None:
        stack = self.sitl.stack
        now = {
            "mode": stack.mode.name,
            "armed": stack.armed,
            "landed_state": stack.landed_state.name,
            "failsafe": stack.failsafe,
            # Rounded: t − (t − t_sp) is t_sp only to an ulp, which would read as a change.
            "setpoint_t_s": round(t_s - stack.setpoint_age_s(t_s), 6),
            "thrust": None if stack.attitude_cmd is None else stack.attitude_cmd.thrust,
        }
        for key, read in self.extra.items():
            now[key] = read()
        with self._lock:
            for key, value in now.items():
                if self._last.get(key, _UNSET) != value:
                    self._last[key] = value
                    self._changes.append((t_s, key, value))

    def first(self, key: str, value: object, after_s: float = -math.inf) -> float | None:
        """The simulated time ``key`` first became ``value``, at or after ``after_s`` (or None).

        At: a status read shows the time of the tick about to run, and a set-point received
        then is stamped, and recorded, at that very tick."""
        with self._lock:
            for t_s, k, v in self._changes:
                if k == key and v == value and t_s >= after_s:
                    return t_s
        return None

    def latest(self, key: str) -> object:
        """The last recorded value of ``key``."""
        with self._lock:
            return self._last.get(key)

    def wait(self, key: str, value: object, sim_s: float, after_s: float = -math.inf) -> float:
        """Wait (``sim_s`` simulated seconds at most) for ``key`` to become ``value`` after
        ``after_s``; return when it did, on the simulated clock."""
        assert wait_sim(self.sitl, lambda: self.first(key, value, after_s) is not None, sim_s), (
            f"{key} never became {value!r} within {sim_s} s simulated: {self.sitl.status().line()}"
        )
        t_s = self.first(key, value, after_s)
        assert t_s is not None
        return t_s
