"""ArduPilot's JSON SITL backend against a fake ArduPilot over UDP loopback (short, seeded)."""

from __future__ import annotations

import math
import socket
import struct
from collections.abc import Iterator

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.errors import LinkError
from rollocli.geometry import euler_from_quat_xyzw
from rollocli.hil import ArduPilotThrust, build_plant
from rollocli.hil.ardupilot import (
    MAGIC_16,
    MAGIC_32,
    ArduPilotJsonBridge,
    decode_servo_packet,
)
from tests.hil.fake_firmware import FakeArduPilot, QuadXHover, free_port

PROFILE = load_profile()
CURVE = ArduPilotThrust()


def _pwm(thrust: float) -> int:
    """ArduCopter's PWM for a thrust fraction (Thrust_Linearization + MOT_PWM_MIN/MAX)."""
    e = CURVE.thst_expo
    ratio = ((e - 1.0) + math.sqrt((1.0 - e) ** 2 + 4.0 * e * thrust)) / (2.0 * e)
    actuator = CURVE.spin_min + (CURVE.spin_max - CURVE.spin_min) * ratio
    return round(CURVE.pwm_min + (CURVE.pwm_max - CURVE.pwm_min) * actuator)


@pytest.fixture
def served() -> Iterator[tuple[ArduPilotJsonBridge, FakeArduPilot]]:
    port = free_port(socket.SOCK_DGRAM)
    plant = build_plant("ardupilot", PROFILE, seed=2)
    bridge = ArduPilotJsonBridge(plant, port=port, battery_port=None)
    bridge.start()
    fake = FakeArduPilot(port)
    yield bridge, fake
    fake.close()
    bridge.close()
    plant.close()


def test_servo_packets_decode_as_sim_json_sends_them() -> None:
    p16 = struct.pack("<HHI16H", MAGIC_16, 400, 7, *range(1000, 1016))
    p32 = struct.pack("<HHI32H", MAGIC_32, 1200, 8, *range(1100, 1132))
    a, b = decode_servo_packet(p16), decode_servo_packet(p32)
    assert a is not None
    assert (a.frame_rate_hz, a.frame_count, a.pwm_us[3]) == (400, 7, 1003)
    assert b is not None
    assert (b.frame_rate_hz, b.frame_count, len(b.pwm_us)) == (1200, 8, 32)
    assert decode_servo_packet(p16[:-2]) is None
    assert decode_servo_packet(struct.pack("<HHI16H", 1234, 400, 7, *([1000] * 16))) is None


def test_json_state_at_rest_and_the_frame_clock(
    served: tuple[ArduPilotJsonBridge, FakeArduPilot],
) -> None:
    bridge, fake = served
    answers = [fake.exchange([1000] * 4, frame_rate_hz=1000) for _ in range(200)]
    stamps = np.array([a["timestamp"] for a in answers])
    assert np.allclose(np.diff(stamps), 0.001)  # ArduPilot's clock follows its frame rate
    assert bridge.plant.time_s() == pytest.approx(0.2, abs=0.004)  # 4 ms steps underneath
    last = answers[-1]
    assert set(last) >= {"timestamp", "imu", "position", "velocity", "quaternion", "rng_1"}
    assert last["imu"]["accel_body"][2] == pytest.approx(-9.81, abs=0.3)
    w, x, y, z = last["quaternion"]
    assert math.degrees(math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))) == (
        pytest.approx(90.0, abs=0.5)
    )  # rollo yaw 0 faces east
    assert last["rng_1"] == pytest.approx(PROFILE.wheels.radius_m, abs=0.02)
    assert last["rng_2"] > PROFILE.sensors.height_up.max_range_m  # nothing above: no return
    assert not bridge.status().armed


def test_a_repeated_frame_is_answered_again_without_stepping(
    served: tuple[ArduPilotJsonBridge, FakeArduPilot],
) -> None:
    bridge, fake = served
    for _ in range(8):
        fake.exchange([1000] * 4, frame_rate_hz=500)
    t = bridge.plant.time_s()
    again = fake.exchange([1000] * 4, frame_rate_hz=500, frame_count=fake.frame_count - 1)
    assert bridge.plant.time_s() == t
    assert bridge.duplicates == 1
    assert again["timestamp"] == pytest.approx(8 / 500)
    fake.exchange([1000] * 4, frame_rate_hz=500, frame_count=0)  # ArduPilot restarted
    assert bridge.restarts == 1


def test_pwm_lifts_and_turns_the_plant_as_arducopter_expects(
    served: tuple[ArduPilotJsonBridge, FakeArduPilot],
) -> None:
    bridge, fake = served
    up = 1.25 * PROFILE.hover_throttle
    # Motors 1 and 2 (front-right, rear-left) are counter-clockwise in ArduCopter's Quad X
    # (AP_MOTORS_MATRIX_YAW_FACTOR_CCW): faster, they yaw the body clockwise, +z in FRD.
    pwm = [_pwm(up + 0.04), _pwm(up + 0.04), _pwm(up - 0.04), _pwm(up - 0.04)]
    answers = [fake.exchange(pwm, frame_rate_hz=400) for _ in range(320)]  # 0.8 s
    assert bridge.status().armed
    assert answers[0]["position"][2] - answers[-1]["position"][2] > 0.1  # climbing (NED z down)
    assert np.mean([a["imu"]["gyro"][2] for a in answers[-20:]]) > 0.05


def test_a_busy_port_is_one_line_error() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        plant = build_plant("ardupilot", PROFILE)
        try:
            with pytest.raises(LinkError, match=f"127.0.0.1:{port}"):
                ArduPilotJsonBridge(plant, port=port, battery_port=None)
        finally:
            plant.close()


def test_a_controller_written_the_arducopter_way_hovers_the_plant(
    served: tuple[ArduPilotJsonBridge, FakeArduPilot],
) -> None:
    bridge, fake = served
    ctrl = QuadXHover(PROFILE.mass.total_kg, PROFILE.rotors.max_thrust_total_n / 4.0, -1.0)
    state = fake.exchange([1000] * 4, frame_rate_hz=400)
    for _ in range(2000):  # 5 s at ArduCopter's 400 Hz loop
        fractions = ctrl.fractions(
            state["quaternion"], state["imu"]["gyro"], state["position"][2], state["velocity"][2]
        )
        state = fake.exchange([_pwm(f) for f in fractions], frame_rate_hz=400)
    p = bridge.plant.truth()
    assert p.p_world_m[2] == pytest.approx(1.0, abs=0.1)
    roll, pitch, yaw = euler_from_quat_xyzw(p.q_wb_xyzw)
    assert abs(roll) < 0.05
    assert abs(pitch) < 0.05
    assert abs(yaw) < 0.1
