"""The MAVLink plant's protocol, seen by a plain pymavlink client over loopback UDP."""

from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np
import pytest
from pymavlink import mavutil

from rollocli.mavlink import MavResult
from tests.sitl.sitl_support import (
    AP_GUIDED,
    AP_LAND,
    MAV_CMD_COMPONENT_ARM_DISARM,
    MAV_CMD_DO_SET_MODE,
    MAV_CMD_SET_MESSAGE_INTERVAL,
    PROFILE,
    free_tcp_port,
    serve,
    sitl_session,
    wait_until,
)

ACCEPTED, TEMPORARILY_REJECTED, DENIED, UNSUPPORTED, FAILED = (
    MavResult.ACCEPTED,
    MavResult.TEMPORARILY_REJECTED,
    MavResult.DENIED,
    MavResult.UNSUPPORTED,
    MavResult.FAILED,
)


@pytest.mark.parametrize(
    ("autopilot", "mav_autopilot", "custom_mode"),
    [("px4", 12, 3 << 16), ("ardupilot", 3, 0)],  # PX4 boots in POSCTL, ArduCopter STABILIZE
)
def test_heartbeat_identity(autopilot: str, mav_autopilot: int, custom_mode: int) -> None:
    with sitl_session(autopilot) as (_, client):
        hb = client.recv("HEARTBEAT", 3.0)
        assert hb is not None
        assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, 1)
        assert hb.get_msgbuf()[0] == 0xFD  # MAVLink 2 framing
        assert hb.type == 2  # MAV_TYPE_QUADROTOR
        assert hb.autopilot == mav_autopilot
        assert hb.custom_mode == custom_mode
        assert hb.base_mode & 1  # custom mode enabled
        assert not hb.base_mode & 128  # disarmed
        assert hb.system_status == 3  # STANDBY


def test_ardupilot_streams_only_what_is_asked_for() -> None:
    with sitl_session("ardupilot") as (_, client):
        other = client.wait_for(
            ["ATTITUDE", "LOCAL_POSITION_NED", "SYS_STATUS", "BATTERY_STATUS"],
            lambda _m: True,
            1.0,
        )
        assert other is None, f"ArduPilot streamed {other} before any request"
        assert client.command(MAV_CMD_SET_MESSAGE_INTERVAL, 30, 50_000) == ACCEPTED
        assert client.recv("ATTITUDE", 1.0) is not None
        client.send(lambda m: m.request_data_stream_encode(1, 1, 6, 10, 1))  # POSITION at 10 Hz
        assert client.recv("LOCAL_POSITION_NED", 1.0) is not None
        assert client.command(MAV_CMD_SET_MESSAGE_INTERVAL, 30, -1) == ACCEPTED
        client.recv("LOCAL_POSITION_NED", 0.3)  # drain what was in flight
        assert client.recv("ATTITUDE", 0.5) is None


def test_px4_streams_by_default_and_answers_every_command() -> None:
    with sitl_session("px4") as (_, client):
        for kind in ("ATTITUDE", "LOCAL_POSITION_NED", "EXTENDED_SYS_STATE", "BATTERY_STATUS"):
            assert client.recv(kind, 1.5) is not None, kind
        assert client.command(31337) == UNSUPPORTED  # an unknown command still gets its ACK
        assert client.command(MAV_CMD_SET_MESSAGE_INTERVAL, 9999, 100_000) == UNSUPPORTED


def test_arming_refused_in_a_mode_that_does_not_allow_it_then_accepted() -> None:
    with sitl_session("ardupilot") as (sitl, client):
        assert client.command(MAV_CMD_DO_SET_MODE, 1, AP_LAND) == ACCEPTED
        # ArduPilot answers a refused arming with FAILED (handle_command_component_arm_disarm)
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == FAILED
        assert not sitl.status().armed
        assert client.command(MAV_CMD_DO_SET_MODE, 1, AP_GUIDED) == ACCEPTED
        sitl.deny_arming("test switch")
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == FAILED
        sitl.deny_arming(None)
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
        hb = client.wait_for("HEARTBEAT", lambda h: h.base_mode & 128, 2.0)
        assert hb is not None
        assert hb.custom_mode == AP_GUIDED


