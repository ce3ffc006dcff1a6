"""PX4's simulator MAVLink interface, served by rollo's plant (lockstep on ``HIL_SENSOR``).

The truth is PX4's ``src/modules/simulation/simulator_mavlink/SimulatorMavlink.cpp``:

* PX4 SITL started with no built-in simulator (``PX4_SIM_MODEL=none_iris``, airframe 10016)
  runs ``simulator_mavlink start -c 4560``: it *connects* over TCP to port ``4560 + instance``,
  where the simulator listens, and sends a HEARTBEAT first and a request for
  ``HIL_STATE_QUATERNION``.
* The simulator sends ``HIL_SENSOR`` (id 0) each physics step. Its ``time_usec`` *sets PX4's
  clock* (``px4_clock_settime``) and lets the lockstep scheduler run PX4's modules up to that time;
  PX4 then answers with one ``HIL_ACTUATOR_CONTROLS`` (outputs ``controls[i]`` in [0, 1] for
  motors, zero while disarmed; ``mode`` has 128 set when armed, ``flags`` bit 0 = lockstep).
  Until PX4 has published its first actuator outputs it sends none, so the bridge waits for a
  reply only after the first one.
* ``fields_updated`` selects what a ``HIL_SENSOR`` carries (``SimulatorMavlink.hpp``
  ``SensorSource``): accel 0b111, gyro 0b111000, mag 0b111000000, baro 0b1101000000000
  (pressure, pressure altitude, temperature).
* ``HIL_GPS`` (lat/lon in 1e-7°, alt in mm, eph/epv in cm, velocities in cm/s), ``DISTANCE_SENSOR``
  (cm; orientation ``MAV_SENSOR_ROTATION_PITCH_270`` down, ``PITCH_90`` up) and
  ``HIL_STATE_QUATERNION`` (ground truth) go on the same link.

Battery: ``simulator_mavlink`` takes no battery, and PX4 SITL runs its own ``battery_simulator``
(a voltage that drains with time, no current). PX4's *normal* MAVLink receiver does take an
external ``BATTERY_STATUS`` (``MavlinkReceiver::handle_message_battery_status``: same system id,
another component; cell voltages summed, ``current_battery`` in cA) and publishes it as
``battery_status``, which PX4 logs and streams. So the bridge sends the plant's power module as
``BATTERY_STATUS`` at 10 Hz, from component ``MAV_COMP_ID_BATTERY``, to one of PX4's MAVLink UDP
ports (default ``udpout:127.0.0.1:14280``, the SITL onboard-payload instance, so that neither
``rollo fly``'s 14540 nor a GCS on 14550 is taken); start PX4 with ``PX4_PARAM_SIM_BAT_ENABLE=0``
so that the battery simulator does not publish a second pack.

Time: PX4 runs exactly as fast as the bridge steps, so the bridge paces the physics to the wall
clock (``speed`` simulated seconds per wall second): ``rollo fly`` on PX4's own MAVLink port runs
on the wall clock, and its 50 Hz set-points and PX4's offboard timeouts must see real time. The
pacer only ever slows the physics down (a busy host makes the simulation slower than real time,
never jumpy), and the lockstep waits for PX4's answer to every sensor message however long PX4
takes (up to :data:`LOCKSTEP_TIMEOUT_S`, which only a stopped or dead PX4 reaches): stepping on
without it would hand PX4 time that its controllers never saw.
"""

from __future__ import annotations

import math
import threading
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from rollocli.errors import LinkError
from rollocli.hil.bridge import LAYOUTS, Pacer, PhysicsBridge, as_floats
from rollocli.hil.frames import Home, NedState
from rollocli.hil.motors import Px4Thrust
from rollocli.mavlink import dialect, open_mavlink

if TYPE_CHECKING:
    from rollocli.plant import Plant

__all__ = [
    "FIELDS_ACCEL",
    "FIELDS_BARO",
    "FIELDS_GYRO",
    "FIELDS_MAG",
    "PX4_SIM_PORT",
    "Px4SimulatorBridge",
]

