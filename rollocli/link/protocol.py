"""The MAVLink numbers rollo uses, and PX4's and ArduPilot's meaning of them.

Spelled out here (rather than read from pymavlink) so that the supervisor, the pre-flight checks
and the conversions import without pymavlink; ``tests/link/test_protocol.py`` checks every value
against pymavlink's generated dialect. Sources: MAVLink ``common.xml``; PX4
``src/modules/commander/px4_custom_mode.h``; ArduCopter ``ArduCopter/mode.h`` (``Mode::Number``).
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass

__all__ = [
    "ARDUPILOT_MODES",
    "ATTITUDE_TARGET_IGNORE_BODY_RATES",
    "ATTITUDE_TARGET_IGNORE_PITCH_RATE",
    "ATTITUDE_TARGET_IGNORE_ROLL_RATE",
    "ATTITUDE_TARGET_IGNORE_YAW_RATE",
    "FORCE_DISARM_MAGIC",
    "POSITION_TARGET_POSITION_YAW_ONLY",
    "PX4_MODES",
    "Autopilot",
    "FlightMode",
    "LandedState",
    "Mav",
    "ModeCode",
    "decode_param_value",
    "encode_param_value",
    "in_mode",
    "mode_code",
    "mode_name",
]


class Mav:
    """MAVLink constants (``common.xml``), named as there."""

    # MAV_AUTOPILOT
    MAV_AUTOPILOT_GENERIC = 0
    MAV_AUTOPILOT_ARDUPILOTMEGA = 3
    MAV_AUTOPILOT_INVALID = 8
    MAV_AUTOPILOT_PX4 = 12
    # MAV_TYPE
    MAV_TYPE_GCS = 6
    MAV_TYPE_ONBOARD_CONTROLLER = 18
    MAV_TYPE_GIMBAL = 26
    # MAV_COMPONENT
    MAV_COMP_ID_AUTOPILOT1 = 1
    MAV_COMP_ID_GIMBAL = 154
    MAV_COMP_ID_ONBOARD_COMPUTER = 191
    # MAV_MODE_FLAG
    MAV_MODE_FLAG_CUSTOM_MODE_ENABLED = 1
    MAV_MODE_FLAG_SAFETY_ARMED = 128
    # MAV_STATE
    MAV_STATE_ACTIVE = 4
    # MAV_CMD
    MAV_CMD_DO_SET_MODE = 176
    MAV_CMD_COMPONENT_ARM_DISARM = 400
    MAV_CMD_SET_MESSAGE_INTERVAL = 511
    MAV_CMD_REQUEST_MESSAGE = 512
    # MAV_RESULT
    MAV_RESULT_ACCEPTED = 0
    MAV_RESULT_TEMPORARILY_REJECTED = 1
    MAV_RESULT_DENIED = 2
    MAV_RESULT_UNSUPPORTED = 3
    MAV_RESULT_FAILED = 4
    MAV_RESULT_IN_PROGRESS = 5
    # MAV_FRAME
    MAV_FRAME_LOCAL_NED = 1
    MAV_FRAME_BODY_FRD = 12
    MAV_FRAME_LOCAL_FRD = 20
    # MAV_SENSOR_ORIENTATION
    MAV_SENSOR_ROTATION_PITCH_90 = 24  # looking up
    MAV_SENSOR_ROTATION_PITCH_270 = 25  # looking down
    # MAV_PARAM_TYPE
    MAV_PARAM_TYPE_UINT8 = 1
    MAV_PARAM_TYPE_INT8 = 2
    MAV_PARAM_TYPE_UINT16 = 3
    MAV_PARAM_TYPE_INT16 = 4
    MAV_PARAM_TYPE_UINT32 = 5
    MAV_PARAM_TYPE_INT32 = 6
    MAV_PARAM_TYPE_REAL32 = 9
    # Message ids rollo asks to be streamed (SET_MESSAGE_INTERVAL takes ids, not names)
    MSG_HEARTBEAT = 0
    MSG_SYS_STATUS = 1
    MSG_ATTITUDE = 30
    MSG_ATTITUDE_QUATERNION = 31
    MSG_LOCAL_POSITION_NED = 32
    MSG_GPS_GLOBAL_ORIGIN = 49
    MSG_HIGHRES_IMU = 105
    MSG_DISTANCE_SENSOR = 132
    MSG_BATTERY_STATUS = 147
    MSG_EKF_STATUS_REPORT = 193  # ardupilotmega.xml
    MSG_ESTIMATOR_STATUS = 230
    MSG_EXTENDED_SYS_STATE = 245
    MSG_OBSTACLE_DISTANCE = 330
    MSG_ODOMETRY = 331
    # Sentinels
    UINT16_MAX = 65535


#: ``MAV_CMD_COMPONENT_ARM_DISARM`` param2 that forces a disarm in flight (both autopilots).
FORCE_DISARM_MAGIC = 21196.0

# SET_ATTITUDE_TARGET type_mask bits (ATTITUDE_TARGET_TYPEMASK)
ATTITUDE_TARGET_IGNORE_ROLL_RATE = 1
ATTITUDE_TARGET_IGNORE_PITCH_RATE = 2
ATTITUDE_TARGET_IGNORE_YAW_RATE = 4
ATTITUDE_TARGET_IGNORE_BODY_RATES = 7

#: SET_POSITION_TARGET_LOCAL_NED type_mask using position and yaw only (velocity, acceleration
#: and yaw rate ignored: 8|16|32 | 64|128|256 | 2048). ArduCopter ``GCS_Mavlink.cpp``
#: ``handle_message_set_position_target_local_ned`` takes this as ``set_pos_NED_m``.
POSITION_TARGET_POSITION_YAW_ONLY = 0b1001_1111_1000  # 2552


class Autopilot(enum.Enum):
    """The flight stack below the boundary."""

    PX4 = "px4"
    ARDUPILOT = "ardupilot"

    @classmethod
    def from_heartbeat(cls, autopilot: int) -> Autopilot | None:
        """Map HEARTBEAT.autopilot (MAV_AUTOPILOT) to a supported stack, or None."""
        return {
            Mav.MAV_AUTOPILOT_PX4: cls.PX4,
            Mav.MAV_AUTOPILOT_ARDUPILOTMEGA: cls.ARDUPILOT,
        }.get(autopilot)

    @property
    def rollo_mode_name(self) -> str:
        """Name of the mode in which the autopilot obeys rollo's set-points."""
        return "OFFBOARD" if self is Autopilot.PX4 else "GUIDED"


