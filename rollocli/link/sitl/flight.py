"""The emulated flight stack above the plant: arming, modes, set-points, land detector, failsafes.

This is what PX4's commander + mc_pos_control + land_detector, or ArduCopter's mode logic +
land detector + motors, do with a companion computer's set-points, reduced to what decides the
:class:`~rollocli.vehicle.AttitudeTarget` handed to the plant. It knows no MAVLink and no pybullet:
set-points come in already converted to ENU/FLU (:mod:`rollocli.link.sitl.server` does that with
:mod:`rollocli.geometry.frames`), and the vehicle is any :class:`~rollocli.vehicle.Vehicle`.

Semantics (sources checked are named in each method's docstring):

* PX4 OFFBOARD: SET_ATTITUDE_TARGET passes through (thrust is throttle, on the ground too);
  SET_POSITION_TARGET_LOCAL_NED runs rollo's :class:`~rollocli.control.FlyingController` as the
  position controller. OFFBOARD can be entered only while set-points are fresh (younger than
  ``COM_OF_LOSS_T``, ``offboardCheck.cpp``); when they go stale the ``COM_OBL_RC_ACT`` failsafe
  runs (0–2 need RC, which the SITL has not, so they fall back to land; 3 return → land without
  GPS; 4 land; 5 hold; 6 terminate; 7 disarm).
* ArduCopter GUIDED (``GCS_Mavlink.cpp``, ``mode_guided.cpp``): thrust is a climb rate
  (``(thrust − 0.5)·2·WPNAV_SPEED_UP`` up, ``·WPNAV_SPEED_DN`` down, 0.5 holds the altitude)
  unless ``GUID_OPTIONS`` bit 3 (8) makes it throttle; attitude targets older than
  ``GUID_TIMEOUT`` level the vehicle at its yaw and hold the altitude. On the ground
  (``land_complete``) zero thrust/climb keeps the motors at ground idle and ignores the attitude;
  positive thrust/climb spools up (``MOT_SPOOL_TIME``), clears ``land_complete`` and runs full
  attitude control. Position targets on the ground wait for MAV_CMD_NAV_TAKEOFF.
* Land detectors and auto-disarm: :mod:`rollocli.link.sitl.landing`.
* ROLLING or FLYING law in the plant: a real autopilot has one attitude loop; the plant's emulated
  one offers the paper's rolling law too. The stack asks for ROLLING while the wheels touch the
  ground and the throttle is below hover, FLYING otherwise.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from rollocli.config import GRAVITY_M_S2, Profile
from rollocli.control.flying import FlyingController, FlyingSetpoint
from rollocli.geometry.frames import (
    euler_from_quat_xyzw,
    quat_from_euler_xyzw,
    quat_rotate_xyzw,
    yaw_from_quat_xyzw,
)
from rollocli.link.sitl.landing import (
    ArduCopterLandDetector,
    LandInputs,
    Px4LandDetector,
    Px4LandState,
)
from rollocli.link.sitl.modes import (
    AutopilotKind,
    Behaviour,
    ModeSpec,
    boot_mode,
    mode_by_name,
)
from rollocli.link.sitl.params import ParamTable
from rollocli.vehicle import AttitudeTarget, ControlProfile, StateEstimate, Vehicle

__all__ = [
    "FORCE_DISARM_MAGIC",
    "AttitudeCommand",
    "CommandResult",
    "FlightStack",
    "LandedState",
    "Outcome",
    "PositionCommand",
]

_Quat = tuple[float, float, float, float]
#: What a mode produces: attitude (FLU in ENU, scalar last), throttle 0..1, yaw-rate feed-forward.
_Out = tuple[_Quat, float, float | None]

#: MAV_CMD_COMPONENT_ARM_DISARM param2 that forces arming/disarming (both autopilots).
FORCE_DISARM_MAGIC = 21196.0
#: Position control runs at this rate inside the stack (PX4 mc_pos_control, ArduCopter 50–400 Hz).
POSITION_RATE_HZ = 50.0
#: LAND: a commanded descent that has stalled this long means touchdown; the throttle then ramps
#: to zero at THROTTLE_CUT_PER_S (PX4's maybe-landed thrust cut, ArduCopter's land_run_vertical).
TOUCHDOWN_STALL_S = 0.5
THROTTLE_CUT_PER_S = 2.0
#: Take-off is done within this of the target height.
TAKEOFF_DONE_M = 0.1


class CommandResult(enum.IntEnum):
    """MAV_RESULT values."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4


