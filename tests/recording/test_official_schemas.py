"""Every message of a short sim, fly-like and tune log against Foxglove's and rollo's schemas.

Foxglove's schemas come from Foxglove's package (foxglove-schemas-protobuf) through
:func:`rollocli.recording.foxglove_schema`; rollo's from its records. Each message is checked with
``jsonschema``'s Draft 2020-12 validator. The same logs pin what Foxglove needs beyond the schema:
PointCloud strides, the VoxelGrid's Z-Y-X layout, one /tf tree, message time = log time.
"""

from __future__ import annotations

import base64
import math
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner
from numpy.typing import NDArray

from rollocli.cli.main import cli
from rollocli.config import load_mission, load_profile
from rollocli.recording import (
    CHANNELS,
    FOXGLOVE_CHANNELS,
    TOPIC_LIDAR,
    TOPIC_MAP,
    TOPIC_SCENE,
    TOPIC_TF,
    RunLog,
    foxglove_schema,
    read_run,
)
from rollocli.vehicle import (
    AttitudeTarget,
    BatteryReading,
    RangeReading,
    StateEstimate,
)
from tests.support import SensorlessVehicle

jsonschema = pytest.importorskip("jsonschema")

#: A walled corridor with one box: three seconds are enough for maps, plans and the scene.
MISSION = """\
schema: rollo.mission/1
name: schema_check
description: a short corridor with one box
mobility: hybrid
obstacles: true
known_map: false
time_limit_s: {limit}
world:
  x_m: [-1.0, 4.0]
  y_m: [-0.8, 0.8]
  height_m: 2.0
  walls:
    - {{from_m: [-1.0, -0.85], to_m: [4.0, -0.85], height_m: 1.5, thickness_m: 0.1}}
    - {{from_m: [-1.0, 0.85], to_m: [4.0, 0.85], height_m: 1.5, thickness_m: 0.1}}
  obstacles:
    - {{center_m: [1.3, 0.0], size_m: [0.2, 1.6], height_m: 0.4}}
start: {{x_m: 0.0, y_m: 0.0, yaw_deg: 0.0}}
goals:
  - {{x_m: 2.7, y_m: 0.0}}
"""


def _mission(directory: Path, limit_s: float) -> Path:
    path = directory / "schema_check.yaml"
    path.write_text(MISSION.format(limit=limit_s))
    return path


@pytest.fixture(scope="module")
def started_ns() -> int:
    return time.time_ns()


@pytest.fixture(scope="module")
def sim_log(tmp_path_factory: pytest.TempPathFactory, started_ns: int) -> Path:
    del started_ns  # taken before the run
    directory = tmp_path_factory.mktemp("sim")
    out = directory / "sim.mcap"
    result = CliRunner().invoke(
        cli, ["sim", str(_mission(directory, 3.0)), "--out", str(out), "--json"]
    )
    assert result.exit_code in (0, 4), result.output  # 4: the 3 s time limit
    return out


class _ScriptedVehicle(SensorlessVehicle):
    """What ``rollo fly`` sees of an autopilot, minus MAVLink: its clock (boot time, not 0),
    an estimate, battery and height; no ground truth, no lidar."""

    def __init__(self, start_p_m: tuple[float, float, float]) -> None:
        self.now_s = 1234.5  # the autopilot booted 20 minutes ago
        self.start = np.array(start_p_m)
        self.targets: list[AttitudeTarget] = []

    def time_s(self) -> float:
        return self.now_s

    def estimate(self) -> StateEstimate:
        p = self.start + np.array([0.05 * len(self.targets) / 50.0, 0.0, 0.0])
        return StateEstimate(
            self.now_s, p, np.array([0.05, 0.0, 0.0]), np.array([0, 0, 0, 1.0]), np.zeros(3)
        )

    def height_down(self) -> RangeReading:
        return RangeReading(round(self.now_s, 2), 0.12)

    def battery(self) -> BatteryReading:
        return BatteryReading(round(self.now_s, 1), 24.5, 8.0, 0.9)

    def send_attitude_target(self, target: AttitudeTarget) -> None:
        self.targets.append(target)


