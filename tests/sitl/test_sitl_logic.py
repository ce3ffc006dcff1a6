"""The emulated flight stack without sockets or physics: modes, parameters, land detectors."""

from __future__ import annotations

import math
import struct
from typing import TypeVar

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.geometry.frames import quat_from_euler_xyzw
from rollocli.mavlink import MavResult
from rollocli.sitl import ArduCopterStack, AttitudeCommand, FlightStack, Px4Stack
from rollocli.sitl.landing import (
    ArduCopterLandDetector,
    Hysteresis,
    LandInputs,
    Px4LandDetector,
)
from rollocli.vehicle import (
    AttitudeTarget,
    StateEstimate,
)
from tests.support import SensorlessVehicle

PROFILE = load_profile()
PX4, AP = Px4Stack, ArduCopterStack
DT = 1.0 / PROFILE.rates.physics_hz


class StillVehicle(SensorlessVehicle):
    """A vehicle at rest on its wheels that records what it is sent."""

    def __init__(self) -> None:
        self.z_m = PROFILE.wheels.radius_m
        self.sent: list[AttitudeTarget | None] = []

    def time_s(self) -> float:
        return 0.0

    def estimate(self) -> StateEstimate:
        return StateEstimate(
            0.0, np.array([0.0, 0.0, self.z_m]), np.zeros(3), np.array([0, 0, 0, 1.0]), np.zeros(3)
        )

    def send_attitude_target(self, target: AttitudeTarget) -> None:
        self.sent.append(target)


S = TypeVar("S", bound=FlightStack)


def _stack(kind: type[S]) -> tuple[S, StillVehicle]:
    vehicle = StillVehicle()
    stack = kind(PROFILE, vehicle, in_contact=lambda: True)
    return stack, vehicle


def _run(stack: FlightStack, t0: float, duration_s: float) -> float:
    t = t0
    for _ in range(round(duration_s / DT)):
        stack.update(t)
        t += DT
    return t


qx, qy, qz, qw = (float(c) for c in quat_from_euler_xyzw(0.0, 0.2, 0.0))
TILTED = (qx, qy, qz, qw)


# --- modes and parameters -------------------------------------------------------------------
def test_px4_custom_modes_pack_main_and_sub_mode() -> None:
    px4, _ = _stack(PX4)
    assert px4.mode_by_name("OFFBOARD").custom_mode == 6 << 16 == 393_216
    assert px4.mode_by_name("AUTO.LOITER").custom_mode == (4 << 16) | (3 << 24) == 50_593_792
    assert px4.mode_by_name("AUTO.LAND").custom_mode == (4 << 16) | (6 << 24) == 100_925_440
    assert px4.mode_by_name("POSCTL").custom_mode == 3 << 16
    assert px4.find_mode(4 << 16).name == "AUTO.LOITER"  # type: ignore[union-attr]  # no sub mode
    assert px4.find_mode(99 << 16) is None
    # DO_SET_MODE: param2 main, param3 sub.
    assert px4.custom_mode_from_command(4.0, 6.0) == 100_925_440


def test_ardupilot_modes_are_copter_mode_numbers() -> None:
    numbers = {s.name: s.custom_mode for s in AP.modes}
    assert (numbers["STABILIZE"], numbers["GUIDED"], numbers["LOITER"], numbers["LAND"]) == (
        0,
        4,
        5,
        9,
    )
    for kind in (PX4, AP):
        stack, _ = _stack(kind)
        for spec in kind.modes:
            assert stack.find_mode(spec.custom_mode) == spec


def test_px4_integer_parameters_are_bytewise_ardupilot_cast() -> None:
    px4 = PX4.default_params(PROFILE)
    param = px4.set("COM_OBL_RC_ACT", 4.4)
    assert param is not None
    assert param.value == 4.0  # integers are rounded
    wire = px4.encode(param)
    assert struct.unpack("<i", struct.pack("<f", wire))[0] == 4
    assert px4.decode(param, wire, 6) == 4.0
    assert px4["MPC_THR_HOVER"] == pytest.approx(PROFILE.hover_throttle, abs=1e-4)
    ap = AP.default_params(PROFILE)
    guid = ap.set("GUID_OPTIONS", 8)
    assert guid is not None
    assert ap.encode(guid) == 8.0
    assert ap.decode(guid, 8.0, 6) == 8.0
    assert ap.set("NO_SUCH_PARAM", 1.0) is None
    assert ap.set("GUID_TIMEOUT", math.nan) is None
    assert (ap["GUID_TIMEOUT"], ap["DISARM_DELAY"], ap["FS_GCS_ENABLE"]) == (3.0, 10.0, 0.0)


