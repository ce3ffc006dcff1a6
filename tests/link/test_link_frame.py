"""Issue 15 item 3: ``rollo fly --start here|as-is``, the mission frame in the autopilot's.

The fake autopilot stands wherever its EKF says; the mission starts at (0.6, 0.6) facing east.
Before ``--start`` a vehicle 0.92 m from there was refused ("start: 0.92 m from the mission's
start"), and the user had to carry it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

from rollocli.cli.main import cli
from rollocli.config import load_mission, load_profile
from rollocli.errors import LinkError
from rollocli.geometry.frames import (
    MissionFrame,
    euler_from_quat_xyzw,
    quat_from_euler_xyzw,
    quat_ned_frd_wxyz_to_enu_flu,
    yaw_from_quat_xyzw,
)
from rollocli.link.flight import TOPIC_FRAME, FlightRequest, fly_mission
from rollocli.recording import TOPIC_ATTITUDE_SETPOINT, Recorder, read_run
from tests.link.fake_autopilot import FakeAutopilot

Factory = Callable[..., FakeAutopilot]
PROFILE = load_profile()
MISSION_TEXT = """\
schema: rollo.mission/1
name: short
description: two seconds on the fake autopilot
known_map: true
time_limit_s: 2.0
world:
  x_m: [-1.0, 4.0]
  y_m: [-1.0, 2.0]
  height_m: 3.0
  obstacles:
    - {center_m: [1.5, 0.6], size_m: [0.4, 0.4], height_m: 0.4}
