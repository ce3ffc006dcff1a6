"""A flight over the link: engage, pass set-points through the supervisor, land, disarm.

One time base per log: the mission runner's scheduler stamps its records (``target.t_s``), and
the session stamps its own (supervisor events, and the estimate and battery while it lands after
the mission) on the same base: the autopilot's time plus the last seen difference between the
two. The autopilot's own time stays in each event's text (``[autopilot 75.852 s]``).

:class:`FlightSession` is itself a :class:`~rollocli.vehicle.Vehicle`: hand it to the autonomy's
``ControlLoop`` instead of the bare :class:`~rollocli.link.link.Link` and every set-point
goes through the :class:`~rollocli.link.supervisor.Supervisor`, which may replace it with a hold,
drop it (link lost, pilot in control) or turn the flight into a landing.
"""

from __future__ import annotations

import contextlib
import dataclasses
import signal
import threading
import time
from collections.abc import Callable, Iterator
from types import FrameType
from typing import TYPE_CHECKING, Any

from rollocli.errors import LinkError
from rollocli.geometry.frames import MissionFrame, quat_from_euler_xyzw, yaw_from_quat_xyzw
from rollocli.link.errors import CommandRefusedError, PreflightRefusedError
from rollocli.link.protocol import Autopilot, FlightMode
from rollocli.link.px4_targets import px4_target
from rollocli.link.safety import ParamGuard, Stance
from rollocli.link.status import LinkStatus
from rollocli.link.supervisor import Action, Decision, Phase, Supervisor
from rollocli.link.telemetry import ForwardedReadings
from rollocli.mavlink.vocabulary import LandedState
from rollocli.vehicle import AttitudeTarget, ControlProfile, StateEstimate

if TYPE_CHECKING:
    from rollocli.link.link import Link
    from rollocli.link.preflight import PreflightReport
    from rollocli.recording import Recorder

__all__ = ["PRESTREAM_S", "FlightSession"]

#: Set-points streamed before asking PX4 for OFFBOARD: its docs ask for > 2 Hz before the switch
#: and commander accepts the mode only after about a second of them.
PRESTREAM_S = 1.0
_STREAM_HZ = 50.0


