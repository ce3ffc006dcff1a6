"""Flight modes of the emulated autopilots and their MAVLink ``custom_mode`` encodings.

PX4 packs its mode into HEARTBEAT ``custom_mode`` as ``main << 16 | sub << 24``
(``px4_custom_mode.h``: main OFFBOARD 6, AUTO 4 with sub LOITER 3 / LAND 6 / TAKEOFF 2, POSCTL 3);
ArduCopter sends its mode number (``mode.h``: STABILIZE 0, GUIDED 4, LOITER 5, LAND 9). Each mode
has a :class:`Behaviour`, which is all the flight stack needs to know about it.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

__all__ = [
    "AutopilotKind",
    "Behaviour",
    "ModeSpec",
    "boot_mode",
    "find_mode",
    "mode_by_name",
    "modes_of",
]


class AutopilotKind(enum.Enum):
    """Whose semantics the MAVLink plant speaks."""

    PX4 = "px4"
    ARDUPILOT = "ardupilot"


class Behaviour(enum.Enum):
    """What a mode does with the vehicle.

    ``MANUAL`` modes need an RC transmitter; the SITL has none, so their throttle is zero (idle on
    the ground, a fall in the air). ``EXTERNAL`` obeys SET_ATTITUDE_TARGET and
    SET_POSITION_TARGET_LOCAL_NED. ``HOLD`` holds the position where it was entered (stays idle if
    landed). ``LAND`` descends, and the land detector disarms. ``TAKEOFF`` climbs, then holds.
    """

    MANUAL = "manual"
    EXTERNAL = "external"
    HOLD = "hold"
    LAND = "land"
    TAKEOFF = "takeoff"


@dataclass(frozen=True)
class ModeSpec:
    """One flight mode of one autopilot.

    Attributes:
        name: the autopilot's own name (``OFFBOARD``, ``AUTO_LOITER``, ``GUIDED``).
        custom_mode: HEARTBEAT ``custom_mode`` value in the autopilot's encoding.
        behaviour: what the mode does (see :class:`Behaviour`).
        armable: arming is allowed in this mode (ArduCopter refuses LAND and RTL; PX4 refuses
            manual modes without RC and LAND).
    """

    name: str
    custom_mode: int
    behaviour: Behaviour
    armable: bool = True

    @property
    def px4_main_mode(self) -> int:
        """PX4 main mode (bits 16–23 of ``custom_mode``)."""
        return (self.custom_mode >> 16) & 0xFF

    @property
    def px4_sub_mode(self) -> int:
        """PX4 sub mode (bits 24–31 of ``custom_mode``)."""
        return (self.custom_mode >> 24) & 0xFF


def _px4(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


_PX4_MODES = (
    ModeSpec("MANUAL", _px4(1), Behaviour.MANUAL, armable=False),
    ModeSpec("ALTCTL", _px4(2), Behaviour.MANUAL, armable=False),
    ModeSpec("POSCTL", _px4(3), Behaviour.MANUAL, armable=False),
    ModeSpec("AUTO_TAKEOFF", _px4(4, 2), Behaviour.TAKEOFF),
    ModeSpec("AUTO_LOITER", _px4(4, 3), Behaviour.HOLD),
    ModeSpec("AUTO_RTL", _px4(4, 5), Behaviour.LAND, armable=False),
    ModeSpec("AUTO_LAND", _px4(4, 6), Behaviour.LAND, armable=False),
    ModeSpec("ACRO", _px4(5), Behaviour.MANUAL, armable=False),
    ModeSpec("OFFBOARD", _px4(6), Behaviour.EXTERNAL),
    ModeSpec("STABILIZED", _px4(7), Behaviour.MANUAL, armable=False),
)

_ARDUPILOT_MODES = (
    ModeSpec("STABILIZE", 0, Behaviour.MANUAL),
    ModeSpec("ACRO", 1, Behaviour.MANUAL),
    ModeSpec("ALT_HOLD", 2, Behaviour.HOLD),
    ModeSpec("GUIDED", 4, Behaviour.EXTERNAL),
    ModeSpec("LOITER", 5, Behaviour.HOLD),
    ModeSpec("RTL", 6, Behaviour.LAND, armable=False),
    ModeSpec("LAND", 9, Behaviour.LAND, armable=False),
    ModeSpec("BRAKE", 17, Behaviour.HOLD, armable=False),
    ModeSpec("GUIDED_NOGPS", 20, Behaviour.EXTERNAL),
)


def modes_of(kind: AutopilotKind) -> tuple[ModeSpec, ...]:
    """Return every mode the emulated autopilot knows."""
    return _PX4_MODES if kind is AutopilotKind.PX4 else _ARDUPILOT_MODES


def boot_mode(kind: AutopilotKind) -> ModeSpec:
    """Return the mode after boot: PX4 POSCTL (its default without a mode switch), ArduCopter
    STABILIZE."""
    return mode_by_name(kind, "POSCTL" if kind is AutopilotKind.PX4 else "STABILIZE")


def mode_by_name(kind: AutopilotKind, name: str) -> ModeSpec:
    """Return the mode called ``name`` (the autopilot's spelling, case-insensitive).

    Raises:
        KeyError: the autopilot has no such mode.
    """
    for spec in modes_of(kind):
        if spec.name == name.upper():
            return spec
    raise KeyError(name)


def find_mode(kind: AutopilotKind, custom_mode: int) -> ModeSpec | None:
    """Return the mode a ``custom_mode`` value asks for, or None if there is none.

    PX4: the main mode AUTO with sub mode 0 (unspecified) means AUTO_LOITER, as PX4's commander
    reads it; every other main mode ignores the sub mode.
    """
    if kind is AutopilotKind.ARDUPILOT:
        return next((s for s in _ARDUPILOT_MODES if s.custom_mode == custom_mode), None)
    main = (custom_mode >> 16) & 0xFF
    sub = (custom_mode >> 24) & 0xFF
    if main == 4:
        sub = sub or 3
        return next((s for s in _PX4_MODES if s.custom_mode == _px4(4, sub)), None)
    return next((s for s in _PX4_MODES if s.px4_main_mode == main), None)
