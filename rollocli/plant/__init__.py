"""The pybullet plant: world, vehicle model, rotors, wheels, battery and sensors.

This package is rollo's only pybullet user. Importing it (or :mod:`rollocli.plant.autopilot`, the
pure-numpy emulated autopilot) does not load pybullet; :class:`Plant` is imported lazily.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from rollocli.plant.autopilot import Autopilot, Mixer
from rollocli.plant.sensors import OdomOffset

if TYPE_CHECKING:
    from rollocli.plant.vehicle import Plant

__all__ = ["Autopilot", "Mixer", "OdomOffset", "Plant"]


def __getattr__(name: str) -> Any:
    if name == "Plant":
        from rollocli.plant.vehicle import Plant  # noqa: PLC0415 - keep pybullet lazy

        return Plant
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