class LandedState(enum.IntEnum):
    """MAV_LANDED_STATE values (EXTENDED_SYS_STATE)."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


@dataclass(frozen=True)
class Outcome:
    """What a command did: the MAV_RESULT and a line for STATUSTEXT ("" for none)."""

    result: CommandResult
    text: str = ""

    @property
    def accepted(self) -> bool:
        """Whether the command was accepted."""
        return self.result is CommandResult.ACCEPTED


@dataclass(frozen=True)
class AttitudeCommand:
    """A SET_ATTITUDE_TARGET, converted to rollo's frames.

    Attributes:
        t_s: autopilot time it arrived.
        q_wb_xyzw: desired attitude, FLU in ENU, scalar last; None when the attitude is masked.
        thrust: the message's thrust field (0..1); None when masked.
        yaw_rate_rad_s: body yaw rate (FLU z, counter-clockwise), None when masked.
    """

    t_s: float
    q_wb_xyzw: tuple[float, float, float, float] | None
    thrust: float | None
    yaw_rate_rad_s: float | None = None


@dataclass(frozen=True)
class PositionCommand:
    """A SET_POSITION_TARGET_LOCAL_NED, converted to ENU.

    Attributes:
        t_s: autopilot time it arrived.
        p_world_m: position (3,), ENU; NaN per masked axis.
        v_world_m_s: velocity (3,), ENU; 0 per masked axis.
        a_world_m_s2: acceleration feed-forward (3,), ENU; 0 per masked axis.
        yaw_rad: ENU heading, None when masked (the heading at entry is held).
        yaw_rate_rad_s: ENU yaw rate, None when masked.
    """

    t_s: float
    p_world_m: tuple[float, float, float]
    v_world_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    a_world_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_rad: float | None = None
    yaw_rate_rad_s: float | None = None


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


class FlightStack:
    """The emulated autopilot's mode logic, above the plant's attitude loops.

    Call :meth:`update` at the physics rate; it sends the plant one
    :class:`~rollocli.vehicle.AttitudeTarget` (or None while disarmed).

    Args:
        kind: PX4 or ArduPilot semantics.
        profile: the vehicle (hover throttle, gains of the position controller).
        vehicle: the plant (read: estimate, IMU; written: send_attitude_target).
        params: the parameter table (read live: changes apply at once).
        in_contact: whether the wheels touch the ground now (selects the plant's attitude law).
        notify: ``notify(severity, text)`` for STATUSTEXT (MAV_SEVERITY: 2 critical, 4 warning,
            6 info).
        home_z_m: height of the ground at the start (take-off altitudes are above it).
    """

    def __init__(
        self,
        kind: AutopilotKind,
        profile: Profile,
        vehicle: Vehicle,
        params: ParamTable,
        *,
        in_contact: Callable[[], bool],
        notify: Callable[[int, str], None] | None = None,
        home_z_m: float = 0.0,
    ) -> None:
        self.kind = kind
        self.profile = profile
        self.vehicle = vehicle
        self.params = params
        self._in_contact = in_contact
        self._notify = notify if notify is not None else (lambda _s, _t: None)
        self.home_z_m = home_z_m
        self.mode: ModeSpec = boot_mode(kind)
        self.armed = False
        self.arm_time_s = 0.0
        #: Test switch: when set, arming is refused with this text.
        self.deny_arming: str | None = None
        self.last_throttle = 0.0
        self.last_target: AttitudeTarget | None = None
        self.failsafe: str = ""
        self.attitude_cmd: AttitudeCommand | None = None
        self.position_cmd: PositionCommand | None = None
        self._last_setpoint_s: float | None = None
        self._last_gcs_heartbeat_s: float | None = None
        self._flying = FlyingController(profile)
        self._pos_target: AttitudeTarget | None = None
        self._pos_last_s: float | None = None
        self._hold_p = (0.0, 0.0, 0.0)
        self._hold_yaw = 0.0
        self._takeoff_z_m: float | None = None
        self._stall_since_s: float | None = None
        self._cut = 1.0
        # PX4
        self._px4_land = Px4LandDetector()
        self.px4_land_state = Px4LandState(True, True, True)
        self._taken_off = False
        self._landed_since_s: float | None = None
        # ArduCopter
        self._ap_land = ArduCopterLandDetector()
        self.land_complete = True
        self._spool = _Spool.SHUT_DOWN
        self._spool_level = 0.0
        self._disarm_timer_s: float | None = None
        self._climb = _ClimbRateController(profile)
        self._use_thrust = False
        self._gcs_failsafe = False
        self._spool_up_wanted = False

    # ------------------------------------------------------------------ state
    @property
    def landed(self) -> bool:
        """Whether the autopilot thinks it is landed (PX4 landed, ArduCopter land_complete)."""
        if self.kind is AutopilotKind.PX4:
            return self.px4_land_state.landed
        return self.land_complete

    @property
    def landed_state(self) -> LandedState:
        """MAV_LANDED_STATE as EXTENDED_SYS_STATE reports it."""
        if not self.armed or self.landed:
            return LandedState.ON_GROUND
        if self.mode.behaviour is Behaviour.TAKEOFF or self._takeoff_z_m is not None:
            return LandedState.TAKEOFF
        if self.mode.behaviour is Behaviour.LAND:
            return LandedState.LANDING
        return LandedState.IN_AIR

    def _estimate(self) -> StateEstimate | None:
        return self.vehicle.estimate()

    def _position_ok(self) -> bool:
        est = self._estimate()
        return est is not None and est.valid

    def setpoint_age_s(self, t_s: float) -> float:
        """Seconds since the last set-point of either kind (inf before the first)."""
        return math.inf if self._last_setpoint_s is None else t_s - self._last_setpoint_s

    # ------------------------------------------------------------------ commands
    def arm(self, t_s: float, force: bool = False) -> Outcome:
        """MAV_CMD_COMPONENT_ARM_DISARM param1 = 1.

        PX4 (commander arming checks) and ArduCopter (``AP_Arming_Copter``) refuse arming in a mode
        that is not armable (PX4: manual modes without RC, LAND/RTL; ArduCopter: LAND, RTL, BRAKE),
        a position mode without a valid position, and OFFBOARD without fresh set-points. PX4
        answers DENIED, ArduPilot FAILED. ``force`` (param2 21196) skips the checks.
        """
        if self.armed:
            return Outcome(CommandResult.ACCEPTED)
        refused = CommandResult.DENIED if self.kind is AutopilotKind.PX4 else CommandResult.FAILED
        if not force:
            reason = self._arming_refusal(t_s)
            if reason:
                return Outcome(refused, f"Arming denied: {reason}")
        self.armed = True
        self.arm_time_s = t_s
        self._taken_off = False
        self._landed_since_s = None
        self.land_complete = True
        self._spool = _Spool.GROUND_IDLE
        self._spool_level = 0.0
        self._disarm_timer_s = t_s
        self._ap_land.reset()
        self._use_thrust = False
        self._gcs_failsafe = False
        self.failsafe = ""
        self._pos_target = None
        self._flying.reset()
        self._enter_mode_state(t_s)
        return Outcome(CommandResult.ACCEPTED, "Armed")

    def _arming_refusal(self, t_s: float) -> str:
        if self.deny_arming:
            return self.deny_arming
        if not self.mode.armable:
            return f"mode {self.mode.name} is not armable"
        if not self._position_ok() and self.mode.behaviour is not Behaviour.MANUAL:
            return "no valid local position"
        if self.mode.name == "OFFBOARD" and not self._offboard_available(t_s):
            return "offboard set-points are not streaming"
        return ""

    def disarm(self, t_s: float, force: bool = False, reason: str = "") -> Outcome:
        """MAV_CMD_COMPONENT_ARM_DISARM param1 = 0.

        Both autopilots refuse a normal disarm while they think they fly (PX4: not landed or
        maybe-landed; ArduCopter ``AP_Arming_Copter::disarm``: not ``land_complete``); param2
        21196 forces it.
        """
        del t_s
        if not self.armed:
            return Outcome(CommandResult.ACCEPTED)
        on_ground = self.landed or (
            self.kind is AutopilotKind.PX4 and self.px4_land_state.maybe_landed
        )
        if not force and not on_ground:
            refused = (
                CommandResult.DENIED if self.kind is AutopilotKind.PX4 else CommandResult.FAILED
            )
            return Outcome(refused, "Disarming denied: not landed")
        self._disarm(reason or ("Disarmed by force" if force else "Disarmed"))
        return Outcome(CommandResult.ACCEPTED)

    def _disarm(self, text: str) -> None:
        self.armed = False
        self._spool = _Spool.SHUT_DOWN
        self._spool_level = 0.0
        self.land_complete = True
        self._takeoff_z_m = None
        self._notify(6, text)

    def set_mode(self, t_s: float, spec: ModeSpec | None) -> Outcome:
        """MAV_CMD_DO_SET_MODE / SET_MODE.

        Refusals: an unknown mode (UNSUPPORTED); PX4 manual modes (no RC); PX4 OFFBOARD without
        fresh set-points (``offboardCheck.cpp``: the newest set-point younger than
        ``COM_OF_LOSS_T``; position set-points also need a valid position); modes that need a
        position without one. PX4 answers TEMPORARILY_REJECTED (commander's ``TRANSITION_DENIED``),
        ArduPilot FAILED (``GCS_MAVLINK::handle_command_do_set_mode``).
        """
        if spec is None:
            return Outcome(CommandResult.UNSUPPORTED, "unknown mode")
        refused = (
            CommandResult.TEMPORARILY_REJECTED
            if self.kind is AutopilotKind.PX4
            else CommandResult.FAILED
        )
        if spec == self.mode:
            return Outcome(CommandResult.ACCEPTED)
        if self.kind is AutopilotKind.PX4 and spec.behaviour is Behaviour.MANUAL:
            return Outcome(refused, f"Switching to {spec.name} is not possible: no RC")
        if spec.name == "OFFBOARD" and not self._offboard_available(t_s):
            return Outcome(refused, "Switching to OFFBOARD is not possible: no set-points")
        needs_position = spec.behaviour in (Behaviour.HOLD, Behaviour.EXTERNAL, Behaviour.TAKEOFF)
        if needs_position and spec.name != "GUIDED_NOGPS" and not self._position_ok():
            return Outcome(refused, f"Switching to {spec.name} needs a position")
        self._switch(t_s, spec)
        return Outcome(CommandResult.ACCEPTED)

    def pilot_mode_change(self, t_s: float, name: str) -> None:
        """Change mode as a pilot's RC switch would: no checks (for failsafe tests)."""
        self._switch(t_s, mode_by_name(self.kind, name), text="Mode changed by RC")

    def _switch(self, t_s: float, spec: ModeSpec, text: str = "") -> None:
        self.mode = spec
        self._enter_mode_state(t_s)
        self._notify(6, text or f"Mode {spec.name}")

    def _enter_mode_state(self, t_s: float) -> None:
        est = self._estimate()
        if est is not None:
            p = est.p_world_m
            self._hold_p = (float(p[0]), float(p[1]), float(p[2]))
            self._hold_yaw = yaw_from_quat_xyzw(est.q_wb_xyzw)
        self._stall_since_s = None
        self._cut = 1.0
        self._pos_target = None
        self._pos_last_s = None
        self._flying.reset()
        if self.mode.behaviour is Behaviour.TAKEOFF and self._takeoff_z_m is None:
            self._takeoff_z_m = self.home_z_m + self.params["MIS_TAKEOFF_ALT"]
        elif self.mode.behaviour is not Behaviour.TAKEOFF and self.kind is AutopilotKind.PX4:
            self._takeoff_z_m = None
        if self.kind is AutopilotKind.ARDUPILOT and self.mode.behaviour is Behaviour.EXTERNAL:
            # ModeGuided::init: hold at the stopping point until a new target arrives.
            self.attitude_cmd = None
            self.position_cmd = None
        self._climb_init(t_s)

    def takeoff(self, t_s: float, altitude_m: float) -> Outcome:
        """MAV_CMD_NAV_TAKEOFF (param7: altitude above home, m; NaN: PX4 MIS_TAKEOFF_ALT).

        PX4 switches to AUTO_TAKEOFF, then AUTO_LOITER at the altitude. ArduCopter takes off in
        GUIDED only, armed and ``land_complete`` (``Mode::do_user_takeoff``), then holds there.
        """
        if not self.armed:
            return Outcome(CommandResult.DENIED, "Takeoff denied: disarmed")
        rel = altitude_m
        if not math.isfinite(rel) and "MIS_TAKEOFF_ALT" in self.params:
            rel = self.params["MIS_TAKEOFF_ALT"]
        if not math.isfinite(rel) or rel <= 0.0:
            return Outcome(CommandResult.DENIED, "Takeoff denied: bad altitude")
        if self.kind is AutopilotKind.PX4:
            self._takeoff_z_m = self.home_z_m + rel
            self._switch(t_s, mode_by_name(self.kind, "AUTO_TAKEOFF"))
            return Outcome(CommandResult.ACCEPTED)
        if self.mode.name != "GUIDED" or not self.land_complete:
            return Outcome(CommandResult.FAILED, "Takeoff refused: not GUIDED on the ground")
        self._takeoff_z_m = self.home_z_m + rel
        self.attitude_cmd = None
        est = self._estimate()
        if est is not None:
            self._hold_p = (float(est.p_world_m[0]), float(est.p_world_m[1]), self._takeoff_z_m)
            self._hold_yaw = yaw_from_quat_xyzw(est.q_wb_xyzw)
        return Outcome(CommandResult.ACCEPTED)

    def land(self, t_s: float) -> Outcome:
        """MAV_CMD_NAV_LAND: switch to the land mode (PX4 AUTO_LAND, ArduCopter LAND)."""
        name = "AUTO_LAND" if self.kind is AutopilotKind.PX4 else "LAND"
        self._switch(t_s, mode_by_name(self.kind, name))
        return Outcome(CommandResult.ACCEPTED)

    # ------------------------------------------------------------------ set-points
    def on_attitude(self, cmd: AttitudeCommand) -> None:
        """A SET_ATTITUDE_TARGET arrived.

        PX4 takes it in any mode as the offboard signal (``mavlink_receiver.cpp`` publishes
        ``offboard_control_mode``) and flies it in OFFBOARD; ArduCopter ignores it outside its
        guided modes (``GCS_MAVLINK_Copter``) and needs the thrust and attitude fields.
        """
        if self.kind is AutopilotKind.ARDUPILOT:
            if self.mode.behaviour is not Behaviour.EXTERNAL:
                return
            if cmd.q_wb_xyzw is None or cmd.thrust is None:
                return
            self._use_thrust = (int(self.params["GUID_OPTIONS"]) & 8) != 0
            self._takeoff_z_m = None
        elif self.attitude_cmd is None or self.position_cmd is not None:
            self._flying.reset()
        self.attitude_cmd = cmd
        self.position_cmd = None
        self._last_setpoint_s = cmd.t_s

    def on_position(self, cmd: PositionCommand) -> None:
        """A SET_POSITION_TARGET_LOCAL_NED arrived (ArduCopter: only in GUIDED)."""
        if self.kind is AutopilotKind.ARDUPILOT and self.mode.name != "GUIDED":
            return
        if self.position_cmd is None:
            self._flying.reset()
            self._pos_target = None
        self.position_cmd = cmd
        self.attitude_cmd = None
        self._last_setpoint_s = cmd.t_s

    def on_gcs_heartbeat(self, t_s: float) -> None:
        """A ground station's (or companion's) HEARTBEAT arrived."""
        self._last_gcs_heartbeat_s = t_s

    def _offboard_available(self, t_s: float) -> bool:
        if self.setpoint_age_s(t_s) >= self.params["COM_OF_LOSS_T"]:
            return False
        return self.position_cmd is None or self._position_ok()

    # ------------------------------------------------------------------ the loop
    def update(self, t_s: float) -> None:
        """Run failsafes, the active mode and the land detector; send the plant its target."""
        est = self._estimate()
        if est is None:
            return
        self._failsafes(t_s)
        if not self.armed:
            self.last_throttle = 0.0
            self.last_target = None
            self.vehicle.send_attitude_target(None)  # type: ignore[arg-type]
            self._update_land_detector(t_s, est, 0.0, 0.0)
            return
        if self.kind is AutopilotKind.ARDUPILOT:
            self._update_spool(t_s)
        q, throttle, yaw_rate = self._run_mode(t_s, est)
        throttle = min(max(throttle, 0.0), 1.0)
        roll, pitch, _ = euler_from_quat_xyzw(q)
        tilt = math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))
        hint = (
            ControlProfile.ROLLING
            if self._in_contact() and throttle < self.profile.hover_throttle
            else ControlProfile.FLYING
        )
        target = AttitudeTarget(t_s, q, throttle, yaw_rate, hint)
        self.last_throttle = throttle
        self.last_target = target
        self.vehicle.send_attitude_target(target)
        self._update_land_detector(t_s, est, throttle, tilt)
        self._auto_disarm(t_s)

    # --- modes ----------------------------------------------------------------------------
    def _level(self, est: StateEstimate, yaw: float | None = None) -> _Quat:
        heading = yaw_from_quat_xyzw(est.q_wb_xyzw) if yaw is None else yaw
        q = quat_from_euler_xyzw(0.0, 0.0, heading)
        return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))

    def _idle(self, est: StateEstimate) -> _Out:
        return self._level(est), 0.0, None

    def _run_mode(self, t_s: float, est: StateEstimate) -> _Out:
        behaviour = self.mode.behaviour
        if behaviour is Behaviour.MANUAL:
            return self._idle(est)  # no RC: throttle stick at zero
        if behaviour is Behaviour.EXTERNAL:
            if self.kind is AutopilotKind.PX4:
                return self._px4_external(t_s, est)
            return self._guided(t_s, est)
        if behaviour is Behaviour.HOLD:
            if self.landed:
                return self._idle(est)
            return self._position(t_s, est, self._hold_setpoint())
        if behaviour is Behaviour.TAKEOFF:
            return self._takeoff_run(t_s, est)
        return self._land_run(t_s, est)

    def _hold_setpoint(self) -> FlyingSetpoint:
        return FlyingSetpoint(
            np.array(self._hold_p), np.zeros(3), np.zeros(3), self._hold_yaw, None
        )

    def _position(self, t_s: float, est: StateEstimate, sp: FlyingSetpoint) -> _Out:
        due = self._pos_last_s is None or t_s - self._pos_last_s >= 1.0 / POSITION_RATE_HZ - 1e-9
        if due or self._pos_target is None:
            self._pos_target = self._flying.update(t_s, sp, est)
            self._pos_last_s = t_s
        target = self._pos_target
        return target.q_wb_xyzw, target.throttle, target.yaw_rate_rad_s

    def _px4_external(self, t_s: float, est: StateEstimate) -> _Out:
        if self.position_cmd is not None:
            return self._position(t_s, est, self._command_setpoint(self.position_cmd))
        cmd = self.attitude_cmd
        if cmd is None:
            return self._idle(est)
        q = cmd.q_wb_xyzw if cmd.q_wb_xyzw is not None else self._level(est)
        thrust = cmd.thrust if cmd.thrust is not None else self.last_throttle
        return q, thrust, cmd.yaw_rate_rad_s

    def _command_setpoint(self, cmd: PositionCommand) -> FlyingSetpoint:
        yaw = self._hold_yaw if cmd.yaw_rad is None else cmd.yaw_rad
        return FlyingSetpoint(
            np.array(cmd.p_world_m),
            np.array(cmd.v_world_m_s),
            np.array(cmd.a_world_m_s2),
            yaw,
            cmd.yaw_rate_rad_s,
        )

    def _guided(self, t_s: float, est: StateEstimate) -> _Out:
        """ArduCopter ``ModeGuided``: angle control, position control or a user take-off."""
        if self._takeoff_z_m is not None:
            return self._takeoff_run(t_s, est)
        cmd = self.attitude_cmd
        if cmd is None:
            if self.land_complete:
                self._desire_spool(up=False)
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
                self._climb_init(t_s)
            positive = False
        else:
            assert cmd.q_wb_xyzw is not None
            assert cmd.thrust is not None
            q = cmd.q_wb_xyzw
            climb = self._climb_rate(cmd.thrust)
            positive = cmd.thrust > 0.0 if self._use_thrust else climb > 0.0
        if self.land_complete and not positive:
            self._desire_spool(up=False)
            return self._idle(est)
        if self.land_complete:
            # Landed with positive thrust or climb: spool up, then take off (mode_guided.cpp).
            self._desire_spool(up=True)
            if self._spool is _Spool.THROTTLE_UNLIMITED:
                self.land_complete = False
                self._ap_land.reset()
                self._climb_init(t_s)
            return self._idle(est)
        self._desire_spool(up=True)
        if self._use_thrust and not timed_out:
            assert cmd.thrust is not None
            return q, cmd.thrust, cmd.yaw_rate_rad_s
        roll, pitch, _ = euler_from_quat_xyzw(q)
        tilt = math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))
        throttle = self._climb.update(
            t_s,
            climb,
            float(est.p_world_m[2]),
            float(est.v_world_m_s[2]),
            self.params["MOT_THST_HOVER"],
            tilt,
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

    def _climb_init(self, t_s: float) -> None:
        del t_s
        est = self._estimate()
        if est is None or self.kind is not AutopilotKind.ARDUPILOT:
            return
        self._climb.init(float(est.p_world_m[2]), self.last_throttle, self.params["MOT_THST_HOVER"])

    def _takeoff_run(self, t_s: float, est: StateEstimate) -> _Out:
        z_target = self._takeoff_z_m if self._takeoff_z_m is not None else self._hold_p[2]
        if self.kind is AutopilotKind.ARDUPILOT and self.land_complete:
            self._desire_spool(up=True)
            if self._spool is not _Spool.THROTTLE_UNLIMITED:
                return self._idle(est)
            self.land_complete = False
            self._ap_land.reset()
        sp = FlyingSetpoint(
            np.array([self._hold_p[0], self._hold_p[1], z_target]),
            np.zeros(3),
            np.zeros(3),
            self._hold_yaw,
            None,
        )
        if abs(float(est.p_world_m[2]) - z_target) < TAKEOFF_DONE_M:
            self._hold_p = (self._hold_p[0], self._hold_p[1], z_target)
            self._takeoff_z_m = None
            if self.kind is AutopilotKind.PX4:
                self._switch(t_s, mode_by_name(self.kind, "AUTO_LOITER"))
            self._notify(6, "Takeoff complete")
        return self._position(t_s, est, sp)

    def _land_run(self, t_s: float, est: StateEstimate) -> _Out:
        if self.landed:
            if self.kind is AutopilotKind.ARDUPILOT:
                self._desire_spool(up=False)
            return self._idle(est)
        speed = (
            self.params["MPC_LAND_SPEED"]
            if self.kind is AutopilotKind.PX4
            else self.params["LAND_SPEED"] / 100.0
        )
        sp = FlyingSetpoint(
            np.array([self._hold_p[0], self._hold_p[1], math.nan]),
            np.array([0.0, 0.0, -speed]),
            np.zeros(3),
            self._hold_yaw,
            None,
        )
        q, throttle, rate = self._position(t_s, est, sp)
        stalled = abs(float(est.v_world_m_s[2])) < 0.3 * speed
        if not stalled:
            self._stall_since_s = None
        elif self._stall_since_s is None:
            self._stall_since_s = t_s
        if self._stall_since_s is not None and t_s - self._stall_since_s >= TOUCHDOWN_STALL_S:
            dt = 1.0 / self.profile.rates.physics_hz
            self._cut = max(0.0, self._cut - THROTTLE_CUT_PER_S * dt)
        elif self._stall_since_s is None:
            self._cut = 1.0
        if self._cut < 1.0:
            q = self._level(est, self._hold_yaw)
        return q, throttle * self._cut, rate

    # --- ArduCopter motors ----------------------------------------------------------------
    def _desire_spool(self, *, up: bool) -> None:
        self._spool_up_wanted = up

    def _update_spool(self, t_s: float) -> None:
        del t_s
        wanted = self._spool_up_wanted
        spool_time = max(self.params["MOT_SPOOL_TIME"], 1e-3)
        step = 1.0 / (self.profile.rates.physics_hz * spool_time)
        if wanted:
            self._spool_level = min(1.0, self._spool_level + step)
            self._spool = (
                _Spool.THROTTLE_UNLIMITED if self._spool_level >= 1.0 else _Spool.SPOOLING_UP
            )
        else:
            self._spool_level = max(0.0, self._spool_level - step)
            self._spool = _Spool.GROUND_IDLE if self._spool_level <= 0.0 else _Spool.SPOOLING_DOWN

    # --- land detector, auto-disarm, failsafes --------------------------------------------
    def _update_land_detector(
        self, t_s: float, est: StateEstimate, throttle: float, tilt: float
    ) -> None:
        v = est.v_world_m_s
        w = est.w_body_rad_s
        vel = (float(v[0]), float(v[1]), float(v[2]))
        rates = (float(w[0]), float(w[1]), float(w[2]))
        accel = self._accel_world(est)
        behaviour = self.mode.behaviour
        climb_rate_control = behaviour in (Behaviour.HOLD, Behaviour.LAND, Behaviour.TAKEOFF) or (
            behaviour is Behaviour.EXTERNAL and self.position_cmd is not None
        )
        inp = LandInputs(
            t_s,
            self.armed,
            throttle,
            vel,
            rates,
            accel,
            climb_rate_control=climb_rate_control,
            descent_commanded=behaviour is Behaviour.LAND,
            tilt_target_rad=tilt,
        )
        if self.kind is AutopilotKind.PX4:
            p = self.params
            self._px4_land.set_trig_time(p["LNDMC_TRIG_TIME"])
            self.px4_land_state = self._px4_land.update(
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
            return
        if self.armed and not self.land_complete and self._ap_land.update(inp):
            self.land_complete = True
            self._notify(6, "Land complete")

    def _accel_world(self, est: StateEstimate) -> tuple[float, float, float]:
        imu = self.vehicle.imu()
        if imu is None:
            return (0.0, 0.0, 0.0)
        a = quat_rotate_xyzw(est.q_wb_xyzw, imu.accel_body_m_s2)
        return (float(a[0]), float(a[1]), float(a[2]) - GRAVITY_M_S2)

    def _auto_disarm(self, t_s: float) -> None:
        if not self.armed:
            return
        if self.kind is AutopilotKind.PX4:
            self._px4_auto_disarm(t_s)
        else:
            self._ap_auto_disarm(t_s)

    def _px4_auto_disarm(self, t_s: float) -> None:
        """PX4 ``Commander::handleAutoDisarm``: ``COM_DISARM_LAND`` s landed after a take-off,
        ``COM_DISARM_PRFLT`` s after arming without one."""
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

    def _ap_auto_disarm(self, t_s: float) -> None:
        """ArduCopter ``auto_disarm_check``: landed, throttle low (no RC: always) and the motors
        at ground idle for ``DISARM_DELAY`` s; LAND disarms at ground idle once landed."""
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

    def _failsafes(self, t_s: float) -> None:
        if not self.armed:
            return
        if self.kind is AutopilotKind.PX4:
            if (
                self.mode.name == "OFFBOARD"
                and self.setpoint_age_s(t_s) >= self.params["COM_OF_LOSS_T"]
            ):
                self._px4_failsafe(t_s, int(self.params["COM_OBL_RC_ACT"]), "offboard lost")
            if self._gcs_lost(t_s, self.params["COM_DL_LOSS_T"]):
                action = int(self.params["NAV_DLL_ACT"])
                if action and not self.failsafe:
                    # NAV_DLL_ACT: 1 hold, 2 return, 3 land, 5 terminate, 6 disarm
                    mapped = {1: 5, 2: 3, 3: 4, 5: 6, 6: 7}.get(action, 4)
                    self._px4_failsafe(t_s, mapped, "data link lost")
            return
        enable = int(self.params["FS_GCS_ENABLE"])
        if enable and not self._gcs_failsafe and self._gcs_lost(t_s, self.params["FS_GCS_TIMEOUT"]):
            self._gcs_failsafe = True
            self.failsafe = "GCS"
            self._notify(2, "GCS Failsafe")
            if self.land_complete:
                self._disarm("Disarmed by GCS failsafe")
            else:
                # RTL and SmartRTL need GPS: without it every option lands.
                self._switch(t_s, mode_by_name(self.kind, "LAND"))

    def _gcs_lost(self, t_s: float, timeout_s: float) -> bool:
        last = self._last_gcs_heartbeat_s
        return last is not None and t_s - last > timeout_s

    def _px4_failsafe(self, t_s: float, action: int, why: str) -> None:
        """Apply a PX4 failsafe action (``COM_OBL_RC_ACT`` numbering)."""
        self.failsafe = why
        if action == 5:
            self._notify(4, f"Failsafe: {why}, holding")
            self._switch(t_s, mode_by_name(self.kind, "AUTO_LOITER"))
        elif action in (6, 7):
            self._notify(2, f"Failsafe: {why}, {'terminating' if action == 6 else 'disarming'}")
            self._disarm("Disarmed by failsafe")
        else:
            # 0–2 need RC (none here), 3 return needs a global position: all land.
            self._notify(4, f"Failsafe: {why}, landing")
            self._switch(t_s, mode_by_name(self.kind, "AUTO_LAND"))
