"""ArduCopter as the sitl emulates it: GUIDED, the motor spool, land_complete, GCS failsafe.

Sources (ArduPilot): ``ArduCopter/mode.h`` (mode numbers), ``ArduCopter/mode_guided.cpp``
(``ModeGuided``: angle control, take-off on positive thrust, ``GUID_TIMEOUT``),
``ArduCopter/GCS_Mavlink.cpp`` (``handle_message_set_attitude_target``: thrust is a climb rate
``(thrust − 0.5)·2·WPNAV_SPEED_UP`` up, ``·WPNAV_SPEED_DN`` down, 0.5 holds the altitude, unless
``GUID_OPTIONS`` bit 3 (8) makes it throttle), ``ArduCopter/land_detector.cpp``
(:class:`~rollocli.sitl.landing.ArduCopterLandDetector`), ``ArduCopter/motors.cpp``
(``auto_disarm_check``: DISARM_DELAY), ``ArduCopter/events.cpp`` (GCS failsafe),
``libraries/AP_Motors`` (spool states, ``MOT_SPOOL_TIME``), ``libraries/GCS_MAVLink/GCS_Common.cpp``
(REQUEST_DATA_STREAM groups, ``all_stream_entries``; ``handle_heartbeat``: only MAV_GCS_SYSID's
heartbeats count for the GCS failsafe).

* GUIDED: attitude targets older than ``GUID_TIMEOUT`` level the vehicle at its yaw and hold the
  altitude. On the ground (``land_complete``) zero thrust/climb keeps the motors at ground idle
  and ignores the attitude; positive thrust/climb spools up (``MOT_SPOOL_TIME``), clears
  ``land_complete`` and runs full attitude control. Position targets on the ground wait for
  MAV_CMD_NAV_TAKEOFF.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from typing import ClassVar

from rollocli.config import GRAVITY_M_S2, Profile
from rollocli.geometry.frames import yaw_from_quat_xyzw
from rollocli.mavlink.vocabulary import Autopilot, MavResult, dialect, msg_id
from rollocli.sitl.landing import ArduCopterLandDetector, LandInputs
from rollocli.sitl.modes import Behaviour, ModeSpec, spec
from rollocli.sitl.params import Param, ParamTable, ParamType
from rollocli.sitl.stack import (
    AttitudeCommand,
    FlightStack,
    ModeOutput,
    Outcome,
    tilt_rad,
)
from rollocli.vehicle import StateEstimate

__all__ = ["ArduCopterStack"]

_AP = Autopilot.ARDUPILOT


def _params(profile: Profile) -> list[Param]:
    f, i8, i16, i32 = ParamType.REAL32, ParamType.INT8, ParamType.INT16, ParamType.INT32
    return [
        Param("GUID_TIMEOUT", 3.0, f),  # attitude target timeout, s
        Param("GUID_OPTIONS", 0, i32),  # bit 3 (8): SET_ATTITUDE_TARGET thrust is thrust
        Param("FS_GCS_ENABLE", 0, i8),  # GCS failsafe: 0 off, 1 RTL, 3/4 (Smart)RTL or land, 5 land
        Param("FS_GCS_TIMEOUT", 5.0, f),
        # The GCS failsafe counts heartbeats from this system only (SYSID_MYGCS before 4.7).
        Param("MAV_GCS_SYSID", 255, i16),
        Param("MOT_THST_HOVER", round(profile.hover_throttle, 4), f),
        Param("MOT_SPIN_ARM", 0.10, f),
        Param("MOT_SPIN_MIN", 0.15, f),
        Param("MOT_SPOOL_TIME", 0.5, f),
        Param("DISARM_DELAY", 10, i8),  # disarm landed at zero throttle this long, s (0: never)
        Param("WPNAV_SPEED_UP", 250.0, f),  # cm/s
        Param("WPNAV_SPEED_DN", 150.0, f),  # cm/s
        Param("LAND_SPEED", 50, i16),  # cm/s
        Param("PILOT_TKOFF_ALT", 0.0, f),
        # EKF sources as shipped (GPS, baro, GPS, compass); 6 is ExternalNav. The SITL's estimate
        # comes from the plant whatever they say: they exist to be checked and set.
        Param("EK3_SRC1_POSXY", 3, i8),
        Param("EK3_SRC1_POSZ", 1, i8),
        Param("EK3_SRC1_VELXY", 3, i8),
        Param("EK3_SRC1_YAW", 1, i8),
        Param("ARMING_CHECK", 1, i32),
        Param("FRAME_CLASS", 1, i8),
    ]


class _Spool(enum.Enum):
    """ArduCopter's motor spool states (AP_Motors)."""

    SHUT_DOWN = "shut_down"
    GROUND_IDLE = "ground_idle"
    SPOOLING_UP = "spooling_up"
    THROTTLE_UNLIMITED = "throttle_unlimited"
    SPOOLING_DOWN = "spooling_down"


