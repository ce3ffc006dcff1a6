"""The motion set-point the planners hand to the hybrid controller."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.errors import RolloError
from rollocli.vehicle import Mode

__all__ = ["MotionSetpoint", "SetpointError"]

Vec = NDArray[np.float64]


class SetpointError(RolloError):
    """A set-point is malformed: a vector of the wrong shape or a non-finite value.

    Args:
        field: the offending field (``p_world_m``).
        message: what was expected and what came.
    """

    exit_code = 1

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"set-point {field}: {message}")


def _vector3(name: str, value: ArrayLike) -> Vec:
    v = np.array(value, dtype=float).reshape(-1)
    if v.shape != (3,):
        raise SetpointError(name, f"expected 3 values, got shape {np.shape(value)}")
    if not np.all(np.isfinite(v)):
        raise SetpointError(name, f"expected finite values, got {v.tolist()}")
    v.setflags(write=False)
    return v


@dataclass(frozen=True)
class MotionSetpoint:
    """A point of the planned motion: the paper's desired state ``x^d`` plus feed-forward ``x^ff``.

    Attributes:
        t_s: time the set-point is for, seconds on the vehicle's clock.
        p_world_m: desired position ``^w p^d`` (3,), ENU, metres. While rolling only x, y are
            used (``^w p_g^d``); ignored when ``velocity_only`` or the estimate is invalid.
        v_world_m_s: feed-forward velocity ``^w v^ff`` (3,), ENU, m/s.
        a_world_m_s2: feed-forward acceleration ``^w a^ff`` (3,), ENU, m/s² (used by the flying
            cascade; the paper's rolling law has no acceleration feed-forward).
        yaw_rad: desired heading ``^w ψ^d`` (ENU, 0 = east, counter-clockwise positive), or None:
            while rolling the law then picks ``ψ^d = atan2(e_y, e_x)``; while flying it holds the
            heading it has.
        yaw_rate_rad_s: yaw-rate feed-forward passed across the boundary, or None.
        velocity_only: localization-free tracking (paper, "Localization-free robustness"): track
            ``v_world_m_s`` only and drop every position term.
        mode: the mobility mode the planner wants (the paper's ``s``): ``Mode.ROLLING`` (ground)
            or ``Mode.FLYING`` (aerial). ``TAKING_OFF`` counts as aerial, ``LANDING`` as ground.
    """

    t_s: float
    p_world_m: Vec
    v_world_m_s: Vec
    a_world_m_s2: Vec
    yaw_rad: float | None = None
    yaw_rate_rad_s: float | None = None
    velocity_only: bool = False
    mode: Mode = Mode.ROLLING

    def __post_init__(self) -> None:
        # Frozen: normalise the vectors once, at the boundary, so the controllers can trust them.
        object.__setattr__(self, "p_world_m", _vector3("p_world_m", self.p_world_m))
        object.__setattr__(self, "v_world_m_s", _vector3("v_world_m_s", self.v_world_m_s))
        object.__setattr__(self, "a_world_m_s2", _vector3("a_world_m_s2", self.a_world_m_s2))
        for name in ("yaw_rad", "yaw_rate_rad_s"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise SetpointError(name, f"expected a finite number or None, got {value}")

    @classmethod
    def hold(
        cls,
        t_s: float,
        p_world_m: ArrayLike,
        mode: Mode = Mode.ROLLING,
        yaw_rad: float | None = None,
    ) -> MotionSetpoint:
        """Make a set-point that holds a position (zero feed-forward).

        Args:
            t_s: time, seconds.
            p_world_m: position to hold (3,), ENU, metres.
            mode: mobility mode wanted.
            yaw_rad: heading to hold, or None.
        """
        zeros = np.zeros(3)
        return cls(
            t_s, np.asarray(p_world_m, dtype=float), zeros, zeros, yaw_rad, None, False, mode
        )

    @classmethod
    def velocity(
        cls,
        t_s: float,
        v_world_m_s: ArrayLike,
        mode: Mode = Mode.ROLLING,
        yaw_rad: float | None = None,
    ) -> MotionSetpoint:
        """Make a localization-free set-point that tracks a velocity only.

        Args:
            t_s: time, seconds.
            v_world_m_s: velocity to track (3,), ENU, m/s.
            mode: mobility mode wanted.
            yaw_rad: heading to hold, or None.
        """
        zeros = np.zeros(3)
        return cls(
            t_s, zeros, np.asarray(v_world_m_s, dtype=float), zeros, yaw_rad, None, True, mode
        )

    @property
    def wants_ground(self) -> bool:
        """True when the planner wants the ground (rolling or landing)."""
        return self.mode in (Mode.ROLLING, Mode.LANDING)
