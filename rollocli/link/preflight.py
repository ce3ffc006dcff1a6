"""Pre-flight checks and the autopilot parameter advice, as data.

:func:`run_preflight` is pure: it judges a :class:`PreflightInputs` snapshot (what the link read:
heartbeat, estimate, battery, parameters) against the profile and the mission.
:func:`gather_inputs` takes that snapshot from a live :class:`~rollocli.link.link.Link`.
A check that fails refuses arming; a warning is printed and flown with.

Sources for the parameter semantics (cited per entry in :data:`PARAM_ADVICE`):
PX4 ``src/modules/commander/commander_params.c`` (COM_OF_LOSS_T, COM_OBL_RC_ACT, COM_OBL_ACT,
COM_DISARM_LAND, COM_DISARM_PRFLT), ``src/modules/land_detector/MulticopterLandDetector.cpp``
(low-throttle ground contact), ``src/modules/mc_pos_control`` (MPC_THR_HOVER, MPC_THR_MIN),
``src/modules/ekf2`` (EKF2_EV_CTRL); ArduCopter ``mode_guided.cpp`` and ``Parameters.cpp``
(GUID_OPTIONS bit 3, GUID_TIMEOUT, FS_GCS_ENABLE, DISARM_DELAY), ``GCS_Mavlink.cpp``
(SET_ATTITUDE_TARGET thrust meaning), AP_Motors (MOT_THST_HOVER), AP_NavEKF3 (EK3_SRC1_*).
"""

from __future__ import annotations

import enum
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from rollocli.link.protocol import Autopilot
from rollocli.vehicle import BatteryReading, StateEstimate

if TYPE_CHECKING:
    from rollocli.config import Profile
    from rollocli.link.link import Link

__all__ = [
    "PARAM_ADVICE",
    "Check",
    "CheckContext",
    "ParamAdvice",
    "PreflightInputs",
    "PreflightReport",
    "Refuses",
    "Severity",
    "Verdict",
    "advice_markdown",
    "autopilot_hover",
    "gather_inputs",
    "params_to_read",
    "rolling_throttle",
    "run_preflight",
]


class Severity(enum.Enum):
    """Outcome of one check. Only FAIL refuses arming."""

    OK = "ok"
    INFO = "info"
    WARN = "warn"
    FAIL = "fail"


@dataclass(frozen=True)
class Check:
    """One line of the report."""

    name: str
    severity: Severity
    detail: str


class Refuses(enum.Enum):
    """When a bad finding of an advice entry refuses arming (otherwise it warns)."""

    ALWAYS = "yes"
    NEVER = "no"
    WITH_EXTERNAL_POSE = "with an external pose"

    def applies(self, *, external_pose: bool) -> bool:
        """Whether a bad finding refuses arming in this flight."""
        return self is Refuses.ALWAYS or (self is Refuses.WITH_EXTERNAL_POSE and external_pose)


class Verdict(enum.Enum):
    """What a check found; :class:`ParamAdvice` turns it into a :class:`Severity`."""

    OK = "ok"
    INFO = "info"
    WARN = "warn"  # doubtful: never refuses
    BAD = "bad"  # refuses arming where the entry's :class:`Refuses` applies, else warns


@dataclass(frozen=True)
class CheckContext:
    """What the parameter checks judge: the parameters read and the flight.

    Attributes:
        params: the autopilot's parameters (None: could not be read).
        hover: the profile's hover throttle.
        roll_thr: the least throttle rolling commands.
        rolling: the mission rolls.
        external_pose: rollo forwards an external pose.
        tol: hover-throttle tolerance.
        source_system: rollo's MAVLink system id.
    """

    params: Mapping[str, float | int | None]
    hover: float
    roll_thr: float
    rolling: bool
    external_pose: bool
    tol: float
    source_system: int

    def num(self, name: str) -> float | None:
        """A parameter as a float (None when missing or NaN)."""
        return _num(self.params, name)


#: ``check(context) -> (verdict, detail)``, or None when the check does not apply.
Finding = tuple[Verdict, str] | None


