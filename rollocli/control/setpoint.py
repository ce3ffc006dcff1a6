"""The motion set-point the planners hand to the hybrid controller, and the rolling follower.

:func:`rolling_follow` turns a chosen local primitive into a rolling set-point: it decides
between an arc and a turn on the spot, which is where rolling spends most of its energy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.errors import RolloError
from rollocli.geometry import d_s1
from rollocli.vehicle import Mode

__all__ = [
    "SPOT_TURN_ERROR_RAD",
    "ArcFollowing",
    "MotionSetpoint",
    "SetpointError",
    "rolling_follow",
]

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
        arc_yaw_accel_rad_s2: the rolling follower's arc needs this yaw acceleration and no more:
            adaptive thrust then holds yaw authority for it only, whatever the heading error
            (None: a large error is a corner to follow now and gets all the yaw PD asks).
    """

    t_s: float
    p_world_m: Vec
    v_world_m_s: Vec
    a_world_m_s2: Vec
    yaw_rad: float | None = None
    yaw_rate_rad_s: float | None = None
    velocity_only: bool = False
    mode: Mode = Mode.ROLLING
    arc_yaw_accel_rad_s2: float | None = None

    def __post_init__(self) -> None:
        # Frozen: normalise the vectors once, at the boundary, so the controllers can trust them.
        object.__setattr__(self, "p_world_m", _vector3("p_world_m", self.p_world_m))
        object.__setattr__(self, "v_world_m_s", _vector3("v_world_m_s", self.v_world_m_s))
        object.__setattr__(self, "a_world_m_s2", _vector3("a_world_m_s2", self.a_world_m_s2))
        for name in ("yaw_rad", "yaw_rate_rad_s", "arc_yaw_accel_rad_s2"):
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


#: Past this heading error the follower stops and turns on the spot when it may not arc.
SPOT_TURN_ERROR_RAD = math.radians(25.0)


@dataclass(frozen=True)
class ArcFollowing:
    """How the rolling follower turns on an arc instead of on the spot.

    Attributes:
        max_error_rad: past this heading error to the carrot it turns on the spot even where an
            arc would be allowed (a carrot behind the axle is no arc).
        carrot_m: the carrot is the first point of the chosen primitive's course at least this
            far away (the course was checked for collisions; its end point was not all of it).
        lateral_accel_m_s2: least-radius speed limit ``v ≤ √(a_lat R)`` (no slip, no tip).
        yaw_rate_rad_s: ``v ≤ ω R``: the yaw rate the thrust's yaw authority holds on an arc.
        min_radius_m: arcs tighter than this turn on the spot instead (half the track and a
            margin: tighter, the inner wheel runs backwards and its resistance brakes the turn).
        min_speed_m_s: arcs slower than this turn on the spot instead.
        braking_m_s2: the speed falls as ``√(2 a d)`` within ``d`` of a stop.
        yaw_accel_rad_s2: the yaw acceleration an arc asks of the adaptive thrust (the set-point's
            ``arc_yaw_accel_rad_s2``).
    """

    max_error_rad: float = math.radians(70.0)
    carrot_m: float = 0.4
    lateral_accel_m_s2: float = 0.6
    yaw_rate_rad_s: float = 0.6
    min_radius_m: float = 0.36
    min_speed_m_s: float = 0.08
    braking_m_s2: float = 0.4
    yaw_accel_rad_s2: float = 0.4


