"""``rollo fly`` over MAVLink against the plant served as PX4 and as ArduPilot, on the test course.

For each autopilot: serve the plant (``rollo sitl`` in-process, real time), fly
``missions/test_course.yaml`` with the obstacles (rolls, hops, lands) with ``rollo fly``, analyse
the MCAP with ``rollo analyse`` and put its per-mode energy beside ``rollo sim`` on the same mission
with the same perception (the prior map; the MAVLink vehicle has no lidar). Target: within 15 %.
Real time: about 2 minutes per autopilot. Run: ``python bench/fly_test_course.py [px4|ardupilot]``.
"""

from __future__ import annotations

import json
import socket
import sys
import tempfile
from pathlib import Path

from click.testing import CliRunner

from rollocli.cli.main import cli
from rollocli.config import load_mission, load_profile
from rollocli.plant import Plant
from rollocli.sitl import MavlinkPlant

PARAMS = {
    "px4": ["COM_OBL_RC_ACT=4"],  # rollo sets COM_DISARM_LAND/PRFLT -1 itself while rolling
    "ardupilot": ["GUID_OPTIONS=8", "FS_GCS_ENABLE=5", "MAV_GCS_SYSID=245"],
}


def analyse(log: Path) -> dict[str, dict[str, float]]:
    result = CliRunner().invoke(cli, ["analyse", str(log), "--json"])
    doc = json.loads(result.stdout)
    return {k: v for k, v in doc["per_mode"].items() if v}


def fly(autopilot: str, out: Path) -> tuple[str, dict[str, dict[str, float]]]:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    mission = load_mission("test_course")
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
    args = ["fly", "test_course", "--connect", f"udpin:127.0.0.1:{port}", "--autopilot"]
    args += [autopilot, "--yes", "--json", "--out", str(out)]
    for p in PARAMS[autopilot]:
        args += ["--param", p]
    with plant, server:
        server.start()
        result = CliRunner().invoke(cli, args)
    # Any outcome prints its JSON (exit 0 only for the goal); a crash prints an error line.
    doc = (
        json.loads(result.stdout) if result.stdout.startswith("{") else {"autonomy": result.output}
    )
    return str(doc["autonomy"]), analyse(out)


def main() -> None:
    autopilots = sys.argv[1:] or ["px4", "ardupilot"]
    with tempfile.TemporaryDirectory() as tmp:
        sim_log = Path(tmp) / "sim.mcap"
        CliRunner().invoke(cli, ["sim", "test_course", "--out", str(sim_log), "--json"])
        sim = analyse(sim_log)
        print(
            "rollo sim:   "
            + ", ".join(f"{k} {v['energy_j'] / 1000:.1f} kJ" for k, v in sim.items())
        )
        for autopilot in autopilots:
            how, flown = fly(autopilot, Path(tmp) / f"fly_{autopilot}.mcap")
            parts = []
            for mode, v in flown.items():
                ref = sim.get(mode, {}).get("energy_j")
                off = "" if not ref else f" ({(v['energy_j'] - ref) / ref:+.0%})"
                parts.append(f"{mode} {v['energy_j'] / 1000:.1f} kJ{off}")
            print(f"rollo fly {autopilot}: {how}; " + ", ".join(parts))


if __name__ == "__main__":
    main()
