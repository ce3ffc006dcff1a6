"""The pybullet plant as a MAVLink vehicle with PX4 or ArduPilot semantics (``rollo sitl``).

This is how ``rollo fly`` is tested end to end without hardware: :class:`MavlinkPlant` runs the
plant in real time and speaks MAVLink 2 as the autopilot. Importing this package loads neither
pymavlink nor pybullet; :class:`MavlinkPlant` does, when built.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from rollocli.link.sitl.flight import (
    AttitudeCommand,
    CommandResult,
    FlightStack,
    LandedState,
    Outcome,
    PositionCommand,
)
from rollocli.link.sitl.modes import AutopilotKind, Behaviour, ModeSpec, find_mode, mode_by_name
from rollocli.link.sitl.params import Param, ParamTable, ParamType, default_params

if TYPE_CHECKING:
    from rollocli.link.sitl.server import MavlinkPlant, SitlStatus

__all__ = [
    "AttitudeCommand",
    "AutopilotKind",
    "Behaviour",
    "CommandResult",
    "FlightStack",
    "LandedState",
    "MavlinkPlant",
    "ModeSpec",
    "Outcome",
    "Param",
    "ParamTable",
    "ParamType",
    "PositionCommand",
    "SitlStatus",
    "default_params",
    "find_mode",
    "mode_by_name",
]


def __getattr__(name: str) -> Any:
    if name in ("MavlinkPlant", "SitlStatus"):
        from rollocli.link.sitl import server  # noqa: PLC0415 - keep pymavlink/pybullet lazy

        return getattr(server, name)
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