def test_px4_arming_denied_without_rc_and_offboard_needs_a_stream() -> None:
    with sitl_session("px4") as (sitl, client):
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == DENIED  # POSCTL needs RC
        # No set-point yet: OFFBOARD is refused (PX4 offboardCheck: nothing fresh).
        assert client.command(MAV_CMD_DO_SET_MODE, 1, 6) == TEMPORARILY_REJECTED
        client.start_stream(0.0)
        assert wait_until(lambda: sitl.status().setpoints >= 5, 10.0)
        assert client.command(MAV_CMD_DO_SET_MODE, 1, 6) == ACCEPTED
        hb = client.wait_for("HEARTBEAT", lambda h: h.custom_mode == 6 << 16, 2.0)
        assert hb is not None
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED
        assert wait_until(lambda: sitl.status().armed, 10.0)
        # A normal disarm on the ground is accepted.
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 0) == ACCEPTED


def test_set_mode_message_is_acknowledged_like_each_autopilot() -> None:
    with sitl_session("ardupilot") as (sitl, client):
        client.send(lambda m: m.set_mode_encode(1, 1, AP_GUIDED))
        ack = client.recv("COMMAND_ACK", 2.0)
        assert ack is not None
        assert (ack.command, ack.result) == (11, ACCEPTED)  # ArduPilot acks with the msg id
        assert wait_until(lambda: sitl.status().mode == "GUIDED", 10.0)


def test_parameters_read_set_and_encoded_as_each_autopilot_does() -> None:
    with sitl_session("px4") as (_, client):
        client.send(lambda m: m.param_request_read_encode(1, 1, b"COM_OF_LOSS_T", -1))
        p = client.wait_for("PARAM_VALUE", lambda v: v.param_id == "COM_OF_LOSS_T", 2.0)
        assert p is not None
        assert p.param_value == pytest.approx(1.0)
        assert p.param_type == 9
        hover = client.param_set("MPC_THR_HOVER", 0.6, 9)
        assert hover.param_value == pytest.approx(0.6)
        # PX4 sends integers bytewise: the int32's bytes in the float field.
        wire = struct.unpack("<f", struct.pack("<i", 4))[0]
        echo = client.param_set("COM_OBL_RC_ACT", wire, 6)
        assert echo.param_type == 6
        assert struct.unpack("<i", struct.pack("<f", echo.param_value))[0] == 4
        client.send(lambda m: m.param_request_list_encode(1, 1))
        first = client.recv("PARAM_VALUE", 2.0)
        assert first is not None
        assert first.param_count >= 10
    with sitl_session("ardupilot") as (_, client):
        echo = client.param_set("GUID_OPTIONS", 8.0, 6)  # ArduPilot casts integers to float
        assert echo.param_value == pytest.approx(8.0)
        client.send(lambda m: m.param_request_read_encode(1, 1, b"DISARM_DELAY", -1))
        delay = client.wait_for("PARAM_VALUE", lambda v: v.param_id == "DISARM_DELAY", 2.0)
        assert delay.param_value == pytest.approx(10.0)


def test_timesync_answers_with_the_autopilot_clock() -> None:
    with sitl_session("px4") as (sitl, client):
        client.send(lambda m: m.timesync_encode(0, 123_456_789))
        reply = client.wait_for("TIMESYNC", lambda t: t.tc1 != 0, 2.0)
        assert reply is not None
        assert reply.ts1 == 123_456_789
        assert reply.tc1 * 1e-9 == pytest.approx(sitl.status().t_s, abs=0.5)


