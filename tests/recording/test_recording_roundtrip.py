"""Round trips through Recorder → MCAP → read_run, and the file's layout."""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from numpy.testing import assert_allclose

from rollocli import __version__
from rollocli.errors import RecordingError
from rollocli.geometry import Box, quat_from_euler_xyzw, quat_multiply_xyzw, quat_rotate_xyzw
from rollocli.recording import (
    CHANNELS,
    CLOCK_ZERO_KEY,
    FOXGLOVE_CHANNELS,
    TOPIC_ATTITUDE_SETPOINT,
    TOPIC_BATTERY,
    TOPIC_CONTROL_TERMS,
    TOPIC_EVENTS,
    TOPIC_HEIGHT_DOWN,
    TOPIC_HEIGHT_UP,
    TOPIC_IMU,
    TOPIC_LIDAR,
    TOPIC_MODE,
    TOPIC_MOTION_SETPOINT,
    TOPIC_MOTORS,
    TOPIC_POSE,
    TOPIC_POSE_ESTIMATE,
    TOPIC_SCENE,
    TOPIC_STATE_ESTIMATE,
    TOPIC_STATE_TRUTH,
    TOPIC_TF,
    TOPIC_WHEELS,
    BatteryRecord,
    EventRecord,
    Record,
    Recorder,
    StateRecord,
    VehicleShape,
    foxglove_schema,
    read_run,
)
from rollocli.vehicle import (
    AttitudeTarget,
    ControlProfile,
    ImuReading,
    Mode,
    PointCloud,
    RangeReading,
    StateEstimate,
    WheelReading,
)

RATE_HZ = 50
DURATION_S = 25.0  # long enough for the world to be redrawn at 10 s and 20 s
N = int(DURATION_S * RATE_HZ)
SHAPE = VehicleShape((0.40, 0.40, 0.15), 0.20, 0.03, 0.62)
BOXES = [
    Box((2.0, 0.0, 0.5), (0.2, 4.0, 1.0), 0.0, "wall"),
    Box((1.0, 1.0, 0.25), (0.5, 0.5, 0.5), 0.4, "obstacle-1", removable=True),
]
PROFILE_YAML = "name: rollocopter\nmass:\n  total_kg: 4.231\n"
MISSION_YAML = "name: corridor\ngoal: [5, 0, 0]\n"
MODES = [Mode.ROLLING, Mode.TAKING_OFF, Mode.FLYING, Mode.LANDING]
CHUNK_SPAN_NS = 1_000_000_000
ZERO_NS = 1_765_000_000_123_456_789  # the run clock's zero: 2025-12-06, Unix ns


def _truth(t: float) -> StateEstimate:
    return StateEstimate(
        t,
        np.array([0.3 * t, math.sin(t), 0.2]),
        np.array([0.3, math.cos(t), 0.0]),
        quat_from_euler_xyzw(0.01, 0.1 * math.sin(t), 0.05 * t),
        np.array([0.0, 0.1 * math.cos(t), 0.05]),
    )


def _estimate(t: float) -> StateEstimate:
    """A drifting estimate: offset grows with time, yaw error too; invalid after 20 s."""
    truth = _truth(t)
    q_err = quat_from_euler_xyzw(0.0, 0.0, 0.002 * t)
    return StateEstimate(
        t,
        truth.p_world_m + np.array([0.01 * t, -0.005 * t, 0.0]),
        truth.v_world_m_s,
        quat_multiply_xyzw(q_err, truth.q_wb_xyzw),
        truth.w_body_rad_s,
        valid=t < 20.0,
    )


def _points(i: int) -> np.ndarray:
    rng = np.random.default_rng(i)
    return rng.uniform(-5.0, 5.0, size=(200, 3))


