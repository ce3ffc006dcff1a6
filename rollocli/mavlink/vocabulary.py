"""The MAVLink vocabulary rollo speaks: constants, enums and the autopilots' mode tables.

Every number here comes from pymavlink: the MAVLink 2 ``ardupilotmega`` dialect (which includes
``common.xml``) for the standard enums and ArduCopter's ``COPTER_MODE``, and ``mavutil``'s
``PX4_CUSTOM_MAIN_MODE_*`` / ``PX4_CUSTOM_SUB_MODE_*`` (PX4 ``px4_custom_mode.h``), so nothing is
typed twice. The link (:mod:`rollocli.link`) and the emulated autopilots (:mod:`rollocli.sitl`)
share these names and numbers, and nothing else: how a mode is entered, how a parameter is
encoded or when a land detector fires is written separately on each side, so that the sitl
checks the link instead of agreeing with it by construction.

Mode names have one spelling each: PX4's as its ground stations show them (``AUTO.LOITER``),
ArduCopter's as its ``mode.h`` does (``GUIDED``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any, Final

from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega

__all__ = [
    "ARDUCOPTER_MODES",
    "FORCE_DISARM_MAGIC",
    "PX4_MODES",
    "Autopilot",
    "AutopilotMode",
    "LandedState",
    "MavResult",
    "ParamType",
    "dialect",
    "find_mode",
    "mode_by_name",
    "modes_of",
    "msg_id",
    "px4_custom_mode",
    "px4_main_sub",
]

#: The generated MAVLink 2 dialect: message ids (``MAVLINK_MSG_ID_*``) and every enum value.
dialect: Any = ardupilotmega

#: ``MAV_CMD_COMPONENT_ARM_DISARM`` param2 that forces arming/disarming past the autopilot's
#: checks (``common.xml``; PX4 ``Commander.cpp``, ArduPilot ``GCS_Common.cpp``
#: ``handle_command_component_arm_disarm``). Disarming in flight stops the motors: a kill.
FORCE_DISARM_MAGIC: Final[float] = 21196.0


def msg_id(name: str) -> int:
    """Return the MAVLink message id of ``name`` (``"HEARTBEAT"`` → 0), from the dialect."""
    return int(getattr(dialect, f"MAVLINK_MSG_ID_{name}"))


class Autopilot(enum.Enum):
    """The flight stacks rollo knows."""

    PX4 = "px4"
    ARDUPILOT = "ardupilot"

    @classmethod
    def from_heartbeat(cls, autopilot: int) -> Autopilot | None:
        """Map HEARTBEAT.autopilot (MAV_AUTOPILOT) to a supported stack, or None."""
        if autopilot == dialect.MAV_AUTOPILOT_PX4:
            return cls.PX4
        if autopilot == dialect.MAV_AUTOPILOT_ARDUPILOTMEGA:
            return cls.ARDUPILOT
        return None

    @property
    def mav_autopilot(self) -> int:
        """HEARTBEAT.autopilot (MAV_AUTOPILOT) of this stack."""
        if self is Autopilot.PX4:
            return int(dialect.MAV_AUTOPILOT_PX4)
        return int(dialect.MAV_AUTOPILOT_ARDUPILOTMEGA)

    @property
    def rollo_mode_name(self) -> str:
        """The mode in which the autopilot obeys a companion's set-points."""
        return "OFFBOARD" if self is Autopilot.PX4 else "GUIDED"


class MavResult(enum.IntEnum):
    """MAV_RESULT: a COMMAND_ACK's answer."""

    ACCEPTED = dialect.MAV_RESULT_ACCEPTED
    TEMPORARILY_REJECTED = dialect.MAV_RESULT_TEMPORARILY_REJECTED
    DENIED = dialect.MAV_RESULT_DENIED
    UNSUPPORTED = dialect.MAV_RESULT_UNSUPPORTED
    FAILED = dialect.MAV_RESULT_FAILED
    IN_PROGRESS = dialect.MAV_RESULT_IN_PROGRESS

    @property
    def mav_name(self) -> str:
        """The dialect's name, e.g. ``MAV_RESULT_DENIED``."""
        return f"MAV_RESULT_{self.name}"


class ParamType(enum.IntEnum):
    """MAV_PARAM_TYPE: how a PARAM_VALUE's value is typed (the ones the sitl's tables use)."""

    UINT8 = dialect.MAV_PARAM_TYPE_UINT8
    INT8 = dialect.MAV_PARAM_TYPE_INT8
    INT16 = dialect.MAV_PARAM_TYPE_INT16
    INT32 = dialect.MAV_PARAM_TYPE_INT32
    REAL32 = dialect.MAV_PARAM_TYPE_REAL32