start: {x_m: 0.6, y_m: 0.6, yaw_deg: 0.0}
goals: [{x_m: 3.0, y_m: 0.6}]
"""
#: The fake's EKF: 3 m north, 7 m east of where it booted (NED), far outside the mission's
#: world, heading north (identity NED quaternion: ENU yaw +90°).
FAR_NED = (3.0, 7.0, -0.2)


@pytest.fixture
def mission_path(tmp_path: Path) -> Path:
    path = tmp_path / "short.yaml"
    path.write_text(MISSION_TEXT)
    return path


def _fly(mission: Path, url: str, out: Path, *extra: str) -> tuple[int, dict[str, object], str]:
    args = ["fly", str(mission), "--connect", url, "--yes", "--json", "--out", str(out), *extra]
    result = CliRunner().invoke(cli, args)
    return result.exit_code, json.loads(result.stdout), result.stderr


def test_start_here_anchors_the_mission_at_the_vehicle(
    fake_factory: Factory, mission_path: Path, tmp_path: Path
) -> None:
    fake = fake_factory(position_ned_m=FAR_NED)
    log = tmp_path / "here.mcap"
    code, doc, err = _fly(mission_path, fake.url, log)
    assert code == 4, err  # flown to the 2 s time limit, not refused
    checks = {c["name"]: c for c in doc["preflight"]["checks"]}  # type: ignore[index]
    assert checks["start"]["detail"].startswith("0.00 m")
    assert checks["geofence"]["severity"] == "ok"  # the geofence moved with the mission
    assert checks["frame"]["severity"] == "ok"
    assert checks["start clearance"]["severity"] == "ok"
    frame = MissionFrame.from_dict(doc["frame"])  # type: ignore[arg-type]
    assert frame.mode == "here"
    assert math.degrees(frame.yaw_offset_rad) == pytest.approx(-90.0, abs=0.5)
    # The vehicle (local ENU (7, 3, 0.2), heading north) is the start (0.6, 0.6, 0.2), east.
    assert_allclose(frame.point_to_mission([7.0, 3.0, 0.2]), [0.6, 0.6, 0.2], atol=1e-3)
    # The log says the same, for `rollo analyse` and any reader.
    logged = read_run(log).messages(TOPIC_FRAME)
    assert [MissionFrame.from_dict(m) for m in logged] == [frame]
    # Set-points go out in the local frame: each attitude the log records (mission frame) is
    # sent turned by -90° (the mission's east is the vehicle's north).
    run = read_run(log)
    recorded = run.messages(TOPIC_ATTITUDE_SETPOINT)
    times_ms = np.array([m["t_s"] * 1000.0 for m in recorded])
    pairs = []
    for r in fake.of_type("SET_ATTITUDE_TARGET"):
        i = int(np.argmin(np.abs(times_ms - r.msg.time_boot_ms - 0.5)))  # sent: ms truncated
        if abs(times_ms[i] - r.msg.time_boot_ms - 0.5) <= 0.5 and r.msg.thrust > 0.0:
            pairs.append((recorded[i]["q_wb_xyzw"], quat_ned_frd_wxyz_to_enu_flu(r.msg.q)))
    assert len(pairs) > 20
    for q_mission, q_local in pairs:
        turned = yaw_from_quat_xyzw(q_local) - yaw_from_quat_xyzw(q_mission)
        assert math.cos(turned - math.radians(90.0)) == pytest.approx(1.0, abs=1e-6)


def test_start_as_is_keeps_the_local_frame_and_refuses_far_from_the_start(
    fake_factory: Factory, mission_path: Path, tmp_path: Path
) -> None:
    fake = fake_factory(position_ned_m=FAR_NED)
    code, doc, _ = _fly(mission_path, fake.url, tmp_path / "a.mcap", "--start", "as-is")
    assert code == 1
    assert doc["outcome"] == "preflight_refused"
    failed = {c["name"] for c in doc["preflight"]["checks"] if c["severity"] == "fail"}  # type: ignore[index]
    assert failed == {"start", "geofence", "start clearance"}  # outside the world, too


def test_as_is_refuses_a_vehicle_standing_against_an_obstacle(
    fake_factory: Factory, mission_path: Path, tmp_path: Path
) -> None:
    # 0.35 m from the start (within its 0.5 m tolerance) but 0.35 m from the box's face, where
    # the vehicle needs half its width plus the buffer.
    fake = fake_factory(position_ned_m=(0.6, 0.95, -0.2))
    code, doc, _ = _fly(mission_path, fake.url, tmp_path / "c.mcap", "--start", "as-is")
    assert code == 1
    failed = {c["name"]: c for c in doc["preflight"]["checks"] if c["severity"] == "fail"}  # type: ignore[index]
    assert list(failed) == ["start clearance"]
    assert "too close to obstacle-1" in failed["start clearance"]["detail"]


def test_a_vehicle_moved_after_the_anchoring_is_not_armed(
    fake_factory: Factory, mission_path: Path, tmp_path: Path
) -> None:
    fake = fake_factory(position_ned_m=FAR_NED)
    mission = load_mission(mission_path)

    def carry(mode: str) -> None:  # the operator moves it while rollo asks
        fake.cfg.position_ned_m = (FAR_NED[0] + 1.0, FAR_NED[1], FAR_NED[2])
        import time  # noqa: PLC0415

        time.sleep(0.3)

    with pytest.raises(LinkError, match=r"moved 1\.00 m"):
        fly_mission(
            FlightRequest(url=fake.url, timeout_s=3.0),
            mission,
            PROFILE,
            open_recorder=lambda: Recorder(tmp_path / "m.mcap"),
            run_autonomy=lambda *_: "running",
            confirm=carry,
        )
    assert not fake.armed


angles = st.floats(-math.pi, math.pi, allow_nan=False)
coords = st.floats(-50.0, 50.0, allow_nan=False)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    yaw_l=angles,
    yaw_m=angles,
    p=st.tuples(coords, coords, coords),
    q=st.tuples(coords, coords, coords),
)
def test_the_frame_maps_both_ways_and_anchors_exactly(
    yaw_l: float, yaw_m: float, p: tuple[float, float, float], q: tuple[float, float, float]
) -> None:
    frame = MissionFrame.anchored(p, yaw_l, q, yaw_m)
    assert_allclose(frame.point_to_mission(p), q, atol=1e-9)
    att = quat_from_euler_xyzw(0.1, -0.2, yaw_l)
    _, _, yaw = euler_from_quat_xyzw(frame.quat_to_mission(att))
    assert math.cos(yaw - yaw_m) == pytest.approx(1.0, abs=1e-9)
    pts = np.array([p, q, (1.0, 2.0, 3.0)])
    assert_allclose(frame.point_to_local(frame.point_to_mission(pts)), pts, atol=1e-9)
    assert_allclose(frame.quat_to_local(frame.quat_to_mission(att)), att, atol=1e-9)
    assert_allclose(frame.vector_to_local(frame.vector_to_mission(q)), q, atol=1e-9)
    assert math.cos(frame.yaw_to_local(yaw_m) - yaw_l) == pytest.approx(1.0, abs=1e-9)
    assert MissionFrame.from_dict(frame.to_dict()).point_to_mission(p) == pytest.approx(
        list(frame.point_to_mission(p)), abs=1e-9
    )
    corners = frame.bounds_to_local_corners(((0, 0, 0), (1, 1, 1)))
    assert_allclose(frame.point_to_mission(corners).min(axis=0), [0, 0, 0], atol=1e-9)


def test_a_geofence_hold_is_judged_in_the_mission_frame_and_sent_in_the_local_one(
    fake_factory: Factory,
) -> None:
    import time  # noqa: PLC0415

    from rollocli.link import FlightSession, Link, Supervisor, SupervisorConfig  # noqa: PLC0415
    from rollocli.link.preflight import PreflightReport  # noqa: PLC0415
    from rollocli.vehicle import AttitudeTarget, ControlProfile  # noqa: PLC0415

    fake = fake_factory(position_ned_m=FAR_NED)
    link = Link.connect(fake.url, timeout_s=2.0)
    try:
        end = time.monotonic() + 3.0
        while link.estimate() is None and time.monotonic() < end:
            time.sleep(0.02)
        # The vehicle at local ENU (7, 3) is mission (0.6, 0.6): inside these bounds in the
        # mission frame, 5 m outside them in the local one.
        frame = MissionFrame.anchored([7.0, 3.0, 0.2], math.pi / 2, [0.6, 0.6, 0.2], 0.0)
        bounds = ((0.0, 0.0, 0.0), (4.0, 2.0, 3.0))
        session = FlightSession(link, Supervisor(SupervisorConfig(bounds_m=bounds)), frame=frame)
        session.engage(PreflightReport(link.url, link.autopilot, ()))
        flying = AttitudeTarget(0.0, (0.0, 0.0, 0.0, 1.0), 0.5, profile=ControlProfile.FLYING)
        for _ in range(10):
            session.send_attitude_target(flying)
            time.sleep(0.02)
        assert session.supervisor.phase.value == "active"  # inside, in the mission frame
        est = session.estimate()
        assert est is not None
        assert_allclose(est.p_world_m, [0.6, 0.6, 0.2], atol=1e-3)
        # Move the mission's geofence under the vehicle: it is now outside, and holds where it
        # is — a hold sent in the autopilot's frame, at its own local position.
        session.supervisor.config = SupervisorConfig(bounds_m=((2.0, 2.0, 0.0), (4.0, 4.0, 3.0)))
        for _ in range(5):
            session.send_attitude_target(flying)
            time.sleep(0.02)
        assert session.supervisor.phase.value == "holding"
        time.sleep(0.1)
        holds = fake.of_type("SET_POSITION_TARGET_LOCAL_NED")
        assert holds
        m = holds[-1].msg
        assert_allclose([m.x, m.y, m.z], FAR_NED, atol=1e-3)
    finally:
        link.close()
