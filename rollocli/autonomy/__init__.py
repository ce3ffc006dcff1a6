"""The pipeline that runs on any :class:`rollocli.vehicle.Vehicle`: plant or Pixhawk alike."""

from rollocli.autonomy.loop import ControlLoop, SetpointSource
from rollocli.autonomy.realtime import run_mission

__all__ = ["ControlLoop", "SetpointSource", "run_mission"]
