"""Armed at rest is idle, not rolling, in every kind of log (analysis/modes.py, issue 16).

ArduCopter's BIN of a rollo flight counted about 4 s of standing armed at zero thrust (before the
first set-point, before the disarm) as rolling, where ``rollo sim`` has no such wait. Each case is
a log written here with the project's own writer (rollo's recorder) or pymavlink, or a real log of
../shared/data, with the idle and rolling times worked out by hand.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink
from pyulog import ULog

from rollocli.analysis import analyse
from rollocli.analysis.modes import IDLE_SHARE
from rollocli.logs import Battery, LogData, Signal, Track, read_log
from rollocli.recording import TOPIC_STATE_TRUTH, Recorder
from rollocli.vehicle.types import Mode, StateEstimate
from tests.logs.conftest import shared
from tests.support import ANALYSE

T = np.round(np.arange(0.0, 20.0 + 1e-9, 0.1), 6)


def _x(t: float) -> float:
    """Stands 0–2 s, rolls at 0.3 m/s 2–14 s, stands 14–20 s."""
    return 0.3 * (min(max(t, 2.0), 14.0) - 2.0)


def _recording(path: Path, first_s: float, last_s: float) -> Path:
    """A rollo recording at 100 W, rolling mode recorded from ``first_s`` to ``last_s`` only."""
    with Recorder(path, profile_name="rollocopter") as rec:
        for t in T:
            rec.battery(t, 24.0, 100.0 / 24.0, 100.0, None)
            if first_s - 1e-9 <= t <= last_s + 1e-9:
                rec.mode(t, Mode.ROLLING)
            state = StateEstimate(
                t_s=t,
                p_world_m=np.array([_x(t), 0.0, 0.2]),
                v_world_m_s=np.zeros(3),
                q_wb_xyzw=np.array([0.0, 0.0, 0.0, 1.0]),
                w_body_rad_s=np.zeros(3),
            )
            rec.state(TOPIC_STATE_TRUTH, t, state)
    return path


def test_rollo_recording_standing_outside_its_mode_records_is_idle(tmp_path: Path) -> None:
    # rollo commands (and records its mode) 2–15 s, as `rollo fly` does between its first
    # set-point and the mission's end; the log goes on until the disarm at 20 s.
    report = analyse(read_log(_recording(tmp_path / "fly.mcap", 2.0, 15.0)), **ANALYSE)
    rolling, idle = report.per_mode["rolling"], report.per_mode["idle"]
    # The record at 15.0 s holds until the next sample (15.1 s): rolling 2.0–15.1 s.
    assert rolling.time_s == pytest.approx(13.1)
    assert idle.time_s == pytest.approx(2.0 + 4.9)
    assert rolling.energy_j == pytest.approx(100.0 * 13.1)
    assert idle.energy_j == pytest.approx(100.0 * 6.9)
    # The 12 s at 0.3 m/s; the path's smoothing window moves a few cm of the start before 2 s.
    assert report.total.distance_m == pytest.approx(3.6, abs=1e-6)
    assert rolling.distance_m == pytest.approx(3.6, abs=0.1)
    assert report.break_even.rolling_time_fraction == pytest.approx(1.0)


def test_rollo_recording_with_its_mode_throughout_is_all_rolling(tmp_path: Path) -> None:
    # `rollo sim` records its mode on every cycle: standing under rollo's command is rolling.
    report = analyse(read_log(_recording(tmp_path / "sim.mcap", 0.0, 20.0)), **ANALYSE)
    assert "idle" not in report.per_mode
    assert report.per_mode["rolling"].time_s == pytest.approx(20.0)


def _tlog(path: Path) -> Path:
    """Armed 2–8 s of 10; VFR_HUD throttle 0 % at 2–3 and 7–8 s, 15 % at 3–7 s, every 0.5 s."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    records = []
    for t in np.arange(0.0, 10.0, 0.5):
        armed = 128 if 2.0 <= t < 8.0 else 0
        throttle = 15 if 3.0 <= t < 7.0 else 0
        records.append((t, mav.heartbeat_encode(2, 3, armed, 0, 4)))  # ArduPilot quadrotor
        records.append((t, mav.vfr_hud_encode(0.0, 0.3, 0, throttle, 0.1, 0.0)))
        records.append((t, mav.distance_sensor_encode(int(t * 1e3), 20, 700, 10, 0, 0, 25, 0)))
    records.append((0.1, mav.param_value_encode(b"MOT_THST_HOVER", 0.45, 9, 900, 1)))
    with path.open("wb") as out:
        for t, msg in sorted(records, key=lambda r: r[0]):
            out.write(struct.pack(">Q", int((1.7e9 + t) * 1e6)) + msg.pack(mav))
    return path


