"""The scheduler runs each task at its own rate, in a fixed order, on exact simulated time."""

from __future__ import annotations

import pytest

from rollocli.timing import Scheduler


def test_rates_counts_and_order() -> None:
    sched = Scheduler(250.0)
    seen: list[tuple[str, float]] = []
    sched.add("physics", 250.0, lambda t: seen.append(("physics", t)))
    sched.add("controller", 50.0, lambda t: seen.append(("controller", t)))
    sched.add("lidar", 10.0, lambda t: seen.append(("lidar", t)))
    sched.run_until(1.0)
    counts = {
        name: sum(1 for n, _ in seen if n == name) for name in ("physics", "controller", "lidar")
    }
    assert counts == {"physics": 250, "controller": 50, "lidar": 10}
    # At t = 0 the order is registration order.
    assert [n for n, t in seen if t == 0.0] == ["physics", "controller", "lidar"]
    controller_times = [t for n, t in seen if n == "controller"]
    assert controller_times[:3] == [0.0, 0.02, 0.04]
    assert sched.time_s == 1.0


def test_rate_must_divide_base() -> None:
    sched = Scheduler(240.0)
    with pytest.raises(ValueError, match="must divide the base rate"):
        sched.add("controller", 50.0, lambda t: None)


def test_stop_condition() -> None:
    sched = Scheduler(100.0)
    calls: list[float] = []
    sched.add("x", 100.0, calls.append)
    sched.run_until(10.0, stop=lambda: len(calls) >= 5)
    assert len(calls) == 5