class FlightMode(enum.Enum):
    """The autopilot modes rollo commands."""

    ROLLO = "rollo"  # PX4 OFFBOARD / ArduPilot GUIDED
    LAND = "land"  # PX4 AUTO.LAND / ArduPilot LAND
    HOLD = "hold"  # PX4 AUTO.LOITER / ArduPilot BRAKE


class LandedState(enum.Enum):
    """EXTENDED_SYS_STATE.landed_state (MAV_LANDED_STATE)."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


@dataclass(frozen=True)
class ModeCode:
    """How a mode is written in MAV_CMD_DO_SET_MODE and read back in HEARTBEAT.custom_mode."""

    name: str
    custom_mode: int  # HEARTBEAT.custom_mode
    param2: float  # DO_SET_MODE custom mode (PX4: main mode)
    param3: float  # DO_SET_MODE custom sub mode (PX4 only)


def _px4(name: str, main: int, sub: int = 0) -> ModeCode:
    # px4_custom_mode.h: union { struct { uint16 reserved; uint8 main_mode; uint8 sub_mode; };
    # uint32 data; }: main mode in bits 16-23, sub mode in bits 24-31.
    return ModeCode(name, (main << 16) | (sub << 24), float(main), float(sub))


def _apm(name: str, number: int) -> ModeCode:
    return ModeCode(name, number, float(number), 0.0)


#: PX4 modes by custom main/sub mode (px4_custom_mode.h): OFFBOARD main 6; AUTO main 4 with
#: sub LOITER 3, LAND 6.
PX4_MODES: dict[FlightMode, ModeCode] = {
    FlightMode.ROLLO: _px4("OFFBOARD", 6),
    FlightMode.LAND: _px4("AUTO.LAND", 4, 6),
    FlightMode.HOLD: _px4("AUTO.LOITER", 4, 3),
}

#: ArduCopter mode numbers (ArduCopter/mode.h): GUIDED 4, LAND 9, BRAKE 17.
ARDUPILOT_MODES: dict[FlightMode, ModeCode] = {
    FlightMode.ROLLO: _apm("GUIDED", 4),
    FlightMode.LAND: _apm("LAND", 9),
    FlightMode.HOLD: _apm("BRAKE", 17),
}

_PX4_NAMES = {
    (1, 0): "MANUAL",
    (2, 0): "ALTCTL",
    (3, 0): "POSCTL",
    (4, 1): "AUTO.READY",
    (4, 2): "AUTO.TAKEOFF",
    (4, 3): "AUTO.LOITER",
    (4, 4): "AUTO.MISSION",
    (4, 5): "AUTO.RTL",
    (4, 6): "AUTO.LAND",
    (5, 0): "ACRO",
    (6, 0): "OFFBOARD",
    (7, 0): "STABILIZED",
}
_APM_NAMES = {
    0: "STABILIZE",
    1: "ACRO",
    2: "ALT_HOLD",
    3: "AUTO",
    4: "GUIDED",
    5: "LOITER",
    6: "RTL",
    9: "LAND",
    16: "POSHOLD",
    17: "BRAKE",
    20: "GUIDED_NOGPS",
    21: "SMART_RTL",
}


def mode_code(autopilot: Autopilot, mode: FlightMode) -> ModeCode:
    """Return how ``mode`` is commanded and reported on ``autopilot``."""
    table = PX4_MODES if autopilot is Autopilot.PX4 else ARDUPILOT_MODES
    return table[mode]


def mode_name(autopilot: Autopilot, custom_mode: int) -> str:
    """Name a HEARTBEAT.custom_mode, e.g. ``OFFBOARD`` or ``GUIDED`` (``MODE(n)`` if unknown)."""
    if autopilot is Autopilot.PX4:
        main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
        name = _PX4_NAMES.get((main, sub if main == 4 else 0))
    else:
        name = _APM_NAMES.get(custom_mode)
    return name if name is not None else f"MODE({custom_mode})"


def in_mode(autopilot: Autopilot, custom_mode: int, mode: FlightMode) -> bool:
    """Whether HEARTBEAT.custom_mode is ``mode`` (PX4 compares main and, for AUTO, sub mode)."""
    want = mode_code(autopilot, mode).custom_mode
    if autopilot is Autopilot.PX4:
        main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
        want_main, want_sub = (want >> 16) & 0xFF, (want >> 24) & 0xFF
        return main == want_main and (main != 4 or sub == want_sub)
    return custom_mode == want


_INT_TYPES = {
    Mav.MAV_PARAM_TYPE_UINT8: "<B",
    Mav.MAV_PARAM_TYPE_INT8: "<b",
    Mav.MAV_PARAM_TYPE_UINT16: "<H",
    Mav.MAV_PARAM_TYPE_INT16: "<h",
    Mav.MAV_PARAM_TYPE_UINT32: "<I",
    Mav.MAV_PARAM_TYPE_INT32: "<i",
}


def decode_param_value(autopilot: Autopilot, value: float, param_type: int) -> float | int:
    """Decode PARAM_VALUE.param_value into the parameter's own type.

    PX4 sends integer parameters **bytewise** (the int's bytes in the float field,
    MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE); ArduPilot casts them to float (C cast).
    """
    fmt = _INT_TYPES.get(param_type)
    if fmt is None:
        return float(value)
    if autopilot is Autopilot.PX4:
        raw = struct.pack("<f", value)
        size = struct.calcsize(fmt)
        return int(struct.unpack(fmt, raw[:size])[0])
    return round(value)


def encode_param_value(autopilot: Autopilot, value: float, param_type: int) -> float:
    """Encode a value for PARAM_SET.param_value (the inverse of :func:`decode_param_value`)."""
    fmt = _INT_TYPES.get(param_type)
    if fmt is None:
        return float(value)
    if autopilot is Autopilot.PX4:
        raw = struct.pack(fmt, int(value)).ljust(4, b"\x00")
        return float(struct.unpack("<f", raw)[0])
    return float(int(value))
