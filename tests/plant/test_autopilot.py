"""The emulated autopilot and mixer, without pybullet."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from rollocli.config import load_profile
from rollocli.geometry import quat_from_euler_xyzw, rotation_matrix_xyzw
from rollocli.plant.autopilot import Autopilot, Mixer
from rollocli.vehicle import AttitudeTarget, ControlProfile

PROFILE = load_profile()
LEVEL = (0.0, 0.0, 0.0, 1.0)


def _quat(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    q = quat_from_euler_xyzw(roll, pitch, yaw)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


@settings(max_examples=50, deadline=None)
@given(
    thrust=st.floats(20.0, 45.0),
    m=st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.1, 0.1)),
)
def test_mixer_round_trip_unsaturated(thrust: float, m: tuple[float, float, float]) -> None:
    mixer = Mixer(PROFILE)
    rotors = np.asarray(mixer.allocate(thrust, m))
    assert np.all(rotors > mixer.min_rotor_n)
    assert np.all(rotors < mixer.max_rotor_n)
    assert_allclose(mixer.wrench(rotors), [thrust, *m], atol=1e-9)


def test_mixer_signs_by_hand() -> None:
    mixer = Mixer(PROFILE)
    a = 0.25 / math.sqrt(2)
    # Front-left (+a, +a), front-right (+a, -a), rear-right, rear-left; spins +1, -1, +1, -1.
    # Only front-left pushing 1 N: M_x = y·T = +a, M_y = -x·T = -a, M_z = -s·k_m·T = -0.016.
    assert_allclose(mixer.wrench([1, 0, 0, 0]), [1, a, -a, -0.016], atol=1e-12)
    # Positive pitch moment (nose down): rear rotors push harder than the front ones.
    rotors = np.asarray(mixer.allocate(30.0, (0.0, 0.3, 0.0)))
    assert rotors[2] > rotors[0]
    assert rotors[3] > rotors[1]


def test_mixer_saturation_keeps_collective_then_roll_pitch() -> None:
    mixer = Mixer(PROFILE)
    rotors = np.asarray(mixer.allocate(12.6, (0.0, 3.0, 1.0)))  # far beyond 3.15 N per rotor
    assert np.all(rotors >= mixer.min_rotor_n - 1e-12)
    assert np.all(rotors <= mixer.max_rotor_n + 1e-12)
    wrench = mixer.wrench(rotors)
    assert_allclose(wrench[0], 12.6, atol=1e-9)
    assert wrench[2] > 0.0
    assert_allclose(wrench[3], 0.0, atol=1e-9)  # yaw dropped first: no room left
    assert_allclose(wrench[1], 0.0, atol=1e-9)


def test_flying_law_zero_error_gives_zero_moment() -> None:
    autopilot = Autopilot(PROFILE, 1 / 250)
    q = _quat(0.1, -0.2, 1.0)
    target = AttitudeTarget(0.0, q, PROFILE.hover_throttle)
    for _ in range(5):
        rotors = np.asarray(autopilot.update(target, q, (0.0, 0.0, 0.0)))
    assert_allclose(autopilot.moment_body_n_m, (0.0, 0.0, 0.0), atol=1e-12)
    assert_allclose(np.sum(rotors), PROFILE.weight_n, rtol=1e-12)


def test_flying_law_signs() -> None:
    autopilot = Autopilot(PROFILE, 1 / 250)
    # Target pitched nose down by 0.1 rad: positive body-y rate and moment.
    autopilot.update(AttitudeTarget(0.0, _quat(0.0, 0.1, 0.0), 0.6), LEVEL, (0.0, 0.0, 0.0))
    assert_allclose(autopilot.rate_setpoint_rad_s[1], 6.5 * 0.1, rtol=1e-3)
    assert autopilot.moment_body_n_m[1] > 0.0
    assert_allclose(autopilot.rate_setpoint_rad_s[0], 0.0, atol=1e-12)
    # Target yawed left by 0.1 rad: positive yaw rate, reduced by attitude_yaw / attitude = 2.8/6.5
    # blending, then times attitude_yaw.kp: 2.8 · (2.8/6.5 · 0.1).
    autopilot.update(AttitudeTarget(0.0, _quat(0.0, 0.0, 0.1), 0.6), LEVEL, (0.0, 0.0, 0.0))
    assert_allclose(autopilot.rate_setpoint_rad_s[2], 2.8 * 2.8 / 6.5 * 0.1, rtol=1e-3)


def test_rolling_yaw_moment_is_vertical_in_the_world() -> None:
    autopilot = Autopilot(PROFILE, 1 / 250)
    pitch = 0.3
    q = _quat(0.0, pitch, 0.0)
    target = AttitudeTarget(0.0, _quat(0.0, pitch, 0.2), 0.2, profile=ControlProfile.ROLLING)
    m_body = np.array(autopilot.rolling_moments(target, q, (0.0, 0.0, 0.0)))
    # Hand: rM_z = yaw.kp · 0.2 = 0.12 N·m; bM_x = -sin 0.3 · 0.12 = -0.03546, bM_z = 0.11464.
    assert_allclose(m_body, [-math.sin(pitch) * 0.12, 0.0, math.cos(pitch) * 0.12], atol=1e-12)
    m_world = rotation_matrix_xyzw(q) @ m_body
    assert_allclose(m_world, [0.0, 0.0, 0.12], atol=1e-12)


def test_rolling_pitch_law_by_hand() -> None:
    autopilot = Autopilot(PROFILE, 1 / 250)
    target = AttitudeTarget(0.0, _quat(0.0, 0.2, 0.0), 0.2, profile=ControlProfile.ROLLING)
    # θ = 0.05 nose down, pitching at 0.5 rad/s; one step of integral e·dt = 0.15/250.
    gains = PROFILE.controller.rolling.pitch
    assert (gains.kp, gains.ki, gains.kd) == (3.0, 0.5, 0.8)
    m = autopilot.rolling_moments(target, _quat(0.0, 0.05, 0.0), (0.0, 0.5, 0.0))
    assert_allclose(m[1], 3.0 * 0.15 - 0.8 * 0.5 + 0.5 * 0.15 / 250, rtol=1e-9)
    # Roll held level: rolled left-wing-up (positive roll) gives a negative roll moment.
    m = autopilot.rolling_moments(target, _quat(0.1, 0.2, 0.0), (0.0, 0.0, 0.0))
    assert_allclose(m[0], -1.0 * 0.1, atol=1e-6)


def test_integrators_reset_on_profile_change() -> None:
    autopilot = Autopilot(PROFILE, 1 / 250)
    rolling = AttitudeTarget(0.0, _quat(0.0, 0.2, 0.0), 0.3, profile=ControlProfile.ROLLING)
    for _ in range(100):
        autopilot.update(rolling, LEVEL, (0.0, 0.0, 0.0))
    assert autopilot._pitch_i > 0.0
    autopilot.update(AttitudeTarget(0.0, LEVEL, 0.7), LEVEL, (0.0, 0.0, 0.0))
    autopilot.update(rolling, LEVEL, (0.0, 0.0, 0.0))
    assert_allclose(autopilot._pitch_i, 0.2 / 250, rtol=1e-12)


def test_disarmed_gives_minimum_thrust() -> None:
    autopilot = Autopilot(PROFILE, 1 / 250)
    assert_allclose(autopilot.update(None, LEVEL, (0.0, 0.0, 0.0)), np.zeros(4))


@pytest.mark.parametrize("module", ["rollocli.plant.autopilot", "rollocli.plant"])
def test_autopilot_import_does_not_load_pybullet(module: str) -> None:
    code = f"import {module}, sys; assert 'pybullet' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