@pytest.fixture(scope="module")
def fly_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A log written the way ``rollo fly`` writes it (the flight runner and a bare Recorder)."""
    from rollocli.autonomy.realtime import run_mission  # noqa: PLC0415
    from rollocli.recording import Recorder  # noqa: PLC0415

    directory = tmp_path_factory.mktemp("fly")
    mission = load_mission(str(_mission(directory, 2.0)))
    profile = load_profile("rollocopter")
    vehicle = _ScriptedVehicle(mission.start_p_world_m)
    wall = [0.0]

    def sleep(dt: float) -> None:  # a fake wall clock: the run takes no real time
        wall[0] += dt
        vehicle.now_s = 1234.5 + wall[0]

    out = directory / "fly.mcap"
    with Recorder(out, command="rollo fly (scripted)", profile_name=profile.name) as recorder:
        recorder.event(vehicle.time_s(), "supervisor", "phase armed")
        run_mission(vehicle, mission, profile, recorder, clock=lambda: wall[0], sleep=sleep)
    assert len(vehicle.targets) > 50
    return out


@pytest.fixture(scope="module")
def tune_log(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from rollocli.tune.experiments import run_step  # noqa: PLC0415

    out = tmp_path_factory.mktemp("tune") / "pitch.mcap"
    run_step(load_profile("rollocopter"), "pitch", record_path=out)
    return out


def _schema_of(topic: str, run: RunLog) -> dict[str, Any]:
    if topic in FOXGLOVE_CHANNELS:
        assert run.schema_names[topic] == FOXGLOVE_CHANNELS[topic]
        return foxglove_schema(FOXGLOVE_CHANNELS[topic])
    record = CHANNELS[topic]
    assert run.schema_names[topic] == record.SCHEMA_NAME
    return record.json_schema()


def _invalid_counts(path: Path) -> dict[str, tuple[int, int]]:
    """topic → (valid, invalid) message counts, every message checked."""
    run = read_run(path)
    counts: dict[str, tuple[int, int]] = {}
    for topic in run.topics:
        validator = jsonschema.Draft202012Validator(_schema_of(topic, run))
        bad = sum(1 for m in run.messages(topic) if not validator.is_valid(m))
        counts[topic] = (len(run.messages(topic)) - bad, bad)
    return counts


@pytest.mark.parametrize("log", ["sim_log", "fly_log", "tune_log"])
def test_every_message_is_valid_against_the_official_schemas(
    log: str, request: pytest.FixtureRequest
) -> None:
    path = request.getfixturevalue(log)
    counts = _invalid_counts(path)
    invalid = {topic: n for topic, (_, n) in counts.items() if n}
    assert invalid == {}
    assert sum(v for v, _ in counts.values()) > 100


def test_the_logs_cover_every_foxglove_channel(sim_log: Path, fly_log: Path) -> None:
    sim = read_run(sim_log)
    assert set(FOXGLOVE_CHANNELS) <= set(sim.topics)
    fly = read_run(fly_log)
    assert "/rollo/pose" not in fly.topics  # no ground truth in a flight
    assert {"/rollo/plan/global", "/rollo/setpoint/attitude", "/rollo/battery"} <= set(fly.topics)


def test_a_bad_scene_entity_is_rejected_by_the_official_schema(sim_log: Path) -> None:
    validator = jsonschema.Draft202012Validator(foxglove_schema("foxglove.SceneUpdate"))
    update = read_run(sim_log).messages(TOPIC_SCENE)[0]
    assert validator.is_valid(update)
    entity = dict(update["entities"][0])
    del entity["triangles"]  # what every entity lacked before: unused arrays left out
    assert not validator.is_valid({**update, "entities": [entity]})


def test_foxglove_schemas_require_what_the_published_files_require() -> None:
    """The generated schemas' required lists, against foxglove-sdk schemas/jsonschema/*.json."""
    scene = foxglove_schema("foxglove.SceneUpdate")
    entity = scene["properties"]["entities"]["items"]
    assert entity["required"] == [
        "timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata",
        "arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models",
    ]  # fmt: skip
    assert scene["required"] == ["deletions", "entities"]
    grid = foxglove_schema("foxglove.VoxelGrid")
    assert grid["required"] == [
        "timestamp", "frame_id", "pose", "row_count", "column_count", "cell_size",
        "slice_stride", "row_stride", "cell_stride", "fields", "data",
    ]  # fmt: skip
    cloud = foxglove_schema("foxglove.PointCloud")
    assert cloud["required"] == ["timestamp", "frame_id", "pose", "point_stride", "fields", "data"]
    assert cloud["properties"]["data"] == {"type": "string", "contentEncoding": "base64"}
    tf = foxglove_schema("foxglove.FrameTransforms")["properties"]["transforms"]["items"]
    assert tf["required"] == [
        "timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation",
    ]  # fmt: skip
    assert tf["properties"]["timestamp"]["properties"]["nsec"]["maximum"] == 999_999_999
    pose = foxglove_schema("foxglove.PoseInFrame")
    assert pose["required"] == ["timestamp", "frame_id", "pose"]
    numeric = cloud["properties"]["fields"]["items"]["properties"]["type"]["oneOf"]
    assert {o["title"]: o["const"] for o in numeric}["FLOAT32"] == 7


