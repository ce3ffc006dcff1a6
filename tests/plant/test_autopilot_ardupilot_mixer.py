"""ArduCopter's mixer as the sim models it, against values worked by hand from ArduPilot's source.

The formulas (``AP_MotorsMatrix::output_armed_stabilizing``, ``AC_AttitudeControl_Multi::
get_throttle_avg_max``), for a quad X with ArduPilot's factors ±0.5 per axis, the profile's hover
throttle h = 4.231 · 9.80665 / 62.5 = 0.66388 and ``ATC_THR_MIX_MAX`` 0.5:

* ``throttle_avg_max = max(thr, thr·0.5 + h·0.5)``: 0.43194 at thr 0.2;
* yaw is allowed up to the room at ``best = min(0.5, throttle_avg_max)``: ``best / 0.5`` on the
  motors it lowers, ``(1 − best) / 0.5`` on those it raises, never below ``MOT_YAW_HEADROOM``;
* the collective is ``max(thr, −rpy_low)`` while the outputs fit, so a yaw of 0.6 at thr 0.2
  lowers two motors by 0.3 and so lifts the collective to 0.3.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rollocli.config import load_profile
from rollocli.config.profile import EmulatedAutopilot
from rollocli.errors import ConfigError
from rollocli.plant.autopilot import ArduCopterMixer, Autopilot, Mixer, ardupilot_params
from rollocli.vehicle import AttitudeTarget, ControlProfile

PROFILE = load_profile()
HOVER = 4.231 * 9.80665 / 62.5
AVG_MAX_AT_02 = 0.2 * 0.5 + HOVER * 0.5  # 0.43194


def _raised(out: list[float], yaw_sign: float) -> list[float]:
    """The motors a positive ArduPilot yaw input raises (yaw factor > 0), then the others."""
    mixer = ArduCopterMixer(PROFILE)
    up = [v for v, f in zip(out, mixer.factors, strict=True) if f[2] * yaw_sign > 0]
    down = [v for v, f in zip(out, mixer.factors, strict=True) if f[2] * yaw_sign < 0]
    return up + down


def test_factors_and_unit_moments_by_hand() -> None:
    mixer = ArduCopterMixer(PROFILE)
    # Rotors front-left, front-right, rear-right, rear-left; spins +1, -1, +1, -1 (profile).
    assert mixer.factors == [
        [0.5, -0.5, -0.5],
        [-0.5, -0.5, 0.5],
        [-0.5, 0.5, -0.5],
        [0.5, 0.5, 0.5],
    ]
    arm = 0.25 / np.sqrt(2.0)
    # One unit of roll: ±0.5 of 15.625 N on each rotor at ±0.1768 m: 4 · 0.5 · 0.1768 · 15.625.
    assert_allclose(mixer.unit_moment_n_m[0], 4 * 0.5 * arm * 15.625)
    assert_allclose(mixer.unit_moment_n_m[1], 4 * 0.5 * arm * 15.625)
    # One unit of yaw: 4 · 0.5 · k_m (0.016 m) · 15.625 N = 0.5 N·m.
    assert_allclose(mixer.unit_moment_n_m[2], 0.5)
    assert_allclose(mixer.hover_throttle, HOVER)


def test_throttle_avg_max_by_hand() -> None:
    mixer = ArduCopterMixer(PROFILE)
    assert_allclose(mixer.throttle_avg_max(0.2), AVG_MAX_AT_02)
    assert_allclose(mixer.throttle_avg_max(0.1), 0.05 + HOVER * 0.5)
    assert_allclose(mixer.throttle_avg_max(0.9), 0.9)  # above hover: the throttle itself


def test_a_small_yaw_keeps_the_asked_collective() -> None:
    mixer = ArduCopterMixer(PROFILE)
    out = mixer.mix(0.2, 0.0, 0.0, 0.2)  # ±0.1 per motor fits under 0.2
    assert_allclose(_raised(out, 1.0), [0.3, 0.3, 0.1, 0.1])
    assert_allclose(mixer.throttle_out, 0.2)


def test_a_spot_turn_yaw_raises_the_collective_to_minus_rpy_low() -> None:
    mixer = ArduCopterMixer(PROFILE)
    out = mixer.mix(0.2, 0.0, 0.0, 0.6)  # allowed: 0.6 < best / 0.5 = 0.864
    assert_allclose(_raised(out, 1.0), [0.6, 0.6, 0.0, 0.0], atol=1e-12)
    assert_allclose(mixer.throttle_out, 0.3)
    out = mixer.mix(0.2, 0.0, 0.0, -0.6)  # the other pair
    assert_allclose(_raised(out, -1.0), [0.6, 0.6, 0.0, 0.0], atol=1e-12)


def test_yaw_beyond_the_room_at_throttle_avg_max_is_cut_there() -> None:
    mixer = ArduCopterMixer(PROFILE)
    out = mixer.mix(0.2, 0.0, 0.0, 1.0)  # yaw_allowed = 0.43194 / 0.5 = 0.86388
    assert_allclose(_raised(out, 1.0), [2 * AVG_MAX_AT_02] * 2 + [0.0] * 2, atol=1e-12)
    assert_allclose(mixer.throttle_out, AVG_MAX_AT_02)


def test_roll_past_the_range_is_scaled_to_keep_throttle_avg_max_plus_rpy_low_at_zero() -> None:
    mixer = ArduCopterMixer(PROFILE)
    out = mixer.mix(0.2, 1.2, 0.0, 0.0)  # rp = ±0.6; scale min(1 / 1.2, 0.43194 / 0.6)
    left = [v for v, f in zip(out, mixer.factors, strict=True) if f[0] > 0]
    right = [v for v, f in zip(out, mixer.factors, strict=True) if f[0] < 0]
    assert_allclose(left, [2 * AVG_MAX_AT_02] * 2)
    assert_allclose(right, [0.0, 0.0], atol=1e-12)
    assert_allclose(mixer.throttle_out, AVG_MAX_AT_02)


def test_the_yaw_headroom_is_yaws_floor() -> None:
    mixer = ArduCopterMixer(PROFILE)
    # Full roll takes the lowered motors to 0 at best = 0.43194: no room left for yaw, but
    # MOT_YAW_HEADROOM 200 lets 0.2 through (then everything is scaled to fit).
    out = np.asarray(mixer.mix(0.2, 0.86388, 0.0, 0.5))
    rpy = np.asarray([0.86388 * f[0] + 0.2 * f[2] for f in mixer.factors])
    scale = min(1.0 / (rpy.max() - rpy.min()), -AVG_MAX_AT_02 / rpy.min())
    assert_allclose(out, -scale * rpy.min() + scale * rpy)


def test_allocate_in_newtons_matches_the_request_when_nothing_is_raised() -> None:
    mixer = ArduCopterMixer(PROFILE)
    request = [40.0, 0.2, -0.3, 0.05]
    rotors = np.asarray(mixer.allocate(request[0], request[1:]))
    assert_allclose(mixer.wrench(rotors), request, atol=1e-9)
    # A spot turn at rollo's rolling thrust: 12.5 N and 0.3 N·m of yaw (0.6 of ArduPilot's).
    rotors = np.asarray(mixer.allocate(12.5, (0.0, 0.0, 0.3)))
    wrench = mixer.wrench(rotors)
    assert_allclose(wrench[0], 0.3 * 62.5)  # the collective went from 0.2 to 0.3
    assert_allclose(wrench[3], 0.3, atol=1e-9)
    # rollo's own mixer keeps 12.5 N and gives up the yaw it cannot fit: 0.2 N·m.
    own = Mixer(PROFILE).wrench(Mixer(PROFILE).allocate(12.5, (0.0, 0.0, 0.3)))
    assert_allclose(own[0], 12.5)
    assert_allclose(own[3], 0.2, atol=1e-9)


def test_yaw_pd_max_clips_the_moment_before_mixing() -> None:
    mixer = ArduCopterMixer(PROFILE, yaw_pd_max=0.4)
    wrench = mixer.wrench(mixer.allocate(12.5, (0.0, 0.0, 0.3)))
    assert_allclose(wrench[3], 0.2, atol=1e-9)  # 0.4 · 0.5 N·m
    assert_allclose(wrench[0], 12.5)  # ±0.2 fits under 0.2: nothing raised


def test_the_default_profile_keeps_rollos_mixer_and_the_option_switches_it() -> None:
    assert PROFILE.autopilot.emulate == "rollo"
    assert type(Autopilot(PROFILE, 1 / 250).mixer) is Mixer
    ap = dataclasses.replace(PROFILE, autopilot=EmulatedAutopilot("ardupilot"))
    autopilot = Autopilot(ap, 1 / 250)
    assert isinstance(autopilot.mixer, ArduCopterMixer)
    # A 90° heading error on the wheels at throttle 0.1: the yaw PD asks 0.6 · π/2 N·m, clipped
    # to ATC_RAT_YAW_PDMX 0.403 (0.2015 N·m); its ±0.2015 per motor lifts the collective from
    # 0.1 to 0.2015 (12.59 N), where rollo's mixer keeps 6.25 N and the yaw that fits in it.
    target = AttitudeTarget(
        0.0, (0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)), 0.1, profile=ControlProfile.ROLLING
    )
    rotors = autopilot.update(target, (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
    assert_allclose(sum(rotors), 0.403 * 0.5 * 62.5)
    rollo = Autopilot(PROFILE, 1 / 250).update(target, (0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
    assert_allclose(sum(rollo), 0.1 * 62.5)


def test_the_profile_option_is_parsed_and_checked(tmp_path: Path) -> None:
    text = (Path(__file__).resolve().parents[2] / "profiles" / "rollocopter.yaml").read_text(
        encoding="utf-8"
    )
    good = tmp_path / "ap.yaml"
    good.write_text(text + "\nautopilot:\n  emulate: ardupilot\n", encoding="utf-8")
    assert load_profile(str(good)).autopilot.emulate == "ardupilot"
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "\nautopilot:\n  emulate: px5\n", encoding="utf-8")
    expected = re.escape("autopilot.emulate: expected one of rollo | ardupilot, got 'px5'")
    with pytest.raises(ConfigError, match=expected):
        load_profile(str(bad))


def test_ardupilot_params_from_the_profile_by_hand() -> None:
    # Rolling yaw PD 0.6 N·m/rad, 0.25 N·m/(rad/s); one unit of yaw 0.5 N·m; fixed_n 12.6 N.
    assert ardupilot_params(PROFILE) == {
        "ATC_RAT_YAW_P": 0.5,  # 0.25 / 0.5
        "ATC_ANG_YAW_P": 2.4,  # 0.6 / 0.25
        "ATC_RAT_YAW_PDMX": 0.403,  # 2 · 12.6 / 62.5
        "ATC_RAT_RLL_IMAX": 0.05,
        "ATC_RATE_FF_ENAB": 0.0,
    }
