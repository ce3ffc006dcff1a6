"""The mode of a Rollocopter flight read from the autopilot's log (issue 15, item 11).

The autopilots' own landed flags are wrong for a rolling vehicle in two opposite ways: PX4's land
detector counts the disarmed wait before arming as on the ground (it became "rolling"), and
ArduCopter keeps a vehicle with any thrust "in the air" (rolling became "flying"). The mode must
come from arming, height above the ground and thrust. Each case below is a hand-built series
whose mode times are known exactly.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink

from rollocli.analysis import analyse, mode_series
from rollocli.logs import Battery, Contact, LogData, Signal, Track, read_log
from tests.support import ANALYSE

T = np.round(np.arange(0.0, 110.0 + 1e-9, 0.1), 6)


def _steps(t: np.ndarray, *pieces: tuple[float, float]) -> np.ndarray:
    """A step function: value v from time a on, for each (a, v) in order."""
    out = np.full(len(t), np.nan)
    for start, value in pieces:
        out[t >= start - 1e-9] = value
    return out


def _flight(**extra: object) -> LogData:
    """Disarmed 0–60 s, armed 60–105 s: lift-off thrust 60–62, up at 1 m 62–100, down and
    rolling at low thrust 100–105, disarmed after. 100 W throughout, so energy = 100 W × time."""
    battery = Battery("b", T, np.full(len(T), 10.0), np.full(len(T), 10.0))
    fields: dict[str, object] = {
        "batteries": (battery,),
        "armed": Signal(T, _steps(T, (0.0, 0.0), (60.0, 1.0), (105.0, 0.0)), "test arming"),
        "thrust": Signal(T, _steps(T, (0.0, 0.0), (60.0, 0.6), (100.0, 0.1), (105.0, 0.0)), "t"),
        "hover_thrust": 0.5,
        "height_agl": Signal(T, _steps(T, (0.0, 0.12), (62.0, 1.12), (100.0, 0.12)), "range"),
    }
    fields.update(extra)
    return LogData(format="test", path="test", vehicle=None, duration_s=110.0, **fields)  # type: ignore[arg-type]


def _times(report: object) -> dict[str, float]:
    return {name: s.time_s for name, s in report.per_mode.items()}  # type: ignore[attr-defined]


def test_the_disarmed_wait_is_idle_not_rolling() -> None:
    # PX4's land detector says "landed" while disarmed, and while rolling: it is not used here.
    landed = Contact(np.array([0.0, 62.0, 100.0]), np.array(["ground", "air", "ground"]), "ld")
    report = analyse(_flight(contact=landed), **ANALYSE)
    times = _times(report)
    assert times["idle"] == pytest.approx(60.0 + 5.0)  # before arming, after disarming
    assert times["transition"] == pytest.approx(2.0)  # 60–62: on the ground at lift-off thrust
    assert times["flying"] == pytest.approx(38.0)  # 62–100 at 1 m
    assert times["rolling"] == pytest.approx(5.0)  # 100–105 on the ground at 0.2 × hover
    assert report.per_mode["idle"].energy_j == pytest.approx(100.0 * 65.0)
    # The rolling share is of the time moving, the disarmed wait left out: 5 / 45.
    assert report.break_even.rolling_time_fraction == pytest.approx(5.0 / 45.0)


def test_arducopter_in_the_air_while_rolling_is_rolling() -> None:
    # ArduCopter: NOT_LANDED from the first thrust on, never landed again.
    in_air = Contact(np.array([0.0, 60.0]), np.array(["ground", "air"]), "EV NOT_LANDED")
    times = _times(analyse(_flight(contact=in_air), **ANALYSE))
    assert times["rolling"] == pytest.approx(5.0)
    assert times["flying"] == pytest.approx(38.0)


def test_the_range_sensor_beats_the_height_above_the_start() -> None:
    # Rolled up onto a 0.5 m platform at 100 s: the local z says 0.5 m up, the range sensor
    # (which reads 0.12 m standing on any floor) says on the ground.
    z = _steps(T, (0.0, 0.0), (62.0, 1.0), (100.0, 0.5))
    track = Track(T, np.column_stack([np.zeros((len(T), 2)), z]), "z")
    times = _times(analyse(_flight(track=track), **ANALYSE))
    assert times["rolling"] == pytest.approx(5.0)
    z_only = _times(analyse(_flight(track=track, height_agl=None, thrust=None), **ANALYSE))
    assert z_only["flying"] == pytest.approx(38.0 + 5.0)  # what z alone would say
    # With the thrust, z alone is overruled: 0.2 × hover cannot hold the vehicle up.
    z_thrust = _times(analyse(_flight(track=track, height_agl=None), **ANALYSE))
    assert z_thrust["rolling"] == pytest.approx(5.0)


def test_low_thrust_is_on_the_ground_whatever_the_height_drifts_to() -> None:
    # A GPS/baro EKF height wanders by metres while the vehicle stands armed at zero thrust
    # (log171 reads +1.3 m before take-off). Here: 1.5 m at 60–62 s at 0 thrust, then as before.
    z = _steps(T, (0.0, 0.0), (60.0, 1.5), (62.0, 1.0), (100.0, 0.0))
    track = Track(T, np.column_stack([np.zeros((len(T), 2)), z]), "z")
    thrust = Signal(T, _steps(T, (0.0, 0.0), (62.0, 0.6), (100.0, 0.1), (105.0, 0.0)), "t")
    times = _times(analyse(_flight(track=track, height_agl=None, thrust=thrust), **ANALYSE))
    # 60–62: on the ground (not flying), and armed at zero thrust standing still: idle.
    assert times["rolling"] == pytest.approx(5.0)  # 100–105
    assert times["idle"] == pytest.approx(60.0 + 2.0 + 5.0)
    assert times["flying"] == pytest.approx(38.0)


def test_without_thrust_on_the_ground_is_rolling() -> None:
    times = _times(analyse(_flight(thrust=None), **ANALYSE))
    assert times["rolling"] == pytest.approx(2.0 + 5.0)
    assert times["transition"] == pytest.approx(0.0)


def test_a_log_without_arming_is_idle_only_at_idle_thrust() -> None:
    # No arming: the zero thrust of 0–60 s and 105–110 s alone says idle; 100–105 s at 0.2 ×
    # hover rolls.
    report = analyse(_flight(armed=None), **ANALYSE)
    assert _times(report)["idle"] == pytest.approx(60.0 + 5.0)
    assert _times(report)["rolling"] == pytest.approx(5.0)
    modes = mode_series(_flight(armed=None))
    assert modes is not None
    assert "disarmed" not in modes.source
    no_thrust = analyse(_flight(armed=None, thrust=None), **ANALYSE)
    assert "idle" not in no_thrust.per_mode


def _tlog(path: Path) -> Path:
    """Armed 2–8 s of 10; VFR_HUD throttle 15 %; down range 0.1 m; MOT_THST_HOVER 0.45."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    records = []
    for t in np.arange(0.0, 10.0, 0.5):
        armed = 128 if 2.0 <= t < 8.0 else 0
        records.append((t, mav.heartbeat_encode(2, 3, armed, 0, 4)))  # ArduPilot quadrotor
        records.append((t, mav.vfr_hud_encode(0.0, 0.3, 0, 15 if armed else 0, 0.1, 0.0)))
        records.append((t, mav.distance_sensor_encode(int(t * 1e3), 20, 700, 10, 0, 0, 25, 0)))
        records.append((t, mav.distance_sensor_encode(int(t * 1e3), 20, 700, 90, 0, 1, 24, 0)))
    records.append((0.1, mav.param_value_encode(b"MOT_THST_HOVER", 0.45, 9, 900, 1)))
    with path.open("wb") as out:
        for t, msg in sorted(records, key=lambda r: r[0]):
            out.write(struct.pack(">Q", int((1.7e9 + t) * 1e6)) + msg.pack(mav))
    return path


def test_the_tlog_reader_gives_arming_thrust_range_and_hover(tmp_path: Path) -> None:
    data = read_log(_tlog(tmp_path / "a.tlog"))
    assert data.armed is not None
    assert data.thrust is not None
    assert data.height_agl is not None
    assert data.hover_thrust == pytest.approx(0.45)
    armed_at = data.armed.t_s[data.armed.value == 1.0]
    assert armed_at.min() == pytest.approx(2.0)
    assert armed_at.max() == pytest.approx(7.5)
    assert set(data.thrust.value) == {0.0, 0.15}
    # Only the downward sensor (orientation 25), in metres; the upward one (24) reads 0.9 m.
    np.testing.assert_allclose(data.height_agl.value, 0.1)
