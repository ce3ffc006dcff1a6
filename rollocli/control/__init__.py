"""The controller above the autopilot boundary: flying cascade, rolling law, hybrid mode manager.

:class:`HybridController` turns a planner's :class:`MotionSetpoint` and the state estimate into a
:class:`rollocli.vehicle.AttitudeTarget` at ``profile.rates.controller_hz``. This package imports
neither pybullet, pymavlink nor matplotlib.
"""

from rollocli.control.flying import FlyingController, FlyingTerms
from rollocli.control.hybrid import HybridController
from rollocli.control.modes import ModeManager
from rollocli.control.rolling import RollingController, RollingTerms
from rollocli.control.setpoint import MotionSetpoint, SetpointError

__all__ = [
    "FlyingController",
    "FlyingTerms",
    "HybridController",
    "ModeManager",
    "MotionSetpoint",
    "RollingController",
    "RollingTerms",
    "SetpointError",
]