@dataclass(frozen=True)
class ParamAdvice:
    """What one autopilot parameter (or derived quantity) should be for rollo, why, and its check.

    The README table (:func:`advice_markdown`), the pre-flight report (:func:`run_preflight`) and
    the decision to refuse arming all come from these entries, so they cannot disagree.

    Attributes:
        autopilot: whose parameter.
        name: the parameter (and the report line's name).
        recommended: the value or range rollo wants, as text for the README.
        why: one sentence.
        refuses: when a bad value refuses arming (the rest warn).
        source: where the semantics come from.
        check: judges the parameters; returns None when it does not apply to this flight.
        reads: every parameter the check reads (default: ``name``; none for a derived check).
    """

    autopilot: Autopilot
    name: str
    recommended: str
    why: str
    refuses: Refuses
    source: str
    check: Callable[[CheckContext], Finding]
    reads: tuple[str, ...] = ()

    @property
    def required(self) -> bool:
        """Whether a bad value always refuses arming."""
        return self.refuses is Refuses.ALWAYS

    @property
    def parameters(self) -> tuple[str, ...]:
        """The parameters the check reads."""
        if self.reads:
            return self.reads
        return (self.name,) if self.name.isupper() else ()

    def judge(self, ctx: CheckContext) -> Check | None:
        """The report line for this flight, or None when the entry does not apply.

        A parameter that could not be read is a bad finding ("could not be read"), except where
        the check says the parameter need not exist.
        """
        finding = self.check(ctx)
        if finding is None:
            return None
        verdict, detail = finding
        refuses = self.refuses.applies(external_pose=ctx.external_pose)
        severity = {
            Verdict.OK: Severity.OK,
            Verdict.INFO: Severity.INFO,
            Verdict.WARN: Severity.WARN,
            Verdict.BAD: Severity.FAIL if refuses else Severity.WARN,
        }[verdict]
        return Check(self.name, severity, detail)


# --- the checks ---------------------------------------------------------------------------
_PX4_OBL = {
    -1: "Disabled",
    0: "Position",
    1: "Altitude",
    2: "Manual",
    3: "Return",
    4: "Land",
    5: "Hold",
    6: "Terminate",
    7: "Disarm",
}


def _ok(ok: bool) -> Verdict:
    return Verdict.OK if ok else Verdict.BAD


def _value(
    name: str, judge: Callable[[float, CheckContext], Finding], *, optional: bool = False
) -> Callable[[CheckContext], Finding]:
    """A check of one parameter's value; a missing one is bad (skipped when ``optional``)."""

    def check(ctx: CheckContext) -> Finding:
        v = ctx.num(name)
        if v is None:
            return None if optional else (Verdict.BAD, "could not be read")
        return judge(v, ctx)

    return check


def _com_obl_rc_act(act: float, ctx: CheckContext) -> Finding:
    text = f"{int(act)} ({_PX4_OBL.get(int(act), '?')}); offboard loss must land (4) or hold (5)"
    if int(act) == 7:
        text += (
            " in the air; rollo sets 7 itself only while on the ground (left by a rollo killed "
            "while rolling? --param COM_OBL_RC_ACT=4)"
        )
    return _ok(int(act) in (4, 5)), text


def _com_obl_act(obl: float, ctx: CheckContext) -> Finding:
    return _ok(
        int(obl) in (0, 1)
    ), f"{int(obl)}; without RC offboard loss must land (0) or hold (1)"


def _seconds_in(hi: float) -> Callable[[float, CheckContext], Finding]:
    def judge(v: float, ctx: CheckContext) -> Finding:
        return _ok(0.0 < v <= hi), f"{v:g} s; must be in (0, {hi:g}] s"

    return judge


def _hover(v: float, ctx: CheckContext) -> Finding:
    text = f"{v:.3f} vs the profile's hover throttle {ctx.hover:.3f}"
    return _ok(abs(v - ctx.hover) <= ctx.tol), text


def _px4_land_detector(ctx: CheckContext) -> Finding:
    thr_min, thr_hover = ctx.num("MPC_THR_MIN"), ctx.num("MPC_THR_HOVER")
    if not ctx.rolling or thr_min is None or thr_hover is None:
        return None
    low_03 = thr_min + (thr_hover - thr_min) * 0.3
    low_06 = thr_min + (thr_hover - thr_min) * 0.6
    above = ctx.roll_thr > low_06
    return (
        Verdict.OK if above else Verdict.INFO,
        f"rolling throttle {ctx.roll_thr:.3f} {'>' if above else '<'} ground-contact "
        f"throttle {low_03:.3f} ({low_06:.3f} with a hover estimate): "
        f"{'not landed' if above else 'may read as landed'}",
    )


def _com_disarm_land(v: float, ctx: CheckContext) -> Finding:
    managed = " (rollo: -1 while rolling)" if ctx.rolling else ""
    if v > 0:
        return Verdict.OK, f"{v:g} s: PX4 disarms this long after a landing{managed}"
    return Verdict.WARN, f"{v:g} s: rollo dead in the air = landed and armed; set 2{managed}"


