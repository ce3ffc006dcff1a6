"""Step metrics against responses whose metrics are known in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.tune.metrics import step_metrics


def test_first_order_by_hand() -> None:
    # y = 1 - exp(-t/τ): rise 10–90 % = τ ln 9, 2 % settling = τ ln 50, no overshoot.
    tau = 0.5
    t = np.linspace(0.0, 10.0, 100_001)
    y = 1.0 - np.exp(-t / tau)
    m = step_metrics(t, y, 0.0, 0.0, 1.0)
    assert m.rise_time_s == pytest.approx(tau * math.log(9.0), abs=1e-4)
    assert m.settling_time_s == pytest.approx(tau * math.log(50.0), abs=1e-3)
    assert m.overshoot_pct == 0.0
    assert m.steady_state_error == pytest.approx(0.0, abs=1e-6)


def test_second_order_overshoot_by_hand() -> None:
    # Underdamped: overshoot = exp(-ζπ/√(1-ζ²)).
    zeta, wn = 0.3, 4.0
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.linspace(0.0, 20.0, 200_001)
    y = 1 - np.exp(-zeta * wn * t) * (
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)
    )
    m = step_metrics(t + 1.0, 2.0 + 3.0 * y, 1.0, 2.0, 5.0)
    assert m.overshoot_pct == pytest.approx(
        100 * math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-3
    )
    assert m.settled


def test_negative_step_and_offset() -> None:
    t = np.linspace(0.0, 5.0, 5001)
    y = np.where(t < 1.0, 1.0, 1.0 - 0.9 * (1 - np.exp(-(t - 1.0) / 0.2)))
    m = step_metrics(t, y, 1.0, 1.0, 0.0)
    # It only reaches 0.1 (90 % of the step): the steady-state error is 0 − 0.1.
    assert m.steady_state_error == pytest.approx(-0.1, abs=1e-3)
    assert math.isnan(m.settling_time_s)
    assert m.as_dict()["settling_time_s"] is None
