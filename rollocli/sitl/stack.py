"""The emulated flight stack above the plant: what PX4 and ArduCopter share.

This is what PX4's commander + mc_pos_control + land_detector, or ArduCopter's mode logic +
land detector + motors, do with a companion computer's set-points, reduced to what decides the
:class:`~rollocli.vehicle.AttitudeTarget` handed to the plant. It knows no MAVLink messages and no
pybullet: set-points come in already converted to ENU/FLU (:mod:`rollocli.sitl.server` does that
with :mod:`rollocli.geometry.frames`), and the vehicle is any :class:`~rollocli.vehicle.Vehicle`.

:class:`FlightStack` holds the mode machinery both autopilots have (arming, modes, hold, take-off
and land runs, the position controller, the land detector's inputs); each autopilot's module
fills in what differs: :class:`~rollocli.sitl.px4.Px4Stack` (OFFBOARD, COM_* failsafes, PX4's land
detector and auto-disarm) and :class:`~rollocli.sitl.ardupilot.ArduCopterStack` (GUIDED, the
motor spool, ``land_complete``, the GCS failsafe, DISARM_DELAY). Sources are named in each
module.

ROLLING or FLYING law in the plant: a real autopilot has one attitude loop; the plant's emulated
one offers the paper's rolling law too. The stack asks for ROLLING while the wheels touch the
ground and the throttle is below hover, FLYING otherwise.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from rollocli.config import GRAVITY_M_S2, Profile
from rollocli.control.flying import FlyingController, FlyingSetpoint
from rollocli.geometry.frames import (
    euler_from_quat_xyzw,
    quat_from_euler_xyzw,
    quat_rotate_xyzw,
    yaw_from_quat_xyzw,
)
from rollocli.mavlink.vocabulary import Autopilot, LandedState, MavResult
from rollocli.sitl.landing import LandInputs
from rollocli.sitl.modes import Behaviour, ModeSpec
from rollocli.sitl.params import ParamTable
from rollocli.vehicle import AttitudeTarget, ControlProfile, StateEstimate, Vehicle

__all__ = [
    "AttitudeCommand",
    "FlightStack",
    "ModeOutput",
    "Outcome",
    "PositionCommand",
    "tilt_rad",
]

Quat = tuple[float, float, float, float]
#: What a mode produces: attitude (FLU in ENU, scalar last), throttle 0..1, yaw-rate feed-forward.
ModeOutput = tuple[Quat, float, float | None]

#: Position control runs at this rate inside the stack (PX4 mc_pos_control, ArduCopter 50–400 Hz).
POSITION_RATE_HZ = 50.0
#: LAND: a commanded descent that has stalled this long means touchdown; the throttle then ramps
#: to zero at THROTTLE_CUT_PER_S (PX4's maybe-landed thrust cut, ArduCopter's land_run_vertical).
TOUCHDOWN_STALL_S = 0.5
THROTTLE_CUT_PER_S = 2.0
#: Take-off is done within this of the target height.
TAKEOFF_DONE_M = 0.1


@dataclass(frozen=True)
class Outcome:
    """What a command did: the MAV_RESULT and a line for STATUSTEXT ("" for none)."""

    result: MavResult
    text: str = ""

    @property
    def accepted(self) -> bool:
        """Whether the command was accepted."""
        return self.result is MavResult.ACCEPTED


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
    q_wb_xyzw: Quat | None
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


class FlightStack(abc.ABC):
    """The emulated autopilot's mode logic, above the plant's attitude loops.

    Call :meth:`update` at the physics rate; it sends the plant one
    :class:`~rollocli.vehicle.AttitudeTarget` (or None while disarmed). Build one with a
    subclass (:data:`rollocli.sitl.STACKS`).

    Args:
        profile: the vehicle (hover throttle, gains of the position controller).
        vehicle: the plant (read: estimate, IMU; written: send_attitude_target).
        params: the parameter table (read live: changes apply at once); None: the defaults.
        in_contact: whether the wheels touch the ground now (selects the plant's attitude law).
        notify: ``notify(severity, text)`` for STATUSTEXT (MAV_SEVERITY: 2 critical, 4 warning,
            6 info).
        home_z_m: height of the ground at the start (take-off altitudes are above it).
    """

    #: Whose semantics.
    autopilot: ClassVar[Autopilot]
    #: The modes the emulation knows.
    modes: ClassVar[tuple[ModeSpec, ...]]
    #: The mode after boot, and the one a landing uses.
    boot_mode_name: ClassVar[str]
    land_mode_name: ClassVar[str]
    #: What a refused arming/disarming and a refused mode change answer.
    refused: ClassVar[MavResult]
    mode_refused: ClassVar[MavResult]
    # --- how the autopilot speaks (read by the server) ------------------------------------
    #: Streams on a fresh link, message id → Hz.
    default_streams_hz: ClassVar[Mapping[int, float]] = {}
    #: REQUEST_DATA_STREAM groups (stream id → message ids); empty: the request is ignored.
    stream_groups: ClassVar[Mapping[int, tuple[int, ...]]] = {}
    #: COMMAND_ACK.command that answers a SET_MODE message.
    set_mode_ack_command: ClassVar[int]
    #: AUTOPILOT_VERSION flight_sw_version and capabilities.
    flight_sw_version: ClassVar[int]
    capabilities: ClassVar[int]

    def __init__(
        self,
        profile: Profile,
        vehicle: Vehicle,
        params: ParamTable | None = None,
        *,
        in_contact: Callable[[], bool],
        notify: Callable[[int, str], None] | None = None,
        home_z_m: float = 0.0,
    ) -> None:
        self.profile = profile
        self.vehicle = vehicle
        self.params = self.default_params(profile) if params is None else params
        self._in_contact = in_contact
        self._notify = notify if notify is not None else (lambda _s, _t: None)
        self.home_z_m = home_z_m
        self.mode: ModeSpec = self.mode_by_name(self.boot_mode_name)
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
        self._setup()

    # ------------------------------------------------------------------ what differs
    @classmethod
    @abc.abstractmethod
    def default_params(cls, profile: Profile) -> ParamTable:
        """A fresh autopilot's parameters, with the profile's hover throttle."""

    @abc.abstractmethod
    def custom_mode_from_command(self, param2: float, param3: float) -> int:
        """The custom mode MAV_CMD_DO_SET_MODE's param2/param3 ask for."""

    @property
    @abc.abstractmethod
    def landed(self) -> bool:
        """Whether the autopilot thinks it is landed."""

    def takeoff(self, t_s: float, altitude_m: float) -> Outcome:
        """MAV_CMD_NAV_TAKEOFF (param7: altitude above home, m).

        Both autopilots answer DENIED while disarmed or to an altitude that is not a positive
        number; what they do then is :meth:`_takeoff`.
        """
        if not self.armed:
            return Outcome(MavResult.DENIED, "Takeoff denied: disarmed")
        above_home_m = self._takeoff_altitude_m(altitude_m)
        if not math.isfinite(above_home_m) or above_home_m <= 0.0:
            return Outcome(MavResult.DENIED, "Takeoff denied: bad altitude")
        return self._takeoff(t_s, above_home_m)

    def _takeoff_altitude_m(self, altitude_m: float) -> float:
        """The take-off altitude above home that param7 asks for (PX4: NaN is its default)."""
        return altitude_m

    @abc.abstractmethod
    def _takeoff(self, t_s: float, above_home_m: float) -> Outcome:
        """Take off, armed, to a valid altitude above home (or refuse, as the autopilot does)."""

    @abc.abstractmethod
    def on_attitude(self, cmd: AttitudeCommand) -> None:
        """A SET_ATTITUDE_TARGET arrived."""

    def on_position(self, cmd: PositionCommand) -> None:
        """A SET_POSITION_TARGET_LOCAL_NED arrived: the position controller's set-point."""
        if not self._takes_position():
            return
        if self.position_cmd is None:
            self._flying.reset()
            self._pos_target = None
        self.position_cmd = cmd
        self.attitude_cmd = None
        self._last_setpoint_s = cmd.t_s

    def _take_attitude(self, cmd: AttitudeCommand) -> None:
        """Fly ``cmd`` from now on (the position target is dropped); it is the latest set-point."""
        self.attitude_cmd = cmd
        self.position_cmd = None
        self._last_setpoint_s = cmd.t_s

    def _takes_position(self) -> bool:
        """Whether position targets are taken in the current mode (PX4: any)."""
        return True

    @abc.abstractmethod
    def _external(self, t_s: float, est: StateEstimate) -> ModeOutput:
        """The companion-controlled mode (PX4 OFFBOARD, ArduCopter GUIDED)."""

    @abc.abstractmethod
    def _land_speed_m_s(self) -> float:
        """The land mode's descent rate."""

    @abc.abstractmethod
    def _detect_landing(self, inp: LandInputs) -> None:
        """Run the land detector."""

    @abc.abstractmethod
    def _auto_disarm(self, t_s: float) -> None:
        """Disarm when landed as the autopilot does."""

    @abc.abstractmethod
    def _failsafes(self, t_s: float) -> None:
        """Set-point and data-link failsafes."""

    # Hooks with a default.
    def _setup(self) -> None:  # noqa: B027  (a hook; most autopilots need nothing)
        """Create the autopilot's own state (called at the end of ``__init__``)."""

    def _on_arm(self, t_s: float) -> None:  # noqa: B027  (a hook)
        """Reset per-flight state at arming."""

    def _on_disarm(self) -> None:  # noqa: B027  (a hook; most autopilots need nothing)
        """Reset per-flight state at disarming."""

    def _on_enter_mode(self, t_s: float) -> None:  # noqa: B027  (a hook)
        """Per-autopilot work on entering ``self.mode``."""

    def _may_disarm(self) -> bool:
        """Whether a normal (not forced) disarm is allowed now."""
        return self.landed

    def _arming_refusal_of_mode(self, t_s: float) -> str:
        """Why arming in the current mode is refused ("" when it is not)."""
        del t_s
        return ""

    def _mode_refusal(self, t_s: float, spec: ModeSpec) -> str:
        """Why switching to ``spec`` is refused ("" when it is not)."""
        del t_s, spec
        return ""

    def _before_mode(self, t_s: float) -> None:  # noqa: B027  (a hook)
        """Work before the mode runs each step (ArduCopter's motor spool)."""

    def _takeoff_ready(self) -> bool:
        """Whether a take-off may climb now (ArduCopter waits for the motors to spool up)."""
        return True

    def _on_takeoff_done(self, t_s: float) -> None:  # noqa: B027  (a hook)
        """What the autopilot does when the take-off height is reached."""

    def _idle_landed(self) -> None:  # noqa: B027  (a hook; most autopilots need nothing)
        """Landed in the land mode: what the motors do."""

    def heartbeat_flags(self) -> int:
        """Extra HEARTBEAT base_mode flags of the current mode (PX4's AUTO flag)."""
        return 0

    # ------------------------------------------------------------------ modes
    def mode_by_name(self, name: str) -> ModeSpec:
        """Return the mode called ``name`` (case-insensitive).

        Raises:
            KeyError: the autopilot has no such mode here.
        """
        for spec in self.modes:
            if spec.name == name.upper():
                return spec
        raise KeyError(name)

    def find_mode(self, custom_mode: int) -> ModeSpec | None:
        """Return the mode a ``custom_mode`` value asks for, or None if there is none."""
        return next((s for s in self.modes if s.custom_mode == custom_mode), None)

    # ------------------------------------------------------------------ state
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
        a position mode without a valid position, and (PX4) OFFBOARD without fresh set-points.
        ``force`` (param2 21196) skips the checks.
        """
        if self.armed:
            return Outcome(MavResult.ACCEPTED)
        if not force:
            reason = self._arming_refusal(t_s)
            if reason:
                return Outcome(self.refused, f"Arming denied: {reason}")
        self.armed = True
        self.arm_time_s = t_s
        self._on_arm(t_s)
        self.failsafe = ""
        self._pos_target = None
        self._flying.reset()
        self._enter_mode_state(t_s)
        return Outcome(MavResult.ACCEPTED, "Armed")

    def _arming_refusal(self, t_s: float) -> str:
        if self.deny_arming:
            return self.deny_arming
        if not self.mode.armable:
            return f"mode {self.mode.name} is not armable"
        if not self._position_ok() and self.mode.behaviour is not Behaviour.MANUAL:
            return "no valid local position"
        return self._arming_refusal_of_mode(t_s)

    def disarm(self, t_s: float, force: bool = False, reason: str = "") -> Outcome:
        """MAV_CMD_COMPONENT_ARM_DISARM param1 = 0.

        Both autopilots refuse a normal disarm while they think they fly (PX4: not landed or
        maybe-landed; ArduCopter ``AP_Arming_Copter::disarm``: not ``land_complete``); param2
        21196 forces it.
        """
        del t_s
        if not self.armed:
            return Outcome(MavResult.ACCEPTED)
        if not force and not self._may_disarm():
            return Outcome(self.refused, "Disarming denied: not landed")
        self._disarm(reason or ("Disarmed by force" if force else "Disarmed"))
        return Outcome(MavResult.ACCEPTED)

    def _disarm(self, text: str) -> None:
        self.armed = False
        self._takeoff_z_m = None
        self._on_disarm()
        self._notify(6, text)

    def set_mode(self, t_s: float, spec: ModeSpec | None) -> Outcome:
        """MAV_CMD_DO_SET_MODE / SET_MODE.

        Refusals: an unknown mode (UNSUPPORTED); the autopilot's own (PX4: manual modes without
        RC, OFFBOARD without fresh set-points); modes that need a position without one.
        """
        if spec is None:
            return Outcome(MavResult.UNSUPPORTED, "unknown mode")
        if spec == self.mode:
            return Outcome(MavResult.ACCEPTED)
        reason = self._mode_refusal(t_s, spec)
        if not reason and spec.positional and not self._position_ok():
            reason = f"Switching to {spec.name} needs a position"
        if reason:
            return Outcome(self.mode_refused, reason)
        self._switch(t_s, spec)
        return Outcome(MavResult.ACCEPTED)

    def pilot_mode_change(self, t_s: float, name: str) -> None:
        """Change mode as a pilot's RC switch would: no checks (for failsafe tests)."""
        self._switch(t_s, self.mode_by_name(name), text="Mode changed by RC")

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
        self._on_enter_mode(t_s)

    def land(self, t_s: float) -> Outcome:
        """MAV_CMD_NAV_LAND: switch to the land mode (PX4 AUTO.LAND, ArduCopter LAND)."""
        self._switch(t_s, self.mode_by_name(self.land_mode_name))
        return Outcome(MavResult.ACCEPTED)

    def on_gcs_heartbeat(self, t_s: float, sysid: int) -> None:
        """A ground station's (or companion's) HEARTBEAT arrived from system ``sysid``."""
        if self._counts_as_gcs(sysid):
            self._last_gcs_heartbeat_s = t_s

    def _counts_as_gcs(self, sysid: int) -> bool:
        """Whether heartbeats from ``sysid`` keep the data-link failsafe quiet (PX4: any)."""
        del sysid
        return True

    def _gcs_lost(self, t_s: float, timeout_s: float) -> bool:
        last = self._last_gcs_heartbeat_s
        return last is not None and t_s - last > timeout_s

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
        self._before_mode(t_s)
        q, throttle, yaw_rate = self._run_mode(t_s, est)
        throttle = min(max(throttle, 0.0), 1.0)
        tilt = tilt_rad(q)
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
    def _level(self, est: StateEstimate, yaw: float | None = None) -> Quat:
        heading = yaw_from_quat_xyzw(est.q_wb_xyzw) if yaw is None else yaw
        q = quat_from_euler_xyzw(0.0, 0.0, heading)
        return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))

    def _idle(self, est: StateEstimate) -> ModeOutput:
        return self._level(est), 0.0, None

    def _run_mode(self, t_s: float, est: StateEstimate) -> ModeOutput:
        behaviour = self.mode.behaviour
        if behaviour is Behaviour.MANUAL:
            return self._idle(est)  # no RC: throttle stick at zero
        if behaviour is Behaviour.EXTERNAL:
            return self._external(t_s, est)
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

    def _position(self, t_s: float, est: StateEstimate, sp: FlyingSetpoint) -> ModeOutput:
        due = self._pos_last_s is None or t_s - self._pos_last_s >= 1.0 / POSITION_RATE_HZ - 1e-9
        if due or self._pos_target is None:
            self._pos_target = self._flying.update(t_s, sp, est)
            self._pos_last_s = t_s
        target = self._pos_target
        return target.q_wb_xyzw, target.throttle, target.yaw_rate_rad_s

    def _command_setpoint(self, cmd: PositionCommand) -> FlyingSetpoint:
        yaw = self._hold_yaw if cmd.yaw_rad is None else cmd.yaw_rad
        return FlyingSetpoint(
            np.array(cmd.p_world_m),
            np.array(cmd.v_world_m_s),
            np.array(cmd.a_world_m_s2),
            yaw,
            cmd.yaw_rate_rad_s,
        )

    def _takeoff_run(self, t_s: float, est: StateEstimate) -> ModeOutput:
        z_target = self._takeoff_z_m if self._takeoff_z_m is not None else self._hold_p[2]
        if not self._takeoff_ready():
            return self._idle(est)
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
            self._on_takeoff_done(t_s)
            self._notify(6, "Takeoff complete")
        return self._position(t_s, est, sp)

    def _land_run(self, t_s: float, est: StateEstimate) -> ModeOutput:
        if self.landed:
            self._idle_landed()
            return self._idle(est)
        speed = self._land_speed_m_s()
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

    # --- land detector --------------------------------------------------------------------
    def _update_land_detector(
        self, t_s: float, est: StateEstimate, throttle: float, tilt: float
    ) -> None:
        v = est.v_world_m_s
        w = est.w_body_rad_s
        behaviour = self.mode.behaviour
        climb_rate_control = behaviour in (Behaviour.HOLD, Behaviour.LAND, Behaviour.TAKEOFF) or (
            behaviour is Behaviour.EXTERNAL and self.position_cmd is not None
        )
        inp = LandInputs(
            t_s,
            self.armed,
            throttle,
            (float(v[0]), float(v[1]), float(v[2])),
            (float(w[0]), float(w[1]), float(w[2])),
            self._accel_world(est),
            climb_rate_control=climb_rate_control,
            descent_commanded=behaviour is Behaviour.LAND,
            tilt_target_rad=tilt,
        )
        self._detect_landing(inp)

    def _accel_world(self, est: StateEstimate) -> tuple[float, float, float]:
        imu = self.vehicle.imu()
        if imu is None:
            return (0.0, 0.0, 0.0)
        a = quat_rotate_xyzw(est.q_wb_xyzw, imu.accel_body_m_s2)
        return (float(a[0]), float(a[1]), float(a[2]) - GRAVITY_M_S2)


def tilt_rad(q: Quat) -> float:
    """Angle between body up and world up of an attitude (FLU in ENU)."""
    roll, pitch, _ = euler_from_quat_xyzw(q)
    return math.acos(max(-1.0, min(1.0, math.cos(roll) * math.cos(pitch))))