def _com_disarm_prflt(v: float, ctx: CheckContext) -> Finding:
    if ctx.rolling:
        return Verdict.OK, f"{v:g} s (rollo: -1 while rolling: a rolling start never takes off)"
    return Verdict.OK, f"{v:g} s: disarms if no take-off follows arming within this time"


def _ekf2_ev_ctrl(ctx: CheckContext) -> Finding:
    ev = ctx.num("EKF2_EV_CTRL")
    if not ctx.external_pose:
        return None if ev is None else (Verdict.INFO, f"{int(ev)} (no external pose forwarded)")
    if ev is None:
        return Verdict.BAD, "could not be read"
    bits = int(ev)
    ok = bool(bits & 1 and bits & 8)
    return (
        Verdict.OK if ok else Verdict.BAD,
        f"{bits}; needs bits 0 (horizontal position) and 3 (yaw) for the external pose",
    )


def _guid_options(v: float, ctx: CheckContext) -> Finding:
    text = f"{int(v)}; bit 3 (8) makes SET_ATTITUDE_TARGET thrust mean throttle"
    return _ok(bool(int(v) & 8)), text


def _fs_gcs_enable(fs: float, ctx: CheckContext) -> Finding:
    value = int(fs)
    verdict = Verdict.BAD if value == 0 else Verdict.OK if value in (5, 7) else Verdict.WARN
    return verdict, f"{value}; 5 (Land) or 7 (Brake or Land), not 0 (disabled)"


def _gcs_sysid(ctx: CheckContext) -> Finding:
    """The GCS failsafe counts only heartbeats from this system id (``GCS_Common.cpp``
    ``handle_heartbeat`` → ``sysid_mygcs_seen``); the parameter is MAV_GCS_SYSID from
    ArduPilot 4.7 and SYSID_MYGCS before, so the check names the one the firmware has."""
    name = "MAV_GCS_SYSID" if ctx.num("MAV_GCS_SYSID") is not None else "SYSID_MYGCS"
    gcs = ctx.num(name)
    if gcs is None:
        return Verdict.BAD, "neither MAV_GCS_SYSID nor SYSID_MYGCS could be read"
    if int(gcs) == ctx.source_system:
        return Verdict.OK, f"{name} {int(gcs)}: the GCS failsafe watches rollo's heartbeat"
    return (
        Verdict.BAD,
        f"{name} {int(gcs)}: the GCS failsafe watches system {int(gcs)}, not rollo "
        f"({ctx.source_system}), so it will not fire if rollo dies "
        f"(--param {name}={ctx.source_system})",
    )


def _ap_landed_state(ctx: CheckContext) -> Finding:
    if not ctx.rolling:
        return None
    return (
        Verdict.OK if ctx.roll_thr > 0 else Verdict.WARN,
        f"rolling throttle {ctx.roll_thr:.3f} > 0 clears ArduCopter's landed flag; "
        "thrust 0 on the ground idles and ignores attitude",
    )


def _disarm_delay(delay: float, ctx: CheckContext) -> Finding:
    return (
        Verdict.INFO,
        f"{delay:g} s: disarms if still landed at zero throttle this long after arming",
    )


def _ek3_src1_posxy(ctx: CheckContext) -> Finding:
    src = ctx.num("EK3_SRC1_POSXY")
    if not ctx.external_pose:
        return None if src is None else (Verdict.INFO, f"{int(src)} (no external pose forwarded)")
    if src is None:
        return Verdict.BAD, "could not be read"
    yaw = ctx.num("EK3_SRC1_YAW")
    ok = int(src) == 6 and (yaw is None or int(yaw) == 6)
    yaw_text = "None" if yaw is None else str(int(yaw))
    return (
        Verdict.OK if ok else Verdict.BAD,
        f"{int(src)} (yaw {yaw_text}); 6 = ExternalNav for the external pose",
    )


#: The phases of the "if rollo dies" lines, in flight order.
DEATH_PHASES = ("ground", "rolling", "flying", "landing")


def _px4_disarm_after_landing(ctx: CheckContext) -> tuple[bool, str]:
    land, prflt = ctx.num("COM_DISARM_LAND"), ctx.num("COM_DISARM_PRFLT")
    if land is not None and land > 0:
        return True, f"disarms {land:g} s after touchdown"
    if ctx.rolling and prflt is not None and prflt > 0:
        return True, f"disarms {prflt:g} s later if it never flew, else stays armed"
    return False, "stays armed on the ground (COM_DISARM_LAND <= 0)"


