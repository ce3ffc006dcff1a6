"""Reference motions for experiments: a straight line, a square, a hover.

Each is a set-point source for :class:`~rollocli.autonomy.ControlLoop`. Rolling references use
the paper's law as it is meant to be used: the position set-point is a carrot a look-ahead
``L = v / pos_k_p`` ahead on the path of a point that advances at the reference speed, and no
heading is given, so ψ^d = atan2(e_y, e_x) steers towards the carrot (pure pursuit) and the
position loop's ^r v_x^d = pos_k_p·L is the reference speed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.config import Profile
from rollocli.control import MotionSetpoint
from rollocli.vehicle import Mode, StateEstimate

__all__ = ["PathReference", "cross_track_m", "square_path", "straight_path"]

Vec = NDArray[np.float64]


def straight_path(start_m: ArrayLike, heading_rad: float, length_m: float) -> Vec:
    """Two vertices (2, 3) of a straight path."""
    p0 = np.asarray(start_m, dtype=float)
    d = np.array([math.cos(heading_rad), math.sin(heading_rad), 0.0])
    return np.stack([p0, p0 + length_m * d])


def square_path(corner_m: ArrayLike, side_m: float, laps: int = 1) -> Vec:
    """Vertices (4·laps + 1, 3) of a counter-clockwise square starting east from ``corner_m``."""
    c = np.asarray(corner_m, dtype=float)
    unit = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float) * side_m
    pts = [c + unit[i % 4] for i in range(4 * laps)] + [c]
    return np.stack(pts)


def cross_track_m(path: Vec, points_m: ArrayLike) -> Vec:
    """Horizontal distance of each point (N, 3) to the nearest segment of the path (M, 3)."""
    p = np.asarray(points_m, dtype=float)[:, None, :2]
    a = path[:-1, None, :2].transpose(1, 0, 2)
    b = path[1:, None, :2].transpose(1, 0, 2)
    ab = b - a
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.sum(ab * ab, axis=-1), 0.0, 1.0)
    nearest = a + t[..., None] * ab
    return np.asarray(np.min(np.linalg.norm(p - nearest, axis=-1), axis=1))


@dataclass
class PathReference:
    """Follow a polyline at a constant speed, rolling or flying.

    Args:
        profile: for the rolling position gain (look-ahead) and nothing else.
        path_m: vertices (M, 3), ENU; z is used only when flying.
        speed_m_s: reference speed along the path.
        mode: ``Mode.ROLLING`` or ``Mode.FLYING``.
        t0_s: when the reference starts moving.
        yaw_rad: flying heading (None: along the path).
    """

    profile: Profile
    path_m: Vec
    speed_m_s: float
    mode: Mode = Mode.ROLLING
    t0_s: float = 0.0
    yaw_rad: float | None = None

    def __post_init__(self) -> None:
        seg = np.diff(self.path_m, axis=0)
        self._lengths = np.linalg.norm(seg, axis=1)
        self._cum = np.concatenate([[0.0], np.cumsum(self._lengths)])
        self.length_m = float(self._cum[-1])
        self.lookahead_m = self.speed_m_s / self.profile.controller.rolling.position.kp

    def duration_s(self) -> float:
        """Time the reference point needs for the whole path."""
        return self.length_m / self.speed_m_s

    def point(self, s_m: float) -> tuple[Vec, Vec]:
        """Position (3,) at arc length ``s_m`` (clamped) and the unit tangent there."""
        s = min(max(s_m, 0.0), self.length_m)
        i = min(int(np.searchsorted(self._cum, s, side="right")) - 1, len(self._lengths) - 1)
        u = (self.path_m[i + 1] - self.path_m[i]) / self._lengths[i]
        return self.path_m[i] + (s - self._cum[i]) * u, u

    def __call__(self, t_s: float, estimate: StateEstimate, mode: Mode) -> MotionSetpoint:
        """The set-point at ``t_s``."""
        s = self.speed_m_s * max(0.0, t_s - self.t0_s)
        done = s >= self.length_m
        if self.mode is Mode.ROLLING:
            p, _ = self.point(s + self.lookahead_m)
            if done:
                p, _ = self.point(self.length_m)
            return MotionSetpoint(t_s, p, np.zeros(3), np.zeros(3), None, None, False, self.mode)
        p, u = self.point(s)
        v = np.zeros(3) if done else self.speed_m_s * u
        yaw = self.yaw_rad if self.yaw_rad is not None else math.atan2(u[1], u[0])
        return MotionSetpoint(t_s, p, v, np.zeros(3), yaw, None, False, self.mode)


def as_path(points: Sequence[Sequence[float]]) -> Vec:
    """Vertices from a list of (x, y, z)."""
    return np.asarray(points, dtype=float).reshape(-1, 3)