# --- land detectors -------------------------------------------------------------------------
def test_hysteresis_turns_true_late_and_false_at_once() -> None:
    h = Hysteresis(False, 0.5)
    assert not h.update(True, 0.0)
    assert not h.update(True, 0.49)
    assert h.update(True, 0.5)
    assert not h.update(False, 0.51)
    assert not h.update(True, 0.6)
    assert not h.update(False, 0.7)  # interrupted: the time starts again
    assert not h.update(True, 0.8)
    assert h.update(True, 1.3)


def _px4_detect(throttle: float, duration_s: float, **kw: object) -> tuple[bool, bool, bool]:
    """Flags after ``duration_s`` at ``throttle``, starting in the air (all flags false)."""
    det = Px4LandDetector(1.0)
    det.update(LandInputs(0.0, True, 0.5, (0, 0, 0), (0, 0, 0)), **_PX4)
    assert not det.landed.state
    state = None
    t = 0.0
    while t <= duration_s:
        inp = LandInputs(t, True, throttle, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), **kw)  # type: ignore[arg-type]
        state = det.update(inp, **_PX4)
        t += 0.01
    assert state is not None
    return state.ground_contact, state.maybe_landed, state.landed


_PX4 = {
    "thr_min": 0.12,
    "thr_hover": 0.66,
    "manthr_min": 0.08,
    "xy_vel_max_m_s": 1.5,
    "z_vel_max_m_s": 0.5,
    "rot_max_rad_s": math.radians(20.0),
}


def test_px4_land_detector_thresholds() -> None:
    # Low throttle: 0.12 + 0.3 (0.66 − 0.12) = 0.282; minimum (no climb-rate control): 0.09.
    assert _px4_detect(0.28, 2.0) == (True, False, False)
    assert _px4_detect(0.29, 2.0) == (False, False, False)
    assert _px4_detect(0.09, 2.0) == (True, True, True)
    # Three stages of 1/3 s from an armed, throttled-up state.
    det = Px4LandDetector(1.0)
    det.update(LandInputs(0.0, True, 0.5, (0, 0, 0), (0, 0, 0)), **_PX4)
    t_landed = None
    for i in range(200):
        t = 0.01 * (i + 1)
        if det.update(LandInputs(t, True, 0.0, (0, 0, 0), (0, 0, 0)), **_PX4).landed:
            t_landed = t
            break
    assert t_landed == pytest.approx(1.0, abs=0.035)  # each stage rounds up to a 10 ms update
    # In climb-rate controlled modes ground contact also needs a commanded descent.
    assert _px4_detect(0.0, 2.0, climb_rate_control=True) == (False, False, False)
    assert _px4_detect(0.0, 2.0, climb_rate_control=True, descent_commanded=True)[2] is True


def test_ardupilot_land_detector_needs_a_second_at_the_lower_limit() -> None:
    det = ArduCopterLandDetector()
    times = [0.01 * i for i in range(150)]
    fired = [det.update(LandInputs(t, True, 0.0, (0, 0, 0), (0, 0, 0))) for t in times]
    assert times[fired.index(True)] == pytest.approx(1.0, abs=0.011)
    det = ArduCopterLandDetector()
    rolling = [det.update(LandInputs(t, True, 0.2, (0, 0, 0), (0, 0, 0))) for t in times]
    assert not any(rolling)  # thrust above the lower limit: it never lands
    det = ArduCopterLandDetector()
    sinking = [det.update(LandInputs(t, True, 0.0, (0, 0, -1.2), (0, 0, 0))) for t in times]
    assert not any(sinking)


# --- the flight stack -----------------------------------------------------------------------
def test_ardupilot_climb_rate_mapping() -> None:
    stack, _ = _stack(AP)
    # (thrust − 0.5)·2·WPNAV_SPEED_UP (250 cm/s) up, ·WPNAV_SPEED_DN (150 cm/s) down.
    assert stack._climb_rate(0.7) == pytest.approx(1.0)
    assert stack._climb_rate(0.5) == 0.0
    assert stack._climb_rate(0.3) == pytest.approx(-0.6)
    assert stack._climb_rate(1.5) == pytest.approx(2.5)