def _write_run(path: Path) -> None:
    with Recorder(
        path,
        seed=42,
        command="rollo sim corridor --seed 42",
        profile_name="rollocopter",
        mission_name="corridor",
        profile_yaml=PROFILE_YAML,
        mission_yaml=MISSION_YAML,
        vehicle_shape=SHAPE,
        clock_zero_unix_ns=ZERO_NS,
    ) as rec:
        rec.world(0.0, BOXES)
        for i in range(N):
            t = i / RATE_HZ
            rec.battery(
                t, 24.0 - 0.01 * t, None if i % 7 == 0 else 10.0 + i, 240.0, 0.95 - 1e-4 * i
            )
            rec.mode(t, MODES[i % 4])
            rec.state(TOPIC_STATE_TRUTH, t, _truth(t))
            rec.state(TOPIC_STATE_ESTIMATE, t, _estimate(t))
            rec.attitude_target(
                AttitudeTarget(
                    t,
                    (0.0, 0.1, 0.0, math.sqrt(0.99)),
                    0.4 + 1e-4 * i,
                    None if i % 2 else 0.1,
                    ControlProfile.ROLLING if i % 3 else ControlProfile.FLYING,
                )
            )
            rec.motion_setpoint(
                t, [t, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0], yaw_rad=0.5, mode=Mode.FLYING
            )
            rec.terms(t, {"e_pitch_rad": 0.01 * i, "i_term": -1.0, "bad": float("nan")})
            rec.motors(t, [1.0, 2.0, 3.0, 4.0], [1.5, 2.5, 3.5, i])
            rec.imu(ImuReading(t, np.array([0.1, 0.2, 0.3]), np.array([0.0, 0.0, 9.8])))
            rec.height_down(RangeReading(t, 0.2 + 0.001 * i))
            rec.height_up(RangeReading(t, None))
            rec.wheels(WheelReading(t, (0.1 * i, 0.2 * i), (5.0, 5.0)))
            rec.poses(t, _estimate(t), _truth(t))
            rec.vehicle_scene(t)
            if i % 5 == 0:
                rec.lidar(PointCloud(t, _points(i), 200))
            if i == 100:
                rec.event(t, "mode", "rolling → taking_off")


@pytest.fixture(scope="module")
def run_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rec") / "run.mcap"
    _write_run(path)
    return path


def _times() -> np.ndarray:
    return np.arange(N) / RATE_HZ


# --- the file's layout ------------------------------------------------------------------------


def test_header_metadata_and_attachments(run_path: Path) -> None:
    run = read_run(run_path)
    assert run.library == f"rollo {__version__}"
    assert run.profile == "rollo"
    assert run.metadata == {
        "version": __version__,
        "seed": "42",
        "command": "rollo sim corridor --seed 42",
        "profile": "rollocopter",
        "mission": "corridor",
    }
    assert run.metadata_records["rollo.clock"] == {
        CLOCK_ZERO_KEY: str(ZERO_NS),
        "clock_zero_utc": "2025-12-06T05:46:40.123456789Z",
    }
    assert run.clock_zero_unix_ns == ZERO_NS
    assert run.attachments == {"profile.yaml": PROFILE_YAML, "mission.yaml": MISSION_YAML}
    assert run.partial is False
    with run_path.open("rb") as f:
        media = {a.name: a.media_type for a in make_reader(f).iter_attachments()}
    assert media == {"profile.yaml": "application/yaml", "mission.yaml": "application/yaml"}


def test_every_chunk_spans_at_most_one_second(run_path: Path) -> None:
    with run_path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    assert summary.statistics is not None
    chunks = summary.chunk_indexes
    # 25 s of data cannot fit in fewer than 25 chunks of ≤ 1 s.
    assert len(chunks) >= 25
    spans = [c.message_end_time - c.message_start_time for c in chunks]
    assert max(spans) <= CHUNK_SPAN_NS
    assert all(c.compression == "zstd" for c in chunks)
    # Log time is the clock zero plus simulated time: the file covers zero + 0 … (N-1)/50 s.
    assert summary.statistics.message_start_time == ZERO_NS
    assert summary.statistics.message_end_time == ZERO_NS + round((N - 1) / RATE_HZ * 1e9)


