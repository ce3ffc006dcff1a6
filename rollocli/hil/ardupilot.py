"""ArduPilot's JSON SITL backend, served by rollo's plant (``--model JSON``, UDP 9002).

The truth is ArduPilot's ``libraries/SITL/SIM_JSON.cpp`` / ``SIM_JSON.h``:

* Each SITL frame ArduPilot sends one binary servo packet to UDP ``9002``: little-endian
  ``uint16 magic`` (18458 for 16 channels, 29569 for 32 with ``SERVO_32_ENABLE``),
  ``uint16 frame_rate`` (Hz, ``SIM_RATE_HZ``), ``uint32 frame_count``, ``uint16 pwm[16|32]`` (µs).
  It then blocks until the physics answers to the packet's source address.
* The answer is one JSON object between newlines: ``timestamp`` (s, absolute physics time, which
  ArduPilot's clock follows), ``imu.gyro`` (rad/s, body FRD), ``imu.accel_body`` (m/s², specific
  force, FRD), ``position`` (m, NED from home), ``velocity`` (m/s, NED), ``quaternion``
  (w, x, y, z, NED ← FRD) and optional ``rng_1`` … ``rng_6`` (m), read by range finders of
  ``RNGFNDn_TYPE = 100`` (SITL). NaN means no sensor; the bridge sends a distance past the
  sensor's maximum for "no return", which ArduPilot reports as out of range.
* ``frame_count`` going backwards means ArduPilot restarted; the same count again means it
  re-sent a frame it got no answer to (it does after 1 s): the bridge answers it again without
  stepping.

Battery: ``SIM_JSON``'s key table has no battery field (its SITL battery is a fixed
``SIM_BATT_VOLTAGE − 0.7·throttle``, ``50 A·throttle`` model). ArduPilot's scripting battery backend
(``BATT_MONITOR 29``, ``AP_BattMonitor_Scripting``) takes a pack from a Lua script, and SITL's Lua
has UDP sockets: :data:`BATTERY_SCRIPT` (rollo's own script, written into the firmware's
``scripts/`` directory by :func:`write_battery_script`, run with ``SCR_ENABLE 1``) listens on UDP
:data:`ARDUPILOT_BATTERY_PORT` for the bridge's 10 Hz ``"volts amps percent"`` datagrams and hands
each to ``battery:handle_scripting``. ArduPilot then logs it (``BAT``) and reports it
(``BATTERY_STATUS``, ``SYS_STATUS``) like a power module.

ArduPilot computes GPS, barometer and compass itself from the position and attitude, and its
``--speedup`` paces the wall clock, so this bridge does not sleep. ArduPilot's frame period
``1 / frame_rate`` and the plant's fixed step need not match: the bridge keeps a frame clock and
steps the plant whenever the frame clock has passed the plant's next step (zero-order hold in
between), and reports the frame clock as ``timestamp``.
"""

from __future__ import annotations

import contextlib
import json
import socket
import struct
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rollocli.errors import LinkError
from rollocli.hil.bridge import LAYOUTS, PhysicsBridge, as_floats
from rollocli.hil.frames import Home, NedState
from rollocli.hil.motors import ArduPilotThrust

if TYPE_CHECKING:
    from rollocli.plant import Plant

__all__ = [
    "ARDUPILOT_BATTERY_PORT",
    "ARDUPILOT_JSON_PORT",
    "BATTERY_SCRIPT",
    "MAGIC_16",
    "MAGIC_32",
    "ArduPilotJsonBridge",
    "ServoPacket",
    "decode_servo_packet",
    "encode_battery",
    "encode_state",
    "write_battery_script",
]