#: ``simulator_mavlink``'s TCP port for instance 0.
PX4_SIM_PORT = 4560
FIELDS_ACCEL = 0b111
FIELDS_GYRO = 0b111000
FIELDS_MAG = 0b111000000
FIELDS_BARO = 0b1101000000000
#: ``HIL_ACTUATOR_CONTROLS.mode`` bit PX4 sets when armed (``mode_flag_armed``).
MODE_FLAG_ARMED = 128
#: PX4's clock starts here, not at 0 (a zero hrt timestamp means "never" to many modules).
TIME_OFFSET_US = 1_000_000
GPS_RATE_HZ = 10.0
MAG_RATE_HZ = 50.0
BARO_RATE_HZ = 50.0
GROUND_TRUTH_RATE_HZ = 50.0
#: Barometer noise (standard deviation, hPa; about 1.7 cm of altitude). PX4's ``DataValidator``
#: (``src/modules/sensors/data_validator``) marks a sensor STALE after 100 consecutive samples
#: equal to within 1e-6, and a noise-free pressure of a vehicle standing still is exactly that
#: (float32 resolves 6e-5 hPa near 955 hPa, half a millimetre): seen on PX4 main as "BARO #0
#: failed: STALE!", after which EKF2 lost its height reference, reset the height by 1.2 m and
#: rollo's landing, flying on that estimate, climbed towards the ceiling for 11 s.
BARO_NOISE_HPA = 0.002
#: GPS accuracy reported (and added as noise to nothing: the position is the truth), m.
GPS_EPH_M = 0.3
GPS_EPV_M = 0.4
#: Wait this long (wall) for PX4's motor outputs before stepping on without them: only a PX4
#: that stopped or died is this slow (a host loaded by other work delays it by tens of ms).
LOCKSTEP_TIMEOUT_S = 5.0
#: Where the plant's battery goes (PX4 SITL's onboard-payload MAVLink instance listens here).
PX4_BATTERY_URL = "udpout:127.0.0.1:14280"
#: ``BATTERY_STATUS`` "unknown" values.
_UNKNOWN_TEMPERATURE = 32767
_NO_CELL = 65535
ORIENTATION_DOWN: int = dialect.MAV_SENSOR_ROTATION_PITCH_270
ORIENTATION_UP: int = dialect.MAV_SENSOR_ROTATION_PITCH_90
DISTANCE_SENSOR_LASER: int = dialect.MAV_DISTANCE_SENSOR_LASER
FIELDS_ALL_IMU = FIELDS_ACCEL | FIELDS_GYRO


def _open(url: str) -> Any:
    """Open the simulator link; a simulator is no autopilot, so it is MAV_COMP_ID_SYSTEM_CONTROL."""
    return open_mavlink(url, source_system=1, source_component=dialect.MAV_COMP_ID_SYSTEM_CONTROL)


