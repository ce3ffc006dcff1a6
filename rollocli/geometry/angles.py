"""Angle maths on S¹."""

from __future__ import annotations

import math

__all__ = ["d_s1", "wrap_pi"]


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle into [-π, π)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def d_s1(target_rad: float, current_rad: float) -> float:
    """Signed shortest rotation from ``current_rad`` to ``target_rad`` on S¹ (the paper's d_S(1)).

    The result is in [-π, π): positive means turn counter-clockwise (ENU yaw increases).
    """
    return wrap_pi(target_rad - current_rad)
