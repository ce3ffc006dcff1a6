"""Sensor noise models of the plant (numpy only): seeded noise, odometry drift, encoders.

The estimate follows VIO fused with the IMU in an EKF: it is the truth delayed by
``estimator.latency_s``, expressed in an *odom* frame that drifts from the map (world) frame by a
random walk in position and yaw, plus white noise. The map → odom transform is
``p_map = p_drift + Rz(yaw_drift) p_odom``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["NoiseStream", "OdomDrift", "OdomOffset", "quantise_angle"]


class NoiseStream:
    """Standard-normal samples drawn in blocks from one generator (cheap per call).

    Args:
        rng: the seeded generator (owned by the plant).
        width: samples per call.
        block: calls per refill.
    """

    def __init__(self, rng: np.random.Generator, width: int, block: int = 1000) -> None:
        self._rng = rng
        self._width = width
        self._block = block
        self._rows: list[list[float]] = []
        self._i = 0

    def next(self) -> list[float]:
        """Return ``width`` fresh N(0, 1) samples."""
        if self._i >= len(self._rows):
            self._rows = self._rng.standard_normal((self._block, self._width)).tolist()
            self._i = 0
        row = self._rows[self._i]
        self._i += 1
        return row


@dataclass(frozen=True)
class OdomOffset:
    """The map → odom transform of the drifting estimate at ``t_s``.

    Attributes:
        t_s: plant time.
        p_map_odom_m: (3,) odom origin in the map (world) frame.
        yaw_map_odom_rad: odom's heading in the map frame.
    """

    t_s: float
    p_map_odom_m: NDArray[np.float64]
    yaw_map_odom_rad: float

    @property
    def q_map_odom_xyzw(self) -> NDArray[np.float64]:
        """Rotation map ← odom, scalar last."""
        half = self.yaw_map_odom_rad / 2.0
        return np.array([0.0, 0.0, math.sin(half), math.cos(half)])


class OdomDrift:
    """Random-walk drift of the odom frame in position (3 axes) and yaw.

    Args:
        drift_m_per_sqrt_s: position random-walk density.
        yaw_drift_rad_per_sqrt_s: yaw random-walk density.
        noise: a 4-wide :class:`NoiseStream`.
    """

    def __init__(
        self, drift_m_per_sqrt_s: float, yaw_drift_rad_per_sqrt_s: float, noise: NoiseStream
    ) -> None:
        self._sigma_p = drift_m_per_sqrt_s
        self._sigma_yaw = yaw_drift_rad_per_sqrt_s
        self._noise = noise
        self.p_m = [0.0, 0.0, 0.0]
        self.yaw_rad = 0.0

    def step(self, dt_s: float) -> None:
        """Advance the random walk by ``dt_s``."""
        n = self._noise.next()
        root = math.sqrt(dt_s)
        for i in range(3):
            self.p_m[i] += self._sigma_p * root * n[i]
        self.yaw_rad += self._sigma_yaw * root * n[3]

    def to_odom(
        self, p_world_m: tuple[float, float, float], v_world_m_s: tuple[float, float, float]
    ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """Express a world position and velocity in the odom frame."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        dx, dy, dz = (p_world_m[i] - self.p_m[i] for i in range(3))
        p = (c * dx + s * dy, -s * dx + c * dy, dz)
        v = (
            c * v_world_m_s[0] + s * v_world_m_s[1],
            -s * v_world_m_s[0] + c * v_world_m_s[1],
            v_world_m_s[2],
        )
        return p, v


def quantise_angle(angle_rad: float, ticks_per_rev: int) -> float:
    """Return the angle an incremental encoder of ``ticks_per_rev`` reports (floor to a tick)."""
    tick = 2.0 * math.pi / ticks_per_rev
    return math.floor(angle_rad / tick) * tick
