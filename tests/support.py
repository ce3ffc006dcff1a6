"""Small typed helpers shared by the tests, so that mypy --strict checks the tests as it does rollo.

Plain functions, constants and one fake-vehicle base (fixtures live in the conftest files).
"""

from __future__ import annotations

from typing import TypedDict, TypeVar

import numpy as np
from numpy.typing import NDArray

from rollocli.mapping import LocalMap
from rollocli.vehicle import (
    BatteryReading,
    ImuReading,
    PointCloud,
    RangeReading,
    Vehicle,
    WheelReading,
)

T = TypeVar("T")


class AnalyseArgs(TypedDict):
    """The keyword arguments of ``rollocli.analysis.analyse`` that every log test passes."""

    mass_kg: float
    drone_power_w: float
    drone_power_source: str


# The Rollocopter's mass and a nominal reference drone: the figures the log tests compare against.
ANALYSE: AnalyseArgs = {"mass_kg": 4.231, "drone_power_w": 650.0, "drone_power_source": "test"}


def present(value: T | None) -> T:
    """Return ``value``, failing the test when it is None.

    Report fields are optional because a log may lack the signal behind them; a test that expects
    the signal says so here, and gets an assertion failure (not a TypeError inside numpy) if the
    signal went missing.
    """
    assert value is not None, "expected a value, got None"
    return value


class SensorlessVehicle(Vehicle):
    """A scripted vehicle's base: every sensor reads nothing, so a test fake states only its clock,
    its estimate, where its set-points go and the one or two sensors the test is about."""

    def imu(self) -> ImuReading | None:
        return None

    def height_down(self) -> RangeReading | None:
        return None

    def height_up(self) -> RangeReading | None:
        return None

    def wheels(self) -> WheelReading | None:
        return None

    def point_cloud(self) -> PointCloud | None:
        return None

    def battery(self) -> BatteryReading | None:
        return None


def random_local_window(
    rng_seed: int,
) -> tuple[LocalMap, NDArray[np.float64], NDArray[np.float64]]:
    """A local map window with random log-odds and observed flags near (5, 4, 0.2), and a cloud
    of 3000 points around it, partly in occupied voxels and partly outside the window: the input
    the obstacle-point fast paths are checked against their slow references on."""
    rng = np.random.default_rng(rng_seed)
    p = np.array([5.0, 4.0, 0.2]) + rng.uniform(-0.5, 0.5, 3)
    local = LocalMap(p)
    local.logodds[:] = rng.uniform(-1.0, 1.0, local.shape).astype(np.float32)
    local.observed[:] = rng.random(local.shape) < 0.7
    cloud = p + rng.normal(0.0, 1.5, (3000, 3))
    return local, p, cloud