class Px4SimulatorBridge(PhysicsBridge):
    """Serve the plant to PX4 SITL as its simulator (TCP server on ``4560``).

    Args:
        plant: see :func:`rollocli.hil.build_plant` (``"px4"``); the caller closes it.
        url: where to listen, ``tcpin:HOST:PORT``.
        home: the world origin on Earth.
        speed: simulated seconds per wall second (1 = real time).
        thrust: PX4's thrust model (``THR_MDL_FAC``).
        lockstep_timeout_s: how long to wait for PX4's outputs before stepping without them.
        battery_url: where the plant's ``BATTERY_STATUS`` goes (None: not sent).
        seed: seed of the barometer's noise (:data:`BARO_NOISE_HPA`).
        baro_noise_hpa: that noise's standard deviation (0: none; PX4 then fails the barometer
            as stale whenever the vehicle stands still for 2 s).
    """

    def __init__(
        self,
        plant: Plant,
        *,
        url: str = f"tcpin:127.0.0.1:{PX4_SIM_PORT}",
        home: Home | None = None,
        speed: float = 1.0,
        thrust: Px4Thrust | None = None,
        lockstep_timeout_s: float = LOCKSTEP_TIMEOUT_S,
        battery_url: str | None = PX4_BATTERY_URL,
        seed: int = 0,
        baro_noise_hpa: float = BARO_NOISE_HPA,
    ) -> None:
        self.endpoint = url
        self._baro_rng = np.random.default_rng(seed)
        self.baro_noise_hpa = baro_noise_hpa
        super().__init__(plant, LAYOUTS["px4"], home or Home())
        self.url = url
        self.thrust = thrust or Px4Thrust()
        self.lockstep_timeout_s = lockstep_timeout_s
        try:
            self._pacer = Pacer(speed)
        except ValueError as exc:
            raise LinkError(str(exc)) from None
        self._conn: Any = _open(url)
        self._mav: Any = self._conn.mav
        self.battery_url = battery_url
        self._battery: Any = None
        if battery_url is not None:
            try:
                self._battery = open_mavlink(
                    battery_url, source_system=1, source_component=dialect.MAV_COMP_ID_BATTERY
                )
            except BaseException:
                self._conn.close()
                raise
        hz = self.profile.rates.physics_hz
        self._every_gps = max(1, round(hz / GPS_RATE_HZ))
        self._every_mag = max(1, round(hz / MAG_RATE_HZ))
        self._every_baro = max(1, round(hz / BARO_RATE_HZ))
        self._every_truth = max(1, round(hz / GROUND_TRUTH_RATE_HZ))
        self._lockstep = False
        self._fractions = [0.0, 0.0, 0.0, 0.0]
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._closed = False
        self.heartbeats = 0

    # ------------------------------------------------------------------ protocol
    def _time_us(self) -> int:
        return TIME_OFFSET_US + round(self.plant.time_s() * 1e6)

    def _send_sensors(self, s: NedState) -> None:
        t_us = self._time_us()
        fields = FIELDS_ALL_IMU
        if self.steps % self._every_mag == 0:
            fields |= FIELDS_MAG
        pressure = s.pressure_hpa
        if self.steps % self._every_baro == 0:
            fields |= FIELDS_BARO
            if self.baro_noise_hpa > 0.0:
                pressure += float(self._baro_rng.normal(0.0, self.baro_noise_hpa))
        a, g, m = s.accel_frd_m_s2, s.gyro_frd_rad_s, s.mag_frd_gauss
        self._mav.hil_sensor_send(
            t_us,
            float(a[0]),
            float(a[1]),
            float(a[2]),
            float(g[0]),
            float(g[1]),
            float(g[2]),
            float(m[0]),
            float(m[1]),
            float(m[2]),
            pressure,
            0.0,
            s.alt_msl_m,
            s.temperature_c,
            fields,
            0,
        )
        if self.steps % self._every_gps == 0:
            self._send_gps(t_us, s)
        plant = self.plant
        sensors = self.profile.sensors
        if self.steps % self._every_down == 0:
            down = plant.height_down()
            self._send_distance(sensors.height_down, None if down is None else down.range_m, 0)
        if self.steps % self._every_up == 0:
            up = plant.height_up()
            self._send_distance(sensors.height_up, None if up is None else up.range_m, 1)
        if self.steps % self._every_truth == 0:
            self._send_ground_truth(t_us, s)
        if self._battery is not None:
            reading = self.battery_due()
            if reading is not None:
                self._send_battery(reading)

    def _send_battery(self, reading: Any) -> None:
        """The plant's pack as an external BATTERY_STATUS (PX4 sums the cell voltages)."""
        cells = self.profile.battery.cells
        cell_mv = min(_NO_CELL - 1, round(reading.voltage_v / cells * 1000.0))
        voltages = [cell_mv] * min(cells, 10) + [_NO_CELL] * (10 - min(cells, 10))
        remaining = -1 if reading.remaining is None else round(100.0 * reading.remaining)
        self._battery.mav.battery_status_send(
            0,
            dialect.MAV_BATTERY_FUNCTION_ALL,
            dialect.MAV_BATTERY_TYPE_LIPO,
            _UNKNOWN_TEMPERATURE,
            voltages,
            round(float(reading.current_a) * 100.0),
            -1,
            -1,
            remaining,
        )

    def _send_gps(self, t_us: int, s: NedState) -> None:
        v = s.v_ned_m_s
        ground = math.hypot(float(v[0]), float(v[1]))
        cog = math.degrees(math.atan2(float(v[1]), float(v[0]))) % 360.0
        self._mav.hil_gps_send(
            t_us,
            3,  # 3-D fix
            round(s.lat_deg * 1e7),
            round(s.lon_deg * 1e7),
            round(s.alt_msl_m * 1e3),
            round(GPS_EPH_M * 100),
            round(GPS_EPV_M * 100),
            round(ground * 100),
            round(float(v[0]) * 100),
            round(float(v[1]) * 100),
            round(float(v[2]) * 100),
            round(cog * 100) if ground > 0.05 else 65535,
            12,
            0,
            0,
        )

    def _send_distance(self, spec: Any, range_m: float | None, sensor_id: int) -> None:
        max_cm = round(spec.max_range_m * 100)
        # Out of range: beyond the maximum, which PX4's range checks read as no valid return.
        current = max_cm + 1 if range_m is None else max(0, round(range_m * 100))
        orientation = ORIENTATION_DOWN if sensor_id == 0 else ORIENTATION_UP
        self._mav.distance_sensor_send(
            round(self._time_us() / 1000),
            round(spec.min_range_m * 100),
            max_cm,
            current,
            DISTANCE_SENSOR_LASER,
            sensor_id,
            orientation,
            max(1, round((spec.noise_m * 100) ** 2)),
        )

    def _send_ground_truth(self, t_us: int, s: NedState) -> None:
        v = s.v_ned_m_s
        a = s.accel_frd_m_s2
        g = s.gyro_frd_rad_s
        self._mav.hil_state_quaternion_send(
            t_us,
            as_floats(s.q_ned_frd_wxyz),
            float(g[0]),
            float(g[1]),
            float(g[2]),
            round(s.lat_deg * 1e7),
            round(s.lon_deg * 1e7),
            round(s.alt_msl_m * 1e3),
            round(float(v[0]) * 100),
            round(float(v[1]) * 100),
            round(float(v[2]) * 100),
            0,
            0,
            round(float(a[0]) / 9.80665 * 1000),
            round(float(a[1]) / 9.80665 * 1000),
            round(float(a[2]) / 9.80665 * 1000),
        )

    def _handle(self, msg: Any) -> bool:
        """Take one message from PX4; True for motor outputs."""
        kind = msg.get_type()
        if kind == "BAD_DATA":
            return False
        self.connected = True
        if kind == "HIL_ACTUATOR_CONTROLS":
            self.frames += 1
            self.armed = bool(int(msg.mode) & MODE_FLAG_ARMED)
            controls = list(msg.controls)[:4]
            self._fractions = [self.thrust.fraction(float(u)) for u in controls]
            self._lockstep = True
            return True
        if kind == "HEARTBEAT":
            self.heartbeats += 1
        return False

    def _receive(self, wait_for_outputs: bool) -> None:
        """Read what PX4 sent; in lockstep, wait (bounded) for this step's motor outputs."""
        deadline = time.monotonic() + self.lockstep_timeout_s
        while True:
            if wait_for_outputs:
                left = deadline - time.monotonic()
                if self._stop.is_set():
                    return
                # Short slices, so that stop() is heard while PX4 is slow.
                msg = self._conn.recv_match(blocking=True, timeout=min(max(left, 0.001), 0.1))
                if msg is None and left > 0.1:
                    continue
            else:
                # No timeout: pymavlink gives up before reading when a zero timeout has passed.
                msg = self._conn.recv_match(blocking=False)
            if msg is None:
                if wait_for_outputs:
                    self.stalls += 1
                return
            if self._handle(msg) and wait_for_outputs:
                # Drain anything else already here without blocking.
                wait_for_outputs = False

    # ------------------------------------------------------------------ running
    def run_steps(self, steps: int | None = None) -> None:
        """Run the lockstep loop for ``steps`` physics steps (None: until :meth:`stop`)."""
        done = 0
        while not self._stop.is_set() and (steps is None or done < steps):
            if not self.connected:
                self._receive(wait_for_outputs=False)
                if not self.connected:
                    time.sleep(0.01)
                    continue
            sensors = self.sample()
            self._send_sensors(sensors)
            self._receive(wait_for_outputs=self._lockstep)
            self.command(self._fractions)
            self.step()
            self._pacer.wait(self.plant.time_s())
            done += 1

    _thread_name = "rollo-px4-sim"

    def _serve(self) -> None:
        self.run_steps()

    def _release(self) -> None:
        self._conn.close()
        if self._battery is not None:
            self._battery.close()
