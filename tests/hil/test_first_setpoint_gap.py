"""PX4 with rollo's plant left OFFBOARD for LAND when the set-points paused after arming.

Reproduced on the real PX4 SITL (ULog ``failsafe_flags.offboard_control_signal_lost`` 1.0 s after
the last ``offboard_control_mode``): between arming and the runner's first tick the autonomy is
built and plans, 0.67 s on an idle host and over PX4's 1 s ``COM_OF_LOSS_T`` on a loaded one. The
session now streams idle set-points until the runner's first one. Checked here against the fake
PX4 over loopback: no gap after arming however long the first set-point takes, and nothing idle
once the runner has spoken.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.link import FlightSession, Link, Supervisor, SupervisorConfig
from rollocli.link.preflight import PreflightReport
from rollocli.vehicle import AttitudeTarget, ControlProfile
from tests.link.fake_autopilot import FakeAutopilot, FakeConfig

PROFILE = load_profile("rollocopter")
TARGET = AttitudeTarget(0.0, (0.0, 0.0, 0.0, 1.0), 0.5, profile=ControlProfile.ROLLING)

pytestmark = pytest.mark.slow


def _wait(predicate: object, timeout_s: float = 3.0) -> None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not predicate():  # type: ignore[operator]
        time.sleep(0.01)


def test_px4_set_points_never_pause_between_arming_and_the_first_tick() -> None:
    fake = FakeAutopilot(FakeConfig(autopilot="px4", disarm_on_land=False)).start()
    link = Link.connect(fake.url, timeout_s=2.0)
    try:
        _wait(lambda: link.estimate() is not None and link.battery() is not None)
        config = SupervisorConfig(
            reserve_soc=PROFILE.battery.reserve_soc, hover_throttle=PROFILE.hover_throttle
        )
        session = FlightSession(link, Supervisor(config))
        session.engage(PreflightReport(link.url, link.autopilot, ()))
        armed_at = time.monotonic()
        time.sleep(1.5)  # the autonomy building and planning: longer than COM_OF_LOSS_T
        first_at = time.monotonic()
        for _ in range(10):
            session.send_attitude_target(TARGET)
            time.sleep(0.02)
        time.sleep(0.3)
        got = [(r.t_s, float(r.msg.thrust)) for r in fake.of_type("SET_ATTITUDE_TARGET")]
    finally:
        link.close()
        fake.stop()
    gap = [(t, thrust) for t, thrust in got if armed_at <= t < first_at]
    assert len(gap) > 40, "no idle set-points while the runner was not yet ticking"
    times = [armed_at, *(t for t, _ in gap)]
    assert max(np.diff(times)) < 0.25
    assert all(thrust == 0.0 for _, thrust in gap)
    after = [thrust for t, thrust in got if t > first_at + 0.05]
    assert after, "the runner's set-points never arrived"
    assert all(thrust == pytest.approx(0.5) for thrust in after)