ARDUPILOT_JSON_PORT = 9002
#: Where rollo's battery script listens inside ArduPilot SITL (UDP).
ARDUPILOT_BATTERY_PORT = 9003
#: File name of the battery script in the firmware's ``scripts/`` directory.
BATTERY_SCRIPT_NAME = "rollo_battery.lua"
#: rollo's plant battery as ArduPilot's battery monitor (``BATT_MONITOR 29``, ``SCR_ENABLE 1``).
BATTERY_SCRIPT = f"""\
-- rollo's plant battery as ArduPilot's battery monitor (BATT_MONITOR 29, SCR_ENABLE 1).
-- Written by rollo (rollocli/hil/ardupilot.py); the JSON bridge sends "volts amps percent"
-- datagrams to UDP {ARDUPILOT_BATTERY_PORT} at 10 Hz.
local PORT = {ARDUPILOT_BATTERY_PORT}
local sock = Socket(1)
assert(sock, "rollo_battery: no UDP socket")
assert(sock:bind("127.0.0.1", PORT), "rollo_battery: cannot bind UDP " .. PORT)
sock:set_blocking(false)
local reports = 0
local function update()
  local latest = nil
  while true do
    local data = sock:recv(128)
    if not data or #data == 0 then break end
    latest = data
  end
  if latest then
    local v, a, pct = string.match(latest, "^(%S+) (%S+) (%S+)")
    if v then
      local state = BattMonitorScript_State()
      state:healthy(true)
      state:voltage(tonumber(v))
      state:current_amps(tonumber(a))
      state:capacity_remaining_pct(math.floor(tonumber(pct) + 0.5))
      battery:handle_scripting(0, state)
      reports = reports + 1
      if reports == 1 then gcs:send_text(6, "rollo_battery: plant battery connected") end
    end
  end
  return update, 20
end
gcs:send_text(6, "rollo_battery: listening on UDP " .. PORT)
return update, 100
"""
MAGIC_16 = 18458
MAGIC_32 = 29569
_HEADER = struct.Struct("<HHI")
#: A motor above this thrust fraction means ArduPilot has the motors spinning (armed).
ARMED_FRACTION = 1e-3
#: Wait this long (wall) for a servo packet before checking for a stop.
RECV_TIMEOUT_S = 0.1


class ServoPacket:
    """One decoded servo packet.

    Attributes:
        frame_rate_hz: ArduPilot's physics rate request.
        frame_count: its frame counter.
        pwm_us: the 16 or 32 servo outputs.
    """

    __slots__ = ("frame_count", "frame_rate_hz", "pwm_us")

    def __init__(self, frame_rate_hz: int, frame_count: int, pwm_us: tuple[int, ...]) -> None:
        self.frame_rate_hz = frame_rate_hz
        self.frame_count = frame_count
        self.pwm_us = pwm_us


def decode_servo_packet(data: bytes) -> ServoPacket | None:
    """Decode a servo packet; None for anything else (wrong size or magic)."""
    if len(data) < _HEADER.size:
        return None
    magic, rate, count = _HEADER.unpack_from(data)
    channels = {MAGIC_16: 16, MAGIC_32: 32}.get(magic)
    if channels is None or len(data) != _HEADER.size + 2 * channels:
        return None
    pwm = struct.unpack_from(f"<{channels}H", data, _HEADER.size)
    return ServoPacket(rate, count, pwm)


def encode_state(timestamp_s: float, s: NedState, ranges_m: list[float]) -> bytes:
    """The JSON answer, between newlines as ``SIM_JSON::recv_fdm`` splits them."""
    state: dict[str, Any] = {
        "timestamp": timestamp_s,
        "imu": {"gyro": as_floats(s.gyro_frd_rad_s), "accel_body": as_floats(s.accel_frd_m_s2)},
        "position": as_floats(s.p_ned_m),
        "velocity": as_floats(s.v_ned_m_s),
        "quaternion": as_floats(s.q_ned_frd_wxyz),
    }
    for i, r in enumerate(ranges_m):
        state[f"rng_{i + 1}"] = r
    return ("\n" + json.dumps(state, separators=(",", ":")) + "\n").encode("ascii")


def encode_battery(voltage_v: float, current_a: float, remaining: float | None) -> bytes:
    """One datagram for :data:`BATTERY_SCRIPT`: volts, amps and percent left (−1: unknown)."""
    pct = -1.0 if remaining is None else 100.0 * remaining
    return f"{voltage_v:.3f} {current_a:.3f} {pct:.1f}".encode("ascii")


def write_battery_script(firmware_dir: Path) -> Path:
    """Write :data:`BATTERY_SCRIPT` where ArduPilot SITL started in ``firmware_dir`` loads it."""
    scripts = firmware_dir / "scripts"
    scripts.mkdir(parents=True, exist_ok=True)
    path = scripts / BATTERY_SCRIPT_NAME
    path.write_text(BATTERY_SCRIPT, encoding="utf-8")
    return path


