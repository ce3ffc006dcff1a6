"""The energy rules of the rolling law and the landing: each one can fail on the old behaviour."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.control import HybridController, MotionSetpoint
from rollocli.control.rolling import (
    ARC_RATE_MAX_RAD_S,
    FORCE_ACCEL_CAP_M_S2,
    RollingController,
)
from rollocli.power.landing import TOUCHDOWN_RAMP_S, landed_hold_j
from rollocli.vehicle import Mode
from tests.control.control_support import DT_S, profile, state


def _arc_carrot_60deg() -> MotionSetpoint:
    """A carrot 1 m ahead at 60° off the heading, on an arc the follower asks 0.4 rad/s² for."""
    return MotionSetpoint(
        0.0,
        np.array([0.5, math.sqrt(3) * 0.5, 0.2]),
        np.zeros(3),
        np.zeros(3),
        arc_yaw_accel_rad_s2=0.4,
    )


def test_a_sudden_slowing_does_not_ask_the_full_rolling_thrust() -> None:
    # The velocity loop asks 1.5 m/s² for a 1 m/s step down; the force rule holds thrust for at
    # most FORCE_ACCEL_CAP_M_S2 of it (the old rule went to the 12.6 N ceiling).
    law = RollingController(profile(), thrust_mode="adaptive")
    big = law.adaptive_thrust_n(-1.5)
    capped = law.adaptive_thrust_n(-FORCE_ACCEL_CAP_M_S2)
    assert big == pytest.approx(capped)
    assert big < 0.7 * profile().controller.rolling.thrust.fixed_n
    assert law.adaptive_thrust_n(-0.2) < capped  # below the cap it still follows the need


def test_an_arc_turns_with_a_rate_profile_and_a_bounded_lead() -> None:
    # A 60° heading error on an arc: the heading set-point leads by no more than the error whose
    # P term the arc's yaw acceleration holds, and the yaw-rate feed-forward is the profile that
    # stops on the heading at that acceleration.
    prof = profile()
    law = RollingController(prof, thrust_mode="adaptive")
    # The follower asks 0.4 rad/s² at most; the law gives an arc what the floor thrust holds.
    accel = min(0.4, law.arc_yaw_accel_rad_s2)
    carrot = _arc_carrot_60deg()
    target = law.update(0.0, carrot, state((0.0, 0.0, 0.2), (0.3, 0.0, 0.0)))
    terms = law.last_terms
    assert terms is not None
    lead = prof.mass.izz_kg_m2 * accel / prof.controller.rolling.yaw.kp
    assert terms.yaw_desired_rad == pytest.approx(lead)
    expected = min(math.sqrt(2.0 * accel * math.radians(60.0)), ARC_RATE_MAX_RAD_S)
    assert target.yaw_rate_rad_s == pytest.approx(expected)
    # Without the arc's acceleration (a corner to follow now) the law is the paper's.
    law.reset()
    plain = MotionSetpoint(0.0, carrot.p_world_m, np.zeros(3), np.zeros(3))
    target = law.update(0.0, plain, state((0.0, 0.0, 0.2), (0.3, 0.0, 0.0)))
    assert target.yaw_rate_rad_s is None
    assert law.last_terms is not None
    assert law.last_terms.yaw_desired_rad == pytest.approx(math.radians(60.0))


def test_the_pitch_rule_holds_room_for_the_moment_the_pitch_pd_asks() -> None:
    # The pitch PD below the boundary asks θk_p e_θ − θk_d θ̇ (plant/autopilot.py). A pitch 10°
    # short of θ^d and closing at 37.5°/s asks 3 · 0.1745 − 0.8 · 0.6545 = 0: no room to hold
    # (the old rule, the terms' magnitudes, held 1.5 · 1.05 N·m / 0.1768 m = 8.9 N for it).
    prof = profile()
    law = RollingController(prof, thrust_mode="adaptive")
    gains = prof.controller.rolling.pitch
    e = math.radians(10.0)
    closing = gains.kp * e / gains.kd
    assert law.adaptive_thrust_n(0.0, pitch_error_rad=e, pitch_rate_rad_s=closing) == 4.0
    # Moving away from θ^d at that rate the moment is both terms: 1.05 N·m → 1.5 · 5.92 N.
    a = prof.frame.arm_length_m / math.sqrt(2.0)
    away = 1.5 * 2.0 * gains.kp * e / a
    assert law.adaptive_thrust_n(
        0.0, pitch_error_rad=e, pitch_rate_rad_s=-closing
    ) == pytest.approx(away, rel=1e-12)
    assert away == pytest.approx(8.88, abs=0.01)


def test_an_arc_turns_with_the_yaw_authority_the_floor_thrust_already_has() -> None:
    # Hand-derived: k_m · floor · (1 − 1/margin) / I_zz = 0.016 · 4 · (1/3) / 0.14 rad/s².
    prof = profile()
    law = RollingController(prof, thrust_mode="adaptive")
    assert law.arc_yaw_accel_rad_s2 == pytest.approx(0.016 * 4.0 / 3.0 / 0.14, rel=1e-12)
    # A 60° error on an arc with nothing else to push: the thrust stays at the floor (the old
    # rule held I_zz · 0.4 / (0.7 k_m) = 5 N for it), and the heading still turns that way.
    carrot = _arc_carrot_60deg()
    law.update(0.0, carrot, state((0.0, 0.0, 0.2), (0.3, 0.0, 0.0)))
    terms = law.last_terms
    assert terms is not None
    assert terms.thrust_n == pytest.approx(prof.controller.rolling.thrust.floor_n)
    assert terms.yaw_desired_rad > 0.0


def _landing(ctrl: HybridController, t_s: float, clearance: float) -> float:
    sp = MotionSetpoint.hold(t_s, (0.0, 0.0, 0.2), Mode.ROLLING)
    z = clearance
    return ctrl.update(t_s, sp, state((0.0, 0.0, z), t_s=t_s), clearance).throttle


def test_a_landing_lets_the_thrust_down_once_on_its_wheels() -> None:
    prof = profile()
    ctrl = HybridController(prof, initial_mode=Mode.FLYING)
    radius = prof.wheels.radius_m
    t = 0.0
    airborne = _landing(ctrl, t, 0.6)  # the ground wanted: landing begins
    assert ctrl.mode is Mode.LANDING
    assert airborne > 0.5 * prof.hover_throttle
    t += DT_S
    throttles = []
    while t < TOUCHDOWN_RAMP_S + 0.2:
        throttles.append(_landing(ctrl, t, radius))
        t += DT_S
    floor = prof.controller.rolling.thrust.floor_n / prof.rotors.max_thrust_total_n
    assert ctrl.mode is Mode.LANDING  # still the paper's one-second hold
    assert throttles[-1] == pytest.approx(floor)
    assert throttles[0] > 2.0 * floor  # a ramp, not a cut
    # A bounce (clearance off the wheel radius) gives the cascade its throttle back at once.
    bounced = _landing(ctrl, t, radius + 0.2)
    assert bounced > 2.0 * floor


def test_the_landed_hold_costs_the_ramp_then_the_floor() -> None:
    prof = profile()
    hover_w = 970.0
    hold = landed_hold_j(prof, hover_w, 1.0)
    assert hold < 0.3 * hover_w  # the old model held hover power for the whole second
    assert hold > landed_hold_j(prof, hover_w, 0.5)
