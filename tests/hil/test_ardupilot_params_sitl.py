"""rollo's ArduCopter rolling parameters exist in the user's real ArduCopter and are taken.

Runs only where ``ROLLO_ARDUPILOT_SITL`` names an ``arducopter`` SITL build (as
``tests/hil/test_firmware_sitl.py``); elsewhere it skips with that reason. A firmware without one
of :func:`~rollocli.plant.autopilot.ardupilot_params` (``ATC_RAT_YAW_PDMX`` is the newest of
them) answers nothing for it, and ``rollo fly --param`` could not set it.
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
from rollocli.plant.autopilot import ardupilot_params

PROFILE = load_profile()


def _arducopter() -> Path:
    value = os.environ.get("ROLLO_ARDUPILOT_SITL")
    if not value:
        pytest.skip("ROLLO_ARDUPILOT_SITL is not set: no real SITL build to run against")
    if not Path(value).is_file():
        pytest.skip(f"ROLLO_ARDUPILOT_SITL={value}: no such file")
    return Path(value)


def _read(conn: Any, name: str, timeout_s: float) -> float | None:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        conn.mav.param_request_read_send(1, 1, name.encode(), -1)
        msg = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
        if msg is not None and msg.param_id == name:
            return float(msg.param_value)
    return None


def test_arducopter_takes_rollos_rolling_parameters() -> None:
    exe = _arducopter()
    wanted = ardupilot_params(PROFILE)
    home = Home()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        lines = ["FRAME_CLASS 1", "FRAME_TYPE 1", *(f"{k} {v:g}" for k, v in wanted.items())]
        (work / "rollo.parm").write_text("\n".join(lines) + "\n", encoding="utf-8")
        args = [str(exe), "--model", "JSON:127.0.0.1", "--speedup", "1", "-I0", "--home"]
        args += [f"{home.lat_deg},{home.lon_deg},{home.alt_m},0", "--defaults", "rollo.parm"]
        plant, bridge = open_bridge("ardupilot", PROFILE, speed=1.0)
        proc = subprocess.Popen(
            ["nice", "-n", "10", *args],
            cwd=work,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        conn: Any = None
        try:
            bridge.start()
            conn = mavutil.mavlink_connection("tcp:127.0.0.1:5760", source_system=245, retries=30)
            conn.wait_heartbeat(timeout=60)
            got = {name: _read(conn, name, 20.0) for name in wanted}
        finally:
            if conn is not None:
                conn.close()
            proc.terminate()
            proc.wait(timeout=10)
            bridge.close()
            plant.close()
    for name, value in wanted.items():
        assert got[name] is not None, f"this ArduCopter has no {name}"
        assert got[name] == pytest.approx(value, abs=1e-4), name