def test_schemas_and_encodings(run_path: Path) -> None:
    run = read_run(run_path)
    assert run.schema_names[TOPIC_STATE_TRUTH] == "rollo.State.v1"
    assert run.schema_names[TOPIC_STATE_ESTIMATE] == "rollo.State.v1"
    assert run.schema_names[TOPIC_BATTERY] == "rollo.Battery.v1"
    assert run.schema_names[TOPIC_TF] == "foxglove.FrameTransforms"
    assert run.schema_names[TOPIC_POSE] == "foxglove.PoseInFrame"
    assert run.schema_names[TOPIC_LIDAR] == "foxglove.PointCloud"
    assert run.schema_names[TOPIC_SCENE] == "foxglove.SceneUpdate"
    with run_path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    assert {s.encoding for s in summary.schemas.values()} == {"jsonschema"}
    assert {c.message_encoding for c in summary.channels.values()} == {"json"}
    # mcap's own (seeking, index-driven) reader sees the same messages as read_run.
    with run_path.open("rb") as f:
        theirs = [
            (m.log_time, json.loads(m.data))
            for _, _, m in make_reader(f).iter_messages(topics=[TOPIC_BATTERY])
        ]
    assert [m for _, m in theirs] == run.messages(TOPIC_BATTERY)
    assert [t for t, _ in theirs] == run.log_times_ns(TOPIC_BATTERY).tolist()


# --- rollo's channels read back ---------------------------------------------------------------


def test_battery_round_trip(run_path: Path) -> None:
    c = read_run(run_path).channel(TOPIC_BATTERY)
    i = np.arange(N)
    assert_allclose(c["t_s"], _times(), atol=0)
    assert_allclose(c["voltage_v"], 24.0 - 0.01 * _times(), rtol=1e-15)
    expected_current = np.where(i % 7 == 0, np.nan, 10.0 + i)
    assert_allclose(c["current_a"], expected_current, rtol=0)  # NaN where null
    assert_allclose(c["soc"], 0.95 - 1e-4 * i, rtol=1e-15)
    assert_allclose(c["power_w"], 240.0)


def test_mode_round_trip(run_path: Path) -> None:
    c = read_run(run_path).channel(TOPIC_MODE)
    expected = np.array([MODES[i % 4].value for i in range(N)])
    assert c["mode"].tolist() == expected.tolist()


def test_state_round_trip(run_path: Path) -> None:
    run = read_run(run_path)
    truth = run.channel(TOPIC_STATE_TRUTH)
    estimate = run.channel(TOPIC_STATE_ESTIMATE)
    ts = _times()
    assert truth["p_world_m"].shape == (N, 3)
    assert truth["q_wb_xyzw"].shape == (N, 4)
    assert_allclose(truth["p_world_m"], [_truth(t).p_world_m for t in ts], rtol=1e-15)
    assert_allclose(truth["v_world_m_s"], [_truth(t).v_world_m_s for t in ts], rtol=1e-15)
    assert_allclose(truth["q_wb_xyzw"], [_truth(t).q_wb_xyzw for t in ts], rtol=1e-15)
    assert_allclose(truth["w_body_rad_s"], [_truth(t).w_body_rad_s for t in ts], rtol=1e-15)
    assert truth["valid"].dtype == bool
    assert truth["valid"].all()
    assert estimate["valid"].tolist() == (ts < 20.0).tolist()
    assert_allclose(estimate["p_world_m"], [_estimate(t).p_world_m for t in ts], rtol=1e-15)


