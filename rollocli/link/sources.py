"""Pluggable sources the link reads from besides MAVLink: an external pose and a point cloud."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from rollocli.vehicle import PointCloud

__all__ = ["ExternalPose", "PointCloudSource", "PoseSource"]


@dataclass(frozen=True)
class ExternalPose:
    """A pose from outside the autopilot (VIO, motion capture, ORB-SLAM2), in rollo's frames.

    Attributes:
        t_s: time of the pose on the companion's clock (seconds).
        p_world_m: position ENU, metres.
        q_wb_xyzw: attitude FLU in ENU, scalar last.
        v_world_m_s: velocity ENU (None if the source has none).
        position_variance_m2: one variance for x, y, z (None: unknown).
        reset_counter: incremented by the source when its frame jumps.
    """

    t_s: float
    p_world_m: NDArray[np.float64] = field(repr=False)
    q_wb_xyzw: NDArray[np.float64] = field(repr=False)
    v_world_m_s: NDArray[np.float64] | None = field(default=None, repr=False)
    position_variance_m2: float | None = None
    reset_counter: int = 0


class PoseSource(Protocol):
    """Something that yields the latest external pose (or None when it has none)."""

    def latest_pose(self) -> ExternalPose | None: ...


class PointCloudSource(Protocol):
    """A lidar driver: yields its latest complete scan in the body frame (or None)."""

    def latest_scan(self) -> PointCloud | None: ...