class _ClimbRateController:
    """ArduCopter's vertical position controller driven by a climb rate (``D_set_pos_target_
    from_climb_rate``): the altitude target integrates the climb rate; position P → velocity PI
    → throttle around hover, divided by the tilt (angle boost)."""

    def __init__(self, profile: Profile) -> None:
        gains = profile.controller.flying
        self._kp_pos = gains.position_z.kp
        self._kp_vel = gains.velocity_z.kp
        self._ki_vel = gains.velocity_z.ki
        self._i_limit = gains.velocity_z.i_limit
        self._z_target_m = 0.0
        self._integrator = 0.0
        self._last_t_s: float | None = None

    def init(self, z_m: float, throttle_now: float, hover: float) -> None:
        """Start at the current height with the integrator matching the current throttle."""
        self._z_target_m = z_m
        self._last_t_s = None
        self._integrator = min(
            max(GRAVITY_M_S2 * (throttle_now / max(hover, 1e-3) - 1.0), -self._i_limit),
            self._i_limit,
        )

    def update(
        self,
        t_s: float,
        climb_rate_m_s: float,
        z_m: float,
        vz_m_s: float,
        hover: float,
        tilt: float,
    ) -> float:
        """Return the throttle (0..1) for a climb-rate demand (ENU, up positive)."""
        dt = 0.0 if self._last_t_s is None else min(max(t_s - self._last_t_s, 0.0), 0.1)
        self._last_t_s = t_s
        self._z_target_m += climb_rate_m_s * dt
        v_sp = climb_rate_m_s + self._kp_pos * (self._z_target_m - z_m)
        err = v_sp - vz_m_s
        self._integrator = min(
            max(self._integrator + self._ki_vel * err * dt, -self._i_limit), self._i_limit
        )
        a_z = self._kp_vel * err + self._integrator
        throttle = hover * (1.0 + a_z / GRAVITY_M_S2) / max(math.cos(tilt), 0.5)
        return min(max(throttle, 0.0), 1.0)


