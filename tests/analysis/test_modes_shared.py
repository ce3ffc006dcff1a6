"""Arming and thrust read from the shared real logs, checked against their bare libraries."""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink import DFReader
from pyulog import ULog

from rollocli.analysis import analyse
from rollocli.logs import read_log
from tests.logs.conftest import shared
from tests.support import ANALYSE


def test_px4_arming_is_vehicle_status() -> None:
    path = shared("px4/auterion_esc_status_log.ulg")
    ulog = ULog(str(path), ["vehicle_status"])
    status = ulog.get_dataset("vehicle_status").data
    t_s = (status["timestamp"].astype(np.int64) - ulog.start_timestamp) / 1e6
    data = read_log(path)
    assert data.armed is not None
    np.testing.assert_allclose(data.armed.t_s, t_s)
    np.testing.assert_array_equal(data.armed.value, (status["arming_state"] == 2).astype(float))
    assert data.hover_thrust == pytest.approx(ulog.initial_parameters["MPC_THR_HOVER"])


def test_old_arducopter_arming_event_comes_before_the_throttle() -> None:
    # log171 (ArduCopter 3.3): EV ARMED has no time field; rollo stamps it in log order.
    path = shared("ardupilot/dronekit_la_testdata_log171.bin")
    reader = DFReader.DFReader_binary(str(path))
    first_ms = None
    throttle_ms = None
    lift_ms = None
    thr_mid = None
    while True:
        msg = reader.recv_match(type=["CTUN", "PARM"])
        if msg is None:
            break
        if msg.get_type() == "PARM":
            thr_mid = msg.Value if msg.Name == "THR_MID" else thr_mid
            continue
        first_ms = msg.TimeMS if first_ms is None else first_ms
        if msg.ThrOut > 0 and throttle_ms is None:
            throttle_ms = msg.TimeMS
        if thr_mid and msg.ThrOut >= 0.4 * thr_mid and lift_ms is None:
            lift_ms = msg.TimeMS  # enough thrust to carry some of the weight
    data = read_log(path)
    assert data.armed is not None
    armed_at = float(data.armed.t_s[np.flatnonzero(data.armed.value == 1.0)[0]])
    assert throttle_ms is not None
    assert first_ms is not None
    # The data's clock starts at the log's first time stamp, at or before the first CTUN.
    throttle_s = (throttle_ms - first_ms) / 1e3
    assert armed_at <= throttle_s + 1.0
    assert throttle_s - armed_at < 10.0
    report = analyse(data, **ANALYSE)
    idle, flying = report.per_mode["idle"], report.per_mode["flying"]
    # Disarmed, and then armed until the first throttle (CTUN.ThrOut 0, standing): idle. The
    # arming wait is 2.1 s here, so idle ends clearly after the arming.
    assert throttle_s - armed_at > 1.5
    assert idle.time_s == pytest.approx(throttle_s, abs=0.5)
    assert idle.mean_power_w is not None
    assert flying.mean_power_w is not None
    # Only the avionics draw; flying draws tens of times more.
    assert idle.mean_power_w < 15.0
    assert flying.mean_power_w > 150.0
    # Armed, throttle above idle but below 0.4 × THR_MID (the hover throttle) until the climb:
    # on the ground, rolling (though the EKF height reads over 1 m there).
    assert lift_ms is not None
    rolling = report.per_mode["rolling"]
    assert rolling.time_s == pytest.approx((lift_ms - first_ms) / 1e3 - throttle_s, abs=1.0)
    assert rolling.mean_power_w is not None
    assert rolling.mean_power_w < 0.25 * flying.mean_power_w  # motors spinning up, no lift


def test_newer_ardupilot_arm_state_throttle_and_hover() -> None:
    path = shared("ardupilot/ardusub_log_tools_small.BIN")
    reader = DFReader.DFReader_binary(str(path))
    arm, thr, hover = [], [], None
    while True:
        msg = reader.recv_match(type=["ARM", "CTUN", "PARM"])
        if msg is None:
            break
        if msg.get_type() == "ARM":
            arm.append(msg.ArmState)
        elif msg.get_type() == "CTUN":
            thr.append(msg.ThO)
        elif msg.Name == "MOT_THST_HOVER":
            hover = msg.Value
    data = read_log(path)
    assert data.armed is not None
    assert data.thrust is not None
    np.testing.assert_array_equal(data.armed.value, (np.array(arm) > 0).astype(float))
    np.testing.assert_allclose(data.thrust.value, thr)
    assert data.hover_thrust == pytest.approx(hover)
    # Disarmed throughout: all of it is idle, none rolling.
    report = analyse(data, **ANALYSE)
    assert report.per_mode["idle"].time_s == pytest.approx(report.total.time_s)
