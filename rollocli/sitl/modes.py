"""What each emulated flight mode does: a :class:`Behaviour` per mode of the MAVLink vocabulary.

The modes' names and ``custom_mode`` numbers are :mod:`rollocli.mavlink.vocabulary`'s (taken from
pymavlink); which of them the sitl offers, what each does and whether it can be armed in are each
autopilot's own (:mod:`rollocli.sitl.px4`, :mod:`rollocli.sitl.ardupilot`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, fields

from rollocli.mavlink.vocabulary import Autopilot, AutopilotMode, mode_by_name

__all__ = ["Behaviour", "ModeSpec", "spec"]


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


@dataclass(frozen=True, kw_only=True)
class ModeSpec(AutopilotMode):
    """One flight mode of one emulated autopilot: the vocabulary's mode (its name and numbers)
    and what the sitl does in it.

    Attributes:
        behaviour: what the mode does (see :class:`Behaviour`).
        armable: arming is allowed in this mode (ArduCopter refuses LAND and RTL; PX4 refuses
            manual modes without RC and LAND).
        positional: entering the mode needs a valid position (HOLD, EXTERNAL and TAKEOFF modes
            do, except ArduCopter's GUIDED_NOGPS).
    """

    behaviour: Behaviour
    armable: bool = True
    positional: bool = False


def spec(
    autopilot: Autopilot,
    name: str,
    behaviour: Behaviour,
    *,
    armable: bool = True,
    positional: bool | None = None,
) -> ModeSpec:
    """The mode ``name`` of ``autopilot`` with its behaviour here.

    ``positional`` defaults to whether the behaviour holds, follows or climbs to a position.
    """
    if positional is None:
        positional = behaviour in (Behaviour.HOLD, Behaviour.EXTERNAL, Behaviour.TAKEOFF)
    mode = mode_by_name(autopilot, name)
    return ModeSpec(
        **{f.name: getattr(mode, f.name) for f in fields(AutopilotMode)},
        behaviour=behaviour,
        armable=armable,
        positional=positional,
    )