def test_setpoints_terms_motors_round_trip(run_path: Path) -> None:
    run = read_run(run_path)
    i = np.arange(N)
    att = run.channel(TOPIC_ATTITUDE_SETPOINT)
    assert_allclose(att["q_wb_xyzw"], np.tile([0.0, 0.1, 0.0, math.sqrt(0.99)], (N, 1)))
    assert_allclose(att["throttle"], 0.4 + 1e-4 * i, rtol=1e-15)
    assert_allclose(att["yaw_rate_rad_s"], np.where(i % 2, np.nan, 0.1))
    assert att["profile"].tolist() == ["rolling" if k % 3 else "flying" for k in range(N)]
    motion = run.channel(TOPIC_MOTION_SETPOINT)
    assert_allclose(motion["p_world_m"][:, 0], _times(), rtol=1e-15)
    assert_allclose(motion["yaw_rad"], 0.5)
    assert set(motion["mode"].tolist()) == {"flying"}
    terms = run.channel(TOPIC_CONTROL_TERMS)
    assert_allclose(terms["e_pitch_rad"], 0.01 * i, rtol=1e-15)
    assert np.isnan(terms["bad"]).all()  # NaN is written as null, read back as NaN
    motors = run.channel(TOPIC_MOTORS)
    assert motors["thrust_n"].shape == (N, 4)
    assert_allclose(motors["command_n"][:, 3], i)


def test_sensors_and_events_round_trip(run_path: Path) -> None:
    run = read_run(run_path)
    imu = run.channel(TOPIC_IMU)
    assert_allclose(imu["gyro_body_rad_s"], np.tile([0.1, 0.2, 0.3], (N, 1)))
    assert_allclose(imu["accel_body_m_s2"][:, 2], 9.8)
    assert_allclose(run.channel(TOPIC_HEIGHT_DOWN)["range_m"], 0.2 + 0.001 * np.arange(N))
    assert np.isnan(run.channel(TOPIC_HEIGHT_UP)["range_m"]).all()
    wheels = run.channel(TOPIC_WHEELS)
    assert_allclose(wheels["angle_rad"], np.c_[0.1 * np.arange(N), 0.2 * np.arange(N)])
    events = run.messages(TOPIC_EVENTS)
    assert events == [{"t_s": 100 / RATE_HZ, "kind": "mode", "text": "rolling → taking_off"}]


def test_messages_are_json_payloads_and_log_times_match(run_path: Path) -> None:
    run = read_run(run_path)
    first = run.messages(TOPIC_BATTERY)[1]
    assert first == {
        "t_s": 1 / RATE_HZ,
        "voltage_v": 24.0 - 0.01 / RATE_HZ,
        "current_a": 11.0,
        "power_w": 240.0,
        "soc": 0.95 - 1e-4,
    }
    expected_ns = ZERO_NS + np.round(_times() * 1e9).astype(np.int64)
    assert (run.log_times_ns(TOPIC_BATTERY) == expected_ns).all()
    assert_allclose(run.times_s(TOPIC_BATTERY), _times(), atol=1e-9)


def test_unknown_topic_is_a_recording_error(run_path: Path) -> None:
    run = read_run(run_path)
    with pytest.raises(RecordingError, match="no messages on /nope"):
        run.channel("/nope")


def test_topics_filter_keeps_only_those(run_path: Path) -> None:
    run = read_run(run_path, topics=[TOPIC_BATTERY])
    assert run.topics == [TOPIC_BATTERY]
    assert len(run.messages(TOPIC_BATTERY)) == N


# --- schemas and Foxglove messages -------------------------------------------------------------


def _embedded_schemas(path: Path) -> dict[str, dict[str, Any]]:
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    by_id = {s.id: s for s in summary.schemas.values()}
    return {c.topic: json.loads(by_id[c.schema_id].data) for c in summary.channels.values()}


def test_embedded_schemas_are_the_records_and_foxglove_packages(run_path: Path) -> None:
    schemas = _embedded_schemas(run_path)
    for topic, schema in schemas.items():
        if topic in FOXGLOVE_CHANNELS:
            assert schema == foxglove_schema(FOXGLOVE_CHANNELS[topic]), topic
        else:
            assert schema == CHANNELS[topic].json_schema(), topic