class ArduCopterStack(FlightStack):
    """ArduCopter's mode logic, land detector and motors, reduced (see the module)."""

    autopilot: ClassVar[Autopilot] = _AP
    modes: ClassVar[tuple[ModeSpec, ...]] = (
        spec(_AP, "STABILIZE", Behaviour.MANUAL),
        spec(_AP, "ACRO", Behaviour.MANUAL),
        spec(_AP, "ALT_HOLD", Behaviour.HOLD),
        spec(_AP, "GUIDED", Behaviour.EXTERNAL),
        spec(_AP, "LOITER", Behaviour.HOLD),
        spec(_AP, "RTL", Behaviour.LAND, armable=False),
        spec(_AP, "LAND", Behaviour.LAND, armable=False),
        spec(_AP, "BRAKE", Behaviour.HOLD, armable=False),
        spec(_AP, "GUIDED_NOGPS", Behaviour.EXTERNAL, positional=False),
    )
    boot_mode_name: ClassVar[str] = "STABILIZE"
    land_mode_name: ClassVar[str] = "LAND"
    #: ``AP_Arming_Copter`` and ``GCS_MAVLINK::handle_command_do_set_mode`` answer FAILED.
    refused: ClassVar[MavResult] = MavResult.FAILED
    mode_refused: ClassVar[MavResult] = MavResult.FAILED
    #: REQUEST_DATA_STREAM groups (``all_stream_entries``, reduced): RAW_SENSORS,
    #: EXTENDED_STATUS, POSITION, EXTRA1, EXTRA3. ArduPilot streams nothing else until asked.
    stream_groups: ClassVar[Mapping[int, tuple[int, ...]]] = {
        int(dialect.MAV_DATA_STREAM_RAW_SENSORS): (msg_id("HIGHRES_IMU"),),
        int(dialect.MAV_DATA_STREAM_EXTENDED_STATUS): (
            msg_id("SYS_STATUS"),
            msg_id("EXTENDED_SYS_STATE"),
        ),
        int(dialect.MAV_DATA_STREAM_POSITION): (msg_id("LOCAL_POSITION_NED"),),
        int(dialect.MAV_DATA_STREAM_EXTRA1): (msg_id("ATTITUDE"), msg_id("ATTITUDE_QUATERNION")),
        int(dialect.MAV_DATA_STREAM_EXTRA3): (
            msg_id("BATTERY_STATUS"),
            msg_id("DISTANCE_SENSOR"),
            msg_id("SYSTEM_TIME"),
        ),
    }
    #: ArduPilot answers SET_MODE with a COMMAND_ACK whose ``command`` is SET_MODE's message id.
    set_mode_ack_command: ClassVar[int] = msg_id("SET_MODE")
    flight_sw_version: ClassVar[int] = (4 << 24) | (5 << 16) | (0 << 8) | 255  # v4.5.0
    capabilities: ClassVar[int] = int(dialect.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST)

    def _setup(self) -> None:
        self._land_detector = ArduCopterLandDetector()
        self.land_complete = True
        self._spool = _Spool.SHUT_DOWN
        self._spool_level = 0.0
        self._spool_up_wanted = False
        self._disarm_timer_s: float | None = None
        self._climb = _ClimbRateController(self.profile)
        self._use_thrust = False
        self._gcs_failsafe = False

    @classmethod
    def default_params(cls, profile: Profile) -> ParamTable:
        """ArduCopter's defaults (``Parameters.cpp``); integers travel as a C cast."""
        return ParamTable(_params(profile), bytewise=False)

    def custom_mode_from_command(self, param2: float, param3: float) -> int:
        """DO_SET_MODE param2 is the mode number."""
        del param3
        return int(param2)

    @property
    def landed(self) -> bool:
        """ArduCopter's ``land_complete``."""
        return self.land_complete

    def _on_arm(self, t_s: float) -> None:
        self.land_complete = True
        self._spool = _Spool.GROUND_IDLE
        self._spool_level = 0.0
        self._disarm_timer_s = t_s
        self._land_detector.reset()
        self._use_thrust = False
        self._gcs_failsafe = False

    def _on_disarm(self) -> None:
        self._spool = _Spool.SHUT_DOWN
        self._spool_level = 0.0
        self.land_complete = True

    def _on_enter_mode(self, t_s: float) -> None:
        if self.mode.behaviour is Behaviour.EXTERNAL:
            # ModeGuided::init: hold at the stopping point until a new target arrives.
            self.attitude_cmd = None
            self.position_cmd = None
        self._climb_init()

    def _takeoff(self, t_s: float, above_home_m: float) -> Outcome:
        """Only in GUIDED and ``land_complete`` (``Mode::do_user_takeoff``); then holds at
        ``above_home_m`` above home."""
        del t_s
        if self.mode.name != "GUIDED" or not self.land_complete:
            return Outcome(MavResult.FAILED, "Takeoff refused: not GUIDED on the ground")
        self._takeoff_z_m = self.home_z_m + above_home_m
        self.attitude_cmd = None
        est = self._estimate()
        if est is not None:
            self._hold_p = (float(est.p_world_m[0]), float(est.p_world_m[1]), self._takeoff_z_m)
            self._hold_yaw = yaw_from_quat_xyzw(est.q_wb_xyzw)
        return Outcome(MavResult.ACCEPTED)

    def on_attitude(self, cmd: AttitudeCommand) -> None:
        """Ignored outside the guided modes (``GCS_MAVLINK_Copter``); needs thrust and attitude."""
        if self.mode.behaviour is not Behaviour.EXTERNAL:
            return
        if cmd.q_wb_xyzw is None or cmd.thrust is None:
            return
        self._use_thrust = (int(self.params["GUID_OPTIONS"]) & 8) != 0
        self._takeoff_z_m = None
        self._take_attitude(cmd)

    def _takes_position(self) -> bool:
        """Position targets are taken in GUIDED only (not GUIDED_NOGPS)."""
        return self.mode.name == "GUIDED"

    def _external(self, t_s: float, est: StateEstimate) -> ModeOutput:
        """``ModeGuided``: angle control, position control or a user take-off."""
        if self._takeoff_z_m is not None:
            return self._takeoff_run(t_s, est)
        cmd = self.attitude_cmd
        if cmd is None:
            if self.land_complete:
                self._spool_up_wanted = False
                return self._idle(est)
            if self.position_cmd is not None:
                return self._position(t_s, est, self._command_setpoint(self.position_cmd))
            return self._position(t_s, est, self._hold_setpoint())
        timed_out = t_s - cmd.t_s > self.params["GUID_TIMEOUT"]
        if timed_out:
            q = self._level(est, self._hold_yaw_of(cmd))
            climb = 0.0
            if self._use_thrust:
                self._use_thrust = False
                self._climb_init()
            positive = False
        else:
            assert cmd.q_wb_xyzw is not None
            assert cmd.thrust is not None
            q = cmd.q_wb_xyzw
            climb = self._climb_rate(cmd.thrust)
            positive = cmd.thrust > 0.0 if self._use_thrust else climb > 0.0
        if self.land_complete and not positive:
            self._spool_up_wanted = False
            return self._idle(est)
        if self.land_complete:
            # Landed with positive thrust or climb: spool up, then take off (mode_guided.cpp).
            self._spool_up_wanted = True
            if self._spool is _Spool.THROTTLE_UNLIMITED:
                self.land_complete = False
                self._land_detector.reset()
                self._climb_init()
            return self._idle(est)
        self._spool_up_wanted = True
        if self._use_thrust and not timed_out:
            assert cmd.thrust is not None
            return q, cmd.thrust, cmd.yaw_rate_rad_s
        throttle = self._climb.update(
            t_s,
            climb,
            float(est.p_world_m[2]),
            float(est.v_world_m_s[2]),
            self.params["MOT_THST_HOVER"],
            tilt_rad(q),
        )
        return q, throttle, None if timed_out else cmd.yaw_rate_rad_s

    def _hold_yaw_of(self, cmd: AttitudeCommand) -> float:
        return yaw_from_quat_xyzw(cmd.q_wb_xyzw) if cmd.q_wb_xyzw is not None else self._hold_yaw

    def _climb_rate(self, thrust: float) -> float:
        """ArduCopter's thrust → climb rate (m/s, up), ``GCS_Mavlink.cpp``."""
        t = min(max(thrust, 0.0), 1.0)
        if t > 0.5:
            return (t - 0.5) * 2.0 * self.params["WPNAV_SPEED_UP"] / 100.0
        return (t - 0.5) * 2.0 * self.params["WPNAV_SPEED_DN"] / 100.0

    def _climb_init(self) -> None:
        est = self._estimate()
        if est is None:
            return
        self._climb.init(float(est.p_world_m[2]), self.last_throttle, self.params["MOT_THST_HOVER"])

    def _takeoff_ready(self) -> bool:
        if not self.land_complete:
            return True
        self._spool_up_wanted = True
        if self._spool is not _Spool.THROTTLE_UNLIMITED:
            return False
        self.land_complete = False
        self._land_detector.reset()
        return True

    def _idle_landed(self) -> None:
        self._spool_up_wanted = False

    def _land_speed_m_s(self) -> float:
        return self.params["LAND_SPEED"] / 100.0

    # --- motors, land detector, auto-disarm, failsafes ------------------------------------
    def _before_mode(self, t_s: float) -> None:
        """Advance the motor spool (``MOT_SPOOL_TIME`` from idle to full, and back)."""
        del t_s
        spool_time = max(self.params["MOT_SPOOL_TIME"], 1e-3)
        step = 1.0 / (self.profile.rates.physics_hz * spool_time)
        if self._spool_up_wanted:
            self._spool_level = min(1.0, self._spool_level + step)
            self._spool = (
                _Spool.THROTTLE_UNLIMITED if self._spool_level >= 1.0 else _Spool.SPOOLING_UP
            )
        else:
            self._spool_level = max(0.0, self._spool_level - step)
            self._spool = _Spool.GROUND_IDLE if self._spool_level <= 0.0 else _Spool.SPOOLING_DOWN

    def _detect_landing(self, inp: LandInputs) -> None:
        if self.armed and not self.land_complete and self._land_detector.update(inp):
            self.land_complete = True
            self._notify(6, "Land complete")

    def _auto_disarm(self, t_s: float) -> None:
        """``auto_disarm_check``: landed, throttle low (no RC: always) and the motors at ground
        idle for ``DISARM_DELAY`` s; LAND disarms at ground idle once landed."""
        if not self.armed:
            return
        if self.mode.behaviour is Behaviour.LAND and self.land_complete:
            if self._spool is _Spool.GROUND_IDLE:
                self._disarm("Disarmed: landed")
            return
        delay = self.params["DISARM_DELAY"]
        if delay <= 0 or not self.land_complete or self._spool is not _Spool.GROUND_IDLE:
            self._disarm_timer_s = t_s
            return
        if self._disarm_timer_s is None:
            self._disarm_timer_s = t_s
        if t_s - self._disarm_timer_s >= delay - 1e-9:
            self._disarm("Disarmed by DISARM_DELAY")

    def _counts_as_gcs(self, sysid: int) -> bool:
        """``GCS_MAVLINK::handle_heartbeat`` calls ``sysid_mygcs_seen`` only for the GCS's system
        id (``gcs().sysid_is_gcs``: MAV_GCS_SYSID, formerly SYSID_MYGCS), so a companion with
        another id does not keep the GCS failsafe quiet (``GCS_Common.cpp``)."""
        return sysid == int(self.params["MAV_GCS_SYSID"])

    def _failsafes(self, t_s: float) -> None:
        """The GCS failsafe (``events.cpp`` ``failsafe_gcs_check``): it runs once the GCS has
        been heard; RTL and SmartRTL need GPS, so every option lands."""
        if not self.armed:
            return
        enable = int(self.params["FS_GCS_ENABLE"])
        if enable and not self._gcs_failsafe and self._gcs_lost(t_s, self.params["FS_GCS_TIMEOUT"]):
            self._gcs_failsafe = True
            self.failsafe = "GCS"
            self._notify(2, "GCS Failsafe")
            if self.land_complete:
                self._disarm("Disarmed by GCS failsafe")
            else:
                self._switch(t_s, self.mode_by_name("LAND"))
