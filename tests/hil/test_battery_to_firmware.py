"""The plant's battery reaches the firmware, so the autopilot's own log carries rollo's energy.

PX4: a ``BATTERY_STATUS`` from the autopilot's system id and another component, on a normal
MAVLink UDP port (``MavlinkReceiver::handle_message_battery_status`` sums the cell voltages and
reads ``current_battery`` in cA). ArduPilot: ``"volts amps percent"`` datagrams for rollo's Lua
battery script (``BATT_MONITOR 29``). Both checked against the plant's own power module.
"""

from __future__ import annotations

import socket
import time
from pathlib import Path
from typing import Any

import pytest
from pymavlink import mavutil

from rollocli.config import load_profile
from rollocli.hil import build_plant
from rollocli.hil.ardupilot import (
    ARDUPILOT_BATTERY_PORT,
    BATTERY_SCRIPT,
    ArduPilotJsonBridge,
    encode_battery,
    write_battery_script,
)
from rollocli.hil.px4 import Px4SimulatorBridge
from tests.hil.fake_firmware import FakeArduPilot, FakePx4, free_port

PROFILE = load_profile()
NO_CELL = 65535


def _spin(msg: Any) -> tuple[list[float], bool]:
    del msg
    return [0.5, 0.5, 0.5, 0.5], True  # half thrust: a current well above the avionics'


def test_px4_gets_the_plant_battery_as_battery_status() -> None:
    sim_port = free_port(socket.SOCK_STREAM)
    battery_port = free_port(socket.SOCK_DGRAM)
    listener: Any = mavutil.mavlink_connection(f"udpin:127.0.0.1:{battery_port}")
    plant = build_plant("px4", PROFILE, seed=3)
    sim = Px4SimulatorBridge(
        plant,
        url=f"tcpin:127.0.0.1:{sim_port}",
        speed=20.0,
        battery_url=f"udpout:127.0.0.1:{battery_port}",
    )
    try:
        sim.start()
        FakePx4(sim_port, _spin).run(n_sensors=250)  # 1 s of plant time
        got: list[Any] = []
        # Drain what was sent: under load more than 8 are queued, and an early one read as the
        # last held the voltage before the rotors' sag (24.64 V against the plant's 24.31 V).
        end = time.monotonic() + 5.0
        while time.monotonic() < end:
            msg = listener.recv_match(type="BATTERY_STATUS", blocking=True, timeout=0.3)
            if msg is not None:
                got.append(msg)
            elif len(got) >= 8:
                break
        reading = plant.battery()
    finally:
        sim.close()
        plant.close()
        listener.close()
    assert len(got) >= 8  # 10 Hz
    assert sim.battery_reports >= 8
    last = got[-1]
    assert last.get_srcSystem() == 1  # PX4 takes it only from its own system id …
    assert last.get_srcComponent() == 180  # … and another component (MAV_COMP_ID_BATTERY)
    cells = [v for v in last.voltages if v != NO_CELL]
    assert len(cells) == PROFILE.battery.cells
    assert reading is not None
    assert reading.current_a is not None
    assert sum(cells) / 1000.0 == pytest.approx(reading.voltage_v, abs=0.05)
    assert last.current_battery / 100.0 == pytest.approx(reading.current_a, rel=0.05)
    assert reading.current_a > 10.0  # the rotors' draw at half thrust, not just the avionics
    assert last.battery_remaining == round(100 * (reading.remaining or 0.0))


def test_ardupilot_battery_script_gets_the_plant_battery() -> None:
    json_port = free_port(socket.SOCK_DGRAM)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as script:
        script.bind(("127.0.0.1", 0))
        script.settimeout(0.01)
        plant = build_plant("ardupilot", PROFILE, seed=4)
        bridge = ArduPilotJsonBridge(plant, port=json_port, battery_port=script.getsockname()[1])
        fake = FakeArduPilot(json_port)
        try:
            bridge.start()
            for _ in range(1200):  # 1 s at ArduPilot's 1200 Hz frames, PWM for half thrust
                fake.exchange([1600] * 4, frame_rate_hz=1200)
            datagrams: list[str] = []
            while True:
                try:
                    datagrams.append(script.recv(256).decode("ascii"))
                except TimeoutError:
                    break
            reading = plant.battery()
        finally:
            fake.close()
            bridge.close()
            plant.close()
    assert len(datagrams) >= 9  # 10 Hz of plant time
    volts, amps, pct = (float(x) for x in datagrams[-1].split())
    assert reading is not None
    assert reading.current_a is not None
    assert volts == pytest.approx(reading.voltage_v, abs=0.01)
    assert amps == pytest.approx(reading.current_a, rel=0.05)
    assert amps > 10.0
    assert pct == pytest.approx(100 * (reading.remaining or 0.0), abs=0.1)


def test_battery_script_is_written_where_sitl_loads_it(tmp_path: Path) -> None:
    path = write_battery_script(tmp_path)
    assert path == tmp_path / "scripts" / "rollo_battery.lua"
    text = path.read_text(encoding="utf-8")
    assert text == BATTERY_SCRIPT
    assert f"local PORT = {ARDUPILOT_BATTERY_PORT}" in text
    assert "battery:handle_scripting(0, state)" in text
    assert encode_battery(24.5, 12.25, None) == b"24.500 12.250 -1.0"
