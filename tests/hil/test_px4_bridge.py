"""PX4's simulator MAVLink interface against a fake PX4 over TCP loopback (short, seeded)."""

from __future__ import annotations

import itertools
import math
import socket
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.geometry import euler_from_quat_xyzw
from rollocli.hil import Home, build_plant
from rollocli.hil.frames import pressure_hpa
from rollocli.hil.px4 import (
    BARO_NOISE_HPA,
    FIELDS_ACCEL,
    FIELDS_BARO,
    FIELDS_GYRO,
    FIELDS_MAG,
    Px4SimulatorBridge,
)
from tests.hil.fake_firmware import FakePx4, QuadXHover, free_port

PROFILE = load_profile()
HOVER = PROFILE.hover_throttle
DT_US = round(1e6 / PROFILE.rates.physics_hz)


@pytest.fixture
def bridge() -> Iterator[tuple[Px4SimulatorBridge, int]]:
    port = free_port(socket.SOCK_STREAM)
    plant = build_plant("px4", PROFILE, seed=1)
    sim = Px4SimulatorBridge(plant, url=f"tcpin:127.0.0.1:{port}", speed=20.0, battery_url=None)
    sim.start()
    yield sim, port
    sim.close()
    plant.close()


def _never(msg: Any) -> None:
    del msg


def test_sensors_at_rest_on_the_floor(bridge: tuple[Px4SimulatorBridge, int]) -> None:
    sim, port = bridge
    px4 = FakePx4(port, _never)  # PX4 before its first actuator outputs: the bridge runs on
    px4.run(n_sensors=130)  # 0.52 s
    sensors = px4.sensors
    assert len(sensors) == 130
    times = np.array([m.time_usec for m in sensors])
    assert np.all(np.diff(times) == DT_US)  # one HIL_SENSOR per 4 ms physics step
    for m in sensors:
        assert m.fields_updated & (FIELDS_ACCEL | FIELDS_GYRO) == FIELDS_ACCEL | FIELDS_GYRO
        assert m.id == 0
    for m in sensors[25:]:  # after the first 0.1 s the wheels have settled on the floor
        assert abs(m.zacc + 9.81) < 0.3
        assert abs(m.xacc) < 0.3
        assert math.hypot(m.xgyro, m.ygyro, m.zgyro) < 0.05
    with_baro = [m for m in sensors if m.fields_updated & FIELDS_BARO == FIELDS_BARO]
    with_mag = [m for m in sensors if m.fields_updated & FIELDS_MAG == FIELDS_MAG]
    assert len(with_baro) == len(with_mag) == 26  # 50 Hz of 250 Hz
    home = Home()
    z = float(sim.plant.truth().p_world_m[2])
    assert with_baro[0].abs_pressure == pytest.approx(pressure_hpa(home.alt_m + z), abs=0.01)
    mag = with_mag[0]
    assert math.sqrt(mag.xmag**2 + mag.ymag**2 + mag.zmag**2) == pytest.approx(
        home.strength_gauss, rel=1e-3
    )
    gps = px4.of_type("HIL_GPS")
    assert len(gps) == 6  # 10 Hz
    assert gps[0].fix_type == 3
    assert gps[0].lat == round(home.lat_deg * 1e7)
    assert gps[0].lon == round(home.lon_deg * 1e7)
    down = [m for m in px4.of_type("DISTANCE_SENSOR") if m.orientation == 25]
    up = [m for m in px4.of_type("DISTANCE_SENSOR") if m.orientation == 24]
    assert down
    assert up
    # The down sensor looks from the axle (centre of mass) to the floor: one wheel radius.
    assert down[-1].current_distance == pytest.approx(PROFILE.wheels.radius_m * 100, abs=2)
    assert up[-1].current_distance > up[-1].max_distance  # nothing above: no return
    assert px4.of_type("HIL_STATE_QUATERNION")


def _longest_equal_run(values: list[float]) -> int:
    """PX4's DataValidator rule: consecutive samples within 1e-6 of each other count as equal."""
    run = longest = 0
    for a, b in itertools.pairwise(values):
        run = run + 1 if abs(a - b) < 1e-6 else 0
        longest = max(longest, run)
    return longest


@pytest.mark.parametrize(("noise_hpa", "stale"), [(BARO_NOISE_HPA, False), (0.0, True)])
def test_the_barometer_of_a_vehicle_at_rest_is_never_stale_to_px4(
    noise_hpa: float, stale: bool
) -> None:
    """PX4 fails a barometer after 100 equal samples (2 s at 50 Hz); at rest on the floor the
    truth's pressure is exactly that, so the bridge adds its seeded noise (0: the failure)."""
    port = free_port(socket.SOCK_STREAM)
    plant = build_plant("px4", PROFILE, seed=1)
    sim = Px4SimulatorBridge(
        plant, url=f"tcpin:127.0.0.1:{port}", speed=20.0, battery_url=None, baro_noise_hpa=noise_hpa
    )
    sim.start()
    try:
        px4 = FakePx4(port, _never)
        px4.run(n_sensors=700)  # 2.8 s: 140 barometer samples
    finally:
        sim.close()
        plant.close()
    baro = [m.abs_pressure for m in px4.sensors if m.fields_updated & FIELDS_BARO == FIELDS_BARO]
    settled = baro[10:]  # after the wheels settled
    assert len(settled) > 120
    assert (_longest_equal_run(settled) >= 100) is stale
    z = float(PROFILE.wheels.radius_m)
    assert float(np.mean(settled)) == pytest.approx(pressure_hpa(Home().alt_m + z), abs=0.002)
    if not stale:
        assert float(np.std(settled)) == pytest.approx(BARO_NOISE_HPA, rel=0.3)