def _px4_if_rollo_dies(phase: str) -> Callable[[CheckContext], Finding]:
    """What PX4 does in ``phase`` when rollo's set-points stop, with rollo's per-phase values
    (:mod:`rollocli.link.safety`): ``failsafe.cpp`` runs COM_OBL_RC_ACT COM_OF_LOSS_T after the
    last set-point (7, Disarm, is a forced disarm at once); ``Commander::handleAutoDisarm``
    disarms COM_DISARM_LAND s after a landing."""

    def check(ctx: CheckContext) -> Finding:
        act, loss = ctx.num("COM_OBL_RC_ACT"), ctx.num("COM_OF_LOSS_T")
        if act is None or loss is None:
            return None
        action = _PX4_OBL.get(int(act), "?").lower()
        disarms, after = _px4_disarm_after_landing(ctx)
        verdict = Verdict.INFO if disarms and int(act) in (4, 5) else Verdict.WARN
        if phase in ("ground", "rolling"):
            if not ctx.rolling:
                if phase == "rolling":
                    return None
                text = f"{action} (it is down) {loss:g} s after the last set-point, {after}"
                return verdict, text
            kill = "; a kill -9 leaves 7 set (see README)" if phase == "rolling" else ""
            text = f"disarms {loss:g} s after the last set-point (rollo's COM_OBL_RC_ACT 7){kill}"
            return Verdict.INFO, text
        if phase == "flying":
            return verdict, f"{action} {loss:g} s after the last set-point, then {after}"
        return verdict, f"LAND goes on with your values (restored at the landing), {after}"

    return check


def _ap_if_rollo_dies(phase: str) -> Callable[[CheckContext], Finding]:
    """What ArduCopter does in ``phase`` when rollo stops (``mode_guided.cpp``: GUID_TIMEOUT
    levels and holds the altitude, not the position; ``events.cpp``: FS_GCS_ENABLE after
    FS_GCS_TIMEOUT, only if the GCS sysid is rollo's, disarms at once when landed
    (``should_disarm_on_failsafe``) and lands otherwise; LAND disarms on touchdown)."""

    def check(ctx: CheckContext) -> Finding:
        timeout = ctx.num("GUID_TIMEOUT")
        if timeout is None or (phase == "rolling" and not ctx.rolling):
            return None
        gcs = ctx.num("MAV_GCS_SYSID")
        gcs = ctx.num("SYSID_MYGCS") if gcs is None else gcs
        fs = ctx.num("FS_GCS_ENABLE")
        seen = gcs is not None and int(gcs) == ctx.source_system and bool(fs)
        fs_timeout = ctx.num("FS_GCS_TIMEOUT")
        wait = "FS_GCS_TIMEOUT" if fs_timeout is None else f"{fs_timeout:g} s"
        if not seen:
            return Verdict.WARN, "no GCS failsafe: it stays armed (in the air: drifts) until landed"
        if phase == "ground":
            return Verdict.INFO, f"the GCS failsafe disarms it {wait} after rollo's last heartbeat"
        if phase == "landing":
            return Verdict.INFO, "LAND goes on and disarms on touchdown"
        drift = " (drifts)" if phase == "flying" else ""
        return (
            Verdict.INFO,
            f"levels, holds altitude{drift} {timeout:g} s after the last set-point; then "
            f"lands {wait} after the last heartbeat (GCS failsafe)",
        )

    return check


_PX4, _AP = Autopilot.PX4, Autopilot.ARDUPILOT
_COMMANDER = "PX4 src/modules/commander/commander_params.c"

