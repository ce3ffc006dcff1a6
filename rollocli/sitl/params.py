"""The emulated autopilots' parameter tables: settable over MAVLink, with the wire encoding.

Only the parameters the flight stacks read (and the client's pre-flight checks) exist; each
autopilot's defaults are in its module (:mod:`rollocli.sitl.px4`, :mod:`rollocli.sitl.ardupilot`).
The hover throttle is the profile's (PX4 ``MPC_USE_HTE`` and ArduCopter ``MOT_HOVER_LEARN`` learn
it in flight; the SITL starts learned).

Wire encoding: PX4 sends integer parameters **bytewise** (the int32's bytes in the float field,
``MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE``); ArduPilot **casts** them to float
(``PARAM_ENCODE_C_CAST``). Written here independently of the link's decoder, so that a test of
the link against the sitl can catch a wrong one.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from rollocli.mavlink.vocabulary import ParamType

__all__ = ["Param", "ParamTable", "ParamType"]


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
        params: the parameters in index order.
        bytewise: integers travel as their bytes in the float (PX4); else as a C cast (ArduPilot).
    """

    def __init__(self, params: list[Param], *, bytewise: bool) -> None:
        self.bytewise = bytewise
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
        if param.is_integer and self.bytewise:
            return float(struct.unpack("<f", struct.pack("<i", int(param.value)))[0])
        return float(param.value)

    def decode(self, param: Param, wire: float, wire_type: int) -> float:
        """Return the value a PARAM_SET's ``param_value`` carries for ``param``."""
        del param
        integer_on_wire = wire_type != ParamType.REAL32
        if integer_on_wire and self.bytewise:
            return float(struct.unpack("<i", struct.pack("<f", wire))[0])
        return float(wire)
