"""The sensors' hand-inlined arithmetic gives what the helpers it replaces give, bit for bit.

The estimator turns the true attitude by the odom drift's yaw in Python floats (125 Hz) instead of
through :func:`~rollocli.geometry.frames.quat_multiply_xyzw` on numpy scalars; a seeded run's
figures are compared bit for bit before and after such a change, so the quaternion must be the
same to the last bit, signed zeros included.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from rollocli.config import load_profile
from rollocli.geometry.frames import quat_multiply_xyzw
from rollocli.plant.components.sensors import Estimator
from rollocli.plant.state import BodyState, rot


def _state(q: tuple[float, float, float, float]) -> BodyState:
    state = BodyState()
    state.p = (1.0, 2.0, 0.3)
    state.q = q
    state.v = (0.1, -0.2, 0.05)
    state.w = (0.01, 0.02, -0.3)
    state.r = rot(q)
    return state


def test_estimate_attitude_is_the_quaternion_product() -> None:
    profile = load_profile()
    # No yaw noise: the turn is the drift's alone, which the test can read back.
    sensors = dataclasses.replace(
        profile.sensors,
        estimator=dataclasses.replace(profile.sensors.estimator, yaw_noise_rad=0.0),
    )
    estimator = Estimator(dataclasses.replace(profile, sensors=sensors), np.random.default_rng(3))
    rng = np.random.default_rng(4)
    for n in range(300):
        x, y, z, w = (float(c) for c in rng.normal(size=4))
        q = (0.0, -0.0, z, w) if n % 7 == 0 else (x, y, z, w)  # signed zeros too
        state = _state(q)
        for _ in range(40):
            estimator.record(state)  # fill the delay line with this state
        estimator.update(state)
        reading = estimator.reading
        assert reading is not None
        half = -estimator.drift.yaw_rad / 2.0
        expected = quat_multiply_xyzw((0.0, 0.0, math.sin(half), math.cos(half)), q)
        assert reading.q_wb_xyzw.tobytes() == expected.tobytes()
