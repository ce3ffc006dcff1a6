"""The link against the fake autopilot over loopback UDP: connecting, telemetry, what is sent."""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable

import numpy as np
import pytest
from numpy.testing import assert_allclose
from pymavlink.dialects.v20 import ardupilotmega as mav2

from rollocli.errors import LinkError, UsageError
from rollocli.geometry.frames import quat_from_euler_xyzw, rotation_matrix_xyzw
from rollocli.link import (
    Autopilot,
    BadUrlError,
    ExternalPose,
    Link,
    NoHeartbeatError,
)
from rollocli.link.link import DEFAULT_STREAMS_HZ
from rollocli.link.signing import key_from_bytes
from rollocli.mavlink import check_url
from rollocli.vehicle import AttitudeTarget
from tests.link.fake_autopilot import FakeAutopilot, free_udp_port

Factory = Callable[..., FakeAutopilot]


def wait_for(predicate: Callable[[], bool], timeout_s: float = 10.0) -> bool:
    """Poll for an "eventually" (a timing is asserted apart): the bound is for CI's load only."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


def connect(fake: FakeAutopilot, links: list[Link], **kw: object) -> Link:
    link = Link.connect(fake.url, timeout_s=2.0, **kw)  # type: ignore[arg-type]
    links.append(link)
    assert wait_for(lambda: link.estimate() is not None)
    return link


def test_picks_the_autopilot_among_a_ground_station_and_a_gimbal(
    fake_factory: Factory, links: list[Link]
) -> None:
    fake = fake_factory(extra_heartbeats=True)
    link = connect(fake, links)
    assert link.target == (1, 1)
    assert link.autopilot is Autopilot.PX4


def test_only_a_ground_station_and_a_gimbal_is_no_heartbeat(fake_factory: Factory) -> None:
    fake = fake_factory(autopilot_heartbeat=False)
    with pytest.raises(NoHeartbeatError) as info:
        Link.connect(fake.url, timeout_s=0.4)
    text = str(info.value)
    assert text.startswith(f"no autopilot heartbeat on {fake.url} within 0.4 s")
    assert "ground station 255/190" in text
    assert "component 1/154" in text
    assert info.value.exit_code == 1
    assert "\n" not in text


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_detects_the_autopilot(fake_factory: Factory, links: list[Link], autopilot: str) -> None:
    link = connect(fake_factory(autopilot=autopilot), links)
    assert link.autopilot is Autopilot(autopilot)
    assert link.status().mode_name == ("POSCTL" if autopilot == "px4" else "LOITER")


def test_the_wrong_autopilot_asked_for_is_one_line(fake_factory: Factory) -> None:
    fake = fake_factory(autopilot="ardupilot")
    with pytest.raises(LinkError) as info:
        Link.connect(fake.url, autopilot="px4", timeout_s=1.0)
    assert str(info.value) == (
        f"the autopilot on {fake.url} is ardupilot, but --autopilot px4 was asked for"
    )


def test_a_vehicle_that_never_sends_a_heartbeat(fake_factory: Factory) -> None:
    fake = fake_factory()
    fake.silent.set()
    t0 = time.monotonic()
    with pytest.raises(NoHeartbeatError) as info:
        Link.connect(fake.url, timeout_s=0.3)
    assert time.monotonic() - t0 < 1.5
    assert str(info.value) == f"no autopilot heartbeat on {fake.url} within 0.3 s"


@pytest.mark.parametrize(
    "url", ["localhost:14550", "udp:127.0.0.1", "http://x:1", "ttyUSB0", "/dev/ttyACM0,fast"]
)
def test_a_wrong_url_is_a_usage_error(url: str) -> None:
    with pytest.raises(BadUrlError) as info:
        Link.connect(url, timeout_s=0.1)
    assert isinstance(info.value, UsageError)
    assert info.value.exit_code == 2
    assert str(info.value).startswith(f"cannot use --connect {url!r}: ")
    assert "\n" not in str(info.value)


def test_urls_pymavlink_takes() -> None:
    assert check_url("udpin:0.0.0.0:14550") == ("udpin:0.0.0.0:14550", 0)
    assert check_url("tcp:127.0.0.1:5760") == ("tcp:127.0.0.1:5760", 0)
    assert check_url("/dev/ttyACM0,921600") == ("/dev/ttyACM0", 921600)


def test_a_refused_tcp_port_is_a_link_error() -> None:
    port = free_udp_port()  # nothing listens on TCP there either, almost surely
    with pytest.raises(LinkError) as info:
        Link.connect(f"tcp:127.0.0.1:{port}", timeout_s=0.5)
    assert str(info.value).startswith(f"cannot open tcp:127.0.0.1:{port}: ")


def test_streams_are_requested(fake_factory: Factory, links: list[Link]) -> None:
    fake = fake_factory(autopilot="ardupilot")  # streams nothing until asked
    connect(fake, links)
    obstacle_distance = mav2.MAVLINK_MSG_ID_OBSTACLE_DISTANCE
    for msg_id, rate_hz in DEFAULT_STREAMS_HZ.items():
        if msg_id == obstacle_distance:
            # ArduPilot has no OBSTACLE_DISTANCE stream ("No ap_message for mavlink id (330)").
            assert msg_id not in fake.intervals
        else:
            assert fake.intervals[msg_id] == pytest.approx(1e6 / rate_hz)
    px4 = fake_factory(autopilot="px4")
    connect(px4, links)
    # PX4's fake streams before it is asked, so the estimate can arrive before the requests do.
    assert wait_for(lambda: obstacle_distance in px4.intervals)
    assert px4.intervals[obstacle_distance] == pytest.approx(1e6 / 10.0)


def _within_boot_time(fake: FakeAutopilot, link: Link, tol_s: float) -> bool:
    """Whether the link's time is the fake's boot time within ``tol_s``, bracketed by two reads
    of the fake's clock (a test thread preempted between two reads measured the load). Retried
    for a second: one telemetry sample received late under load skews the estimate for a while;
    a link on a wrong clock is never within it."""

    def once() -> bool:
        before = fake.boot_ms() / 1000.0
        t_s = link.time_s()
        after = (fake.boot_ms() + 1) / 1000.0  # boot_ms truncates to the millisecond
        return before - tol_s <= t_s <= after + tol_s

    return wait_for(once, timeout_s=1.0)


def test_time_is_the_autopilot_boot_time_by_timesync(
    fake_factory: Factory, links: list[Link]
) -> None:
    fake = fake_factory(boot_offset_s=123.0)
    link = connect(fake, links)
    assert wait_for(lambda: link.clock_synced)
    assert _within_boot_time(fake, link, 0.03)

    def fresh_on_the_same_clock() -> bool:
        est = link.estimate()
        return est is not None and abs(link.time_s() - est.t_s) < 0.05

    # Eventually a sample less than 50 ms old (one may wait longer for a core, under load); a
    # sample on another clock (the 123 s boot offset) never is.
    assert wait_for(fresh_on_the_same_clock)


def test_time_without_timesync_comes_from_the_telemetry(
    fake_factory: Factory, links: list[Link]
) -> None:
    fake = fake_factory(answer_timesync=False, boot_offset_s=50.0)
    link = connect(fake, links)
    time.sleep(0.1)
    assert not link.clock_synced
    assert _within_boot_time(fake, link, 0.04)


def test_telemetry_is_decoded_into_rollo_frames(fake_factory: Factory, links: list[Link]) -> None:
    yaw_ned = 0.5
    q_ned = (math.cos(yaw_ned / 2), 0.0, 0.0, math.sin(yaw_ned / 2))
    fake = fake_factory(position_ned_m=(1.0, 2.0, -0.3), q_wxyz=q_ned, obstacle_ring=True)
    link = connect(fake, links)
    est = link.estimate()
    assert est is not None
    assert est.valid
    assert_allclose(est.p_world_m, (2.0, 1.0, 0.3), atol=1e-6)
    nose = rotation_matrix_xyzw(est.q_wb_xyzw)[:, 0]  # NED yaw 0.5 from north, clockwise
    assert_allclose(nose, (math.sin(yaw_ned), math.cos(yaw_ned), 0.0), atol=1e-6)
    assert wait_for(lambda: link.battery() is not None and link.point_cloud() is not None)
    battery = link.battery()
    assert battery is not None
    assert (battery.voltage_v, battery.current_a, battery.remaining) == pytest.approx(
        (24.0, 12.34, 0.8)
    )
    down, up = link.height_down(), link.height_up()
    assert down is not None
    assert down.range_m == pytest.approx(0.2)
    assert up is not None
    assert up.range_m == pytest.approx(3.0)
    cloud = link.point_cloud()
    assert cloud is not None
    assert_allclose(cloud.points_body_m, [[1.5, 0.0, 0.0], [0.0, -2.5, 0.0]], atol=1e-6)
    assert link.wheels() is None
    assert link.imu() is None  # not streamed


def test_position_stops_is_an_invalid_estimate(fake_factory: Factory, links: list[Link]) -> None:
    fake = fake_factory()
    link = connect(fake, links)
    fake.no_position.set()
    assert wait_for(lambda: not link.estimate().valid, timeout_s=1.5)  # type: ignore[union-attr]


@pytest.mark.parametrize("autopilot", list(Autopilot))
def test_the_attitude_target_arrives_as_sent(
    fake_factory: Factory, links: list[Link], autopilot: Autopilot
) -> None:
    fake = fake_factory(autopilot=autopilot.value)
    link = connect(fake, links)
    theta = 0.25
    q = quat_from_euler_xyzw(0.0, theta, math.pi / 2)  # facing north, nose down
    link.send_attitude_target(AttitudeTarget(42.5, tuple(float(c) for c in q), 0.2016))  # type: ignore[arg-type]
    assert wait_for(lambda: bool(fake.of_type("SET_ATTITUDE_TARGET")))
    msg = fake.of_type("SET_ATTITUDE_TARGET")[0].msg
    assert (msg.target_system, msg.target_component) == (1, 1)
    assert msg.time_boot_ms == 42500
    assert_allclose(msg.q, (math.cos(theta / 2), 0.0, -math.sin(theta / 2), 0.0), atol=1e-6)
    assert msg.thrust == pytest.approx(0.2016, abs=1e-7)  # float32 on the wire
    assert msg.type_mask == 7
    assert msg.get_srcSystem() == 245
    assert msg.get_srcComponent() == mav2.MAV_COMP_ID_ONBOARD_COMPUTER


def test_rollo_sends_heartbeats_as_an_onboard_computer(
    fake_factory: Factory, links: list[Link]
) -> None:
    fake = fake_factory()
    connect(fake, links)
    beats = fake.of_type("HEARTBEAT")
    assert beats
    assert beats[0].msg.type == mav2.MAV_TYPE_ONBOARD_CONTROLLER
    assert beats[0].msg.autopilot == mav2.MAV_AUTOPILOT_INVALID


def test_parameters_travel_in_each_autopilots_encoding(
    fake_factory: Factory, links: list[Link]
) -> None:
    px4 = connect(fake_factory(params={"COM_OBL_RC_ACT": (5, mav2.MAV_PARAM_TYPE_INT32)}), links)
    assert px4.params.read(["COM_OBL_RC_ACT", "COM_OF_LOSS_T"]) == {
        "COM_OBL_RC_ACT": 5,
        "COM_OF_LOSS_T": 0.5,
    }
    assert px4.params.set("COM_OBL_RC_ACT", 4, param_type=mav2.MAV_PARAM_TYPE_INT32).ok
    assert px4.params.read(["COM_OBL_RC_ACT"]) == {"COM_OBL_RC_ACT": 4}
    apm = connect(fake_factory(autopilot="ardupilot"), links)
    assert apm.params.read(["GUID_OPTIONS", "FS_GCS_ENABLE"]) == {
        "GUID_OPTIONS": 8,
        "FS_GCS_ENABLE": 5,
    }


def test_the_link_listens_with_udpin(fake_factory: Factory, links: list[Link]) -> None:
    port = free_udp_port()
    fake_factory(target_port=port)
    # The fake sends first (as PX4 SITL does to 14540); the link answers to where it heard it.
    link = Link.connect(f"udpin:127.0.0.1:{port}", timeout_s=2.0)
    links.append(link)
    assert link.autopilot is Autopilot.PX4


def test_signing_signs_and_rejects_unsigned(fake_factory: Factory, links: list[Link]) -> None:
    key = key_from_bytes(b"rollo test passphrase")
    signed = fake_factory(signing_key=key)
    link = connect(signed, links, signing_key=key)
    assert wait_for(lambda: bool(signed.of_type("HEARTBEAT")))
    assert all(r.msg.get_signed() for r in signed.of_type("HEARTBEAT"))
    unsigned = fake_factory()
    with pytest.raises(NoHeartbeatError):
        Link.connect(unsigned.url, timeout_s=0.4, signing_key=key)
    wrong = fake_factory(signing_key=key_from_bytes(b"another key"))
    with pytest.raises(NoHeartbeatError):
        Link.connect(wrong.url, timeout_s=0.4, signing_key=key)
    assert link.autopilot is Autopilot.PX4


def test_signing_keys_from_files() -> None:
    raw = bytes(range(32))
    assert key_from_bytes(raw) == raw
    assert key_from_bytes(raw.hex().encode() + b"\n") == raw
    assert key_from_bytes(b"secret\n") == hashlib.sha256(b"secret").digest()


def test_the_ekf_origin_is_set_and_checked(fake_factory: Factory, links: list[Link]) -> None:
    fake = fake_factory()
    link = connect(fake, links)
    origin = link.commands.set_gps_global_origin(34.2013, -118.1714, 300.0, timeout_s=1.0)
    assert origin.reported
    assert origin.matches
    assert fake.origin == (342013000, -1181714000, 300000)


def test_an_external_pose_is_forwarded_in_ned(fake_factory: Factory, links: list[Link]) -> None:
    fake = fake_factory()
    link = connect(fake, links)
    q = quat_from_euler_xyzw(0.0, 0.0, math.pi / 2)  # facing north
    pose = ExternalPose(1.5, np.array([2.0, 1.0, 0.5]), q, position_variance_m2=0.01)
    link.pose.forward(pose)
    link.pose.forward(pose, as_odometry=True)
    assert wait_for(
        lambda: bool(fake.of_type("VISION_POSITION_ESTIMATE")) and bool(fake.of_type("ODOMETRY"))
    )
    vpe = fake.of_type("VISION_POSITION_ESTIMATE")[0].msg
    assert (vpe.x, vpe.y, vpe.z) == pytest.approx((1.0, 2.0, -0.5))
    assert (vpe.roll, vpe.pitch, vpe.yaw) == pytest.approx((0.0, 0.0, 0.0), abs=1e-6)
    assert vpe.usec == 1_500_000
    odo = fake.of_type("ODOMETRY")[0].msg
    assert odo.frame_id == mav2.MAV_FRAME_LOCAL_FRD
    assert odo.child_frame_id == mav2.MAV_FRAME_BODY_FRD
    assert_allclose(odo.q, (1.0, 0.0, 0.0, 0.0), atol=1e-6)