# --- the good parts, pinned -------------------------------------------------------------------


def test_point_cloud_strides(sim_log: Path) -> None:
    clouds = read_run(sim_log).messages(TOPIC_LIDAR)
    assert len(clouds) >= 20  # 10 Hz for 3 s
    for cloud in clouds:
        assert cloud["point_stride"] == 12
        assert cloud["fields"] == [
            {"name": "x", "offset": 0, "type": 7},
            {"name": "y", "offset": 4, "type": 7},
            {"name": "z", "offset": 8, "type": 7},
        ]
        data = base64.b64decode(cloud["data"])
        assert len(data) % 12 == 0
    points = np.frombuffer(base64.b64decode(clouds[-1]["data"]), dtype="<f4").reshape(-1, 3)
    assert len(points) > 100
    # Decoded at this stride and type the points are ranges a lidar returns (a wrong stride or
    # type would give garbage), and most hit the corridor's walls, ±0.85 m to the sides.
    assert np.all(np.isfinite(points))
    assert np.linalg.norm(points, axis=1).max() < 150.0
    assert np.median(np.abs(points[:, 1])) < 1.0


def _solids(run: RunLog) -> list[tuple[NDArray[np.float64], NDArray[np.float64], float]]:
    """The world's boxes from the scene's world entity: centre, size, yaw."""
    world = next(e for m in run.messages(TOPIC_SCENE) for e in m["entities"] if e["id"] == "world")
    out = []
    for cube in world["cubes"]:
        q = cube["pose"]["orientation"]
        yaw = 2.0 * math.atan2(q["z"], q["w"])
        centre = np.array([cube["pose"]["position"][a] for a in "xyz"])
        out.append((centre, np.array([cube["size"][a] for a in "xyz"]), yaw))
    return out


def test_voxel_grid_is_z_y_x_and_its_occupied_cells_are_inside_solids(sim_log: Path) -> None:
    run = read_run(sim_log)
    grid = run.messages(TOPIC_MAP)[-1]
    nx, ny = grid["column_count"], grid["row_count"]
    assert grid["cell_stride"] == 1
    assert grid["row_stride"] == nx
    assert grid["slice_stride"] == nx * ny
    assert grid["fields"] == [{"name": "occupancy", "offset": 0, "type": 1}]  # UINT8
    cells = np.frombuffer(base64.b64decode(grid["data"]), dtype=np.uint8)
    assert cells.size % grid["slice_stride"] == 0
    zyx = np.argwhere(cells.reshape(-1, ny, nx) == 255)
    assert len(zyx) > 50
    res = grid["cell_size"]["x"]
    origin = np.array([grid["pose"]["position"][a] for a in "xyz"])
    centres = origin + (zyx[:, ::-1] + 0.5) * res  # (x, y, z) of each occupied cell
    inside = centres[:, 2] < res  # the floor
    for centre, size, yaw in _solids(run):
        c, s = math.cos(yaw), math.sin(yaw)
        d = centres - centre
        local = np.c_[c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1], d[:, 2]]
        inside |= np.all(np.abs(local) <= size / 2.0 + res, axis=1)
    assert inside.mean() > 0.95


