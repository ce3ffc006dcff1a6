"""The rolling follower: an arc along the primitive where allowed, else a turn on the spot."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.control.setpoint import (
    SPOT_TURN_ERROR_RAD,
    ArcFollowing,
    MotionSetpoint,
    rolling_follow,
)

KP = 0.8
P = np.array([0.0, 0.0, 0.2])


def _end(deg: float, r: float = 1.0) -> np.ndarray:
    a = math.radians(deg)
    return np.array([r * math.cos(a), r * math.sin(a), 0.2])


def _course(deg: float, radius: float = 0.5, n: int = 7) -> np.ndarray:
    """Points on a left arc of ``radius`` from P heading east, turning through ``deg``."""
    t = np.linspace(0.0, math.radians(deg), n + 1)[1:]
    return np.stack([radius * np.sin(t), radius * (1 - np.cos(t)), np.full(n, 0.2)], axis=1)


def _on_arc(
    course: np.ndarray, *, stop_m: float | None = None, min_speed_m_s: float = 0.0
) -> MotionSetpoint:
    """Follow ``course`` from P at 0.6 m/s towards its end, with arcs allowed."""
    return rolling_follow(
        0.0,
        P,
        0.0,
        course[-1],
        course[-1],
        0.6,
        KP,
        course_m=course,
        arc=ArcFollowing(),
        stop_m=stop_m,
        min_speed_m_s=min_speed_m_s,
    )


def test_without_arcs_it_turns_on_the_spot_past_25_degrees() -> None:
    sp = rolling_follow(0.0, P, 0.0, _end(30.0), _end(30.0), 0.6, KP)
    assert sp.yaw_rad == pytest.approx(math.radians(30.0))
    assert np.allclose(sp.p_world_m, P)  # no position to go to: on the spot
    sp = rolling_follow(0.0, P, 0.0, _end(20.0), _end(20.0), 0.6, KP)
    assert sp.yaw_rad is None
    # Slowed as cos²(20°): the carrot is v / kp ahead, but not past the local goal (1 m).
    speed = 0.6 * math.cos(math.radians(20.0)) ** 2
    assert np.linalg.norm(sp.p_world_m - P) == pytest.approx(speed / KP)
    assert math.radians(20.0) < SPOT_TURN_ERROR_RAD


def test_with_arcs_it_rolls_the_primitives_curve() -> None:
    course = _course(90.0)
    sp = _on_arc(course)
    # The end point is 45° off (a stop and turn without arcs); the carrot on the course is
    # the first point ≥ 0.4 m away, less than 30° off: an arc.
    assert sp.yaw_rad is None
    assert sp.arc_yaw_accel_rad_s2 == ArcFollowing().yaw_accel_rad_s2
    d = sp.p_world_m[:2] - P[:2]
    heading = math.atan2(d[1], d[0])
    assert 0.0 < heading < math.radians(30.0)
    # Speed capped by the pursuit arc's yaw rate: v ≤ ω / κ, κ = 2 sin e / dist.
    far = course[np.argmax(np.linalg.norm(course[:, :2] - P[:2], axis=1) >= 0.4)]
    dist = float(np.linalg.norm(far[:2] - P[:2]))
    kappa = 2 * math.sin(heading) / dist
    rate = ArcFollowing().yaw_rate_rad_s
    expected = min(0.6 * math.cos(heading), math.sqrt(0.6 / kappa), rate / kappa)
    assert np.linalg.norm(d) == pytest.approx(expected / KP, rel=1e-6)


def test_arcs_tighter_than_the_least_radius_turn_on_the_spot() -> None:
    course = _course(170.0, radius=0.25)
    sp = _on_arc(course)
    assert sp.yaw_rad is not None


def test_stop_distance_brakes_and_stops_the_carrot() -> None:
    course = _course(10.0, radius=5.0)
    free = _on_arc(course)
    near = _on_arc(course, stop_m=0.1)
    assert np.linalg.norm(near.p_world_m - P) < np.linalg.norm(free.p_world_m - P)
    # √(2 · 0.4 · 0.1) = 0.283 m/s, and the carrot stops at the 0.1 m stop.
    assert np.linalg.norm(near.p_world_m - P) <= 0.1 + 1e-9


def test_on_an_arc_it_slows_gradually_but_still_stops() -> None:
    # A 90° course the carrot is well off: alone the follower would drop the speed at once
    # (cos e, the arc's yaw-rate cap); with the last speed as a floor it slows gradually.
    course = _course(90.0, radius=0.6)
    alone = _on_arc(course)
    floored = _on_arc(course, min_speed_m_s=0.55)
    assert np.linalg.norm(alone.p_world_m - P) * KP < 0.5
    assert np.linalg.norm(floored.p_world_m - P) * KP == pytest.approx(0.55)
    # Never past a stop: 5 cm from the path's end the carrot brakes whatever the floor.
    stopping = _on_arc(course, stop_m=0.05, min_speed_m_s=0.55)
    assert np.linalg.norm(stopping.p_world_m - P) * KP < 0.25