PARAM_ADVICE: tuple[ParamAdvice, ...] = (
    ParamAdvice(
        _PX4,
        "COM_OBL_RC_ACT",
        "4 (Land) or 5 (Hold)",
        "the offboard-loss failsafe is the primary one: it must land or hold, never hand a "
        "vehicle without set-points to Position/Altitude/Manual (0/1/2)",
        Refuses.ALWAYS,
        _COMMANDER,
        _value("COM_OBL_RC_ACT", _com_obl_rc_act),
    ),
    ParamAdvice(
        _PX4,
        "COM_OBL_ACT",
        "0 (Land) or 1 (Hold), where it exists",
        "older PX4 uses it when no RC is connected",
        Refuses.ALWAYS,
        _COMMANDER,
        _value("COM_OBL_ACT", _com_obl_act, optional=True),  # newer PX4 has none
    ),
    ParamAdvice(
        _PX4,
        "COM_OF_LOSS_T",
        "0 < t <= 1 s (0.5 s)",
        "how long PX4 waits without set-points before the offboard-loss action",
        Refuses.ALWAYS,
        _COMMANDER,
        _value("COM_OF_LOSS_T", _seconds_in(1.0)),
    ),
    ParamAdvice(
        _PX4,
        "MPC_THR_HOVER",
        "the profile's hover throttle (weight / max thrust) ± 0.05",
        "rollo's throttle is normalised so that the profile's hover throttle hovers; a "
        "different value means the profile's mass or thrust is not this vehicle's",
        Refuses.NEVER,
        "PX4 src/modules/mc_pos_control/multicopter_position_control_params.c",
        _value("MPC_THR_HOVER", _hover),
    ),
    ParamAdvice(
        _PX4,
        "land detector",
        "rolling throttle above MPC_THR_MIN + 0.6·(MPC_THR_HOVER − MPC_THR_MIN), when rolling",
        "below it PX4's land detector may read rolling as landed (information only)",
        Refuses.NEVER,
        "PX4 src/modules/land_detector/MulticopterLandDetector.cpp",
        _px4_land_detector,
        reads=("MPC_THR_MIN", "MPC_THR_HOVER"),
    ),
    ParamAdvice(
        _PX4,
        "COM_DISARM_LAND",
        "> 0 (2 s); rollo sets -1 itself while rolling and restores yours",
        "rolling at low thrust is ground contact to the land detector, so rollo disables the "
        "auto-disarm while it rolls; in the air and after any exit yours makes PX4 disarm "
        "after the landing that follows rollo's death",
        Refuses.NEVER,
        "PX4 src/modules/commander/Commander.cpp handleAutoDisarm",
        _value("COM_DISARM_LAND", _com_disarm_land),
    ),
    ParamAdvice(
        _PX4,
        "COM_DISARM_PRFLT",
        "any; rollo sets -1 itself while rolling and restores yours",
        "PX4 disarms if no take-off follows arming within this time; a rolling start never "
        "'takes off'",
        Refuses.NEVER,
        _COMMANDER,
        _value("COM_DISARM_PRFLT", _com_disarm_prflt),
    ),
    ParamAdvice(
        _PX4,
        "EKF2_EV_CTRL",
        "bits 0 (horizontal position) and 3 (yaw) set, with an external pose",
        "the EKF fuses VISION_POSITION_ESTIMATE/ODOMETRY only where enabled (indoors: no GPS)",
        Refuses.WITH_EXTERNAL_POSE,
        "PX4 src/modules/ekf2/module.yaml",
        _ekf2_ev_ctrl,
    ),
    *(
        ParamAdvice(
            _PX4,
            f"if rollo dies: {phase}",
            "a disarm" if phase in ("ground", "rolling") else "a landing, and a disarm after it",
            f"what PX4 does when rollo's set-points stop ({phase}), with these parameters "
            "and rollo's per-phase values (information; the failsafe checks above refuse)",
            Refuses.NEVER,
            "PX4 commander/failsafe/failsafe.cpp, commander/Commander.cpp handleAutoDisarm",
            _px4_if_rollo_dies(phase),
            reads=("COM_OBL_RC_ACT", "COM_OF_LOSS_T", "COM_DISARM_LAND", "COM_DISARM_PRFLT"),
        )
        for phase in DEATH_PHASES
    ),
    ParamAdvice(
        _AP,
        "GUID_OPTIONS",
        "bit 3 set (value includes 8)",
        "without it SET_ATTITUDE_TARGET's thrust is a climb rate (0.5 holds altitude), not "
        "throttle: rollo's rolling thrust would command a descent",
        Refuses.ALWAYS,
        "ArduCopter GCS_Mavlink.cpp handle_message_set_attitude_target, mode_guided.cpp",
        _value("GUID_OPTIONS", _guid_options),
    ),
    ParamAdvice(
        _AP,
        "GUID_TIMEOUT",
        "0 < t <= 3 s",
        "GUIDED without new set-points for this long levels and holds altitude: the "
        "guided-loss failsafe",
        Refuses.ALWAYS,
        "ArduCopter mode_guided.cpp, Parameters.cpp",
        _value("GUID_TIMEOUT", _seconds_in(3.0)),
    ),
    ParamAdvice(
        _AP,
        "FS_GCS_ENABLE",
        "5 (Land) or 7 (Brake or Land); not 0",
        "the companion's heartbeats stopping must end the flight; RTL indoors without GPS is no "
        "option (other values warn)",
        Refuses.ALWAYS,
        "ArduCopter Parameters.cpp, events.cpp",
        _value("FS_GCS_ENABLE", _fs_gcs_enable),
    ),
    ParamAdvice(
        _AP,
        "MAV_GCS_SYSID",
        "rollo's system id (245); SYSID_MYGCS before ArduPilot 4.7",
        "FS_GCS_ENABLE watches the heartbeats of this system id only: with another one, a rollo "
        "that dies leaves the copter in GUIDED with no failsafe (GUID_TIMEOUT only levels)",
        Refuses.ALWAYS,
        "libraries/GCS_MAVLink/GCS_Common.cpp handle_heartbeat, ArduCopter/events.cpp",
        _gcs_sysid,
        reads=("MAV_GCS_SYSID", "SYSID_MYGCS"),
    ),
    ParamAdvice(
        _AP,
        "MOT_THST_HOVER",
        "the profile's hover throttle ± 0.05",
        "as MPC_THR_HOVER (ArduPilot learns it with MOT_HOVER_LEARN)",
        Refuses.NEVER,
        "libraries/AP_Motors/AP_MotorsMulticopter.cpp",
        _value("MOT_THST_HOVER", _hover),
    ),
    ParamAdvice(
        _AP,
        "landed state",
        "a rolling throttle > 0, when rolling",
        "thrust 0 on the ground idles the motors and ignores the attitude; any thrust > 0 "
        "clears ArduCopter's landed flag (rolling stays 'in air')",
        Refuses.NEVER,
        "ArduCopter mode_guided.cpp",
        _ap_landed_state,
    ),
    ParamAdvice(
        _AP,
        "DISARM_DELAY",
        "any; rollo sends thrust > 0 right after arming",
        "ArduCopter disarms an armed vehicle still landed at zero throttle after this many "
        "seconds; thrust 0 on the ground idles the motors and ignores attitude, any thrust "
        "> 0 clears the landed flag (rolling stays 'in air')",
        Refuses.NEVER,
        "ArduCopter motors.cpp auto_disarm_check",
        _value("DISARM_DELAY", _disarm_delay, optional=True),
    ),
    ParamAdvice(
        _AP,
        "EK3_SRC1_POSXY",
        "6 (ExternalNav), with an external pose (also EK3_SRC1_YAW 6)",
        "EKF3 uses VISION_POSITION_ESTIMATE/ODOMETRY only as ExternalNav",
        Refuses.WITH_EXTERNAL_POSE,
        "libraries/AP_NavEKF3/AP_NavEKF3.cpp",
        _ek3_src1_posxy,
        reads=("EK3_SRC1_POSXY", "EK3_SRC1_YAW"),
    ),
    *(
        ParamAdvice(
            _AP,
            f"if rollo dies: {phase}",
            "a disarm" if phase == "ground" else "a landing by the GCS failsafe",
            f"what ArduCopter does when rollo stops ({phase}), with these parameters "
            "(information; the failsafe checks above refuse)",
            Refuses.NEVER,
            "ArduCopter mode_guided.cpp, events.cpp",
            _ap_if_rollo_dies(phase),
            reads=(
                "GUID_TIMEOUT",
                "FS_GCS_ENABLE",
                "FS_GCS_TIMEOUT",
                "MAV_GCS_SYSID",
                "SYSID_MYGCS",
            ),
        )
        for phase in DEATH_PHASES
    ),
)


