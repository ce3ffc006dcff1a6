"""The take-off ramp (issue 15, item 12): lift off from the measured hover throttle, no slam.

Before the ramp the first take-off set-point asked for 0.93 throttle where 0.66 hovers; on a
vehicle whose profile says hover 0.80 while it hovers at 0.66 (the autopilot's MPC_THR_HOVER) the
take-off slammed full throttle and overshot the 0.55 m flight height by SLAM_OVERSHOOT_M.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.control import HybridController, MotionSetpoint
from rollocli.control.flying import FlyingSetpoint
from rollocli.control.takeoff import (
    TakeoffRamp,
    TakeoffShape,
    profile_with_hover,
    stopping_speed_m_s,
)
from rollocli.errors import ConfigError
from rollocli.geometry.shapes import Box
from rollocli.simulation import SimSession
from rollocli.vehicle import AttitudeTarget, Mode, StateEstimate

PROFILE = load_profile()
R = PROFILE.wheels.radius_m
G = 9.80665
FLIGHT_Z_M = 0.55  # the flight height `rollo sim open_floor --mobility fly-only` plans
#: The stated margin: how far above the asked height a take-off may rise. The take-off keeps its
#: climb rate up to the take-off height (the local planner needs it to climb on), so the margin
#: is the braking of a 1 m/s climb by the flying cascade (0.12–0.14 m with a right profile).
OVERSHOOT_MARGIN_M = 0.20
#: Measured before (seeds 1-3): the mismatched profile's take-off rose to 0.82-0.84 m and then
#: held 0.65 m, not 0.55 (its throttle is the wrong vehicle's).
SLAM_OVERSHOOT_M = 0.27


def _heavier(profile_hover: float) -> object:
    """The user's profile: the same vehicle believed heavier, so its hover throttle reads higher."""
    mass = dataclasses.replace(
        PROFILE.mass, total_kg=PROFILE.mass.total_kg * profile_hover / PROFILE.hover_throttle
    )
    return dataclasses.replace(PROFILE, mass=mass)


def _on_ground(t_s: float = 0.0) -> StateEstimate:
    return StateEstimate(
        t_s, np.array([0.0, 0.0, R]), np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3)
    )


def _flying_at(z_m: float) -> FlyingSetpoint:
    return FlyingSetpoint(np.array([0.0, 0.0, z_m]), np.zeros(3), np.zeros(3), 0.0)


def _hover_at(z_m: float) -> MotionSetpoint:
    return MotionSetpoint(
        0.0, np.array([0.0, 0.0, z_m]), np.zeros(3), np.zeros(3), yaw_rad=0.0, mode=Mode.FLYING
    )


def test_the_first_take_off_throttle_is_the_hover_throttle() -> None:
    controller = HybridController(PROFILE, Mode.ROLLING)
    first = controller.update(0.0, _hover_at(FLIGHT_Z_M), _on_ground(), R)
    assert controller.mode is Mode.TAKING_OFF
    assert first.throttle == pytest.approx(PROFILE.hover_throttle, abs=1e-9)
    later = controller.update(0.25, _hover_at(FLIGHT_Z_M), _on_ground(0.25), R)
    assert PROFILE.hover_throttle < later.throttle <= PROFILE.hover_throttle * (1 + 2.5 / G / 2)


def test_ceiling_rises_from_hover_and_is_off_for_a_take_off_in_the_air() -> None:
    ramp = TakeoffRamp(PROFILE, hover_throttle=0.5)
    sp = _flying_at(FLIGHT_Z_M)
    ramp.setpoint(10.0, sp, R)
    assert ramp.ceiling(10.0) == pytest.approx(0.5)
    assert ramp.ceiling(10.5) == pytest.approx(0.5 * (1 + 2.5 / G))
    slammed = AttitudeTarget(10.1, (0.0, 0.0, 0.0, 1.0), 1.0)
    assert ramp.limit(slammed).throttle == pytest.approx(ramp.ceiling(10.1))
    ramp.reset()
    ramp.setpoint(20.0, sp, 1.2)  # a landing turned back at 1.2 m
    assert ramp.ceiling(20.0) == 1.0


def test_climb_rate_ramps_up_by_velocity_not_by_a_running_z_reference() -> None:
    ramp = TakeoffRamp(PROFILE)
    sp = _flying_at(FLIGHT_Z_M)
    first = ramp.setpoint(0.0, sp, R)
    assert np.isnan(first.p_world_m[2])
    assert first.v_world_m_s[2] == 0.0
    rate = PROFILE.controller.mode.takeoff_climb_rate_m_s
    assert ramp.setpoint(0.25, sp, R).v_world_m_s[2] == pytest.approx(rate / 2)
    assert ramp.setpoint(1.0, sp, R).v_world_m_s[2] == pytest.approx(rate)


def test_profile_with_hover_scales_full_thrust_and_refuses_nonsense() -> None:
    scaled = profile_with_hover(PROFILE, 0.5)
    assert scaled.hover_throttle == pytest.approx(0.5)
    assert scaled.mass == PROFILE.mass
    for bad in (0.0, 1.0, float("nan")):
        with pytest.raises(ConfigError):
            profile_with_hover(PROFILE, bad)