def test_ardupilot_ground_idle_then_thrust_takes_over_then_guided_timeout_levels() -> None:
    stack, vehicle = _stack(AP)
    stack.params.set("GUID_OPTIONS", 8)
    assert stack.set_mode(0.0, stack.mode_by_name("GUIDED")).accepted
    assert stack.arm(0.0).accepted
    stack.on_attitude(AttitudeCommand(0.0, TILTED, 0.0))  # thrust 0: idle, attitude ignored
    t = _run(stack, 0.0, 0.5)
    last = vehicle.sent[-1]
    assert last is not None
    assert last.throttle == 0.0
    np.testing.assert_allclose(last.q_wb_xyzw, [0, 0, 0, 1], atol=1e-9)
    assert stack.land_complete
    stack.on_attitude(AttitudeCommand(t, TILTED, 0.3))
    t_cmd = t
    t = _run(stack, t, 0.6)  # MOT_SPOOL_TIME 0.5 s
    assert not stack.land_complete
    last = vehicle.sent[-1]
    assert last is not None
    assert last.throttle == pytest.approx(0.3)
    np.testing.assert_allclose(last.q_wb_xyzw, TILTED, atol=1e-9)
    # No new target for GUID_TIMEOUT (3 s): level at the target's yaw, climb-rate control.
    t = _run(stack, t, t_cmd + 2.9 - t)
    assert vehicle.sent[-1].q_wb_xyzw == pytest.approx(TILTED)
    t = _run(stack, t, 0.2)
    np.testing.assert_allclose(vehicle.sent[-1].q_wb_xyzw, [0, 0, 0, 1], atol=1e-9)
    assert not stack._use_thrust
    assert stack.disarm(t).result is MavResult.FAILED  # not landed
    assert stack.disarm(t, force=True).accepted


def test_px4_offboard_entry_loss_and_failsafe_actions() -> None:
    for action, mode, armed in ((0, "AUTO.LAND", True), (5, "AUTO.LOITER", True), (7, None, False)):
        stack, _ = _stack(PX4)
        stack.params.set("COM_OBL_RC_ACT", action)
        assert stack.arm(0.0).result is MavResult.DENIED  # POSCTL: no RC
        offboard = stack.mode_by_name("OFFBOARD")
        assert stack.set_mode(0.0, offboard).result is MavResult.TEMPORARILY_REJECTED
        stack.on_attitude(AttitudeCommand(0.0, (0, 0, 0, 1.0), 0.2))
        assert stack.set_mode(0.1, offboard).accepted
        assert stack.arm(0.1).accepted
        _run(stack, 0.1, 0.85)
        assert stack.mode.name == "OFFBOARD"  # 0.95 s since the set-point: still fresh
        _run(stack, 0.95, 0.1)
        assert stack.armed is armed
        if mode is not None:
            assert stack.mode.name == mode
        assert stack.failsafe == "offboard lost"


def test_px4_preflight_disarm_when_it_never_takes_off() -> None:
    stack, _ = _stack(PX4)
    stack.on_attitude(AttitudeCommand(0.0, (0, 0, 0, 1.0), 0.0))
    assert stack.set_mode(0.0, stack.mode_by_name("OFFBOARD")).accepted
    assert stack.arm(0.0).accepted
    t = 0.0
    while t < 9.9:
        stack.on_attitude(AttitudeCommand(t, (0, 0, 0, 1.0), 0.0))
        t = _run(stack, t, 0.1)
    assert stack.armed
    for _ in range(3):
        stack.on_attitude(AttitudeCommand(t, (0, 0, 0, 1.0), 0.0))
        t = _run(stack, t, 0.1)
    assert not stack.armed  # COM_DISARM_PRFLT 10 s


def test_ardupilot_gcs_failsafe_counts_only_its_gcs_sysid() -> None:
    # GCS_Common.cpp handle_heartbeat: only MAV_GCS_SYSID's heartbeats keep FS_GCS quiet.
    for sender, fires in ((255, True), (245, False)):
        stack, _ = _stack(AP)
        stack.params.set("FS_GCS_ENABLE", 5)
        stack.params.set("MAV_GCS_SYSID", 245)
        stack.params.set("GUID_OPTIONS", 8)
        assert stack.set_mode(0.0, stack.mode_by_name("GUIDED")).accepted
        assert stack.arm(0.0).accepted
        stack.on_gcs_heartbeat(0.0, 245)  # rollo was heard once: the failsafe is armed
        t = 0.0
        while t < 6.0:
            stack.on_gcs_heartbeat(t, sender)
            stack.on_attitude(AttitudeCommand(t, (0, 0, 0, 1.0), 0.3))
            t = _run(stack, t, 0.5)
        assert (stack.failsafe == "GCS") is fires