def test_local_position_and_attitude_are_ned() -> None:
    # Start 3 m east and 2 m south of the origin, nose north (ENU yaw +90°).
    r = PROFILE.wheels.radius_m
    with sitl_session("px4", start_p_world_m=(3.0, -2.0, r + 1e-4), start_yaw_rad=math.pi / 2) as (
        _,
        client,
    ):
        pos = client.recv("LOCAL_POSITION_NED", 2.0)
        assert pos is not None
        # NED: x north = ENU y, y east = ENU x, z down = −ENU z (estimate noise 5 mm + drift).
        np.testing.assert_allclose([pos.x, pos.y, pos.z], [-2.0, 3.0, -r], atol=0.03)
        att = client.recv("ATTITUDE", 2.0)
        assert att is not None
        np.testing.assert_allclose([att.roll, att.pitch, att.yaw], [0.0, 0.0, 0.0], atol=0.02)


def test_position_target_north_moves_the_plant_north() -> None:
    with sitl_session("px4") as (sitl, client):
        # Hold 1 m up and 1 m north (NED x = +1, z = −1); yaw/velocity/acceleration ignored.
        mask = 0b0000_1101_1111_1000

        def target() -> None:
            client.send(
                lambda m: m.set_position_target_local_ned_encode(
                    0, 1, 1, 1, mask, 1.0, 0.0, -1.0, 0, 0, 0, 0, 0, 0, 0, 0
                )
            )

        for _ in range(5):
            target()
        assert client.command(MAV_CMD_DO_SET_MODE, 1, 6) == ACCEPTED
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == ACCEPTED

        def there() -> bool:
            target()
            p = sitl.status().p_world_m
            return bool(abs(p[1] - 1.0) < 0.15 and abs(p[2] - 1.0) < 0.15)

        assert wait_until(there, 4.0), sitl.status().line()
        x_east = sitl.status().p_world_m[0]
        assert abs(x_east) < 0.1


@pytest.mark.parametrize("sih", [False, True])
def test_battery_current_is_power_over_voltage(sih: bool) -> None:
    with sitl_session("px4", px4_sih_current=sih) as (sitl, client):
        assert wait_until(lambda: math.isfinite(sitl.status().voltage_v), 2.0)
        client.recv("BATTERY_STATUS", 2.0)
        bat = client.recv("BATTERY_STATUS", 2.0)  # sent after the status had a battery sample
        assert bat is not None
        status = sitl.status()
        volts = bat.voltages[0] / 1000.0
        assert volts == pytest.approx(status.voltage_v, abs=0.01)
        assert bat.voltages[1] == 65535
        sys_status = client.recv("SYS_STATUS", 2.0)
        if sih:
            assert bat.current_battery == -1
            assert sys_status.current_battery == -1
            return
        # Disarmed: the avionics alone (40 W) at the pack's voltage, in centiamps.
        expected_ca = status.power_w / volts * 100.0
        assert bat.current_battery == pytest.approx(expected_ca, abs=2.0)
        assert sys_status.current_battery == pytest.approx(expected_ca, abs=2.0)
        assert bat.battery_remaining == round(100 * PROFILE.battery.initial_soc)


def test_distance_sensors_on_the_floor() -> None:
    with sitl_session("px4") as (_, client):
        seen: dict[int, Any] = {}
        while len(seen) < 2:
            msg = client.recv("DISTANCE_SENSOR", 3.0)
            assert msg is not None
            seen[msg.orientation] = msg
        down, up = seen[25], seen[24]  # MAV_SENSOR_ROTATION_PITCH_270 / PITCH_90
        r_cm = PROFILE.wheels.radius_m * 100.0
        assert down.current_distance == pytest.approx(r_cm, abs=4)  # 1 cm sensor noise
        assert up.current_distance == up.max_distance + 1  # no ceiling: out of range
        assert down.max_distance == round(PROFILE.sensors.height_down.max_range_m * 100)


def test_tcp_server_like_ardupilot_sitl() -> None:
    port = free_tcp_port()
    plant, sitl = serve({}, url=f"tcpin:127.0.0.1:{port}", autopilot="ardupilot", speed=4.0)
    try:
        sitl.start()
        conn = mavutil.mavlink_connection(
            f"tcp:127.0.0.1:{port}", source_system=255, source_component=190
        )
        try:
            hb = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=3.0)
            assert hb is not None
            assert (hb.get_srcSystem(), hb.autopilot) == (1, 3)
        finally:
            conn.close()
    finally:
        sitl.close()
        plant.close()