def test_every_message_validates_against_its_embedded_schema(run_path: Path) -> None:
    jsonschema = pytest.importorskip("jsonschema")
    run = read_run(run_path)
    schemas = _embedded_schemas(run_path)
    for topic in run.topics:
        jsonschema.Draft202012Validator.check_schema(schemas[topic])
        validator = jsonschema.Draft202012Validator(schemas[topic])
        for message in run.messages(topic):
            validator.validate(message)


def test_record_schemas_reject_what_the_records_do_not_allow() -> None:
    jsonschema = pytest.importorskip("jsonschema")
    battery = jsonschema.Draft202012Validator(BatteryRecord.json_schema())
    assert battery.is_valid(BatteryRecord(0.0, 24.0, None, None, 0.5).to_json())
    assert not battery.is_valid({"t_s": 0.0, "voltage_v": 24.0})  # required fields missing
    state = jsonschema.Draft202012Validator(StateRecord.json_schema())
    good = StateRecord(0.0, (0.0, 0.0, 0.0), (0.0,) * 3, (0.0, 0.0, 0.0, 1.0), (0.0,) * 3, True)
    assert state.is_valid(json.loads(json.dumps(good.to_json())))
    assert not state.is_valid({**good.to_json(), "q_wb_xyzw": [0.0, 0.0, 1.0]})  # 3 of 4
    assert not state.is_valid({**good.to_json(), "valid": 1})
    mode = jsonschema.Draft202012Validator(CHANNELS[TOPIC_MODE].json_schema())
    assert not mode.is_valid({"t_s": 0.0, "mode": "swimming"})


def test_records_round_trip_through_their_json() -> None:
    event = EventRecord(1.5, "mode", "rolling → flying")
    assert EventRecord.from_json(json.loads(json.dumps(event.to_json()))) == event
    state = StateRecord(0.1, (1.0, 2.0, 3.0), (0.0,) * 3, (0.0, 0.0, 0.0, 1.0), (0.0,) * 3, False)
    assert StateRecord.from_json(json.loads(json.dumps(state.to_json()))) == state


def test_record_of_makes_values_what_the_fields_declare() -> None:
    # Record.of is what every Sink call builds its record with: widths and types are the record's.
    state = StateRecord.of(
        0.5, np.array([1, 2, 3]), [0, 0, 0], np.array([0.0, 0.0, 0.0, 1.0]), (0, 0, 0), np.True_
    )
    assert state == StateRecord(
        0.5, (1.0, 2.0, 3.0), (0.0,) * 3, (0.0, 0.0, 0.0, 1.0), (0.0,) * 3, True
    )
    assert all(type(c) is float for c in state.p_world_m)
    assert type(state.valid) is bool
    battery = BatteryRecord.of(0.0, np.float32(24.5), None, np.int64(12), None)
    assert battery == BatteryRecord(0.0, 24.5, None, 12.0, None)
    assert type(battery.power_w) is float
    assert CHANNELS[TOPIC_MODE].of(0.0, Mode.FLYING).to_json()["mode"] == "flying"
    with pytest.raises(RecordingError, match="q_wb_xyzw: expected 4 numbers"):
        StateRecord.of(0.0, (0, 0, 0), (0, 0, 0), (0, 0, 1), (0, 0, 0), True)
    with pytest.raises(RecordingError, match="mode: expected one of rolling"):
        CHANNELS[TOPIC_MODE].of(0.0, "swimming")
    with pytest.raises(TypeError, match="takes 2 values after t_s, got 1"):
        CHANNELS[TOPIC_IMU].of(0.0, (0, 0, 0))