def test_tlog_armed_at_zero_throttle_is_idle(tmp_path: Path) -> None:
    report = analyse(read_log(_tlog(tmp_path / "a.tlog")), **ANALYSE)
    times = {name: s.time_s for name, s in report.per_mode.items()}
    # No power in this tlog: times from the modes over the log (last sample 9.5 s). Disarmed
    # 0–2 and 8–9.5 s, armed at 0 % 2–3 and 7–8 s: idle. 15 % (0.33 of hover) 3–7 s: rolling.
    assert times["idle"] == pytest.approx(2.0 + 1.0 + 1.0 + 1.5)
    assert times["rolling"] == pytest.approx(4.0)


def _standing_then_coasting(x_m: np.ndarray) -> LogData:
    t = np.round(np.arange(0.0, 10.0 + 1e-9, 0.1), 6)
    battery = Battery("b", t, np.full(len(t), 10.0), np.full(len(t), 10.0))
    return LogData(
        format="test",
        path="test",
        vehicle=None,
        duration_s=10.0,
        batteries=(battery,),
        track=Track(t, np.column_stack([x_m, np.zeros(len(t)), np.zeros(len(t))]), "x"),
        armed=Signal(t, np.ones(len(t)), "armed throughout"),
        thrust=Signal(t, np.where(t < 5.0 - 1e-9, 0.2, 0.0), "0.2 then 0"),
        hover_thrust=0.5,
        height_agl=Signal(t, np.full(len(t), 0.1), "range"),
    )


def test_zero_thrust_while_moving_is_rolling_and_standing_is_idle() -> None:
    t = np.round(np.arange(0.0, 10.0 + 1e-9, 0.1), 6)
    # Rolling at 0.5 m/s throughout, thrust cut at 5 s: coasting, not standing.
    coasting = analyse(_standing_then_coasting(0.5 * t), **ANALYSE)
    assert "idle" not in coasting.per_mode
    assert coasting.per_mode["rolling"].time_s == pytest.approx(10.0)
    # Standing throughout: the zero thrust from 5 s on is idle.
    standing = analyse(_standing_then_coasting(np.zeros(len(t))), **ANALYSE)
    assert standing.per_mode["idle"].time_s == pytest.approx(5.0)
    assert standing.per_mode["idle"].energy_j == pytest.approx(100.0 * 5.0)
    assert standing.per_mode["rolling"].time_s == pytest.approx(5.0)


def test_px4_armed_after_landing_at_zero_thrust_is_idle() -> None:
    # auterion_esc_status_log: lands at about 41 s, thrust 0 from about 42.4 s, disarmed at
    # 43.9 s. Hand: the crossing of IDLE_SHARE × MPC_THR_HOVER by actuator_controls_0[3].
    path = shared("px4/auterion_esc_status_log.ulg")
    ulog = ULog(str(path), ["actuator_controls_0", "vehicle_status"])
    start = ulog.start_timestamp
    act = ulog.get_dataset("actuator_controls_0").data
    t_thr = (act["timestamp"].astype(np.int64) - start) / 1e6
    thrust = act["control[3]"]
    status = ulog.get_dataset("vehicle_status").data
    t_arm = (status["timestamp"].astype(np.int64) - start) / 1e6
    armed = status["arming_state"] == 2
    disarm_s = float(t_arm[np.flatnonzero(armed[:-1] & ~armed[1:])[0] + 1])
    limit = IDLE_SHARE * float(ulog.initial_parameters["MPC_THR_HOVER"])
    before = t_thr < disarm_s
    last_up = int(np.flatnonzero(before & (thrust >= limit))[-1])
    a, b = t_thr[last_up], t_thr[last_up + 1]
    cross_s = float(
        a + (thrust[last_up] - limit) / (thrust[last_up] - thrust[last_up + 1]) * (b - a)
    )
    data = read_log(path)
    report = analyse(data, **ANALYSE)
    # The power samples end at the disarm (within one battery sample): idle is the armed wait.
    assert disarm_s - cross_s > 1.0
    assert report.per_mode["idle"].time_s == pytest.approx(disarm_s - cross_s, abs=0.15)
    # The modes still partition the run's time and energy.
    total = report.total
    assert sum(m.time_s or 0.0 for m in report.per_mode.values()) == pytest.approx(total.time_s)
    assert sum(m.energy_j or 0.0 for m in report.per_mode.values()) == pytest.approx(total.energy_j)