class FlightSession(ForwardedReadings):
    """The flight: a link, its supervisor and (optionally) a recorder.

    Args:
        link: the connected link (``dry_run`` taken from it).
        supervisor: the failsafe state machine.
        recorder: phase changes and failsafes go to ``/rollo/events`` (optional).
        sleep: how to wait (tests pass a fake).
        guard: PX4's auto-disarm and offboard-loss parameters per phase (:mod:`rollocli.link.
            safety`); None changes none (ArduPilot, fly-only missions, dry runs).
        notify: told every supervisor phase change and failsafe, as one line (the CLI prints
            it; the core does not).
        frame: where the mission frame sits in the autopilot's local frame: the session's
            readings are in the mission frame and its set-points are turned back into the local
            one (:class:`~rollocli.geometry.frames.MissionFrame`); the supervisor, its geofence
            and holds, and the log all work in the mission frame.
    """

    def __init__(
        self,
        link: Link,
        supervisor: Supervisor,
        recorder: Recorder | None = None,
        sleep: Callable[[float], None] = time.sleep,
        guard: ParamGuard | None = None,
        notify: Callable[[str], None] = lambda _text: None,
        frame: MissionFrame | None = None,
    ) -> None:
        self.link = link
        self.frame = MissionFrame.identity() if frame is None else frame
        self.guard = guard
        self._notify = notify
        self._told = 0
        self._held_takeoff = False
        self._last_rolling: AttitudeTarget | None = None
        self.supervisor = supervisor
        self.recorder = recorder
        self.last_decision: Decision | None = None
        self._sleep = sleep
        self._lock = threading.Lock()
        self._phase_logged: Phase | None = None
        #: The log's time minus the autopilot's (the runner's scheduler lags the wall clock).
        self._log_offset_s = 0.0
        self._last_battery_t_s = -1.0
        #: Set once the runner's first set-point is here (PX4: ends the idle bridge stream).
        self._first_target = threading.Event()
        self._bridge: threading.Thread | None = None

    @property
    def dry_run(self) -> bool:
        """Shadow mode: nothing that moves or arms the vehicle is sent."""
        return bool(self.link.dry_run)

    @property
    def active(self) -> bool:
        """Whether the mission may go on (rollo commands and no failsafe has fired)."""
        return self.supervisor.phase is Phase.ACTIVE

    @property
    def finished(self) -> bool:
        """Whether the flight is over (done, killed, or a disarmed pilot take-over)."""
        return self.supervisor.finished

    # ------------------------------------------------------------------ engaging

    def _idle_target(self) -> AttitudeTarget:
        est = self.link.estimate()
        yaw = 0.0 if est is None else yaw_from_quat_xyzw(est.q_wb_xyzw)
        q = quat_from_euler_xyzw(0.0, 0.0, yaw)
        return AttitudeTarget(
            t_s=self.link.time_s(),
            q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            throttle=0.0,
        )

    def _stream_idle(self) -> None:
        self.link.offboard.send_attitude_target(self._idle_target())

    def _bridge_to_first_target(self) -> None:
        """Stream idle set-points in the background until the runner sends its first one.

        Between arming and the runner's first tick the autonomy is built and plans its first
        path: 0.67 s of the 1 s COM_OF_LOSS_T on an idle host, more than 1 s on a loaded one,
        where PX4 (its clock lockstepped to the simulation's) then left OFFBOARD for LAND 1.4 s
        after arming (ULog ``failsafe_flags.offboard_control_signal_lost``). An idle set-point
        (level, thrust 0) is what :meth:`engage` already streams on the ground.
        """

        def stream() -> None:
            while not self._first_target.is_set() and self.active:
                with self._lock:
                    if self._first_target.is_set() or not self.active:
                        return
                    self._stream_idle()
                self._first_target.wait(1.0 / _STREAM_HZ)

        self._bridge = threading.Thread(target=stream, name="rollo-first-setpoint", daemon=True)
        self._bridge.start()

    def _stream_for(self, duration_s: float) -> None:
        end = time.monotonic() + duration_s
        while time.monotonic() < end:
            self._stream_idle()
            self._sleep(1.0 / _STREAM_HZ)

    def engage(self, report: PreflightReport, *, confirm_timeout_s: float = 3.0) -> None:
        """Enter OFFBOARD/GUIDED and arm, after a passed pre-flight report.

        PX4: stream idle set-points (level, current heading, thrust 0) for :data:`PRESTREAM_S`,
        then OFFBOARD, then arm, streaming throughout. ArduPilot: GUIDED, then arm. Both: wait
        until HEARTBEAT shows the mode and the arming. A dry run arms nothing and goes ACTIVE.

        Raises:
            PreflightRefusedError: the report has a failed check (not in a dry run).
            CommandRefusedError: the autopilot refused the mode or the arming (COMMAND_ACK result).
            LinkError: the autopilot never showed the mode and the arming.
        """
        if not report.ok and not self.dry_run:
            raise PreflightRefusedError([(c.name, c.detail) for c in report.failed])
        if self.dry_run:
            self._event("supervisor", "dry run: no arming, set-points logged only")
            self.supervisor.engaged(self.link.time_s())
            return
        px4 = self.link.autopilot is Autopilot.PX4
        idle = self._stream_idle if px4 else None
        if px4:
            self._stream_for(PRESTREAM_S)
        mode = self.link.autopilot.rollo_mode_name
        result = self.link.commands.set_mode(FlightMode.ROLLO, idle=idle)
        if not result.accepted:
            raise CommandRefusedError(f"{mode} mode", result.result_name)
        self.link.commands.arm(idle=idle)
        deadline = time.monotonic() + confirm_timeout_s
        while time.monotonic() < deadline:
            status = self.link.status()
            if status.armed and status.in_rollo_mode:
                self._event("supervisor", f"armed in {mode}")
                self.supervisor.engaged(self.link.time_s())
                if px4:
                    self._bridge_to_first_target()
                return
            if px4:
                self._stream_idle()
            self._sleep(1.0 / _STREAM_HZ)
        status = self.link.status()
        msg = (
            f"the autopilot accepted {mode} and arming but reports {status.mode_name}, "
            f"{'armed' if status.armed else 'disarmed'}"
        )
        raise LinkError(msg)

    # ------------------------------------------------------------------ the cycle

    def cycle(self, wanted: AttitudeTarget | None) -> Decision:
        """Run the supervisor once on the latest telemetry and carry out its decision."""
        with self._lock:
            link = self.link
            t_s = link.time_s()
            status = link.status()
            wanted = self._gate(t_s, status, wanted)
            decision = self.supervisor.step(t_s, status, self.estimate(), link.battery(), wanted)
            if self.guard is not None and decision.phase not in (
                Phase.IDLE,
                Phase.ACTIVE,
                Phase.LEVELING,
            ):
                self.guard.want(Stance.USER)  # landing, holding, left, pilot: the user's values
            self._execute(t_s, decision)
            self.last_decision = decision
            self._tell()
            return decision

    def _gate(
        self, t_s: float, status: LinkStatus, wanted: AttitudeTarget | None
    ) -> AttitudeTarget | None:
        """Bring PX4's parameters to the target's stance; hold a take-off on the ground until
        COM_OBL_RC_ACT is the user's again (7, Disarm, is a fall in the air; see
        :mod:`rollocli.link.safety`)."""
        guard = self.guard
        if guard is None or wanted is None or self.supervisor.phase is not Phase.ACTIVE:
            return wanted
        if wanted.profile is ControlProfile.ROLLING:
            self._last_rolling = wanted
            self._held_takeoff = False
            guard.want(Stance.GROUND)
            return wanted
        if not guard.want(Stance.TAKEOFF):
            if not self._held_takeoff:
                self._held_takeoff = True
                act = guard.user["COM_OBL_RC_ACT"]
                self._event("supervisor", f"take-off held until COM_OBL_RC_ACT is {act:g}", t_s)
            return self._ground_hold(wanted)
        if self._held_takeoff:
            self._held_takeoff = False
            self._event("supervisor", "take-off released: COM_OBL_RC_ACT confirmed", t_s)
        if status.landed_state is LandedState.IN_AIR:
            guard.want(Stance.AIR)
        return wanted

    def _ground_hold(self, wanted: AttitudeTarget) -> AttitudeTarget:
        """Level, the wanted heading, the last rolling throttle (or none): stays on the wheels."""
        yaw = yaw_from_quat_xyzw(wanted.q_wb_xyzw)
        q = quat_from_euler_xyzw(0.0, 0.0, yaw)
        last = self._last_rolling
        return AttitudeTarget(
            t_s=wanted.t_s,
            q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            throttle=0.0 if last is None else min(last.throttle, wanted.throttle),
            profile=ControlProfile.ROLLING,
        )

    def _tell(self) -> None:
        history = self.supervisor.history
        if self.supervisor.phase is Phase.IDLE or history[:1] == [] or history[0][2] != "engaged":
            self._told = len(history)  # never engaged (refused, declined): nothing to tell
            return
        for t_s, phase, text in history[self._told :]:
            self._notify(f"{t_s:9.2f} s  {phase.value}: {text}")
        self._told = len(history)

    def _execute(self, t_s: float, d: Decision) -> None:
        link = self.link
        if d.failsafe is not None:
            detail = f" ({d.text})" if d.text and d.text != d.failsafe.value else ""
            self._event("failsafe", f"{d.failsafe.value}: {d.phase.value}{detail}", t_s)
        if d.phase is not self._phase_logged:
            self._event("supervisor", f"phase {d.phase.value}", t_s)
            self._phase_logged = d.phase
        frame = self.frame
        if d.action is Action.SEND_ATTITUDE and d.attitude is not None:
            q = frame.quat_to_local(d.attitude.q_wb_xyzw)
            local = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
            target = dataclasses.replace(d.attitude, q_wb_xyzw=local)
            now = link.estimate() if link.autopilot is Autopilot.PX4 else None
            if now is not None:  # what the target means to PX4 (link/px4_targets.py)
                target = px4_target(target, now.q_wb_xyzw)
            link.offboard.send_attitude_target(target)
        elif d.action is Action.SEND_POSITION_HOLD and d.hold_p_world_m is not None:
            p = frame.point_to_local(d.hold_p_world_m)
            yaw = frame.yaw_to_local(d.hold_yaw_rad)
            link.offboard.send_position_target(t_s, (float(p[0]), float(p[1]), float(p[2])), yaw)
        elif d.action is Action.SET_LAND_MODE:
            link.commands.send_mode(FlightMode.LAND)
        elif d.action is Action.DISARM:
            link.commands.disarm(wait=False)
        elif d.action is Action.FORCE_DISARM:
            for _ in range(3):  # UDP may drop one; a kill must get through
                link.commands.disarm(force=True, wait=False)

    def log_time_s(self, autopilot_t_s: float | None = None) -> float:
        """The log's time (the runner's time base) of an autopilot time (default: now)."""
        t = self.link.time_s() if autopilot_t_s is None else autopilot_t_s
        return t + self._log_offset_s

    def log_event(self, kind: str, text: str) -> None:
        """Record one event on ``/rollo/events`` at the log's time now (if recording)."""
        self._event(kind, text)

    def _event(self, kind: str, text: str, t_s: float | None = None) -> None:
        if self.recorder is not None and not self.recorder.closed:
            autopilot_t = self.link.time_s() if t_s is None else t_s
            stamped = f"{text} [autopilot {autopilot_t:.3f} s]"
            self.recorder.event(self.log_time_s(autopilot_t), kind, stamped)

    def _record_telemetry(self) -> None:
        """The estimate and the battery while the session lands on its own after the mission,
        so that the log's energy includes the landing (``rollo analyse``)."""
        from rollocli.recording import TOPIC_STATE_ESTIMATE  # noqa: PLC0415

        recorder = self.recorder
        if recorder is None or recorder.closed:
            return
        t_s = self.log_time_s()
        est = self.estimate()
        if est is not None:
            recorder.state(TOPIC_STATE_ESTIMATE, t_s, est)
        battery = self.link.battery()
        if battery is not None and battery.t_s != self._last_battery_t_s:
            self._last_battery_t_s = battery.t_s
            recorder.battery(
                t_s, battery.voltage_v, battery.current_a, battery.power_w, battery.remaining
            )

    def finish(self) -> None:
        """The mission is over: land and disarm (see :meth:`run_until_done`)."""
        self.supervisor.finish()

    def interrupt(self) -> None:
        """Ctrl-C/SIGTERM: the first lands; the second force-disarms on the ground, leaves in
        the air (see :class:`~rollocli.link.supervisor.Supervisor`)."""
        self.supervisor.interrupt()

    def kill(self) -> None:
        """Ctrl-\\ (SIGQUIT): force-disarm, in the air too."""
        self.supervisor.kill()

    def run_until_done(self, timeout_s: float = 120.0, rate_hz: float = _STREAM_HZ) -> Phase:
        """Cycle without set-points until the flight is over (landed and disarmed) or timeout."""
        end = time.monotonic() + timeout_s
        while not self.finished and time.monotonic() < end:
            self.cycle(None)
            self._record_telemetry()
            self._sleep(1.0 / rate_hz)
        self._record_telemetry()  # the last state: on the ground, disarmed
        return self.supervisor.phase

    @contextlib.contextmanager
    def signals(self) -> Iterator[None]:
        """Within: SIGINT/SIGTERM call :meth:`interrupt` and SIGQUIT (Ctrl-\\) :meth:`kill`
        instead of raising (main thread only)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return

        def handler(signum: int, frame: FrameType | None) -> None:
            if signum == signal.SIGQUIT:
                self.kill()
            else:
                self.interrupt()

        previous: dict[signal.Signals, Any] = {}
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGQUIT):
            previous[sig] = signal.signal(sig, handler)
        try:
            yield
        finally:
            for sig, old in previous.items():
                signal.signal(sig, old)

    # ------------------------------------------------------------------ Vehicle
    def _readings(self) -> Link:
        return self.link

    def estimate(self) -> StateEstimate | None:
        """The EKF's estimate in the mission frame (:attr:`frame`)."""
        est = self.link.estimate()
        if est is None:
            return None
        f = self.frame
        return dataclasses.replace(
            est,
            p_world_m=f.point_to_mission(est.p_world_m),
            v_world_m_s=f.vector_to_mission(est.v_world_m_s),
            q_wb_xyzw=f.quat_to_mission(est.q_wb_xyzw),
        )

    def send_attitude_target(self, target: AttitudeTarget) -> None:
        """Hand the controller's target to the supervisor (see :meth:`cycle`).

        The target's time is the runner's: it sets the log's time base for the session's own
        records.
        """
        self._log_offset_s = target.t_s - self.link.time_s()
        self._first_target.set()
        self.cycle(target)