def advice_markdown() -> str:
    """The parameter advice as a Markdown table (for the README)."""
    lines = [
        "| autopilot | parameter | rollo wants | why | refuses arming |",
        "|---|---|---|---|---|",
    ]
    for a in PARAM_ADVICE:
        name = f"`{a.name}`" if a.name.isupper() else a.name
        others = [f"`{n}`" for n in a.parameters if n != a.name]
        if others:
            name += f" ({', '.join(others)})"
        lines.append(
            f"| {a.autopilot.value} | {name} | {a.recommended} | {a.why} | {a.refuses.value} |"
        )
    return "\n".join(lines)


def params_to_read(autopilot: Autopilot) -> list[str]:
    """Every parameter the checks look at on this autopilot."""
    names = [n for a in PARAM_ADVICE if a.autopilot is autopilot for n in a.parameters]
    return list(dict.fromkeys(names))


@dataclass(frozen=True)
class PreflightInputs:
    """What the link knows before arming (a snapshot; see :func:`gather_inputs`)."""

    url: str
    autopilot: Autopilot
    target: tuple[int, int]
    heartbeat_age_s: float
    mode_name: str
    armed: bool
    clock_synced: bool
    estimate: StateEstimate | None
    battery: BatteryReading | None
    params: Mapping[str, float | int | None]
    source_system: int = 245
    streams: tuple[str, ...] = ()


