"""The bridges against the real firmware: the user's own PX4 / ArduCopter SITL builds.

These run only where ``ROLLO_PX4_SITL`` (PX4's ``build/px4_sitl_default``) or
``ROLLO_ARDUPILOT_SITL`` (``build/sitl/bin/arducopter``) name a build; elsewhere they skip with
that reason. They check the handshake (the firmware connects, its outputs come back at its rate,
the plant rests disarmed), that the firmware reports the plant's battery as its own, and that
ArduCopter takes rollo's rolling parameters;
``bench/firmware_in_loop.py`` flies the course.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavutil

from rollocli.config import load_profile
from rollocli.hil import Home, open_bridge
from rollocli.hil.ardupilot import write_battery_script
from rollocli.plant import Plant
from rollocli.plant.autopilot import ardupilot_params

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


@contextlib.contextmanager
def _firmware(
    autopilot: str, firmware: list[str], env: dict[str, str], work: Path, telemetry: str
) -> Iterator[tuple[Plant, Any, Any]]:
    """The plant served to the firmware, the firmware running, and a MAVLink link to it; all
    closed on the way out, whatever the test found."""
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
        yield plant, bridge, conn
    finally:
        if conn is not None:
            conn.close()
        proc.terminate()
        proc.wait(timeout=10)
        bridge.close()
        plant.close()


def _arducopter_args(exe: Path, work: Path, defaults: str) -> list[str]:
    """ArduCopter SITL on the JSON backend, at the plant's home, with ``defaults`` as its
    parameter file (written to ``work``)."""
    (work / "rollo.parm").write_text(defaults, encoding="utf-8")
    home = Home()
    args = [str(exe), "--model", "JSON:127.0.0.1", "--speedup", "1", "-I0", "--home"]
    return [*args, f"{home.lat_deg},{home.lon_deg},{home.alt_m},0", "--defaults", "rollo.parm"]


def _serve_and_boot(
    autopilot: str, firmware: list[str], env: dict[str, str], work: Path, telemetry: str
) -> tuple[int, list[float], float]:
    with _firmware(autopilot, firmware, env, work, telemetry) as (plant, bridge, conn):
        end = time.monotonic() + 60.0
        while time.monotonic() < end and bridge.status().frames < 500:
            time.sleep(0.1)
        frames = int(bridge.status().frames)
        assert not bridge.status().armed
        volts = _battery_volts(conn, autopilot == "ardupilot", 60.0)
        reading = plant.battery()
        assert reading is not None
    return frames, volts, reading.voltage_v


def _read_param(conn: Any, name: str, timeout_s: float) -> float | None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        conn.mav.param_request_read_send(1, 1, name.encode(), -1)
        msg = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
        if msg is not None and msg.param_id == name:
            return float(msg.param_value)
    return None


def test_arducopter_sitl_runs_on_the_json_bridge_with_the_plant_battery() -> None:
    exe = _build("ROLLO_ARDUPILOT_SITL", "")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        write_battery_script(work)
        args = _arducopter_args(exe, work, ARDUPILOT_DEFAULTS)
        frames, volts, plant_v = _serve_and_boot(
            "ardupilot", args, dict(os.environ), work, "tcp:127.0.0.1:5760"
        )
    assert frames >= 500
    assert volts, "ArduPilot never reported a battery with current: the Lua script did not run"
    assert volts[-1] == pytest.approx(plant_v, abs=0.1)


def test_arducopter_takes_rollos_rolling_parameters() -> None:
    """rollo's ArduCopter rolling parameters exist in the user's real ArduCopter and are taken.

    A firmware without one of :func:`~rollocli.plant.autopilot.ardupilot_params`
    (``ATC_RAT_YAW_PDMX`` is the newest of them) answers nothing for it, and ``rollo fly
    --param`` could not set it.
    """
    exe = _build("ROLLO_ARDUPILOT_SITL", "")
    wanted = ardupilot_params(PROFILE)
    lines = ["FRAME_CLASS 1", "FRAME_TYPE 1", *(f"{k} {v:g}" for k, v in wanted.items())]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        args = _arducopter_args(exe, work, "\n".join(lines) + "\n")
        with _firmware("ardupilot", args, dict(os.environ), work, "tcp:127.0.0.1:5760") as (
            _plant,
            _bridge,
            conn,
        ):
            conn.wait_heartbeat(timeout=60)
            got = {name: _read_param(conn, name, 20.0) for name in wanted}
    for name, value in wanted.items():
        assert got[name] is not None, f"this ArduCopter has no {name}"
        assert got[name] == pytest.approx(value, abs=1e-4), name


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