class LandedState(enum.IntEnum):
    """MAV_LANDED_STATE (EXTENDED_SYS_STATE.landed_state)."""

    UNDEFINED = dialect.MAV_LANDED_STATE_UNDEFINED
    ON_GROUND = dialect.MAV_LANDED_STATE_ON_GROUND
    IN_AIR = dialect.MAV_LANDED_STATE_IN_AIR
    TAKEOFF = dialect.MAV_LANDED_STATE_TAKEOFF
    LANDING = dialect.MAV_LANDED_STATE_LANDING


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """HEARTBEAT.custom_mode of a PX4 main/sub mode.

    ``px4_custom_mode.h``: ``union { struct { uint16 reserved; uint8 main_mode; uint8 sub_mode;
    }; uint32 data; }``, so the main mode is bits 16-23 and the sub mode bits 24-31.
    """
    return ((main & 0xFF) << 16) | ((sub & 0xFF) << 24)


def px4_main_sub(custom_mode: int) -> tuple[int, int]:
    """(main mode, sub mode) of a PX4 HEARTBEAT.custom_mode."""
    return (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF


@dataclass(frozen=True)
class AutopilotMode:
    """One flight mode of one autopilot, as MAVLink carries it.

    Attributes:
        autopilot: whose mode.
        name: its one spelling (``OFFBOARD``, ``AUTO.LAND``, ``GUIDED``).
        custom_mode: HEARTBEAT.custom_mode.
        main: MAV_CMD_DO_SET_MODE param2 (PX4 main mode; ArduCopter mode number).
        sub: MAV_CMD_DO_SET_MODE param3 (PX4 sub mode; 0 on ArduCopter).
    """

    autopilot: Autopilot
    name: str
    custom_mode: int
    main: int
    sub: int = 0


def _px4(name: str, main: str, sub: str | None = None) -> AutopilotMode:
    main_n = int(getattr(mavutil, f"PX4_CUSTOM_MAIN_MODE_{main}"))
    sub_n = 0 if sub is None else int(getattr(mavutil, f"PX4_CUSTOM_SUB_MODE_{sub}"))
    return AutopilotMode(Autopilot.PX4, name, px4_custom_mode(main_n, sub_n), main_n, sub_n)


#: PX4's modes (main and sub mode numbers from pymavlink's ``mavutil``, i.e. px4_custom_mode.h).
PX4_MODES: tuple[AutopilotMode, ...] = (
    _px4("MANUAL", "MANUAL"),
    _px4("ALTCTL", "ALTCTL"),
    _px4("POSCTL", "POSCTL"),
    _px4("AUTO.READY", "AUTO", "AUTO_READY"),
    _px4("AUTO.TAKEOFF", "AUTO", "AUTO_TAKEOFF"),
    _px4("AUTO.LOITER", "AUTO", "AUTO_LOITER"),
    _px4("AUTO.MISSION", "AUTO", "AUTO_MISSION"),
    _px4("AUTO.RTL", "AUTO", "AUTO_RTL"),
    _px4("AUTO.LAND", "AUTO", "AUTO_LAND"),
    _px4("ACRO", "ACRO"),
    _px4("OFFBOARD", "OFFBOARD"),
    _px4("STABILIZED", "STABILIZED"),
)

#: ArduCopter's modes (``COPTER_MODE`` of the dialect, i.e. ArduCopter ``mode.h``).
ARDUCOPTER_MODES: tuple[AutopilotMode, ...] = tuple(
    AutopilotMode(Autopilot.ARDUPILOT, entry.name.removeprefix("COPTER_MODE_"), n, n)
    for n, entry in sorted(dialect.enums["COPTER_MODE"].items())
    if not entry.name.endswith("ENUM_END")
)


def modes_of(autopilot: Autopilot) -> tuple[AutopilotMode, ...]:
    """Every mode of ``autopilot`` that rollo can name."""
    return PX4_MODES if autopilot is Autopilot.PX4 else ARDUCOPTER_MODES


def mode_by_name(autopilot: Autopilot, name: str) -> AutopilotMode:
    """Return the mode spelled ``name`` (case-insensitive).

    Raises:
        KeyError: the autopilot has no mode of that name.
    """
    for mode in modes_of(autopilot):
        if mode.name == name.upper():
            return mode
    raise KeyError(name)


def find_mode(autopilot: Autopilot, custom_mode: int) -> AutopilotMode | None:
    """Return the mode a HEARTBEAT.custom_mode shows exactly, or None."""
    return next((m for m in modes_of(autopilot) if m.custom_mode == custom_mode), None)