def gather_inputs(link: Link) -> PreflightInputs:
    """Read the snapshot from a live link (reads the parameters: about a second)."""
    status = link.status()
    params = link.params.read(params_to_read(link.autopilot))
    seen = tuple(
        k
        for k in (
            "LOCAL_POSITION_NED",
            "ODOMETRY",
            "ATTITUDE_QUATERNION",
            "SYS_STATUS",
            "BATTERY_STATUS",
            "EXTENDED_SYS_STATE",
            "DISTANCE_SENSOR",
        )
        if link.telemetry.latest_message(k) is not None
    )
    return PreflightInputs(
        url=link.url,
        autopilot=link.autopilot,
        target=link.target,
        heartbeat_age_s=status.heartbeat_age_s,
        mode_name=status.mode_name,
        armed=status.armed,
        clock_synced=link.clock_synced,
        estimate=link.estimate(),
        battery=link.battery(),
        params=params,
        source_system=link.own_system,
        streams=seen,
    )


#: The autopilot's hover throttle is used only inside this range (outside it is no measurement).
HOVER_RANGE = (0.1, 0.9)


def autopilot_hover(params: Mapping[str, float | int | None], autopilot: Autopilot) -> float | None:
    """The hover throttle the autopilot measured (PX4 MPC_THR_HOVER, ArduPilot MOT_THST_HOVER,
    which it learns with MOT_HOVER_LEARN), or None when unread or outside :data:`HOVER_RANGE`."""
    name = "MPC_THR_HOVER" if autopilot is Autopilot.PX4 else "MOT_THST_HOVER"
    value = _num(params, name)
    if value is None or not HOVER_RANGE[0] <= value <= HOVER_RANGE[1]:
        return None
    return value


def rolling_throttle(profile: Profile) -> float:
    """The least throttle the rolling controller commands (fixed thrust, or the adaptive floor)."""
    thrust = profile.controller.rolling.thrust
    newton = thrust.fixed_n if thrust.mode == "fixed" else thrust.floor_n
    return newton / profile.rotors.max_thrust_total_n


@dataclass(frozen=True)
class PreflightReport:
    """The pre-flight report: one screen of text, or JSON.

    Attributes:
        url, autopilot: what was checked.
        checks: every check in order.
    """

    url: str
    autopilot: Autopilot
    checks: tuple[Check, ...] = field(default=())

    @property
    def ok(self) -> bool:
        """Whether arming is allowed (no check failed)."""
        return not self.failed

    @property
    def failed(self) -> list[Check]:
        """The failed checks."""
        return [c for c in self.checks if c.severity is Severity.FAIL]

    def to_dict(self) -> dict[str, Any]:
        """Plain data (severities as strings)."""
        return {
            "url": self.url,
            "autopilot": self.autopilot.value,
            "ok": self.ok,
            "checks": [{**asdict(c), "severity": c.severity.value} for c in self.checks],
        }

    def to_json(self) -> str:
        """One JSON document."""
        return json.dumps(self.to_dict(), indent=2)

    def text(self) -> str:
        """One screen: a line per check, then the verdict."""
        width = max((len(c.name) for c in self.checks), default=8)
        lines = [f"pre-flight: {self.autopilot.value} on {self.url}"]
        for c in self.checks:
            lines.append(f"  {c.severity.value.upper():4}  {c.name:<{width}}  {c.detail}")
        verdict = "ready to arm" if self.ok else f"REFUSED: {len(self.failed)} check(s) failed"
        lines.append(verdict)
        return "\n".join(lines)


def _num(params: Mapping[str, float | int | None], name: str) -> float | None:
    value = params.get(name)
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return None
    return float(value)


