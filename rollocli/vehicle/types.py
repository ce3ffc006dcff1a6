"""Values that cross the vehicle interface. Units and frames are in every field name.

World ENU, body FLU, quaternions scalar-last (``_xyzw``). Times are seconds on the vehicle's clock
(simulated time in the plant, the autopilot's boot time mapped by TIMESYNC on hardware).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "AttitudeTarget",
    "BatteryReading",
    "ControlProfile",
    "ImuReading",
    "Mode",
    "PointCloud",
    "RangeReading",
    "StateEstimate",
    "WheelReading",
]


class Mode(enum.Enum):
    """Mobility state of the hybrid mode manager (paper: s ∈ {g, a} plus the transitions)."""

    ROLLING = "rolling"
    TAKING_OFF = "taking_off"
    FLYING = "flying"
    LANDING = "landing"


class ControlProfile(enum.Enum):
    """Which attitude law the autopilot below the boundary runs.

    In the plant's emulated autopilot ``ROLLING`` selects the paper's pitch PID and yaw PD rotated
    into body M_x, M_z; on hardware the autopilot's own attitude loop serves both and the link
    ignores this hint.
    """

    FLYING = "flying"
    ROLLING = "rolling"


@dataclass(frozen=True)
class AttitudeTarget:
    """The autopilot boundary: what PX4 offboard / ArduPilot guided take as SET_ATTITUDE_TARGET.

    Attributes:
        t_s: time the set-point was made.
        q_wb_xyzw: desired attitude, FLU body in ENU world, scalar last.
        throttle: collective thrust normalised the way PX4 (MPC_THR_HOVER) and ArduPilot
            (MOT_THST_HOVER) do: 0..1 of full thrust, with the profile's hover throttle at hover.
        yaw_rate_rad_s: optional yaw-rate feed-forward (ENU, counter-clockwise positive).
        profile: the attitude law hint (see :class:`ControlProfile`).
    """

    t_s: float
    q_wb_xyzw: tuple[float, float, float, float]
    throttle: float
    yaw_rate_rad_s: float | None = None
    profile: ControlProfile = ControlProfile.FLYING


@dataclass(frozen=True)
class StateEstimate:
    """The navigation estimate (EKF) the autonomy runs on.

    ``valid`` is False while localization is lost: position is then unusable, velocity and
    attitude still are (paper, "Localization-free robustness").
    """

    t_s: float
    p_world_m: NDArray[np.float64]
    v_world_m_s: NDArray[np.float64]
    q_wb_xyzw: NDArray[np.float64]
    w_body_rad_s: NDArray[np.float64]
    valid: bool = True


@dataclass(frozen=True)
class ImuReading:
    """Body-frame gyro and specific force."""

    t_s: float
    gyro_body_rad_s: NDArray[np.float64]
    accel_body_m_s2: NDArray[np.float64]


@dataclass(frozen=True)
class RangeReading:
    """One height sensor sample. ``range_m`` is None when out of range (no return)."""

    t_s: float
    range_m: float | None


@dataclass(frozen=True)
class WheelReading:
    """Wheel encoders: accumulated angle and rate of the left and right wheel."""

    t_s: float
    angle_rad: tuple[float, float]
    rate_rad_s: tuple[float, float]


@dataclass(frozen=True)
class BatteryReading:
    """What a Pixhawk power module reports. ``current_a`` positive while discharging."""

    t_s: float
    voltage_v: float
    current_a: float | None
    remaining: float | None = None

    @property
    def power_w(self) -> float | None:
        """Electrical power V·I, or None without a current sensor."""
        return None if self.current_a is None else self.voltage_v * self.current_a


@dataclass(frozen=True)
class PointCloud:
    """A lidar scan: points in the **body** frame (metres) and the pose it was taken at."""

    t_s: float
    points_body_m: NDArray[np.float64] = field(repr=False)
    ray_count: int = 0
