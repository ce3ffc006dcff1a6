"""``rollo fly`` end to end against the plant served as a MAVLink vehicle (real time, loopback).

The same mission also runs in ``rollo sim``; both logs analysed with ``rollo analyse`` must give
the same rolling energy (the same pipeline, controller and plant, with MAVLink in between).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from rollocli.cli.main import cli
from rollocli.config import load_mission, load_profile
from rollocli.plant import Plant
from rollocli.recording import TOPIC_BATTERY, TOPIC_EVENTS, read_run
from rollocli.sitl import MavlinkPlant

MISSION = """\
schema: rollo.mission/1
name: short_roll
description: roll 1.6 m ahead on an open floor
known_map: true
time_limit_s: 25.0
world: {x_m: [-1.0, 4.0], y_m: [-1.5, 1.5], height_m: 3.0}
start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0}
goals: [{x_m: 1.6, y_m: 0.0}]
"""

PARAMS = {
    "px4": ["COM_OBL_RC_ACT=4"],  # rollo sets COM_DISARM_LAND/PRFLT -1 itself while rolling
    "ardupilot": ["GUID_OPTIONS=8", "FS_GCS_ENABLE=5", "MAV_GCS_SYSID=245"],
}

#: Real time on loopback: simulated seconds at a fixed wall-clock pace.
pytestmark = pytest.mark.slow


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _energy(log: Path) -> dict[str, object]:
    result = CliRunner().invoke(cli, ["analyse", str(log), "--json"])
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert isinstance(doc, dict)
    return doc


@pytest.fixture(scope="module")
def mission_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("fly") / "short_roll.yaml"
    path.write_text(MISSION)
    return path


@pytest.fixture(scope="module")
def sim_energy(mission_path: Path, tmp_path_factory: pytest.TempPathFactory) -> float:
    log = tmp_path_factory.mktemp("sim") / "sim.mcap"
    result = CliRunner().invoke(cli, ["sim", str(mission_path), "--out", str(log), "--json"])
    assert result.exit_code == 0, result.output
    rolling = _energy(log)["per_mode"]["rolling"]  # type: ignore[index]
    return float(rolling["energy_j"])


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_fly_rolls_the_mission_like_sim(
    autopilot: str, mission_path: Path, sim_energy: float, tmp_path: Path
) -> None:
    port = _free_udp_port()
    mission = load_mission(mission_path)
    profile = load_profile()
    x, y, z = mission.start_p_world_m
    plant = Plant(
        profile,
        mission.boxes(),
        start_p_world_m=(x, y, z + profile.wheels.radius_m),
        start_yaw_rad=mission.start_yaw_rad,
        lidar=False,
    )
    server = MavlinkPlant(plant, url=f"udpout:127.0.0.1:{port}", autopilot=autopilot)
    log = tmp_path / "fly.mcap"
    args = ["fly", str(mission_path), "--connect", f"udpin:127.0.0.1:{port}"]
    args += ["--autopilot", autopilot, "--yes", "--json", "--out", str(log)]
    for p in PARAMS[autopilot]:
        args += ["--param", p]
    with plant, server:
        server.start()
        result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["autonomy"] == "rollocli.autonomy.run_mission: goal_reached"
    assert doc["phase"] == "done"
    flown = _energy(log)
    # The log goes on until the vehicle is disarmed (the landing is part of the flight's
    # energy); the stretch the simulation rolled ends where the mission ended.
    run = read_run(log)
    events = run.messages(TOPIC_EVENTS)
    end = next(
        t
        for t, e in zip(run.times_s(TOPIC_EVENTS), events, strict=True)
        if e["text"].startswith(("phase leveling", "phase landing"))
    )
    t = run.times_s(TOPIC_BATTERY)
    power = np.array([m["power_w"] for m in run.messages(TOPIC_BATTERY)], dtype=float)
    mission = t <= end
    assert t[-1] > end + 0.5  # recorded on into the landing
    rolled_j = float(np.trapezoid(power[mission], t[mission]))
    # The same stretch rolled through MAVLink costs what it costs in the simulation. This 1.6 m
    # roll (~5 s) is mostly start and stop, whose timing follows the wall clock here, so ±25 %;
    # bench/fly_test_course.py checks the whole test course against 15 %.
    assert rolled_j == pytest.approx(sim_energy, rel=0.25)
    rolling = flown["per_mode"]["rolling"]  # type: ignore[index]
    assert float(rolling["energy_j"]) > rolled_j  # the landing is in the log's energy
    assert flown["per_mode"]["flying"]["time_s"] in (0.0, None)  # type: ignore[index]


def test_kill_9_while_rolling_leaves_px4_disarmed(tmp_path: Path) -> None:
    """Issue 15 item 6: with the old advice (COM_DISARM_LAND/PRFLT -1) a rollo killed while
    rolling left PX4 landed and armed for ever; rollo's COM_OBL_RC_ACT 7 while on the ground
    makes PX4 disarm COM_OF_LOSS_T (1 s) after the last set-point. A kill -9 restores nothing:
    the 7 stays (the report and the README say so, and the next pre-flight refuses it)."""
    port = _free_udp_port()
    mission_path = tmp_path / "long_roll.yaml"
    mission_path.write_text(MISSION.replace("x_m: 1.6", "x_m: 3.5"))  # time to be killed in
    mission = load_mission(mission_path)
    profile = load_profile()
    x, y, z = mission.start_p_world_m
    plant = Plant(profile, mission.boxes(), start_p_world_m=(x, y, z + profile.wheels.radius_m))
    server = MavlinkPlant(plant, url=f"udpout:127.0.0.1:{port}", autopilot="px4")
    args = [sys.executable, "-m", "rollocli", "fly", str(mission_path), "--yes", "--autopilot"]
    args += ["px4", "--connect", f"udpin:127.0.0.1:{port}", "--out", str(tmp_path / "k.mcap")]
    for p in ("COM_OBL_RC_ACT=4", "COM_DISARM_LAND=-1", "COM_DISARM_PRFLT=-1"):
        args += ["--param", p]
    root = str(Path(__file__).resolve().parents[2])
    env = {**os.environ, "PYTHONPATH": root + os.pathsep + os.environ.get("PYTHONPATH", "")}
    with plant, server:
        server.start()
        proc = subprocess.Popen(
            args,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            end = time.monotonic() + 60.0
            status = server.status()
            while time.monotonic() < end and not (status.armed and status.p_world_m[0] > x + 0.3):
                time.sleep(0.02)
                status = server.status()
            assert status.armed, f"rollo never rolled the sitl: {status.line()}"
            rolled_to = status.p_world_m
            proc.kill()  # SIGKILL: no handler, no finally, no restore
            proc.wait(timeout=10)
            killed = time.monotonic()
            while time.monotonic() < killed + 8.0 and server.status().armed:
                time.sleep(0.02)
            disarmed_after_s = time.monotonic() - killed
        finally:
            if proc.poll() is None:
                proc.kill()
        obl = server.stack.params["COM_OBL_RC_ACT"]
    assert rolled_to[0] > x + 0.05  # it was rolling when killed
    assert disarmed_after_s < 1.0 + 1.5  # COM_OF_LOSS_T, plus the wall-clock margin under load
    assert obl == 7


def test_start_here_rolls_the_mission_from_where_the_vehicle_stands(tmp_path: Path) -> None:
    """Issue 15 item 3 end to end: the plant stands 2 m east and 1 m north of the mission's
    start, facing north; with ``--start here`` the mission (1.6 m ahead) is laid out from it, so
    the vehicle rolls 1.6 m north in the autopilot's frame and reaches the goal."""
    port = _free_udp_port()
    mission_path = tmp_path / "short_roll.yaml"
    mission_path.write_text(MISSION)
    profile = load_profile()
    start_local = (2.0, 1.0, profile.wheels.radius_m)
    plant = Plant(profile, (), start_p_world_m=start_local, start_yaw_rad=np.pi / 2, lidar=False)
    server = MavlinkPlant(plant, url=f"udpout:127.0.0.1:{port}", autopilot="px4")
    log = tmp_path / "here.mcap"
    args = ["fly", str(mission_path), "--connect", f"udpin:127.0.0.1:{port}", "--autopilot"]
    args += ["px4", "--yes", "--json", "--out", str(log), "--param", "COM_OBL_RC_ACT=4"]
    with plant, server:
        server.start()
        result = CliRunner().invoke(cli, args)
        end_local = server.status().p_world_m
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    assert doc["outcome"] == "goal_reached"
    assert doc["frame"]["mode"] == "here"
    assert doc["frame"]["yaw_offset_deg"] == pytest.approx(-90.0, abs=2.0)
    # 1.6 m "east" in the mission is 1.6 m north here (the goal's tolerance is 0.3 m).
    assert end_local[0] == pytest.approx(2.0, abs=0.35)
    assert end_local[1] == pytest.approx(1.0 + 1.6, abs=0.35)
