"""The Vehicle interface and the state and set-point types shared by the plant and the link."""

from rollocli.vehicle.interface import Vehicle
from rollocli.vehicle.types import (
    AttitudeTarget,
    BatteryReading,
    ControlProfile,
    ImuReading,
    Mode,
    PointCloud,
    RangeReading,
    StateEstimate,
    WheelReading,
)

__all__ = [
    "AttitudeTarget",
    "BatteryReading",
    "ControlProfile",
    "ImuReading",
    "Mode",
    "PointCloud",
    "RangeReading",
    "StateEstimate",
    "Vehicle",
    "WheelReading",
]