@pytest.mark.parametrize(
    ("room_m", "brake_m_s2", "lag_s"), [(0.45, 1.0, 0.3), (0.05, 1.0, 0.3), (2.0, 2.5, 0.0)]
)
def test_the_stopping_speed_stops_in_the_room(
    room_m: float, brake_m_s2: float, lag_s: float
) -> None:
    v = stopping_speed_m_s(room_m, brake_m_s2, lag_s)
    # On at v for the lag, then braked at a: exactly the room.
    assert v * lag_s + v * v / (2 * brake_m_s2) == pytest.approx(room_m, rel=1e-12)
    if lag_s == 0.0:
        assert v == pytest.approx((2 * brake_m_s2 * room_m) ** 0.5)
    assert stopping_speed_m_s(0.0, brake_m_s2, lag_s) == 0.0
    assert stopping_speed_m_s(-0.1, brake_m_s2, lag_s) == 0.0


def test_the_climb_is_capped_by_the_room_left_and_the_room_is_forgotten_after() -> None:
    ramp = TakeoffRamp(PROFILE)
    sp = _flying_at(FLIGHT_Z_M)
    rate = PROFILE.controller.mode.takeoff_climb_rate_m_s
    shape = TakeoffShape()
    ramp.setpoint(0.0, sp, R)
    assert ramp.setpoint(1.0, sp, 0.4).v_world_m_s[2] == pytest.approx(rate)  # open sky
    ramp.limit_room(0.7)  # the centre may rise to 0.7 m above the surface
    want = stopping_speed_m_s(0.7 - 0.4, shape.brake_m_s2, shape.lag_s)
    assert want < rate
    assert ramp.setpoint(1.0, sp, 0.4).v_world_m_s[2] == pytest.approx(want)
    assert ramp.setpoint(1.1, sp, 0.7).v_world_m_s[2] == 0.0
    assert ramp.setpoint(1.1, sp, None).v_world_m_s[2] == pytest.approx(rate)  # no return
    ramp.reset()
    assert ramp.top_clearance_m is None
    ramp.setpoint(2.0, sp, R)
    assert ramp.setpoint(3.0, sp, 0.7).v_world_m_s[2] == pytest.approx(rate)


def test_sim_take_off_under_a_low_ceiling_stops_under_it() -> None:
    # A ceiling 0.845 m up: the envelope (0.225 m half height) may take its centre to 0.62 m.
    # The take-off ends at 0.5 m of clearance, and at its 1 m/s it used to rise to 0.645 m,
    # the wheels' tops (0.2 m above the centre) into the ceiling.
    ceiling_m = 0.845
    top_m = ceiling_m - 0.225
    ceiling = Box((0.0, 0.0, ceiling_m + 0.05), (4.0, 4.0, 0.1), name="ceiling")
    with SimSession(PROFILE, [ceiling], seed=1, initial_mode=Mode.ROLLING) as session:
        session.controller.takeoff.limit_room(top_m)  # what the autonomy's map gives it

        def source(t_s: float, estimate: StateEstimate, mode: Mode) -> MotionSetpoint:
            return _hover_at(FLIGHT_Z_M)

        session.control(source)
        session.run(3.0)
        a = session.trace.arrays()
        modes = set(session.trace.mode)
    assert "flying" in modes  # the take-off ended: the room holds its 0.5 m clearance
    assert float(a["p_world_m"][:, 2].max()) < top_m


def _peak_z(seed: int, controller_profile: object) -> tuple[float, float, set[str]]:
    """Roll on the plant (the true vehicle), asked to hover at 0.55 m by a controller built from
    ``controller_profile``; return the peak height, the mean height after 3 s and the modes."""
    with SimSession(PROFILE, seed=seed, initial_mode=Mode.ROLLING) as session:
        session.controller = HybridController(controller_profile, Mode.ROLLING)  # type: ignore[arg-type]

        def source(t_s: float, estimate: StateEstimate, mode: Mode) -> MotionSetpoint:
            return _hover_at(FLIGHT_Z_M)

        session.control(source)
        session.run(4.0)
        a = session.trace.arrays()
        modes = set(session.trace.mode)
    z = a["p_world_m"][:, 2]
    return float(z.max()), float(z[a["t_s"] > 3.0].mean()), modes


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_sim_take_off_from_the_measured_hover_does_not_overshoot(seed: int) -> None:
    """The plant hovers at 0.66; the user's profile says 0.80; the autopilot measured 0.66.

    ``rollo fly`` flies :func:`profile_with_hover` of the user's profile with the measured value.
    """
    wrong = _heavier(0.80)
    peak, settled, modes = _peak_z(seed, profile_with_hover(wrong, PROFILE.hover_throttle))  # type: ignore[arg-type]
    assert "flying" in modes
    assert peak - FLIGHT_Z_M <= OVERSHOOT_MARGIN_M
    assert abs(settled - FLIGHT_Z_M) < 0.06


def test_sim_take_off_with_the_right_profile_stays_within_the_margin() -> None:
    peak, settled, modes = _peak_z(1, PROFILE)
    assert "flying" in modes
    assert peak - FLIGHT_Z_M <= OVERSHOOT_MARGIN_M
    assert abs(settled - FLIGHT_Z_M) < 0.06
