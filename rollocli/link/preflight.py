"""Pre-flight checks and the autopilot parameter advice, as data.

:func:`run_preflight` is pure: it judges a :class:`PreflightInputs` snapshot (what the link read:
heartbeat, estimate, battery, parameters) against the profile and the mission.
:func:`gather_inputs` takes that snapshot from a live :class:`~rollocli.link.connection.Link`.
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
import functools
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
    from rollocli.link.connection import Link

__all__ = [
    "PARAM_ADVICE",
    "Check",
    "ParamAdvice",
    "PreflightInputs",
    "PreflightReport",
    "Severity",
    "advice_markdown",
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


@dataclass(frozen=True)
class ParamAdvice:
    """What one autopilot parameter should be for rollo, and why.

    Attributes:
        autopilot: whose parameter.
        name: the parameter.
        recommended: the value or range rollo wants, as text for the README.
        why: one sentence.
        required: a wrong value refuses arming (the rest warn).
        source: where the semantics come from.
    """

    autopilot: Autopilot
    name: str
    recommended: str
    why: str
    required: bool
    source: str


PARAM_ADVICE: tuple[ParamAdvice, ...] = (
    ParamAdvice(
        Autopilot.PX4,
        "COM_OBL_RC_ACT",
        "4 (Land) or 5 (Hold)",
        "the offboard-loss failsafe is the primary one: it must land or hold, never hand a "
        "vehicle without set-points to Position/Altitude/Manual (0/1/2)",
        True,
        "PX4 src/modules/commander/commander_params.c",
    ),
    ParamAdvice(
        Autopilot.PX4,
        "COM_OBL_ACT",
        "0 (Land) or 1 (Hold), where it exists",
        "older PX4 uses it when no RC is connected",
        True,
        "PX4 src/modules/commander/commander_params.c",
    ),
    ParamAdvice(
        Autopilot.PX4,
        "COM_OF_LOSS_T",
        "0 < t <= 1 s (0.5 s)",
        "how long PX4 waits without set-points before the offboard-loss action",
        True,
        "PX4 src/modules/commander/commander_params.c",
    ),
    ParamAdvice(
        Autopilot.PX4,
        "MPC_THR_HOVER",
        "the profile's hover throttle (weight / max thrust) ± 0.05",
        "rollo's throttle is normalised so that the profile's hover throttle hovers; a "
        "different value means the profile's mass or thrust is not this vehicle's",
        False,
        "PX4 src/modules/mc_pos_control/multicopter_position_control_params.c",
    ),
    ParamAdvice(
        Autopilot.PX4,
        "COM_DISARM_LAND",
        "<= 0 (disabled; -1 on newer PX4)",
        "rolling at low thrust is ground contact to the land detector (throttle below "
        "MPC_THR_MIN + 0.3–0.6·(MPC_THR_HOVER − MPC_THR_MIN)); once 'landed' PX4 auto-disarms "
        "after this many seconds and the rolling vehicle stops",
        False,
        "PX4 src/modules/land_detector/MulticopterLandDetector.cpp",
    ),
    ParamAdvice(
        Autopilot.PX4,
        "COM_DISARM_PRFLT",
        "<= 0 (disabled)",
        "PX4 disarms if no take-off follows arming within this time; a rolling start never "
        "'takes off'",
        False,
        "PX4 src/modules/commander/commander_params.c",
    ),
    ParamAdvice(
        Autopilot.PX4,
        "EKF2_EV_CTRL",
        "bits 0 (horizontal position) and 3 (yaw) set, with an external pose",
        "the EKF fuses VISION_POSITION_ESTIMATE/ODOMETRY only where enabled (indoors: no GPS)",
        False,
        "PX4 src/modules/ekf2/module.yaml",
    ),
    ParamAdvice(
        Autopilot.ARDUPILOT,
        "GUID_OPTIONS",
        "bit 3 set (value includes 8)",
        "without it SET_ATTITUDE_TARGET's thrust is a climb rate (0.5 holds altitude), not "
        "throttle: rollo's rolling thrust would command a descent",
        True,
        "ArduCopter GCS_Mavlink.cpp handle_message_set_attitude_target, mode_guided.cpp",
    ),
    ParamAdvice(
        Autopilot.ARDUPILOT,
        "GUID_TIMEOUT",
        "0 < t <= 3 s",
        "GUIDED without new set-points for this long levels and holds altitude: the "
        "guided-loss failsafe",
        True,
        "ArduCopter mode_guided.cpp, Parameters.cpp",
    ),
    ParamAdvice(
        Autopilot.ARDUPILOT,
        "FS_GCS_ENABLE",
        "5 (Land) or 7 (Brake or Land); not 0",
        "the companion's heartbeats stopping must end the flight; RTL indoors without GPS is no "
        "option",
        True,
        "ArduCopter Parameters.cpp, events.cpp",
    ),
    ParamAdvice(
        Autopilot.ARDUPILOT,
        "SYSID_MYGCS",
        "rollo's system id (245)",
        "FS_GCS_ENABLE watches the heartbeats of this system id only (MAV_GCS_SYSID on newer "
        "ArduPilot)",
        False,
        "libraries/GCS_MAVLink/GCS_Common.cpp",
    ),
    ParamAdvice(
        Autopilot.ARDUPILOT,
        "MOT_THST_HOVER",
        "the profile's hover throttle ± 0.05",
        "as MPC_THR_HOVER (ArduPilot learns it with MOT_HOVER_LEARN)",
        False,
        "libraries/AP_Motors/AP_MotorsMulticopter.cpp",
    ),
    ParamAdvice(
        Autopilot.ARDUPILOT,
        "DISARM_DELAY",
        "any; rollo sends thrust > 0 right after arming",
        "ArduCopter disarms an armed vehicle still landed at zero throttle after this many "
        "seconds; thrust 0 on the ground idles the motors and ignores attitude, any thrust "
        "> 0 clears the landed flag (rolling stays 'in air')",
        False,
        "ArduCopter motors.cpp auto_disarm_check",
    ),
    ParamAdvice(
        Autopilot.ARDUPILOT,
        "EK3_SRC1_POSXY",
        "6 (ExternalNav), with an external pose (also EK3_SRC1_YAW 6)",
        "EKF3 uses VISION_POSITION_ESTIMATE/ODOMETRY only as ExternalNav",
        False,
        "libraries/AP_NavEKF3/AP_NavEKF3.cpp",
    ),
)


def advice_markdown() -> str:
    """The parameter advice as a Markdown table (for the README)."""
    lines = [
        "| autopilot | parameter | rollo wants | why | refuses arming |",
        "|---|---|---|---|---|",
    ]
    for a in PARAM_ADVICE:
        lines.append(
            f"| {a.autopilot.value} | `{a.name}` | {a.recommended} | {a.why} | "
            f"{'yes' if a.required else 'no'} |"
        )
    return "\n".join(lines)


def params_to_read(autopilot: Autopilot) -> list[str]:
    """Every parameter the checks look at on this autopilot."""
    names = [a.name for a in PARAM_ADVICE if a.autopilot is autopilot]
    if autopilot is Autopilot.PX4:
        names += ["MPC_THR_MIN"]
    else:
        names += ["MAV_GCS_SYSID", "EK3_SRC1_YAW"]
    return names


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
    params = link.read_params(params_to_read(link.autopilot))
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
        if link.latest_message(k) is not None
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

    params = inputs.params
    hover = profile.hover_throttle
    roll_thr = rolling_throttle(profile)
    if ap is Autopilot.PX4:
        _px4_checks(
            add,
            params,
            hover,
            roll_thr,
            rolling=rolling,
            external_pose=external_pose,
            tol=hover_tolerance,
        )
    else:
        _ardupilot_checks(
            add,
            params,
            hover,
            roll_thr,
            rolling=rolling,
            external_pose=external_pose,
            tol=hover_tolerance,
            source_system=inputs.source_system,
        )
    return PreflightReport(inputs.url, ap, tuple(checks))


def _missing(add: Any, name: str, required: bool) -> None:
    sev = Severity.FAIL if required else Severity.WARN
    add(Check(name, sev, "could not be read"))


def _param_check(
    add: Any,
    params: Mapping[str, float | int | None],
    name: str,
    ok: Callable[[float], bool],
    text: Callable[[float], str],
    *,
    required: bool,
    bad: Severity = Severity.FAIL,
) -> None:
    """Check one parameter: missing → :func:`_missing`, else OK or ``bad`` with ``text(value)``."""
    value = _num(params, name)
    if value is None:
        _missing(add, name, required=required)
        return
    add(Check(name, Severity.OK if ok(value) else bad, text(value)))


def _seconds_with(hint: str, value: float) -> str:
    return f"{value:g} s; {hint}"


def _hover_check(add: Any, name: str, value: float | None, hover: float, tol: float) -> None:
    if value is None:
        _missing(add, name, required=False)
        return
    sev = Severity.OK if abs(value - hover) <= tol else Severity.WARN
    add(Check(name, sev, f"{value:.3f} vs the profile's hover throttle {hover:.3f}"))


def _px4_checks(
    add: Any,
    params: Mapping[str, float | int | None],
    hover: float,
    roll_thr: float,
    *,
    rolling: bool,
    external_pose: bool,
    tol: float,
) -> None:
    act = _num(params, "COM_OBL_RC_ACT")
    names = {
        -1: "Disabled",
        0: "Position",
        1: "Altitude",
        2: "Manual",
        3: "Return",
        4: "Land",
        5: "Hold",
        6: "Terminate",
        7: "Lockdown",
    }
    if act is None:
        _missing(add, "COM_OBL_RC_ACT", required=True)
    else:
        sev = Severity.OK if int(act) in (4, 5) else Severity.FAIL
        add(
            Check(
                "COM_OBL_RC_ACT",
                sev,
                f"{int(act)} ({names.get(int(act), '?')}); offboard loss must land (4) or hold (5)",
            )
        )
    obl = _num(params, "COM_OBL_ACT")
    if obl is not None:
        sev = Severity.OK if int(obl) in (0, 1) else Severity.FAIL
        add(
            Check(
                "COM_OBL_ACT",
                sev,
                f"{int(obl)}; without RC offboard loss must land (0) or hold (1)",
            )
        )
    _param_check(
        add,
        params,
        "COM_OF_LOSS_T",
        lambda v: 0.0 < v <= 1.0,
        lambda v: f"{v:g} s; must be in (0, 1] s",
        required=True,
    )
    _hover_check(add, "MPC_THR_HOVER", _num(params, "MPC_THR_HOVER"), hover, tol)
    thr_min = _num(params, "MPC_THR_MIN")
    thr_hover = _num(params, "MPC_THR_HOVER")
    if rolling:
        if thr_min is not None and thr_hover is not None:
            low_03 = thr_min + (thr_hover - thr_min) * 0.3
            low_06 = thr_min + (thr_hover - thr_min) * 0.6
            above = roll_thr > low_06
            add(
                Check(
                    "land detector",
                    Severity.OK if above else Severity.INFO,
                    f"rolling throttle {roll_thr:.3f} {'>' if above else '<'} ground-contact "
                    f"throttle {low_03:.3f} ({low_06:.3f} with a hover estimate): "
                    f"{'not landed' if above else 'may read as landed'}",
                )
            )
        for name, hint in (
            ("COM_DISARM_LAND", "set <= 0 (-1) so that rolling at low thrust is not auto-disarmed"),
            ("COM_DISARM_PRFLT", "set <= 0: a rolling start never takes off"),
        ):
            _param_check(
                add,
                params,
                name,
                lambda v: v <= 0,
                functools.partial(_seconds_with, hint),
                required=False,
                bad=Severity.WARN,
            )
    ev = _num(params, "EKF2_EV_CTRL")
    if external_pose:
        if ev is None:
            _missing(add, "EKF2_EV_CTRL", required=True)
        else:
            bits = int(ev)
            sev = Severity.OK if bits & 1 and bits & 8 else Severity.FAIL
            add(
                Check(
                    "EKF2_EV_CTRL",
                    sev,
                    f"{bits}; needs bits 0 (horizontal position) and 3 (yaw) for the external pose",
                )
            )
    elif ev is not None:
        add(Check("EKF2_EV_CTRL", Severity.INFO, f"{int(ev)} (no external pose forwarded)"))


def _ardupilot_checks(
    add: Any,
    params: Mapping[str, float | int | None],
    hover: float,
    roll_thr: float,
    *,
    rolling: bool,
    external_pose: bool,
    tol: float,
    source_system: int,
) -> None:
    _param_check(
        add,
        params,
        "GUID_OPTIONS",
        lambda v: bool(int(v) & 8),
        lambda v: f"{int(v)}; bit 3 (8) makes SET_ATTITUDE_TARGET thrust mean throttle",
        required=True,
    )
    _param_check(
        add,
        params,
        "GUID_TIMEOUT",
        lambda v: 0.0 < v <= 3.0,
        lambda v: f"{v:g} s; must be in (0, 3] s",
        required=True,
    )
    fs = _num(params, "FS_GCS_ENABLE")
    if fs is None:
        _missing(add, "FS_GCS_ENABLE", required=True)
    else:
        value = int(fs)
        sev = Severity.FAIL if value == 0 else Severity.OK if value in (5, 7) else Severity.WARN
        add(
            Check("FS_GCS_ENABLE", sev, f"{value}; 5 (Land) or 7 (Brake or Land), not 0 (disabled)")
        )
    gcs = _num(params, "SYSID_MYGCS")
    if gcs is None:
        gcs = _num(params, "MAV_GCS_SYSID")
    if gcs is not None:
        sev = Severity.OK if int(gcs) == source_system else Severity.WARN
        add(
            Check(
                "SYSID_MYGCS",
                sev,
                f"{int(gcs)}; the GCS failsafe watches this system, rollo is {source_system}",
            )
        )
    _hover_check(add, "MOT_THST_HOVER", _num(params, "MOT_THST_HOVER"), hover, tol)
    delay = _num(params, "DISARM_DELAY")
    if rolling:
        sev = Severity.OK if roll_thr > 0 else Severity.WARN
        add(
            Check(
                "landed state",
                sev,
                f"rolling throttle {roll_thr:.3f} > 0 clears ArduCopter's landed flag; "
                "thrust 0 on the ground idles and ignores attitude",
            )
        )
    if delay is not None:
        add(
            Check(
                "DISARM_DELAY",
                Severity.INFO,
                f"{delay:g} s: disarms if still landed at zero throttle this long after arming",
            )
        )
    src = _num(params, "EK3_SRC1_POSXY")
    if external_pose:
        yaw = _num(params, "EK3_SRC1_YAW")
        if src is None:
            _missing(add, "EK3_SRC1_POSXY", required=True)
        else:
            sev = Severity.OK if int(src) == 6 and (yaw is None or int(yaw) == 6) else Severity.FAIL
            add(
                Check(
                    "EK3_SRC1_POSXY",
                    sev,
                    f"{int(src)} (yaw {yaw if yaw is None else int(yaw)}); "
                    "6 = ExternalNav for the external pose",
                )
            )
    elif src is not None:
        add(Check("EK3_SRC1_POSXY", Severity.INFO, f"{int(src)} (no external pose forwarded)"))
