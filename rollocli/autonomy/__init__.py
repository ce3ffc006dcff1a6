"""The pipeline that runs on any :class:`rollocli.vehicle.Vehicle`: plant or Pixhawk alike."""

from rollocli.autonomy.loop import ControlLoop, SetpointSource

__all__ = ["ControlLoop", "SetpointSource"]