def rolling_follow(
    t_s: float,
    p_world_m: NDArray[np.float64],
    yaw_rad: float,
    end_m: NDArray[np.float64],
    goal_m: NDArray[np.float64],
    speed_m_s: float,
    position_kp: float,
    *,
    course_m: NDArray[np.float64] | None = None,
    arc: ArcFollowing | None = None,
    stop_m: float | None = None,
    mode: Mode = Mode.ROLLING,
    min_speed_m_s: float = 0.0,
) -> MotionSetpoint:
    """The rolling set-point that follows a chosen local primitive: a carrot, or a turn on the spot.

    The paper's law steers ``ψ^d = atan2(e_y, e_x)`` onto a carrot ``L = v / pos_k_p`` ahead and
    rolls at ``^r v_x^d = v``; an explicit heading with no position error turns on the spot.

    * Without ``arc`` (the corridor is too tight, the primitive near a wall, or arcs are off): the
      carrot points at the primitive's end; past :data:`SPOT_TURN_ERROR_RAD` of heading error
      it stops and turns on the spot, else slows as cos²(error).
    * With ``arc`` and the primitive's ``course_m``: the carrot points at the course's first
      point ``arc.carrot_m`` away, so the vehicle rolls the primitive's curve. Pure pursuit of
      a point d away at heading error e rolls an arc of curvature ``κ = 2 sin e / d``; the speed
      is capped by ``√(a_lat / κ)`` and ``ω / κ``. Past ``arc.max_error_rad``, or below
      ``arc.min_speed_m_s``, it turns on the spot. A turn on the spot holds the thrust of the
      least-energy turn (≈ the paper's fixed thrust, :mod:`rollocli.power.turns`) for seconds;
      an arc costs the rolling power over its length.

    Args:
        t_s: time, seconds.
        p_world_m: (3,) the vehicle.
        yaw_rad: its heading.
        end_m: (3,) the chosen primitive's end point.
        goal_m: (3,) the local goal (the carrot never passes it).
        speed_m_s: the cruise speed of this stretch.
        position_kp: the rolling law's ``pos_k_p`` (carrot distance for a speed).
        course_m: (Q, 3) the chosen primitive's query points, start excluded.
        arc: arc-following limits, or None to turn on the spot past 25°.
        stop_m: with ``arc``, the distance to where the vehicle must stop (the path's end),
            None when the path goes on: then the carrot may pass the local goal, which is only
            0.6 m ahead (without ``arc`` the carrot stops at the local goal, as it always did).
        mode: the set-point's mode.
        min_speed_m_s: with ``arc``, the least speed of this set-point (the caller's last one
            less a step of gradual braking), unless a stop or a turn on the spot comes first.
    """
    p = np.asarray(p_world_m, dtype=float)
    to_goal = float(np.linalg.norm(np.asarray(goal_m, dtype=float) - p))
    target = np.asarray(end_m, dtype=float)
    if arc is not None and course_m is not None and len(course_m) > 0:
        pts = np.asarray(course_m, dtype=float).reshape(-1, 3)
        far = np.linalg.norm(pts[:, :2] - p[:2], axis=1) >= arc.carrot_m
        target = pts[int(np.argmax(far))] if far.any() else pts[-1]
    d = target[:2] - p[:2]
    dist = float(np.hypot(d[0], d[1]))
    if dist < 1e-6:
        return MotionSetpoint.hold(t_s, p, mode, yaw_rad=yaw_rad)
    heading_d = math.atan2(d[1], d[0])
    error = abs(d_s1(heading_d, yaw_rad))
    if arc is None:
        if error > SPOT_TURN_ERROR_RAD:
            return MotionSetpoint(t_s, p, np.zeros(3), np.zeros(3), heading_d, None, False, mode)
        speed = speed_m_s * math.cos(error) ** 2
    else:
        kappa = 2.0 * math.sin(error) / dist
        speed = speed_m_s * math.cos(error)
        if kappa > 1e-6:
            speed = min(
                speed, math.sqrt(arc.lateral_accel_m_s2 / kappa), arc.yaw_rate_rad_s / kappa
            )
        # Slowing down on an arc is gradual (``min_speed_m_s``, the last speed less a step of
        # braking), never above the cruise speed nor past a stop.
        speed = max(speed, min(min_speed_m_s, speed_m_s))
        if stop_m is not None:
            speed = min(speed, math.sqrt(2.0 * arc.braking_m_s2 * max(stop_m, 0.0)))
        too_tight = kappa * arc.min_radius_m > 1.0
        if error > arc.max_error_rad or too_tight or speed < arc.min_speed_m_s:
            return MotionSetpoint(t_s, p, np.zeros(3), np.zeros(3), heading_d, None, False, mode)
        to_goal = math.inf if stop_m is None else stop_m
    lookahead = min(speed / position_kp, to_goal)
    u = np.array([d[0] / dist, d[1] / dist, 0.0])
    accel = None if arc is None else arc.yaw_accel_rad_s2
    z3 = np.zeros(3)
    return MotionSetpoint(t_s, p + lookahead * u, z3, z3, None, None, False, mode, accel)