def test_schema_names_follow_the_class_names() -> None:
    names = {r.__name__: r.SCHEMA_NAME for r in CHANNELS.values()}
    assert names["AttitudeTargetRecord"] == "rollo.AttitudeTarget.v1"
    assert names["HybridPathRecord"] == "rollo.HybridPath.v1"
    assert names["TuneStepRecord"] == "rollo.TuneStep.v1"

    class StateRecord2(Record, name="State", version=2):
        """A later State."""

    assert StateRecord2.SCHEMA_NAME == "rollo.State.v2"
    assert StateRecord2.json_schema()["title"] == "rollo.State.v2"


def test_typed_reading_refuses_another_schema(run_path: Path) -> None:
    run = read_run(run_path)
    assert run.records(TOPIC_EVENTS, EventRecord) == [
        EventRecord(100 / RATE_HZ, "mode", "rolling → taking_off")
    ]
    with pytest.raises(RecordingError, match=r"carries rollo\.Battery\.v1, not rollo\.State\.v1"):
        run.columns(TOPIC_BATTERY, StateRecord)


def test_lidar_points_are_base64_float32(run_path: Path) -> None:
    run = read_run(run_path)
    clouds = run.messages(TOPIC_LIDAR)
    assert len(clouds) == N // 5
    cloud = clouds[3]
    assert cloud["frame_id"] == "base_link"
    assert cloud["point_stride"] == 12
    assert cloud["fields"] == [
        {"name": "x", "offset": 0, "type": 7},
        {"name": "y", "offset": 4, "type": 7},
        {"name": "z", "offset": 8, "type": 7},
    ]
    points = np.frombuffer(base64.b64decode(cloud["data"]), dtype="<f4").reshape(-1, 3)
    assert_allclose(points, _points(15), rtol=1e-6)  # float32: 7 significant digits
    t_ns = ZERO_NS + 300_000_000
    assert cloud["timestamp"] == {"sec": t_ns // 10**9, "nsec": t_ns % 10**9}


def test_tf_chain_puts_base_link_at_the_truth(run_path: Path) -> None:
    run = read_run(run_path)
    k = 1000  # t = 20 s: the estimate has drifted 0.2 m and 0.04 rad
    t = k / RATE_HZ
    tf = run.messages(TOPIC_TF)[k]["transforms"]
    assert [(x["parent_frame_id"], x["child_frame_id"]) for x in tf] == [
        ("map", "odom"),
        ("odom", "base_link"),
    ]

    def parts(x: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
        p = np.array([x["translation"][a] for a in "xyz"])
        q = np.array([x["rotation"][a] for a in "xyzw"])
        return p, q

    p_mo, q_mo = parts(tf[0])
    p_ob, q_ob = parts(tf[1])
    p_mb = p_mo + quat_rotate_xyzw(q_mo, p_ob)
    q_mb = quat_multiply_xyzw(q_mo, q_ob)
    truth, estimate = _truth(t), _estimate(t)
    assert_allclose(p_ob, estimate.p_world_m, atol=1e-12)
    assert_allclose(p_mb, truth.p_world_m, atol=1e-12)
    assert_allclose(np.abs(q_mb @ truth.q_wb_xyzw), 1.0, atol=1e-12)
    # The drift is visible: map → odom is not the identity.
    assert np.linalg.norm(p_mo) > 0.1
    pose = run.messages(TOPIC_POSE)[k]
    assert pose["frame_id"] == "map"
    assert_allclose([pose["pose"]["position"][a] for a in "xyz"], truth.p_world_m, atol=1e-12)
    est_pose = run.messages(TOPIC_POSE_ESTIMATE)[k]
    assert est_pose["frame_id"] == "odom"  # the estimate's values are odom → base_link
    assert_allclose(
        [est_pose["pose"]["position"][a] for a in "xyz"], estimate.p_world_m, atol=1e-12
    )


def test_scene_has_world_every_10_s_and_vehicle_at_10_hz(run_path: Path) -> None:
    run = read_run(run_path)
    updates = run.messages(TOPIC_SCENE)
    t = run.channel(TOPIC_SCENE)["t_s"]
    ids = [u["entities"][0]["id"] for u in updates]
    world_t = [ti for ti, i in zip(t, ids, strict=True) if i == "world"]
    assert_allclose(world_t, [0.0, 10.0, 20.0], atol=1e-9)
    assert ids.count("vehicle") == 250  # 25 s at 10 Hz
    world = updates[ids.index("world")]["entities"][0]
    assert world["frame_id"] == "map"
    cubes = world["cubes"]
    assert len(cubes) == 2
    assert cubes[1]["size"] == {"x": 0.5, "y": 0.5, "z": 0.5}
    assert_allclose(cubes[1]["pose"]["orientation"]["z"], math.sin(0.2))
    vehicle = updates[ids.index("vehicle")]["entities"][0]
    assert vehicle["frame_id"] == "base_link"
    assert vehicle["frame_locked"] is True
    assert vehicle["cubes"][0]["size"] == {"x": 0.40, "y": 0.40, "z": 0.15}
    wheel_y = sorted(c["pose"]["position"]["y"] for c in vehicle["cylinders"])
    assert_allclose(wheel_y, [-0.31, 0.31])
    assert vehicle["cylinders"][0]["size"] == {"x": 0.40, "y": 0.40, "z": 0.03}


# --- the generic channel and misuse -----------------------------------------------------------


def test_generic_json_channel_with_registered_schema(tmp_path: Path) -> None:
    path = tmp_path / "g.mcap"
    schema = {"type": "object", "properties": {"t_s": {"type": "number"}}}
    with Recorder(path) as rec:
        rec.register_schema("rollo.Plan.v1", schema)
        rec.json("/rollo/plan", "rollo.Plan.v1", 1.5, {"t_s": 1.5, "path": np.eye(2)})
        rec.json("/rollo/other", "rollo.Other.v1", 2.0, {"n": 3}, schema={"type": "object"})
    run = read_run(path)
    assert run.messages("/rollo/plan") == [{"t_s": 1.5, "path": [[1.0, 0.0], [0.0, 1.0]]}]
    assert run.schema_names == {"/rollo/plan": "rollo.Plan.v1", "/rollo/other": "rollo.Other.v1"}
    # From the log time, on the run clock (the zero of a recording without one is its first
    # message's wall-clock time less its t_s).
    assert_allclose(run.channel("/rollo/other")["t_s"], [2.0], atol=1e-9)
    assert run.attachments == {}


def test_misuse_raises_recording_error(tmp_path: Path) -> None:
    rec = Recorder(tmp_path / "m.mcap")
    rec.battery(0.0, 24.0, 1.0, 24.0, 0.9)
    with pytest.raises(RecordingError, match=r"carries rollo\.Battery\.v1"):
        rec.json(TOPIC_BATTERY, "rollo.Mode.v1", 0.1, {"t_s": 0.1, "mode": "flying"})
    with pytest.raises(RecordingError, match="unknown schema"):
        rec.json("/x", "rollo.Nope.v1", 0.1, {})
    with pytest.raises(RecordingError, match="non-negative"):
        rec.battery(-1.0, 24.0, 1.0, 24.0, 0.9)
    with pytest.raises(RecordingError, match="expected 4 numbers"):
        rec.motors(0.0, [1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 4.0])
    with pytest.raises(RecordingError, match="different definition"):
        rec.register_schema("rollo.Battery.v1", {"type": "object"})
    rec.close()
    rec.close()  # idempotent
    with pytest.raises(RecordingError, match="closed"):
        rec.mode(1.0, Mode.FLYING)
    assert read_run(tmp_path / "m.mcap").partial is False


def test_unwritable_path_is_a_recording_error(tmp_path: Path) -> None:
    with pytest.raises(RecordingError, match="cannot create"):
        Recorder(tmp_path / "missing-dir" / "x.mcap")
