"""PX4 as the sitl emulates it: modes, parameters, OFFBOARD, land detector, failsafes, streams.

Sources (PX4-Autopilot): ``src/modules/commander/px4_custom_mode.h`` (modes),
``src/modules/commander/Commander.cpp`` (``handleAutoDisarm``, arming), ``.../failsafe`` and
``commander_params.c`` (COM_OF_LOSS_T, COM_OBL_RC_ACT, COM_DL_LOSS_T, NAV_DLL_ACT,
COM_DISARM_LAND, COM_DISARM_PRFLT), ``.../ModeUtil/offboardCheck.cpp`` (OFFBOARD needs fresh
set-points), ``src/modules/mavlink/mavlink_receiver.cpp`` (SET_ATTITUDE_TARGET in any mode is the
offboard signal), ``src/modules/land_detector/MulticopterLandDetector.cpp``
(:class:`~rollocli.sitl.landing.Px4LandDetector`).

* OFFBOARD: SET_ATTITUDE_TARGET passes through (thrust is throttle, on the ground too);
  SET_POSITION_TARGET_LOCAL_NED runs rollo's :class:`~rollocli.control.FlyingController` as the
  position controller. OFFBOARD can be entered only while set-points are fresh (younger than
  ``COM_OF_LOSS_T``); when they go stale the ``COM_OBL_RC_ACT`` failsafe runs (0–2 need RC,
  which the SITL has not, so they fall back to land; 3 return → land without GPS; 4 land; 5 hold;
  6 terminate; 7 disarm).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import ClassVar

from rollocli.config import Profile
from rollocli.mavlink.vocabulary import (
    Autopilot,
    MavResult,
    dialect,
    msg_id,
    px4_custom_mode,
    px4_main_sub,
)
from rollocli.sitl.landing import LandInputs, Px4LandDetector, Px4LandState
from rollocli.sitl.modes import Behaviour, ModeSpec, spec
from rollocli.sitl.params import Param, ParamTable, ParamType
from rollocli.sitl.stack import (
    AttitudeCommand,
    FlightStack,
    ModeOutput,
    Outcome,
)
from rollocli.vehicle import StateEstimate

__all__ = ["Px4Stack"]

_PX4 = Autopilot.PX4


def _params(profile: Profile) -> list[Param]:
    f, i = ParamType.REAL32, ParamType.INT32
    return [
        Param("COM_OF_LOSS_T", 1.0, f),  # offboard set-point timeout, s
        Param("COM_OBL_RC_ACT", 0, i),  # 0 position, 1 altitude, 2 manual, 3 return, 4 land, 5 hold
        Param("COM_DISARM_LAND", 2.0, f),  # disarm this long after landing, s (≤ 0: never)
        Param("COM_DISARM_PRFLT", 10.0, f),  # disarm if no take-off this long after arming, s
        Param("COM_DL_LOSS_T", 10.0, f),  # GCS data-link loss timeout, s
        Param("NAV_DLL_ACT", 0, i),  # data-link loss action: 0 off, 1 hold, 2 return, 3 land
        Param("MPC_THR_HOVER", round(profile.hover_throttle, 4), f),
        Param("MPC_THR_MIN", 0.12, f),
        Param("MPC_MANTHR_MIN", 0.08, f),
        Param("MPC_LAND_SPEED", 0.7, f),
        Param("MPC_TKO_SPEED", 1.5, f),
        Param("MIS_TAKEOFF_ALT", 2.5, f),
        Param("LNDMC_TRIG_TIME", 1.0, f),
        Param("LNDMC_XY_VEL_MAX", 1.5, f),
        Param("LNDMC_Z_VEL_MAX", 0.5, f),
        Param("LNDMC_ROT_MAX", 20.0, f),
        # external vision: horizontal + vertical position, velocity, yaw
        Param("EKF2_EV_CTRL", 15, i),
        Param("EKF2_HGT_REF", 1, i),  # height reference: 0 baro, 1 GNSS, 2 range, 3 vision
        Param("COM_RC_IN_MODE", 0, i),
        Param("SYS_AUTOSTART", 10040, i),
    ]


class Px4Stack(FlightStack):
    """PX4's commander, mc_pos_control and land detector, reduced (see the module)."""

    autopilot: ClassVar[Autopilot] = _PX4
    modes: ClassVar[tuple[ModeSpec, ...]] = (
        spec(_PX4, "MANUAL", Behaviour.MANUAL, armable=False),
        spec(_PX4, "ALTCTL", Behaviour.MANUAL, armable=False),
        spec(_PX4, "POSCTL", Behaviour.MANUAL, armable=False),
        spec(_PX4, "AUTO.TAKEOFF", Behaviour.TAKEOFF),
        spec(_PX4, "AUTO.LOITER", Behaviour.HOLD),
        spec(_PX4, "AUTO.RTL", Behaviour.LAND, armable=False),
        spec(_PX4, "AUTO.LAND", Behaviour.LAND, armable=False),
        spec(_PX4, "ACRO", Behaviour.MANUAL, armable=False),
        spec(_PX4, "OFFBOARD", Behaviour.EXTERNAL),
        spec(_PX4, "STABILIZED", Behaviour.MANUAL, armable=False),
    )
    #: POSCTL is PX4's default without a mode switch.
    boot_mode_name: ClassVar[str] = "POSCTL"
    land_mode_name: ClassVar[str] = "AUTO.LAND"
    #: Commander answers DENIED to arming and TEMPORARILY_REJECTED (``TRANSITION_DENIED``) to a
    #: refused mode.
    refused: ClassVar[MavResult] = MavResult.DENIED
    mode_refused: ClassVar[MavResult] = MavResult.TEMPORARILY_REJECTED
    #: PX4's default streams on a fresh link, Hz (reduced to what the SITL produces).
    default_streams_hz: ClassVar[Mapping[int, float]] = {
        msg_id("SYS_STATUS"): 1.0,
        msg_id("EXTENDED_SYS_STATE"): 1.0,
        msg_id("BATTERY_STATUS"): 1.0,
        msg_id("ATTITUDE"): 10.0,
        msg_id("ATTITUDE_QUATERNION"): 10.0,
        msg_id("LOCAL_POSITION_NED"): 10.0,
        msg_id("DISTANCE_SENSOR"): 1.0,
    }
    set_mode_ack_command: ClassVar[int] = int(dialect.MAV_CMD_DO_SET_MODE)
    flight_sw_version: ClassVar[int] = (1 << 24) | (14 << 16) | (0 << 8) | 255  # v1.14.0
    capabilities: ClassVar[int] = int(dialect.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE)

    def _setup(self) -> None:
        self._land_detector = Px4LandDetector()
        self.px4_land_state = Px4LandState(True, True, True)
        self._taken_off = False
        self._landed_since_s: float | None = None

    @classmethod
    def default_params(cls, profile: Profile) -> ParamTable:
        """PX4's defaults (``*_params.c``, ``module.yaml``); integers travel bytewise."""
        return ParamTable(_params(profile), bytewise=True)

    def custom_mode_from_command(self, param2: float, param3: float) -> int:
        """DO_SET_MODE param2 is the main mode, param3 the sub mode."""
        return px4_custom_mode(int(param2) & 0xFF, int(param3) & 0xFF)

    def find_mode(self, custom_mode: int) -> ModeSpec | None:
        """AUTO with sub mode 0 (unspecified) means AUTO.LOITER, as commander reads it; every
        other main mode ignores the sub mode."""
        main, sub = px4_main_sub(custom_mode)
        if main == 4:
            return super().find_mode(px4_custom_mode(4, sub or 3))
        return next((s for s in self.modes if px4_main_sub(s.custom_mode)[0] == main), None)

    def heartbeat_flags(self) -> int:
        """MAV_MODE_FLAG_AUTO_ENABLED in the AUTO modes."""
        if px4_main_sub(self.mode.custom_mode)[0] == 4:
            return int(dialect.MAV_MODE_FLAG_AUTO_ENABLED)
        return 0

    @property
    def landed(self) -> bool:
        """PX4's land detector's ``landed``."""
        return self.px4_land_state.landed

    def _on_arm(self, t_s: float) -> None:
        self._taken_off = False
        self._landed_since_s = None

    def _may_disarm(self) -> bool:
        return self.landed or self.px4_land_state.maybe_landed

    def _offboard_available(self, t_s: float) -> bool:
        if self.setpoint_age_s(t_s) >= self.params["COM_OF_LOSS_T"]:
            return False
        return self.position_cmd is None or self._position_ok()

    def _arming_refusal_of_mode(self, t_s: float) -> str:
        if self.mode.name == "OFFBOARD" and not self._offboard_available(t_s):
            return "offboard set-points are not streaming"
        return ""

    def _mode_refusal(self, t_s: float, spec: ModeSpec) -> str:
        if spec.behaviour is Behaviour.MANUAL:
            return f"Switching to {spec.name} is not possible: no RC"
        if spec.name == "OFFBOARD" and not self._offboard_available(t_s):
            return "Switching to OFFBOARD is not possible: no set-points"
        return ""

    def _on_enter_mode(self, t_s: float) -> None:
        if self.mode.behaviour is Behaviour.TAKEOFF:
            if self._takeoff_z_m is None:
                self._takeoff_z_m = self.home_z_m + self.params["MIS_TAKEOFF_ALT"]
        else:
            self._takeoff_z_m = None

    def _takeoff_altitude_m(self, altitude_m: float) -> float:
        """NaN means MIS_TAKEOFF_ALT."""
        return altitude_m if math.isfinite(altitude_m) else self.params["MIS_TAKEOFF_ALT"]

    def _takeoff(self, t_s: float, above_home_m: float) -> Outcome:
        """AUTO.TAKEOFF to ``above_home_m`` above home, then AUTO.LOITER there."""
        self._takeoff_z_m = self.home_z_m + above_home_m
        self._switch(t_s, self.mode_by_name("AUTO.TAKEOFF"))
        return Outcome(MavResult.ACCEPTED)

    def _on_takeoff_done(self, t_s: float) -> None:
        self._switch(t_s, self.mode_by_name("AUTO.LOITER"))

    def on_attitude(self, cmd: AttitudeCommand) -> None:
        """PX4 takes SET_ATTITUDE_TARGET in any mode as the offboard signal
        (``mavlink_receiver.cpp`` publishes ``offboard_control_mode``) and flies it in OFFBOARD."""
        if self.attitude_cmd is None or self.position_cmd is not None:
            self._flying.reset()
        self._take_attitude(cmd)

    def _external(self, t_s: float, est: StateEstimate) -> ModeOutput:
        if self.position_cmd is not None:
            return self._position(t_s, est, self._command_setpoint(self.position_cmd))
        cmd = self.attitude_cmd
        if cmd is None:
            return self._idle(est)
        q = cmd.q_wb_xyzw if cmd.q_wb_xyzw is not None else self._level(est)
        thrust = cmd.thrust if cmd.thrust is not None else self.last_throttle
        return q, thrust, cmd.yaw_rate_rad_s

    def _land_speed_m_s(self) -> float:
        return self.params["MPC_LAND_SPEED"]

    def _detect_landing(self, inp: LandInputs) -> None:
        p = self.params
        self._land_detector.set_trig_time(p["LNDMC_TRIG_TIME"])
        self.px4_land_state = self._land_detector.update(
            inp,
            thr_min=p["MPC_THR_MIN"],
            thr_hover=p["MPC_THR_HOVER"],
            manthr_min=p["MPC_MANTHR_MIN"],
            xy_vel_max_m_s=p["LNDMC_XY_VEL_MAX"],
            z_vel_max_m_s=p["LNDMC_Z_VEL_MAX"],
            rot_max_rad_s=math.radians(p["LNDMC_ROT_MAX"]),
        )
        if self.armed and not self.px4_land_state.landed:
            if not self._taken_off:
                self._notify(6, "Takeoff detected")
            self._taken_off = True

    def _auto_disarm(self, t_s: float) -> None:
        """``Commander::handleAutoDisarm``: ``COM_DISARM_LAND`` s landed after a take-off,
        ``COM_DISARM_PRFLT`` s after arming without one."""
        if not self.armed:
            return
        land_s, preflight_s = self.params["COM_DISARM_LAND"], self.params["COM_DISARM_PRFLT"]
        if self._taken_off and land_s > 0.0:
            if not self.px4_land_state.landed:
                self._landed_since_s = None
                return
            if self._landed_since_s is None:
                self._landed_since_s = t_s
            if t_s - self._landed_since_s >= land_s - 1e-9:
                self._disarm("Disarmed by auto disarm on land")
        elif not self._taken_off and preflight_s > 0.0 and t_s - self.arm_time_s >= preflight_s:
            self._disarm("Disarmed by auto preflight disarming")

    def _failsafes(self, t_s: float) -> None:
        if not self.armed:
            return
        if (
            self.mode.name == "OFFBOARD"
            and self.setpoint_age_s(t_s) >= self.params["COM_OF_LOSS_T"]
        ):
            self._failsafe(t_s, int(self.params["COM_OBL_RC_ACT"]), "offboard lost")
        if self._gcs_lost(t_s, self.params["COM_DL_LOSS_T"]):
            action = int(self.params["NAV_DLL_ACT"])
            if action and not self.failsafe:
                # NAV_DLL_ACT: 1 hold, 2 return, 3 land, 5 terminate, 6 disarm
                mapped = {1: 5, 2: 3, 3: 4, 5: 6, 6: 7}.get(action, 4)
                self._failsafe(t_s, mapped, "data link lost")

    def _failsafe(self, t_s: float, action: int, why: str) -> None:
        """Apply a failsafe action (``COM_OBL_RC_ACT`` numbering)."""
        self.failsafe = why
        if action == 5:
            self._notify(4, f"Failsafe: {why}, holding")
            self._switch(t_s, self.mode_by_name("AUTO.LOITER"))
        elif action in (6, 7):
            self._notify(2, f"Failsafe: {why}, {'terminating' if action == 6 else 'disarming'}")
            self._disarm("Disarmed by failsafe")
        else:
            # 0–2 need RC (none here), 3 return needs a global position: all land.
            self._notify(4, f"Failsafe: {why}, landing")
            self._switch(t_s, self.mode_by_name("AUTO.LAND"))