class ArduPilotJsonBridge(PhysicsBridge):
    """Serve the plant to ArduPilot SITL as its JSON physics backend.

    Args:
        plant: see :func:`rollocli.hil.build_plant` (``"ardupilot"``); the caller closes it.
        host, port: where to listen for servo packets (ArduPilot sends to 127.0.0.1:9002).
        home: the world origin on Earth (ArduPilot's own ``--home`` sets its geodetic origin; the
            JSON position is relative to it, so only the magnetometer-free frames matter here).
        thrust: ArduPilot's motor parameters (``MOT_PWM_MIN/MAX``, ``MOT_SPIN_MIN/MAX``,
            ``MOT_THST_EXPO``).
        battery_port: UDP port of :data:`BATTERY_SCRIPT` on ``host`` (None: no battery sent).

    The two height sensors are ``rng_1`` (down, ``RNGFND1_ORIENT = 25``) and ``rng_2`` (up,
    ``RNGFND2_ORIENT = 24``).
    """

    def __init__(
        self,
        plant: Plant,
        *,
        host: str = "127.0.0.1",
        port: int = ARDUPILOT_JSON_PORT,
        home: Home | None = None,
        thrust: ArduPilotThrust | None = None,
        battery_port: int | None = ARDUPILOT_BATTERY_PORT,
    ) -> None:
        self.endpoint = f"udp {host}:{port}"
        super().__init__(plant, LAYOUTS["ardupilot"], home or Home())
        self.thrust = thrust or ArduPilotThrust()
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._sock.bind((host, port))
        except OSError as exc:
            self._sock.close()
            msg = f"cannot listen for ArduPilot's servo packets on {host}:{port}: {exc.strerror}"
            raise LinkError(msg) from None
        self._sock.settimeout(RECV_TIMEOUT_S)
        self.address = self._sock.getsockname()
        self.battery_address = None if battery_port is None else (host, battery_port)
        self._last_count: int | None = None
        self._frame_clock_s = 0.0
        self._reply: bytes | None = None
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._closed = False
        self.restarts = 0
        self.duplicates = 0
        self.lost_frames = 0
        self._state = self.sample()

    def _ranges(self) -> list[float]:
        out = []
        for reading, spec in (
            (self.plant.height_down(), self.profile.sensors.height_down),
            (self.plant.height_up(), self.profile.sensors.height_up),
        ):
            value = None if reading is None else reading.range_m
            out.append(spec.max_range_m + 1.0 if value is None else float(value))
        return out

    def handle(self, packet: ServoPacket) -> bytes:
        """Advance the plant for one ArduPilot frame and return the JSON answer."""
        last = self._last_count
        if last is not None and packet.frame_count == last and self._reply is not None:
            self.duplicates += 1
            return self._reply
        if last is not None and packet.frame_count < last:
            self.restarts += 1  # ArduPilot restarted; the plant goes on from where it is
        elif last is not None and packet.frame_count > last + 1:
            self.lost_frames += packet.frame_count - last - 1
        self._last_count = packet.frame_count
        self.frames += 1
        fractions = [self.thrust.fraction(float(p)) for p in packet.pwm_us[:4]]
        self.armed = any(f > ARMED_FRACTION for f in fractions)
        self.command(fractions)
        rate = packet.frame_rate_hz if packet.frame_rate_hz > 0 else self.profile.rates.physics_hz
        self._frame_clock_s += 1.0 / rate
        dt = self.plant.dt_s
        while self.plant.time_s() + dt <= self._frame_clock_s + 1e-9:
            self.step()
            self._state = self.sample()
            if self.battery_address is not None:
                reading = self.battery_due()
                if reading is not None and reading.current_a is not None:
                    datagram = encode_battery(
                        reading.voltage_v, reading.current_a, reading.remaining
                    )
                    # The script may not be up yet (or not installed): a lost report is harmless.
                    with contextlib.suppress(OSError):
                        self._sock.sendto(datagram, self.battery_address)
        self._reply = encode_state(self._frame_clock_s, self._state, self._ranges())
        return self._reply

    def serve_once(self) -> bool:
        """Wait (up to 0.1 s) for one servo packet and answer it; False if none came."""
        try:
            data, address = self._sock.recvfrom(512)
        except TimeoutError:
            return False
        except OSError:
            return False
        packet = decode_servo_packet(data)
        if packet is None:
            return False
        self.connected = True
        self._sock.sendto(self.handle(packet), address)
        return True

    def run(self) -> None:
        """Serve until :meth:`stop`."""
        while not self._stop.is_set():
            self.serve_once()

    _thread_name = "rollo-ardupilot-json"

    def _serve(self) -> None:
        self.run()

    def _release(self) -> None:
        self._sock.close()