def run_preflight(
    inputs: PreflightInputs,
    profile: Profile,
    *,
    start_xy_m: tuple[float, float] | None = None,
    start_tolerance_m: float = 0.5,
    bounds_m: tuple[Sequence[float], Sequence[float]] | None = None,
    rolling: bool = True,
    external_pose: bool = False,
    hover_tolerance: float = 0.05,
) -> PreflightReport:
    """Judge the snapshot.

    Args:
        inputs: the snapshot.
        profile: the vehicle (battery reserve, hover throttle, rolling thrust).
        start_xy_m: the mission's start (ENU x, y); the vehicle must be within
            ``start_tolerance_m`` of it.
        bounds_m: the geofence ``(min xyz, max xyz)`` (the mission's world bounds).
        rolling: the mission rolls (the land-detector advice then matters).
        external_pose: rollo forwards an external pose (the EKF must accept it).
    """
    checks: list[Check] = []
    add = checks.append
    ap = inputs.autopilot
    sysid, compid = inputs.target

    if inputs.heartbeat_age_s < 3.0:
        state = "armed" if inputs.armed else "disarmed"
        add(
            Check("heartbeat", Severity.OK, f"system {sysid}/{compid}, {inputs.mode_name}, {state}")
        )
    else:
        add(Check("heartbeat", Severity.FAIL, f"last heartbeat {inputs.heartbeat_age_s:.1f} s ago"))
    add(Check("autopilot", Severity.INFO, f"{ap.value} (rollo flies it in {ap.rollo_mode_name})"))
    if inputs.armed:
        add(Check("armed", Severity.FAIL, "already armed: rollo arms the vehicle itself"))
    add(
        Check("clock", Severity.OK, "TIMESYNC answered")
        if inputs.clock_synced
        else Check("clock", Severity.WARN, "no TIMESYNC answer: time from telemetry stamps")
    )

    est = inputs.estimate
    if est is None:
        add(Check("local position", Severity.FAIL, "no LOCAL_POSITION_NED/ODOMETRY + attitude"))
    elif not est.valid:
        add(Check("local position", Severity.FAIL, "the EKF's position is not valid"))
    else:
        p = est.p_world_m
        add(
            Check(
                "local position",
                Severity.OK,
                f"valid at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m ENU",
            )
        )

    reserve = profile.battery.reserve_soc
    bat = inputs.battery
    if bat is None:
        add(Check("battery", Severity.FAIL, "no BATTERY_STATUS/SYS_STATUS"))
    elif bat.remaining is None:
        add(
            Check(
                "battery",
                Severity.WARN,
                f"{bat.voltage_v:.2f} V, remaining unknown (reserve {reserve:.0%} not checked)",
            )
        )
    elif bat.remaining <= reserve:
        add(
            Check(
                "battery",
                Severity.FAIL,
                f"{bat.remaining:.0%} left, at or below the reserve {reserve:.0%}",
            )
        )
    else:
        current = "current unknown" if bat.current_a is None else f"{bat.current_a:.1f} A"
        add(
            Check(
                "battery",
                Severity.OK,
                f"{bat.remaining:.0%} left (reserve {reserve:.0%}), "
                f"{bat.voltage_v:.2f} V, {current}",
            )
        )

    if start_xy_m is not None:
        if est is None or not est.valid:
            add(
                Check(
                    "start",
                    Severity.FAIL,
                    "cannot compare with the mission's start without a position",
                )
            )
        else:
            d = float(np.hypot(est.p_world_m[0] - start_xy_m[0], est.p_world_m[1] - start_xy_m[1]))
            sev = Severity.OK if d <= start_tolerance_m else Severity.FAIL
            add(
                Check(
                    "start",
                    sev,
                    f"{d:.2f} m from the mission's start (tolerance {start_tolerance_m:g} m)",
                )
            )
    if bounds_m is not None:
        lo, hi = np.asarray(bounds_m[0], float), np.asarray(bounds_m[1], float)
        text = f"x {lo[0]:g}..{hi[0]:g}, y {lo[1]:g}..{hi[1]:g}, z {lo[2]:g}..{hi[2]:g} m"
        if (
            est is not None
            and est.valid
            and (np.any(est.p_world_m[:2] < lo[:2]) or np.any(est.p_world_m[:2] > hi[:2]))
        ):
            add(Check("geofence", Severity.FAIL, f"the vehicle is outside {text}"))
        else:
            add(Check("geofence", Severity.OK, f"hold then land outside {text}"))

    ctx = CheckContext(
        params=inputs.params,
        hover=profile.hover_throttle,
        roll_thr=rolling_throttle(profile),
        rolling=rolling,
        external_pose=external_pose,
        tol=hover_tolerance,
        source_system=inputs.source_system,
    )
    for advice in PARAM_ADVICE:
        if advice.autopilot is ap:
            line = advice.judge(ctx)
            if line is not None:
                add(line)
    return PreflightReport(inputs.url, ap, tuple(checks))
