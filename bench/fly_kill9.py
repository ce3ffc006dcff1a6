"""What the autopilot does when ``rollo fly`` is killed with ``kill -9`` (issue 15, item 6).

For each case, serve the plant as PX4 or ArduPilot (``rollo sitl`` in-process, real time, the
autopilots' defaults plus the one ``--param`` the pre-flight asks for), run ``rollo fly`` as a
subprocess, SIGKILL it once the vehicle is rolling (or flying), and print how long the vehicle
then stays armed and what PX4's COM_OBL_RC_ACT is left at. rollo's own rule on PX4: COM_OBL_RC_ACT 7
(Disarm) while on the ground, the user's (Land) in the air. About 20 s of wall time per case.
Run: ``python bench/fly_kill9.py``.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from rollocli.config import load_profile
from rollocli.plant import Plant
from rollocli.sitl import MavlinkPlant

MISSION = """\
schema: rollo.mission/1
name: kill_roll
description: roll (or fly) 3.5 m ahead on an open floor
known_map: true
time_limit_s: 40.0
world: {x_m: [-1.0, 5.0], y_m: [-1.5, 1.5], height_m: 3.0}
start: {x_m: 0.0, y_m: 0.0, yaw_deg: 0.0}
goals: [{x_m: 3.5, y_m: 0.0}]
"""
CASES = (
    ("px4", "hybrid", ["COM_OBL_RC_ACT=4", "COM_DISARM_LAND=2"]),
    ("px4", "fly-only", ["COM_OBL_RC_ACT=4", "COM_DISARM_LAND=2"]),
    ("ardupilot", "hybrid", ["GUID_OPTIONS=8", "FS_GCS_ENABLE=5", "MAV_GCS_SYSID=245"]),
)
WAIT_S = 30.0


def run(autopilot: str, mobility: str, params: list[str], folder: Path) -> str:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    mission = folder / "kill_roll.yaml"
    mission.write_text(MISSION)
    profile = load_profile()
    plant = Plant(profile, (), start_p_world_m=(0.0, 0.0, profile.wheels.radius_m), lidar=False)
    server = MavlinkPlant(plant, url=f"udpout:127.0.0.1:{port}", autopilot=autopilot)
    args = [sys.executable, "-m", "rollocli", "fly", str(mission), "--yes", "--autopilot"]
    args += [autopilot, "--connect", f"udpin:127.0.0.1:{port}", "--mobility", mobility]
    args += ["--out", str(folder / "k.mcap")]
    for p in params:
        args += ["--param", p]
    root = str(Path(__file__).resolve().parents[1])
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
            while time.monotonic() < end and not (status.armed and status.p_world_m[0] > 0.5):
                time.sleep(0.02)
                status = server.status()
            if not status.armed:
                return f"never got going: {status.line()}"
            before = status
            proc.kill()
            proc.wait(timeout=10)
            killed = time.monotonic()
            while time.monotonic() < killed + WAIT_S and server.status().armed:
                time.sleep(0.02)
            after = server.status()
            armed_s = time.monotonic() - killed
        finally:
            if proc.poll() is None:
                proc.kill()
        extra = ""
        if autopilot == "px4":
            extra = f", COM_OBL_RC_ACT left at {server.stack.params['COM_OBL_RC_ACT']:g}"
    state = "still ARMED" if after.armed else "disarmed"
    return (
        f"killed at z {before.p_world_m[2]:.2f} m ({before.mode}); {state} {armed_s:.1f} s later, "
        f"{after.mode}, z {after.p_world_m[2]:.2f} m{extra}"
    )


def main() -> None:
    for autopilot, mobility, params in CASES:
        with tempfile.TemporaryDirectory() as tmp:
            line = run(autopilot, mobility, params, Path(tmp))
        print(f"{autopilot:9s} {mobility:8s} kill -9: {line}", flush=True)


if __name__ == "__main__":
    main()
