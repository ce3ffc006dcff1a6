"""The flight supervisor: an explicit state machine between the controller and the autopilot.

Each cycle the autonomy loop hands it the time, the autopilot's :class:`LinkStatus`, the estimate,
the battery and the controller's wanted :class:`AttitudeTarget`; it answers with a
:class:`Decision`: what to send (the wanted target, a position hold, a level hover, or nothing)
and which autopilot command to issue. It imports neither pymavlink nor pybullet.

The autopilot's own offboard/guided-loss failsafe stays the primary one (a set-point sent over a
dead link does nothing); the pre-flight check refuses to arm unless it lands or holds.

::

    IDLE ──engaged──▶ ACTIVE ──finish/Ctrl-C──────────────▶ LANDING ──on ground──▶ DISARMING ─▶ DONE
                        │  ├─(rolling) finish/Ctrl-C/failsafe▶ LEVELING ──level_s──▶ LANDING
                        │  ├─geofence/battery/localization─▶ HOLDING ──hold_s──▶ LANDING
                        │  ├─telemetry silent > 1 s───────▶ LINK_LOST ──link back──▶ LANDING
                        │  ├─disarmed by the autopilot (ACTIVE/HOLDING/LEVELING)─▶ DONE
                        │  └─mode changed by the pilot────▶ PILOT (hands off, for good)
                        LANDING/DISARMING ──Ctrl-C──▶ LEFT (rollo stops; LAND goes on)
                        any ──second Ctrl-C on the ground, or Ctrl-\\ (SIGQUIT) anywhere──▶ KILLED

Leveling: after rolling, the last attitude target leans (the rolling law pitches the body up to
−25°); ArduCopter's LAND keeps that lean and its land detector refuses "landed" above 15° of
requested lean (``ArduCopter/land_detector.cpp``), so rollo first sends a level attitude at the
rolling throttle for ``level_s``.

Kill: a force disarm stops the motors, which in the air is a fall. A second Ctrl-C kills only on
the ground (the autopilot reports ON_GROUND, the vehicle is disarmed, or the last set-point was a
rolling one: the wheels are down). In the air it is never a kill, however long after the first:
an operator pressing Ctrl-C again because the landing seems slow is not asking to drop the
vehicle (two Ctrl-C 0.16 s apart dropped one from 0.6 m; a 1 s gap is no better evidence). It
makes rollo leave instead (LEFT: the autopilot's LAND goes on, rollo's parameters restored). The
deliberate kill in the air is another key: Ctrl-\\ (SIGQUIT), :meth:`Supervisor.kill`.

Disarmed by the autopilot: ArduCopter's crash check (``Crash: Disarming: AngErr=52>30``), a PX4
failsafe whose action is Disarm, a kill switch or another ground station can disarm the vehicle
while rollo flies it; the mode often stays OFFBOARD/GUIDED, so nothing else changes. Seen on
ArduCopter SITL: rollo streamed set-points to the disarmed vehicle for 180 s, to its time limit.
While rollo's own phases expect the motors on (ACTIVE: rolling, taking off, flying; HOLDING;
LEVELING), ``disarm_heartbeats`` (2) consecutive disarmed HEARTBEATs end the flight at once:
DONE, nothing more sent (no LAND, no disarm: there is nothing to land), the autopilot's latest
STATUSTEXT in the text. Two, not one: a single stale or reordered HEARTBEAT must not drop a
flight; at the autopilots' 1 Hz the second comes about a second after the first. The disarms
rollo expects are not this: DISARMING is its own command; in LANDING the autopilot's LAND
disarming on touchdown is the normal end, and after the fact a crash there is not told apart
(both autopilots report ON_GROUND once disarmed).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from rollocli.geometry.frames import (
    euler_from_quat_xyzw,
    quat_from_euler_xyzw,
    yaw_from_quat_xyzw,
)
from rollocli.link.status import LinkStatus
from rollocli.mavlink.vocabulary import LandedState
from rollocli.vehicle import AttitudeTarget, BatteryReading, ControlProfile, StateEstimate

__all__ = ["Action", "Decision", "Failsafe", "Phase", "Supervisor", "SupervisorConfig"]


class Phase(enum.Enum):
    """Where the flight is."""

    IDLE = "idle"  # connected, rollo not commanding
    ACTIVE = "active"  # the controller's set-points pass through
    HOLDING = "holding"  # failsafe: hold, then land
    LEVELING = "leveling"  # after rolling: level attitude at rolling thrust before LAND
    LANDING = "landing"  # autopilot LAND mode, waiting for the ground
    DISARMING = "disarming"  # on the ground, disarming
    LINK_LOST = "link_lost"  # telemetry silent: nothing is sent
    PILOT = "pilot"  # a pilot changed the mode: rollo is hands off for good
    KILLED = "killed"  # force-disarmed on the operator's second Ctrl-C
    LEFT = "left"  # Ctrl-C while landing: rollo stops waiting, the autopilot's LAND goes on
    DONE = "done"  # landed and disarmed


class Failsafe(enum.Enum):
    """Why the supervisor left ACTIVE."""

    MISSION_END = "mission end"
    INTERRUPT = "interrupted (Ctrl-C/SIGTERM)"
    KILL = "killed (second Ctrl-C on the ground, or Ctrl-\\)"
    TELEMETRY_LOST = "telemetry lost"
    PILOT_TAKEOVER = "pilot took over"
    GEOFENCE = "geofence breach"
    BATTERY_LOW = "battery below reserve"
    LOCALIZATION_LOST = "localization lost while flying"
    AUTOPILOT_DISARMED = "disarmed by the autopilot in flight"


class Action(enum.Enum):
    """What the session must do this cycle."""

    NONE = "none"  # send nothing
    SEND_ATTITUDE = "send_attitude"  # send Decision.attitude (SET_ATTITUDE_TARGET)
    SEND_POSITION_HOLD = (
        "send_position_hold"  # send Decision.hold_* (SET_POSITION_TARGET_LOCAL_NED)
    )
    SET_LAND_MODE = "set_land_mode"  # command the autopilot's LAND mode
    DISARM = "disarm"
    FORCE_DISARM = "force_disarm"


@dataclass(frozen=True)
class SupervisorConfig:
    """Thresholds of the failsafes.

    Attributes:
        telemetry_timeout_s: silence that counts as a lost link (issue: 1 s).
        hold_s: how long a hold lasts before the landing.
        bounds_m: geofence ``((xmin, ymin, zmin), (xmax, ymax, zmax))`` in the world (ENU), or
            None; usually the mission's world bounds.
        geofence_margin_m: how far outside the bounds still counts as inside.
        reserve_soc: land below this battery state of charge (profile.battery.reserve_soc).
        battery_grace_s: the battery must stay below the reserve this long (load sags).
        localization_grace_s: the estimate must stay invalid this long while flying.
        hover_throttle: throttle of the level hover used when a hold has no position.
        command_retry_s: how often an unconfirmed LAND/disarm command is repeated.
        level_s: how long a level attitude is held after rolling before LAND.
        dry_run: shadow mode: the autopilot's mode and arming are not rollo's, so they are not
            watched.
        disarm_heartbeats: consecutive disarmed HEARTBEATs that prove a disarm by the autopilot
            in an armed phase (see the module).
    """

    telemetry_timeout_s: float = 1.0
    hold_s: float = 2.0
    bounds_m: tuple[tuple[float, float, float], tuple[float, float, float]] | None = None
    geofence_margin_m: float = 0.5
    reserve_soc: float = 0.0
    battery_grace_s: float = 2.0
    localization_grace_s: float = 0.3
    hover_throttle: float = 0.5
    command_retry_s: float = 1.0
    dry_run: bool = False
    level_s: float = 0.5
    disarm_heartbeats: int = 2


@dataclass(frozen=True)
class Decision:
    """The supervisor's answer for one cycle.

    Attributes:
        phase: the phase after this cycle.
        action: what to do.
        attitude: the target to send with SEND_ATTITUDE.
        hold_p_world_m, hold_yaw_rad: the hold with SEND_POSITION_HOLD (ENU).
        failsafe: the failsafe raised this cycle (None if none).
        text: one line for the log.
    """

    phase: Phase
    action: Action
    attitude: AttitudeTarget | None = None
    hold_p_world_m: tuple[float, float, float] | None = None
    hold_yaw_rad: float = 0.0
    failsafe: Failsafe | None = None
    text: str = ""


@dataclass
class _Since:
    """When a condition became continuously true (None while false)."""

    t_s: float | None = None

    def update(self, t_s: float, condition: bool) -> float:
        """Return how long the condition has held (0 when false)."""
        if not condition:
            self.t_s = None
            return 0.0
        if self.t_s is None:
            self.t_s = t_s
        return t_s - self.t_s


@dataclass
class _State:
    phase: Phase = Phase.IDLE
    reason: Failsafe | None = None
    phase_since_s: float = 0.0
    last_command_s: float = -math.inf
    seen_land_mode: bool = False
    hold_p_m: tuple[float, float, float] | None = None
    hold_yaw_rad: float = 0.0
    hold_level: AttitudeTarget | None = None
    battery_low: _Since = field(default_factory=_Since)
    localization_lost: _Since = field(default_factory=_Since)
    interrupts: int = 0
    last_rolling: AttitudeTarget | None = None
    level: AttitudeTarget | None = None
    land_reason: Failsafe | None = None
    autopilot_disarm: str | None = None
    history: list[tuple[float, Phase, str]] = field(default_factory=list)


class Supervisor:
    """The failsafe state machine. Pure: no I/O, driven by :meth:`step`.

    Args:
        config: thresholds (see :class:`SupervisorConfig`).
    """

    def __init__(self, config: SupervisorConfig | None = None) -> None:
        self.config = config or SupervisorConfig()
        self._s = _State()
        self._pending: Failsafe | None = None
        self._kill_now = False  # Ctrl-\\: the deliberate kill, whatever the phase

    @property
    def phase(self) -> Phase:
        """The current phase."""
        return self._s.phase

    @property
    def reason(self) -> Failsafe | None:
        """Why ACTIVE was left (None while it was not)."""
        return self._s.reason

    @property
    def autopilot_disarm(self) -> str | None:
        """The line on the autopilot's unexpected disarm, if it ended the flight (else None)."""
        return self._s.autopilot_disarm

    @property
    def history(self) -> list[tuple[float, Phase, str]]:
        """Every phase change: (time, new phase, why)."""
        return list(self._s.history)

    @property
    def finished(self) -> bool:
        """Whether the flight is over for rollo (DONE, KILLED, or the pilot has it and disarmed)."""
        return self._s.phase in (Phase.DONE, Phase.KILLED, Phase.LEFT)

    # ------------------------------------------------------------------ operator inputs

    def engaged(self, t_s: float) -> None:
        """The autopilot is in OFFBOARD/GUIDED and armed (or the dry run starts): go ACTIVE."""
        if self._s.phase is Phase.IDLE:
            self._go(t_s, Phase.ACTIVE, "engaged")

    def finish(self) -> None:
        """The mission is over: land (and disarm) at the next step.

        During a failsafe's hold the hold runs its course first (``hold_s``, then LAND): the
        mission loop ends *because* the phase left ACTIVE, and must not cut the hold short.
        """
        if self._pending is None:
            self._pending = Failsafe.MISSION_END

    def interrupt(self) -> None:
        """Ctrl-C/SIGTERM: the first lands (or, while landing, stops rollo's wait); a second one
        kills (force disarm) on the ground only; in the air rollo leaves (see the module)."""
        self._s.interrupts += 1
        self._pending = Failsafe.KILL if self._s.interrupts >= 2 else Failsafe.INTERRUPT

    def kill(self) -> None:
        """Ctrl-\\ (SIGQUIT): force-disarm now, in the air too (the deliberate kill)."""
        self._kill_now = True

    # ------------------------------------------------------------------ the cycle

    def step(
        self,
        t_s: float,
        status: LinkStatus,
        estimate: StateEstimate | None,
        battery: BatteryReading | None,
        wanted: AttitudeTarget | None,
    ) -> Decision:
        """Advance one cycle and decide what to send.

        Args:
            t_s: the vehicle's time (Link.time_s()).
            status: the autopilot's mode, arming, landed state and message ages.
            estimate: the latest estimate (None if none).
            battery: the latest battery reading (None if none).
            wanted: the controller's target this cycle (None if it has none).
        """
        s = self._s
        pending, self._pending = self._pending, None
        kill_now, self._kill_now = self._kill_now, False
        if kill_now or (pending is Failsafe.KILL and self._on_ground(status)):
            if s.phase is not Phase.KILLED:
                self._go(t_s, Phase.KILLED, Failsafe.KILL.value, Failsafe.KILL)
            return Decision(
                Phase.KILLED, Action.FORCE_DISARM, failsafe=Failsafe.KILL, text=Failsafe.KILL.value
            )
        if pending is Failsafe.KILL:
            # In the air a second Ctrl-C is no kill: rollo leaves, the autopilot lands.
            s.history.append(
                (t_s, s.phase, "second Ctrl-C in the air: not killing (Ctrl-\\ kills); leaving")
            )
            pending = Failsafe.INTERRUPT
            if s.phase in (Phase.ACTIVE, Phase.HOLDING, Phase.LEVELING):
                self._land_now(t_s, Failsafe.INTERRUPT)
            if s.phase in (Phase.LANDING, Phase.DISARMING):
                self._go(t_s, Phase.LEFT, "left in the air: the autopilot's LAND goes on")
                return Decision(Phase.LEFT, Action.SET_LAND_MODE, text="left landing")
        if s.phase in (Phase.DONE, Phase.KILLED, Phase.LEFT):
            return Decision(s.phase, Action.NONE)
        if pending is Failsafe.INTERRUPT and s.phase in (Phase.LANDING, Phase.DISARMING):
            self._go(t_s, Phase.LEFT, "interrupted while landing: the autopilot's LAND goes on")
            return Decision(Phase.LEFT, Action.NONE, text="left landing")
        if s.phase is Phase.PILOT:
            if not status.armed and not self.config.dry_run:
                self._go(t_s, Phase.DONE, "disarmed by the pilot")
            return Decision(self._s.phase, Action.NONE)

        silent = status.telemetry_age_s > self.config.telemetry_timeout_s
        if s.phase in (Phase.ACTIVE, Phase.HOLDING) and silent:
            return self._raise(t_s, Phase.LINK_LOST, Failsafe.TELEMETRY_LOST, Action.NONE)
        if s.phase is Phase.LINK_LOST:
            if silent:
                return Decision(Phase.LINK_LOST, Action.NONE)
            self._go(t_s, Phase.LANDING, "telemetry back: landing, never resuming")

        if self._disarmed_by_autopilot(status):
            return self._end_disarmed(t_s, status)

        if pending is Failsafe.MISSION_END and s.phase is Phase.HOLDING:
            pending = None  # the mission ended because of the hold: the hold lands by itself
        if pending is not None and s.phase is Phase.LEVELING:
            return self._land_now(t_s, s.land_reason)  # a Ctrl-C skips the leveling
        if pending is not None and s.phase in (Phase.ACTIVE, Phase.HOLDING, Phase.IDLE):
            if s.phase is Phase.IDLE:
                self._go(t_s, Phase.DONE, pending.value, pending)
                return Decision(Phase.DONE, Action.NONE, failsafe=pending, text=pending.value)
            return self._land(t_s, pending)

        if s.phase is Phase.ACTIVE:
            return self._active(t_s, status, estimate, battery, wanted)
        if s.phase is Phase.HOLDING:
            if not self.config.dry_run and not status.in_rollo_mode:
                return self._raise(t_s, Phase.PILOT, Failsafe.PILOT_TAKEOVER, Action.NONE)
            if t_s - s.phase_since_s >= self.config.hold_s:
                return self._land(t_s, s.reason)
            return self._hold_decision()
        if s.phase is Phase.LEVELING:
            if t_s - s.phase_since_s >= self.config.level_s:
                return self._land_now(t_s, s.land_reason)
            return Decision(Phase.LEVELING, Action.SEND_ATTITUDE, attitude=s.level)
        if s.phase is Phase.LANDING:
            return self._landing(t_s, status)
        if s.phase is Phase.DISARMING:
            if not status.armed or self.config.dry_run:
                self._go(t_s, Phase.DONE, "disarmed")
                return Decision(Phase.DONE, Action.NONE, text="disarmed")
            return self._retry(t_s, Phase.DISARMING, Action.DISARM)
        return Decision(s.phase, Action.NONE)

    # ------------------------------------------------------------------ phases

    def _disarmed_by_autopilot(self, status: LinkStatus) -> bool:
        """An armed phase of rollo's, and the autopilot's HEARTBEATs say disarmed (see the
        module: two in a row)."""
        armed_phase = self._s.phase in (Phase.ACTIVE, Phase.HOLDING, Phase.LEVELING)
        proof = status.disarmed_heartbeats >= self.config.disarm_heartbeats
        return armed_phase and proof and not status.armed and not self.config.dry_run

    def _end_disarmed(self, t_s: float, status: LinkStatus) -> Decision:
        s = self._s
        if s.phase is Phase.ACTIVE:
            where = "rolling" if s.last_rolling is not None else "flying"
        else:
            where = {Phase.HOLDING: "holding", Phase.LEVELING: "leveling to land"}[s.phase]
        said = "no message from the autopilot"
        if status.last_text:
            said = f"its last message ({status.last_text_age_s:.1f} s before): {status.last_text!r}"
        why = Failsafe.AUTOPILOT_DISARMED
        text = (
            f"{why.value} while {where} ({status.disarmed_heartbeats} disarmed heartbeats, "
            f"{status.mode_name}); {said}; rollo stopped sending set-points"
        )
        s.autopilot_disarm = text
        self._go(t_s, Phase.DONE, text, why)
        return Decision(Phase.DONE, Action.NONE, failsafe=why, text=text)

    def _on_ground(self, status: LinkStatus) -> bool:
        """Whether a force disarm is safe: on the ground, disarmed, or the wheels down (the last
        set-point rolled: the autopilot may think a rolling vehicle flies)."""
        rolled = self._s.last_rolling is not None
        return status.landed_state is LandedState.ON_GROUND or not status.armed or rolled

    def _active(
        self,
        t_s: float,
        status: LinkStatus,
        estimate: StateEstimate | None,
        battery: BatteryReading | None,
        wanted: AttitudeTarget | None,
    ) -> Decision:
        cfg = self.config
        s = self._s
        if not cfg.dry_run and not status.in_rollo_mode:
            return self._raise(t_s, Phase.PILOT, Failsafe.PILOT_TAKEOVER, Action.NONE)
        rolling = wanted is not None and wanted.profile is ControlProfile.ROLLING
        if wanted is not None:
            s.last_rolling = wanted if rolling else None
        valid = estimate is not None and estimate.valid
        # A position gone stale because all telemetry stopped is the lost link's business, not
        # localization's: count only while the rest of the telemetry is fresh.
        fresh = status.telemetry_age_s < 0.5 * cfg.telemetry_timeout_s
        lost_for = s.localization_lost.update(t_s, not valid and not rolling and fresh)
        if lost_for > cfg.localization_grace_s:
            return self._hold(t_s, Failsafe.LOCALIZATION_LOST, estimate, rolling)
        if valid and cfg.bounds_m is not None and estimate is not None:
            lo = np.asarray(cfg.bounds_m[0]) - cfg.geofence_margin_m
            hi = np.asarray(cfg.bounds_m[1]) + cfg.geofence_margin_m
            if np.any(estimate.p_world_m < lo) or np.any(estimate.p_world_m > hi):
                return self._hold(t_s, Failsafe.GEOFENCE, estimate, rolling)
        low = battery is not None and battery.remaining is not None
        low = low and battery is not None and (battery.remaining or 0.0) < cfg.reserve_soc
        if s.battery_low.update(t_s, low) > cfg.battery_grace_s:
            return self._hold(t_s, Failsafe.BATTERY_LOW, estimate, rolling)
        if wanted is None:
            return Decision(Phase.ACTIVE, Action.NONE)
        return Decision(Phase.ACTIVE, Action.SEND_ATTITUDE, attitude=wanted)

    def _hold(
        self, t_s: float, why: Failsafe, estimate: StateEstimate | None, rolling: bool
    ) -> Decision:
        s = self._s
        if rolling:
            # Already on the ground: a hover hold would lift off. Land straight away.
            return self._land(t_s, why)
        s.hold_p_m = None
        s.hold_level = None
        if estimate is not None:
            s.hold_yaw_rad = yaw_from_quat_xyzw(estimate.q_wb_xyzw)
        if estimate is not None and estimate.valid:
            s.hold_p_m = (
                float(estimate.p_world_m[0]),
                float(estimate.p_world_m[1]),
                float(estimate.p_world_m[2]),
            )
        else:
            # No position to hold: level, heading kept, hover throttle, for hold_s only.
            q = quat_from_euler_xyzw(0.0, 0.0, s.hold_yaw_rad)
            s.hold_level = AttitudeTarget(
                t_s=t_s,
                q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
                throttle=self.config.hover_throttle,
            )
        self._go(t_s, Phase.HOLDING, why.value, why)
        return self._hold_decision(failsafe=why)

    def _hold_decision(self, failsafe: Failsafe | None = None) -> Decision:
        s = self._s
        text = failsafe.value if failsafe is not None else ""
        if s.hold_p_m is not None:
            return Decision(
                Phase.HOLDING,
                Action.SEND_POSITION_HOLD,
                hold_p_world_m=s.hold_p_m,
                hold_yaw_rad=s.hold_yaw_rad,
                failsafe=failsafe,
                text=text,
            )
        return Decision(
            Phase.HOLDING, Action.SEND_ATTITUDE, attitude=s.hold_level, failsafe=failsafe, text=text
        )

    def _land(self, t_s: float, why: Failsafe | None) -> Decision:
        """Land; after rolling, level first (see the module)."""
        s = self._s
        rolled = s.last_rolling
        if rolled is not None and not self.config.dry_run and s.phase is Phase.ACTIVE:
            _, _, yaw = euler_from_quat_xyzw(rolled.q_wb_xyzw)
            q = quat_from_euler_xyzw(0.0, 0.0, yaw)
            s.level = AttitudeTarget(
                t_s=t_s,
                q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
                throttle=rolled.throttle,
                profile=ControlProfile.ROLLING,
            )
            s.land_reason = why
            self._go(t_s, Phase.LEVELING, "level before landing", why)
            return Decision(Phase.LEVELING, Action.SEND_ATTITUDE, attitude=s.level, failsafe=why)
        return self._land_now(t_s, why)

    def _land_now(self, t_s: float, why: Failsafe | None) -> Decision:
        reason = why.value if why is not None else "landing"
        self._go(t_s, Phase.LANDING, reason, why)
        self._s.last_command_s = t_s
        return Decision(Phase.LANDING, Action.SET_LAND_MODE, failsafe=why, text=reason)

    def _landing(self, t_s: float, status: LinkStatus) -> Decision:
        s = self._s
        if self.config.dry_run:
            self._go(t_s, Phase.DONE, "dry run over")
            return Decision(Phase.DONE, Action.NONE)
        if status.landed_state is LandedState.ON_GROUND or not status.armed:
            if not status.armed:
                self._go(t_s, Phase.DONE, "landed and disarmed by the autopilot")
                return Decision(Phase.DONE, Action.NONE, text="landed")
            self._go(t_s, Phase.DISARMING, "on the ground")
            s.last_command_s = t_s
            return Decision(Phase.DISARMING, Action.DISARM, text="on the ground: disarming")
        if status.in_land_mode:
            s.seen_land_mode = True
            return Decision(Phase.LANDING, Action.NONE)
        if s.seen_land_mode:
            # It was landing and someone changed the mode: the pilot has it.
            return self._raise(t_s, Phase.PILOT, Failsafe.PILOT_TAKEOVER, Action.NONE)
        return self._retry(t_s, Phase.LANDING, Action.SET_LAND_MODE)

    def _retry(self, t_s: float, phase: Phase, action: Action) -> Decision:
        s = self._s
        if t_s - s.last_command_s >= self.config.command_retry_s:
            s.last_command_s = t_s
            return Decision(phase, action)
        return Decision(phase, Action.NONE)

    def _raise(self, t_s: float, phase: Phase, why: Failsafe, action: Action) -> Decision:
        self._go(t_s, phase, why.value, why)
        return Decision(phase, action, failsafe=why, text=why.value)

    def _go(self, t_s: float, phase: Phase, text: str, why: Failsafe | None = None) -> None:
        s = self._s
        if why is not None and s.reason is None:
            s.reason = why
        s.phase = phase
        s.phase_since_s = t_s
        if phase is Phase.LANDING:
            s.seen_land_mode = False
        s.history.append((t_s, phase, text))
