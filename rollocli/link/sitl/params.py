"""The emulated autopilots' parameter tables: defaults of a fresh autopilot, settable over MAVLink.

Only the parameters the flight stack reads (and the client's pre-flight checks) exist. Defaults
are the autopilots' own (PX4 ``*_params.c``/``module.yaml``, ArduCopter ``Parameters.cpp``), except
the hover throttle, which is the profile's (PX4 ``MPC_USE_HTE`` and ArduCopter
``MOT_HOVER_LEARN`` learn it in flight; the SITL starts learned).

Wire encoding: PX4 sends integer parameters **bytewise** (the int32's bytes in the float field,
``MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE``); ArduPilot **casts** them to float
(``PARAM_ENCODE_C_CAST``).
"""

from __future__ import annotations

import enum
import math
import struct
from dataclasses import dataclass

from rollocli.config import Profile
from rollocli.link.sitl.modes import AutopilotKind

__all__ = ["Param", "ParamTable", "ParamType", "default_params"]


class ParamType(enum.IntEnum):
    """MAV_PARAM_TYPE values used here."""

    UINT8 = 1
    INT8 = 2
    INT16 = 4
    INT32 = 6
    REAL32 = 9


@dataclass
class Param:
    """One parameter: its id (≤ 16 characters), value and MAVLink type."""

    name: str
    value: float
    kind: ParamType

    @property
    def is_integer(self) -> bool:
        """Whether the type is an integer type."""
        return self.kind is not ParamType.REAL32


class ParamTable:
    """An ordered parameter table with the autopilot's wire encoding.

    Args:
        kind: the autopilot (chooses bytewise or C-cast integer encoding).
        params: the parameters in index order.
    """

    def __init__(self, kind: AutopilotKind, params: list[Param]) -> None:
        self.kind = kind
        self._params = list(params)
        self._index = {p.name: i for i, p in enumerate(self._params)}

    def __len__(self) -> int:
        return len(self._params)

    def __contains__(self, name: object) -> bool:
        return name in self._index

    def __getitem__(self, name: str) -> float:
        return self._params[self._index[name]].value

    def names(self) -> list[str]:
        """Return the ids in index order."""
        return [p.name for p in self._params]

    def lookup(self, name: str) -> Param | None:
        """Return the parameter called ``name``, or None."""
        i = self._index.get(name)
        return None if i is None else self._params[i]

    def at(self, index: int) -> Param | None:
        """Return the parameter at ``index``, or None when out of range."""
        return self._params[index] if 0 <= index < len(self._params) else None

    def index_of(self, name: str) -> int:
        """Return the index of ``name`` (-1 if unknown)."""
        return self._index.get(name, -1)

    def set(self, name: str, value: float) -> Param | None:
        """Set ``name`` to ``value`` (integers rounded); None when unknown or not finite."""
        param = self.lookup(name)
        if param is None or not math.isfinite(value):
            return None
        param.value = float(round(value)) if param.is_integer else float(value)
        return param

    def encode(self, param: Param) -> float:
        """Return the float that goes in PARAM_VALUE's ``param_value`` field."""
        if param.is_integer and self.kind is AutopilotKind.PX4:
            return float(struct.unpack("<f", struct.pack("<i", int(param.value)))[0])
        return float(param.value)

    def decode(self, param: Param, wire: float, wire_type: int) -> float:
        """Return the value a PARAM_SET's ``param_value`` carries for ``param``."""
        del param
        integer_on_wire = wire_type != ParamType.REAL32
        if integer_on_wire and self.kind is AutopilotKind.PX4:
            return float(struct.unpack("<i", struct.pack("<f", wire))[0])
        return float(wire)


def _px4(profile: Profile) -> list[Param]:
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
        Param(
            "EKF2_EV_CTRL", 15, i
        ),  # external vision: horizontal + vertical position, velocity, yaw
        Param("EKF2_HGT_REF", 1, i),  # height reference: 0 baro, 1 GNSS, 2 range, 3 vision
        Param("COM_RC_IN_MODE", 0, i),
        Param("SYS_AUTOSTART", 10040, i),
    ]


def _ardupilot(profile: Profile) -> list[Param]:
    f, i8, i16, i32 = ParamType.REAL32, ParamType.INT8, ParamType.INT16, ParamType.INT32
    return [
        Param("GUID_TIMEOUT", 3.0, f),  # attitude target timeout, s
        Param("GUID_OPTIONS", 0, i32),  # bit 3 (8): SET_ATTITUDE_TARGET thrust is thrust
        Param("FS_GCS_ENABLE", 0, i8),  # GCS failsafe: 0 off, 1 RTL, 3/4 (Smart)RTL or land, 5 land
        Param("FS_GCS_TIMEOUT", 5.0, f),
        Param("MOT_THST_HOVER", round(profile.hover_throttle, 4), f),
        Param("MOT_SPIN_ARM", 0.10, f),
        Param("MOT_SPIN_MIN", 0.15, f),
        Param("MOT_SPOOL_TIME", 0.5, f),
        Param("DISARM_DELAY", 10, i8),  # disarm landed at zero throttle this long, s (0: never)
        Param("WPNAV_SPEED_UP", 250.0, f),  # cm/s
        Param("WPNAV_SPEED_DN", 150.0, f),  # cm/s
        Param("LAND_SPEED", 50, i16),  # cm/s
        Param("PILOT_TKOFF_ALT", 0.0, f),
        # EKF sources as shipped (GPS, baro, GPS, compass); 6 is ExternalNav. The SITL's estimate
        # comes from the plant whatever they say: they exist to be checked and set.
        Param("EK3_SRC1_POSXY", 3, i8),
        Param("EK3_SRC1_POSZ", 1, i8),
        Param("EK3_SRC1_VELXY", 3, i8),
        Param("EK3_SRC1_YAW", 1, i8),
        Param("ARMING_CHECK", 1, i32),
        Param("FRAME_CLASS", 1, i8),
    ]


def default_params(kind: AutopilotKind, profile: Profile) -> ParamTable:
    """Return a fresh parameter table for ``kind`` with the profile's hover throttle."""
    params = _px4(profile) if kind is AutopilotKind.PX4 else _ardupilot(profile)
    return ParamTable(kind, params)