def _tf_edges(run: RunLog) -> Iterator[tuple[str, str]]:
    for message in run.messages(TOPIC_TF):
        for transform in message["transforms"]:
            yield transform["parent_frame_id"], transform["child_frame_id"]


def test_tf_is_one_tree_with_one_root_holding_every_frame(sim_log: Path) -> None:
    run = read_run(sim_log)
    parents: dict[str, set[str]] = {}
    for parent, child in _tf_edges(run):
        parents.setdefault(child, set()).add(parent)
    assert all(len(p) == 1 for p in parents.values())  # one parent per frame, all run long
    frames = set(parents) | {p for ps in parents.values() for p in ps}
    roots = {f for f in frames if f not in parents}
    assert roots == {"map"}
    for start in frames:  # every frame reaches the root without a cycle
        frame, seen = start, {start}
        while frame in parents:
            (frame,) = parents[frame]
            assert frame not in seen
            seen.add(frame)
    used = {m["frame_id"] for t in ("/rollo/pose", "/rollo/pose/estimate") for m in run.messages(t)}
    used |= {e["frame_id"] for m in run.messages(TOPIC_SCENE) for e in m["entities"]}
    used |= {m["frame_id"] for t in (TOPIC_LIDAR, TOPIC_MAP) for m in run.messages(t)}
    assert used <= frames
    assert {m["frame_id"] for m in run.messages("/rollo/pose/estimate")} == {"odom"}


def _ns(stamp: dict[str, int]) -> int:
    return stamp["sec"] * 1_000_000_000 + stamp["nsec"]


@pytest.mark.parametrize("log", ["sim_log", "fly_log", "tune_log"])
def test_message_time_is_log_time(log: str, request: pytest.FixtureRequest) -> None:
    run = read_run(request.getfixturevalue(log))
    zero = run.clock_zero_unix_ns
    for topic in run.topics:
        log_ns = run.log_times_ns(topic)
        for k, message in enumerate(run.messages(topic)):
            if topic == TOPIC_TF:
                stamps = [_ns(t["timestamp"]) for t in message["transforms"]]
            elif topic == TOPIC_SCENE:
                stamps = [_ns(e["timestamp"]) for e in message["entities"]]
            elif topic in FOXGLOVE_CHANNELS:
                stamps = [_ns(message["timestamp"])]
            else:
                stamps = [zero + round(message["t_s"] * 1e9)]
            assert stamps
            assert set(stamps) == {int(log_ns[k])}, (topic, k)


def test_log_times_are_the_wall_clock_at_the_start_plus_sim_time(
    sim_log: Path, started_ns: int
) -> None:
    run = read_run(sim_log)
    zero = run.clock_zero_unix_ns
    assert started_ns <= zero <= time.time_ns()
    assert run.metadata_records["rollo.clock"]["clock_zero_unix_ns"] == str(zero)
    battery = run.channel("/rollo/battery")
    assert battery["t_s"][0] < 0.1  # the reader hands out the run clock
    assert 2.5 < battery["t_s"][-1] <= 3.0
    assert run.times_s(TOPIC_MAP)[0] < 1.5


def test_a_flight_s_zero_is_the_autopilot_s_boot(fly_log: Path) -> None:
    run = read_run(fly_log)
    first = run.channel("/rollo/events")["t_s"][0]
    assert first == pytest.approx(1234.5)  # the autopilot's clock is kept as the run clock
    # log time = zero + boot time ≈ the wall clock when the flight was recorded
    assert abs(run.log_times_ns("/rollo/events")[0] - time.time_ns()) < 600e9


def test_analyse_and_tune_read_relative_time(sim_log: Path, tune_log: Path) -> None:
    import json  # noqa: PLC0415

    from rollocli.tune.fromlog import steps_from_log  # noqa: PLC0415

    result = CliRunner().invoke(cli, ["analyse", str(sim_log), "--json"])
    assert result.exit_code == 0, result.output
    assert 2.5 < json.loads(result.stdout)["duration_s"] <= 3.0
    pitch = steps_from_log(tune_log)["pitch"]
    assert pitch.t_step_s == pytest.approx(1.0, abs=0.05)
    assert pitch.t_s[0] < 0.05