def test_lockstep_waits_for_each_answer(bridge: tuple[Px4SimulatorBridge, int]) -> None:
    sim, port = bridge

    def idle(msg: Any) -> tuple[list[float], bool]:
        del msg
        return [0.0, 0.0, 0.0, 0.0], False

    # Answer from the 10th sensor message on, 30 ms late each time: in lockstep the bridge must
    # not step (nor send) before each answer, so simulated time stays 4 ms per answer.
    px4 = FakePx4(port, idle, answer_after=10, reply_delay_s=0.03)
    px4.run(n_sensors=20)
    times = np.array([m.time_usec for m in px4.sensors])
    assert np.all(np.diff(times) == DT_US)
    assert sim.stalls == 0
    gaps = np.diff(px4.answered_at_wall)
    assert np.all(gaps > 0.025)  # the fake set the pace, not the bridge's 20x clock
    assert sim.status().frames >= 9


def test_lockstep_outwaits_a_px4_slowed_by_a_loaded_host(
    bridge: tuple[Px4SimulatorBridge, int],
) -> None:
    sim, port = bridge

    def idle(msg: Any) -> tuple[list[float], bool]:
        del msg
        return [0.0, 0.0, 0.0, 0.0], False

    # 0.8 s per PX4 step: more than the 0.5 s after which the bridge used to step on without
    # PX4's outputs, handing PX4 simulated time its controllers never saw.
    px4 = FakePx4(port, idle, answer_after=5, reply_delay_s=0.8)
    px4.run(n_sensors=8)
    times = np.array([m.time_usec for m in px4.sensors])
    assert np.all(np.diff(times) == DT_US)
    assert sim.stalls == 0


def _thrust_policy(outputs: list[float]) -> Any:
    def policy(msg: Any) -> tuple[list[float], bool]:
        del msg
        return outputs, True

    return policy


def test_motor_outputs_lift_and_turn_the_plant_as_px4_expects(
    bridge: tuple[Px4SimulatorBridge, int],
) -> None:
    sim, port = bridge
    # Motors 1 and 2 (front-right, rear-left) spin counter-clockwise in PX4's Quad X: running
    # them faster must yaw the body clockwise seen from above, +z in FRD (CA_ROTORn_KM > 0).
    up = 1.25 * HOVER
    px4 = FakePx4(port, _thrust_policy([up + 0.05, up + 0.05, up - 0.05, up - 0.05]))
    px4.run(n_sensors=200)  # 0.8 s
    assert sim.status().armed
    assert sim.plant.truth().p_world_m[2] > PROFILE.wheels.radius_m + 0.1
    assert np.mean([m.zgyro for m in px4.sensors[-20:]]) > 0.05


def test_motors_on_the_right_roll_the_plant_left(bridge: tuple[Px4SimulatorBridge, int]) -> None:
    sim, port = bridge
    up = 1.25 * HOVER
    # Motors 1 and 4 are on the right (FRD +y): faster, they roll the body left (−x in FRD).
    px4 = FakePx4(port, _thrust_policy([up + 0.02, up - 0.02, up - 0.02, up + 0.02]))
    px4.run(n_sensors=150)
    del sim
    assert np.mean([m.xgyro for m in px4.sensors[-20:]]) < -0.05


def test_a_controller_written_the_px4_way_hovers_the_plant(
    bridge: tuple[Px4SimulatorBridge, int],
) -> None:
    sim, port = bridge
    ctrl = QuadXHover(PROFILE.mass.total_kg, PROFILE.rotors.max_thrust_total_n / 4.0, -1.0)
    truth: dict[str, Any] = {}

    def policy(msg: Any) -> tuple[list[float], bool]:
        for m in reversed(px4.others):  # the latest ground truth (50 Hz)
            if m.get_type() == "HIL_STATE_QUATERNION":
                truth["m"] = m
                break
        gt = truth.get("m")
        if gt is None:
            return [0.0] * 4, True
        z = -(gt.alt / 1000.0 - Home().alt_m)
        gyro = (msg.xgyro, msg.ygyro, msg.zgyro)
        return ctrl.fractions(gt.attitude_quaternion, gyro, z, gt.vz / 100.0), True

    px4 = FakePx4(port, policy)
    px4.run(n_sensors=1250)  # 5 s
    p = sim.plant.truth()
    assert p.p_world_m[2] == pytest.approx(1.0, abs=0.1)
    roll, pitch, yaw = euler_from_quat_xyzw(p.q_wb_xyzw)
    assert abs(roll) < 0.05
    assert abs(pitch) < 0.05
    assert abs(yaw) < 0.1
