"""The bridges against the real firmware: the user's own PX4 / ArduCopter SITL builds.

These run only where ``ROLLO_PX4_SITL`` (PX4's ``build/px4_sitl_default``) or
``ROLLO_ARDUPILOT_SITL`` (``build/sitl/bin/arducopter``) name a build; elsewhere they skip with
that reason. They check the handshake (the firmware connects, its outputs come back at its rate,
the plant rests disarmed) and that the firmware reports the plant's battery as its own;
``bench/firmware_in_loop.py`` flies the course.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavutil

from rollocli.config import load_profile
from rollocli.hil import Home, open_bridge
from rollocli.hil.ardupilot import write_battery_script

PROFILE = load_profile()
#: What the firmware needs to take the plant's battery (README, "Real firmware in the loop").
ARDUPILOT_DEFAULTS = "FRAME_CLASS 1\nFRAME_TYPE 1\nSCR_ENABLE 1\nBATT_MONITOR 29\n"


def _build(var: str, relative: str) -> Path:
    value = os.environ.get(var)
    if not value:
        pytest.skip(f"{var} is not set: no real SITL build to run against")
    exe = Path(value) / relative if relative else Path(value)
    if not exe.is_file():
        pytest.skip(f"{var}={value}: {exe} does not exist")
    return Path(value)


def _battery_volts(conn: Any, ask_streams: bool, timeout_s: float) -> list[float]:
    """Battery voltages the firmware reports over MAVLink (SYS_STATUS), up to ``timeout_s``."""
    volts: list[float] = []
    end = time.monotonic() + timeout_s
    asked = False
    while time.monotonic() < end and len(volts) < 5:
        msg = conn.recv_match(type=["HEARTBEAT", "SYS_STATUS"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "HEARTBEAT" and ask_streams and not asked:
            conn.mav.request_data_stream_send(1, 1, 0, 4, 1)  # ArduPilot streams on demand
            asked = True
        elif msg.get_type() == "SYS_STATUS" and msg.current_battery > 0:
            volts.append(msg.voltage_battery / 1000.0)
    return volts


def _serve_and_boot(
    autopilot: str, firmware: list[str], env: dict[str, str], work: Path, telemetry: str
) -> tuple[int, list[float], float]:
    plant, bridge = open_bridge(autopilot, PROFILE, speed=1.0)
    proc = subprocess.Popen(
        ["nice", "-n", "10", *firmware],
        cwd=work,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    conn: Any = None
    try:
        bridge.start()
        # ArduPilot SITL starts its physics only once SERIAL0 has a client.
        conn = mavutil.mavlink_connection(telemetry, source_system=245, retries=30)
        end = time.monotonic() + 60.0
        while time.monotonic() < end and bridge.status().frames < 500:
            time.sleep(0.1)
        frames = int(bridge.status().frames)
        assert not bridge.status().armed
        volts = _battery_volts(conn, autopilot == "ardupilot", 60.0)
        reading = plant.battery()
        assert reading is not None
    finally:
        if conn is not None:
            conn.close()
        proc.terminate()
        proc.wait(timeout=10)
        bridge.close()
        plant.close()
    return frames, volts, reading.voltage_v


def test_arducopter_sitl_runs_on_the_json_bridge_with_the_plant_battery() -> None:
    exe = _build("ROLLO_ARDUPILOT_SITL", "")
    home = Home()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        (work / "rollo.parm").write_text(ARDUPILOT_DEFAULTS, encoding="utf-8")
        write_battery_script(work)
        args = [str(exe), "--model", "JSON:127.0.0.1", "--speedup", "1", "-I0", "--home"]
        args += [f"{home.lat_deg},{home.lon_deg},{home.alt_m},0", "--defaults", "rollo.parm"]
        frames, volts, plant_v = _serve_and_boot(
            "ardupilot", args, dict(os.environ), work, "tcp:127.0.0.1:5760"
        )
    assert frames >= 500
    assert volts, "ArduPilot never reported a battery with current: the Lua script did not run"
    assert volts[-1] == pytest.approx(plant_v, abs=0.1)


def test_px4_sitl_runs_lockstep_on_the_simulator_bridge_with_the_plant_battery() -> None:
    build = _build("ROLLO_PX4_SITL", "bin/px4")
    env = {**os.environ, "PX4_SIM_MODEL": "none_iris", "PX4_PARAM_SIM_BAT_ENABLE": "0"}
    with tempfile.TemporaryDirectory() as rootfs:
        args = [str(build / "bin" / "px4"), "-d", str(build / "etc"), "-w", rootfs]
        frames, volts, plant_v = _serve_and_boot(
            "px4", args, env, Path(rootfs), "udpin:127.0.0.1:14540"
        )
    assert frames >= 500
    assert volts, "PX4 never reported a battery with current: BATTERY_STATUS not taken"
    assert volts[-1] == pytest.approx(plant_v, abs=0.1)
