"""A whole flight over the link: connect, set parameters, pre-flight, arm, fly, land, disarm.

:func:`fly_mission` is what ``rollo fly`` does, as a library call: the command parses its options
into a :class:`FlightRequest`, passes what only it may do (ask the operator, print the report,
open the MCAP, run the autonomy), and prints the :class:`FlightResult`. The link package stays
below the autonomy: the mission runner is handed in (``run_autonomy``), never imported.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from rollocli.errors import LinkError
from rollocli.geometry.angles import wrap_pi
from rollocli.geometry.frames import MissionFrame, yaw_from_quat_xyzw
from rollocli.link.errors import PreflightRefusedError
from rollocli.link.link import Link
from rollocli.link.pose import PoseForwarder
from rollocli.link.preflight import (
    Check,
    PreflightReport,
    Severity,
    autopilot_hover,
    gather_inputs,
    run_preflight,
)
from rollocli.link.protocol import Autopilot
from rollocli.link.safety import PX4_MANAGED, ParamGuard, Stance
from rollocli.link.session import FlightSession
from rollocli.link.sources import UdpJsonPoseSource
from rollocli.link.supervisor import Failsafe, Phase, Supervisor, SupervisorConfig

if TYPE_CHECKING:
    from rollocli.config import Mission, Profile
    from rollocli.recording import Recorder
    from rollocli.vehicle import StateEstimate

__all__ = [
    "EXIT_CODES",
    "TOPIC_FRAME",
    "FlightRequest",
    "FlightResult",
    "flight_outcome",
    "fly_mission",
]

#: Let the streams asked for at connection arrive before the pre-flight reads them.
STREAMS_SETTLE_S = 0.5

#: Exit code per outcome, ``rollo sim``'s where they mean the same; anything else that ended
#: the flight early (a failsafe, the pilot, a landing that never completed) is 1.
EXIT_CODES: dict[str, int] = {
    "goal_reached": 0,
    "collision": 3,
    "geofence": 3,
    "timeout": 4,
    "no_path": 5,
    "interrupted": 130,
}

_REASONS = {
    Failsafe.INTERRUPT: "interrupted",
    Failsafe.KILL: "interrupted",
    Failsafe.GEOFENCE: "geofence",
    Failsafe.TELEMETRY_LOST: "telemetry_lost",
    Failsafe.PILOT_TAKEOVER: "pilot_took_over",
    Failsafe.BATTERY_LOW: "battery_low",
    Failsafe.LOCALIZATION_LOST: "localization_lost",
    # The autopilot ended the flight (its crash check, a failsafe whose action is Disarm, a
    # kill switch): like the other failsafes exit 1. Not ``collision`` (3): rollo does not know
    # that it hit something; the autopilot's STATUSTEXT, in the warning, says why.
    Failsafe.AUTOPILOT_DISARMED: "autopilot_disarmed",
}


def flight_outcome(autonomy: str, reason: Failsafe | None, phase: Phase) -> str:
    """How the flight ended, in one word.

    A failsafe or the operator outranks the autonomy's own outcome (a mission interrupted on its
    way is ``interrupted``, not ``running``); a mission that ended but did not land and disarm
    is ``not_landed``.

    Args:
        autonomy: the mission runner's outcome (``goal_reached``, ``collision``, ``timeout``,
            ``no_path``, ``running``).
        reason: why the supervisor left ACTIVE (MISSION_END when the mission ended it).
        phase: the supervisor's last phase.
    """
    if reason is not None and reason in _REASONS:
        return _REASONS[reason]
    if phase is Phase.LEFT:
        return "interrupted"
    if phase not in (Phase.DONE, Phase.KILLED):
        return "not_landed"
    return autonomy


@dataclass(frozen=True)
class FlightRequest:
    """What to fly against, validated by the caller.

    Attributes:
        url: the MAVLink URL.
        autopilot: the flight stack expected (``auto``: from the HEARTBEAT).
        timeout_s: seconds to wait for the autopilot's heartbeat.
        signing_key: MAVLink 2 signing key (32 bytes), or None.
        dry_run: shadow mode: no arming, no set-points.
        params: ``(NAME, value)`` set before the pre-flight (not in a dry run).
        pose_address: ``(host, port)`` of the external pose's UDP datagrams, or None.
        pose_as_odometry: forward the pose as ODOMETRY instead of VISION_POSITION_ESTIMATE.
        start: ``here``: the mission frame is anchored at the vehicle's pose (position and
            heading) when the pre-flight runs; ``as-is``: the autopilot's local frame is the
            mission's (:class:`~rollocli.geometry.frames.MissionFrame`).
    """

    url: str
    autopilot: Literal["auto", "px4", "ardupilot"] = "auto"
    timeout_s: float = 10.0
    signing_key: bytes | None = None
    dry_run: bool = False
    params: tuple[tuple[str, float], ...] = ()
    pose_address: tuple[str, int] | None = None
    pose_as_odometry: bool = False
    start: Literal["here", "as-is"] = "here"


@dataclass(frozen=True)
class FlightResult:
    """How a flight ended.

    Attributes:
        report: the pre-flight report.
        mission: the mission's name.
        autonomy: what the mission runner returned (its outcome, as text).
        outcome: how the flight ended (:func:`flight_outcome`); :attr:`exit_code` follows it.
        phase, reason: the supervisor's last phase and its reason (None: none).
        history: ``(t_s, phase, text)`` of every supervisor phase change.
        dry_run: it was a dry run.
        shadow_records: set-points and commands a dry run recorded.
        log: the MCAP's path.
        warning: what the operator must know when rollo stopped before the vehicle was
            disarmed ("" otherwise).
        frame: where the mission frame sat in the autopilot's local frame.
    """

    report: PreflightReport
    mission: str
    autonomy: str
    outcome: str
    phase: str
    reason: str | None
    history: tuple[tuple[float, str, str], ...] = field(default=())
    dry_run: bool = False
    shadow_records: int = 0
    log: str = ""
    warning: str = ""
    frame: MissionFrame = field(default_factory=MissionFrame.identity)

    @property
    def landed_and_done(self) -> bool:
        """Whether the supervisor ended in ``done`` (landed and disarmed, or a dry run over)."""
        return self.phase == "done"

    @property
    def exit_code(self) -> int:
        """``rollo fly``'s exit code (:data:`EXIT_CODES`; 1 for any other outcome)."""
        if self.outcome == "goal_reached" and not self.landed_and_done:
            return 1
        return EXIT_CODES.get(self.outcome, 1)

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` document of ``rollo fly``."""
        return {
            "preflight": self.report.to_dict(),
            "mission": self.mission,
            "autonomy": self.autonomy,
            "outcome": self.outcome,
            "exit_code": self.exit_code,
            "phase": self.phase,
            "reason": self.reason,
            "history": [[round(t, 3), p, text] for t, p, text in self.history],
            "dry_run": self.dry_run,
            "shadow_records": self.shadow_records,
            "log": self.log,
            "warning": self.warning or None,
            "frame": self.frame.to_dict(),
        }


def fly_mission(
    request: FlightRequest,
    mission: Mission,
    profile: Profile,
    *,
    open_recorder: Callable[[], Recorder],
    run_autonomy: Callable[[FlightSession, Recorder, Supervisor, Profile], str],
    runner_name: str = "rollocli.autonomy.run_mission",
    on_report: Callable[[PreflightReport], None] = lambda _r: None,
    confirm: Callable[[str], None] = lambda _mode: None,
    notify: Callable[[str], None] = lambda _text: None,
) -> FlightResult:
    """Fly ``mission`` on the autopilot at ``request.url``.

    Args:
        request: where and how.
        mission, profile: what and with which vehicle.
        open_recorder: makes the flight's MCAP (after the pre-flight passed and the operator
            agreed: a refused flight leaves no log).
        run_autonomy: runs the mission on the session with the flight's profile (the given one
            with the autopilot's measured hover throttle, :func:`rollocli.control.takeoff.
            profile_with_hover`); returns its outcome's value (``goal_reached``, ``collision``,
            ``timeout``, ``no_path``, ``running``).
        runner_name: names the runner in :attr:`FlightResult.autonomy`.
        on_report: shown the pre-flight report before anything is armed.
        confirm: asked before arming (``confirm(mode name)``; raise to decline); not in a dry run.
        notify: told each supervisor phase change as it happens (one line).

    Raises:
        PreflightRefusedError: a check failed (not in a dry run).
        LinkError: the autopilot did not take a parameter, or the link failed.
    """
    from rollocli.config import Mobility  # noqa: PLC0415  (config imports nothing of link)
    from rollocli.control.takeoff import profile_with_hover  # noqa: PLC0415

    link = Link.connect(
        request.url,
        autopilot=request.autopilot,
        timeout_s=request.timeout_s,
        signing_key=request.signing_key,
        dry_run=request.dry_run,
    )
    forwarder = None
    guard: ParamGuard | None = None
    try:
        if request.pose_address is not None:
            host, port = request.pose_address
            source = UdpJsonPoseSource(host, port, link.time_s)
            forwarder = PoseForwarder(link.pose, source, request.pose_as_odometry)
        if not request.dry_run:
            for name, value in request.params:
                result = link.params.set(name, value)
                if not result.ok:
                    msg = f"the autopilot did not take {name}={value:g} ({result.status.value})"
                    raise LinkError(msg)
        time.sleep(STREAMS_SETTLE_S)
        start = mission.start_p_world_m
        inputs = gather_inputs(link)
        frame = _mission_frame(request.start, inputs.estimate, mission, profile)
        rolling = mission.mobility is not Mobility.FLY_ONLY
        hover = autopilot_hover(inputs.params, link.autopilot)
        flight_profile = profile if hover is None else profile_with_hover(profile, hover)
        report = run_preflight(
            dataclasses.replace(inputs, estimate=_to_mission(frame, inputs.estimate)),
            profile,
            start_xy_m=(start[0], start[1]),
            start_tolerance_m=max(0.5, mission.tolerance_m),
            bounds_m=mission.bounds_m,
            rolling=rolling,
            external_pose=forwarder is not None,
        )
        extra = [_frame_check(frame, inputs.estimate, request.start)]
        extra += _pose_clearance(frame, inputs.estimate, mission, profile)
        report = PreflightReport(report.url, report.autopilot, (*report.checks, *extra))
        if hover is not None:
            scale = flight_profile.rotors.max_thrust_total_n / profile.rotors.max_thrust_total_n
            line = Check(
                "flight hover",
                Severity.INFO,
                f"flying with the autopilot's hover throttle {hover:.3f} (the profile's "
                f"{profile.hover_throttle:.3f}): thrust per throttle x{scale:.3f}",
            )
            report = PreflightReport(report.url, report.autopilot, (*report.checks, line))
        on_report(report)
        if not report.ok and not request.dry_run:
            raise PreflightRefusedError([(c.name, c.detail) for c in report.failed])
        if not request.dry_run:
            confirm(link.autopilot.rollo_mode_name)
            _still_where_anchored(frame, inputs.estimate, link.estimate())
        guard = _param_guard(link, inputs.params, rolling=rolling, dry_run=request.dry_run)
        if guard is not None and not guard.apply(Stance.GROUND):
            values = ", ".join(f"{n}={v:g}" for n, v in guard.user.items())
            msg = f"the autopilot did not take rollo's on-the-ground parameters (yours: {values})"
            raise LinkError(msg)
        recorder = open_recorder()
        recorder.json(TOPIC_FRAME, FRAME_SCHEMA_NAME, 0.0, frame.to_dict(), FRAME_SCHEMA)
        supervisor = Supervisor(
            SupervisorConfig(
                bounds_m=mission.bounds_m,
                reserve_soc=profile.battery.reserve_soc,
                hover_throttle=flight_profile.hover_throttle,
                dry_run=request.dry_run,
            )
        )
        session = FlightSession(link, supervisor, recorder, guard=guard, notify=notify, frame=frame)
        unrestored: list[str] = []
        user_values = {} if guard is None else dict(guard.user)
        how = "running"
        waited = False
        try:
            with session.signals():
                session.engage(report)
                how = run_autonomy(session, recorder, supervisor, flight_profile)
                if not session.finished:
                    session.finish()
                    waited = True
                    session.run_until_done()
        finally:
            if not session.finished and not request.dry_run and not waited:
                session.finish()
                with session.signals():
                    session.run_until_done()
            if guard is not None:
                unrestored = _restore(guard)
                done = "not restored: " + ", ".join(unrestored) if unrestored else "restored"
                session.log_event("supervisor", f"parameters {', '.join(PX4_MANAGED)} {done}")
                guard = None
            recorder.close()
        warning = ""
        if not request.dry_run and supervisor.phase not in (Phase.DONE, Phase.KILLED):
            status = link.status()
            if status.armed:
                warning = (
                    f"rollo stopped with the vehicle still armed in {status.mode_name} "
                    f"({supervisor.phase.value}): the autopilot has it now; watch it land"
                )
        if supervisor.autopilot_disarm is not None:
            # The one line an operator must see (the CLI prints it on stderr).
            detail = supervisor.autopilot_disarm.removeprefix(Failsafe.AUTOPILOT_DISARMED.value)
            warning = "the autopilot disarmed the vehicle" + detail
        if unrestored:
            left = " ".join(f"--param {n}={user_values[n]:g}" for n in unrestored)
            warning = (warning + "; " if warning else "") + (
                f"the autopilot did not confirm your {', '.join(unrestored)} back: set them "
                f"({left})"
            )
        return FlightResult(
            report=report,
            mission=mission.name,
            autonomy=f"{runner_name}: {how}",
            outcome=flight_outcome(how, supervisor.reason, supervisor.phase),
            phase=supervisor.phase.value,
            reason=None if supervisor.reason is None else supervisor.reason.value,
            history=tuple((t, p.value, text) for t, p, text in supervisor.history),
            dry_run=request.dry_run,
            shadow_records=len(link.dry),
            log=str(recorder.path),
            warning=warning,
            frame=frame,
        )
    finally:
        if guard is not None:
            _restore(guard)  # an exit before the flight began (declined, failed to engage)
        if forwarder is not None:
            forwarder.stop()
        link.close()


#: The log's record of the mission frame (one message at t 0): ``MissionFrame.to_dict()``.
TOPIC_FRAME = "/rollo/frame"
FRAME_SCHEMA_NAME = "rollo.MissionFrame.v1"
FRAME_SCHEMA: dict[str, Any] = {
    "type": "object",
    "title": FRAME_SCHEMA_NAME,
    "description": "p_mission = Rz(yaw_offset) p_local + translation (both ENU); read it back "
    "with rollocli.geometry.frames.MissionFrame.from_dict",
    "properties": {
        "mode": {"type": "string", "enum": ["here", "as-is"]},
        "yaw_offset_deg": {"type": "number"},
        "translation_m": {"type": "array", "items": {"type": "number"}},
    },
}
#: How far the vehicle may move between the pre-flight (which anchors ``here``) and arming.
ANCHOR_DRIFT_M = 0.25
ANCHOR_DRIFT_DEG = 10.0


def _rest_pose(mission: Mission, profile: Profile) -> tuple[tuple[float, float, float], float]:
    """The body's pose standing at the mission's start (as ``rollo sim`` places it)."""
    x, y, z = mission.start_p_world_m
    return (x, y, z + profile.wheels.radius_m), mission.start_yaw_rad


def _mission_frame(
    start: str, estimate: StateEstimate | None, mission: Mission, profile: Profile
) -> MissionFrame:
    """``here``: anchored at the vehicle's pose now (needs a valid estimate); else as-is."""
    if start != "here" or estimate is None or not estimate.valid:
        return MissionFrame.identity() if start != "here" else MissionFrame("here", 0.0, (0, 0, 0))
    p, yaw = _rest_pose(mission, profile)
    return MissionFrame.anchored(estimate.p_world_m, yaw_from_quat_xyzw(estimate.q_wb_xyzw), p, yaw)


def _to_mission(frame: MissionFrame, est: StateEstimate | None) -> StateEstimate | None:
    if est is None:
        return None
    return dataclasses.replace(
        est,
        p_world_m=frame.point_to_mission(est.p_world_m),
        v_world_m_s=frame.vector_to_mission(est.v_world_m_s),
        q_wb_xyzw=frame.quat_to_mission(est.q_wb_xyzw),
    )


def _frame_check(frame: MissionFrame, est: StateEstimate | None, start: str) -> Check:
    """The report's line on the mission frame."""
    if start != "here":
        return Check("frame", Severity.INFO, "as-is: the autopilot's local frame is the mission's")
    if est is None or not est.valid:
        return Check("frame", Severity.FAIL, "here: no valid position to anchor the mission at")
    p = est.p_world_m
    yaw = math.degrees(yaw_from_quat_xyzw(est.q_wb_xyzw))
    t = frame.translation_m
    return Check(
        "frame",
        Severity.OK,
        f"here: the vehicle at local ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m, heading {yaw:.0f} deg "
        f"is the mission's start; mission = local turned {math.degrees(frame.yaw_offset_rad):.1f}"
        f" deg, moved ({t[0]:.2f}, {t[1]:.2f}, {t[2]:.2f}) m",
    )


def _pose_clearance(
    frame: MissionFrame, est: StateEstimate | None, mission: Mission, profile: Profile
) -> list[Check]:
    """The vehicle where it stands, in the mission frame, checked as a start: clear of every
    solid and of the world's edge by the vehicle's half-width + buffer, goals reachable."""
    from rollocli.config.mission import Start  # noqa: PLC0415
    from rollocli.errors import ConfigError  # noqa: PLC0415

    if est is None or not est.valid:
        return []
    p = frame.point_to_mission(est.p_world_m)
    yaw = yaw_from_quat_xyzw(frame.quat_to_mission(est.q_wb_xyzw))
    here = dataclasses.replace(mission, start=Start(float(p[0]), float(p[1]), math.degrees(yaw)))
    try:
        here.check_against(profile)
    except ConfigError as error:
        return [
            Check("start clearance", Severity.FAIL, f"where the vehicle stands: {error.message}")
        ]
    return [Check("start clearance", Severity.OK, "the vehicle stands clear of every solid")]


def _still_where_anchored(
    frame: MissionFrame, then: StateEstimate | None, now: StateEstimate | None
) -> None:
    """Refuse to arm a ``here`` flight whose vehicle moved after the pre-flight anchored it."""
    if frame.mode != "here" or then is None or now is None or not now.valid:
        return
    moved_m = float(np.linalg.norm(np.asarray(now.p_world_m) - np.asarray(then.p_world_m)))
    turned = wrap_pi(yaw_from_quat_xyzw(now.q_wb_xyzw) - yaw_from_quat_xyzw(then.q_wb_xyzw))
    if moved_m > ANCHOR_DRIFT_M or abs(math.degrees(turned)) > ANCHOR_DRIFT_DEG:
        msg = (
            f"the vehicle moved {moved_m:.2f} m and turned {math.degrees(turned):.0f} deg since "
            "the pre-flight anchored the mission on it: run rollo fly again"
        )
        raise LinkError(msg)


def _restore(guard: ParamGuard) -> list[str]:
    """Put the user's parameters back; the names the autopilot did not confirm.

    Ctrl-C and SIGTERM wait for it (at most the restore's 3 s): an operator pressing Ctrl-C
    again as rollo exits must not leave the autopilot with rollo's on-the-ground values.
    """
    held: dict[signal.Signals, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            held[sig] = signal.signal(sig, signal.SIG_IGN)
    try:
        return guard.restore()
    except LinkError:
        return sorted(guard.changed)
    finally:
        for sig, old in held.items():
            signal.signal(sig, old)


def _param_guard(
    link: Link, params: Mapping[str, float | int | None], *, rolling: bool, dry_run: bool
) -> ParamGuard | None:
    """PX4 and a mission that rolls: the parameters rollo manages per phase (link/safety.py)."""
    if dry_run or not rolling or link.autopilot is not Autopilot.PX4:
        return None
    user = {n: params.get(n) for n in PX4_MANAGED}
    if any(v is None for v in user.values()):
        missing = ", ".join(n for n, v in user.items() if v is None)
        msg = f"cannot read {missing}: rollo sets them per phase and must restore yours"
        raise LinkError(msg)
    return ParamGuard(link.params, {n: float(v) for n, v in user.items() if v is not None})
