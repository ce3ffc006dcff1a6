"""Rotor power and battery against hand-computed values."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rollocli.config import GRAVITY_M_S2, load_profile
from rollocli.power import (
    Battery,
    current_for_power_a,
    electrical_power_w,
    ground_effect_power_factor,
    rotor_power_w,
    thrust_for_power_n,
)


def test_hover_power_matches_paper_table() -> None:
    profile = load_profile()
    thrust = np.full(4, 4.231 * GRAVITY_M_S2 / 4)
    assert_allclose(thrust[0], 10.373, atol=1e-3)
    # Hand: A = π 0.1395² = 0.061136 m², sqrt(2ρA) = 0.38702, T^1.5 = 33.408,
    # 4 · 33.408 / (0.4687 · 0.7905 · 0.38702) = 931.9 W, + 40 W avionics = 971.9 W.
    assert_allclose(electrical_power_w(thrust, None, profile), 971.9, rtol=0.01)
    far = np.full(4, 1e6)  # far above the ground: same as out of ground effect
    assert_allclose(electrical_power_w(thrust, far, profile), 971.9, rtol=0.01)


def test_rolling_power_in_ground_effect() -> None:
    profile = load_profile()
    thrust = np.full(4, 12.6 / 4)
    # Hand: k_ge = 1 - (0.1395 / 1.0)² = 0.98054; 4 · 3.15^1.5 · k / 0.14340 + 40 = 192.9 W.
    power = electrical_power_w(thrust, np.full(4, 0.25), profile)
    assert_allclose(power, 194.5, rtol=0.03)
    assert_allclose(power, 192.9, rtol=0.002)


def test_quad_without_wheels_hover_power() -> None:
    profile = load_profile("quad-no-wheels")
    thrust = np.full(4, profile.weight_n / 4)
    assert_allclose(electrical_power_w(thrust, None, profile), 650.0, rtol=0.01)


def test_ground_effect_factor_clamped_and_switchable() -> None:
    r = 0.1395
    k = ground_effect_power_factor([0.01, r / 4 / math.sqrt(0.5), 1.0, math.inf, math.nan], r)
    assert_allclose(k, [0.5, 0.5, 1 - (r / 4) ** 2, 1.0, 1.0], rtol=1e-12)
    assert_allclose(ground_effect_power_factor([0.01], r, enabled=False), [1.0])


def test_thrust_for_power_inverts_rotor_power() -> None:
    profile = load_profile()
    thrust = np.array([0.0, 2.0, 10.0, 15.0])
    height = np.array([0.1, 0.25, 3.0, 0.2])
    power = rotor_power_w(thrust, height, profile)
    assert_allclose(thrust_for_power_n(power, height, profile), thrust, rtol=1e-12, atol=1e-12)


def test_current_is_the_physical_root() -> None:
    ocv, r, p = 24.0, 0.02, 972.0
    i = current_for_power_a(p, ocv, r)
    # Hand: I = (24 - sqrt(576 - 77.76)) / 0.04 = 41.97 A; the other root (1158 A) is unphysical.
    assert_allclose(i, (24 - math.sqrt(576 - 4 * r * p)) / (2 * r), rtol=1e-12)
    assert_allclose(i, 41.97, atol=0.01)
    assert_allclose((ocv - i * r) * i, p, rtol=1e-12)
    assert current_for_power_a(p, ocv, 0.0) == pytest.approx(p / ocv)
    assert current_for_power_a(1e6, ocv, r) == pytest.approx(ocv / (2 * r))  # saturated


def test_battery_ocv_and_soc_integration() -> None:
    config = load_profile().battery
    battery = Battery(config)
    # initial soc 0.95: cell 4.04 + 0.5 · (4.20 - 4.08)... = 4.08 + 0.5 · 0.12 = 4.14 V; × 6.
    assert_allclose(battery.ocv_v(), 6 * 4.14, rtol=1e-12)
    power, dt, steps = 972.0, 0.02, 500  # ten seconds of hover
    currents = [battery.step(power, dt).current_a for _ in range(steps)]
    # Hand: E = 24.84 V, I = 2P / (E + sqrt(E² - 4RP)) = 40.45 A, Δsoc = I · 10 / (3600 · 8)
    # = 0.01404; over 10 s E falls by 6 · 1.2 V · 0.014 = 0.1 V, so I rises ≈ 0.2 % on average.
    e = 6 * 4.14
    i0 = 2 * power / (e + math.sqrt(e * e - 4 * 0.02 * power))
    assert_allclose(currents[0], i0, rtol=1e-12)
    assert_allclose(i0, 40.45, atol=0.01)
    assert_allclose(0.95 - battery.soc, i0 * 10 / (3600 * 8), rtol=0.005)
    assert_allclose(battery.soc, 0.95 - sum(currents) * dt / (3600 * 8), rtol=1e-12)
    last = battery.last
    assert_allclose(last.voltage_v * last.current_a, power, rtol=1e-9)
    assert last.voltage_v < last.ocv_v


def test_power_package_does_not_import_pybullet() -> None:
    code = "import rollocli.power, sys; assert 'pybullet' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True)
