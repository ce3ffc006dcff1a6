"""Pre-flight judgement of a snapshot: failsafes refuse arming, the rest warns."""

from __future__ import annotations

import dataclasses
import itertools
import json
from pathlib import Path

import numpy as np
import pytest

from rollocli.config import load_profile
from rollocli.link.preflight import (
    PARAM_ADVICE,
    PreflightInputs,
    PreflightReport,
    Refuses,
    Severity,
    advice_markdown,
    params_to_read,
    rolling_throttle,
    run_preflight,
)
from rollocli.link.protocol import Autopilot
from rollocli.vehicle import BatteryReading, StateEstimate

PROFILE = load_profile("rollocopter")
GOOD_PX4 = {
    "COM_OBL_RC_ACT": 4,
    "COM_OF_LOSS_T": 0.5,
    "MPC_THR_HOVER": 0.66,
    "MPC_THR_MIN": 0.08,
    "COM_DISARM_LAND": -1.0,
    "COM_DISARM_PRFLT": -1.0,
    "EKF2_EV_CTRL": 9,
}
GOOD_APM = {
    "GUID_OPTIONS": 8,
    "GUID_TIMEOUT": 1.0,
    "FS_GCS_ENABLE": 5,
    "SYSID_MYGCS": 245,
    "MOT_THST_HOVER": 0.66,
    "DISARM_DELAY": 10,
    "EK3_SRC1_POSXY": 6,
    "EK3_SRC1_YAW": 6,
}


def inputs(autopilot: Autopilot = Autopilot.PX4, **kw: object) -> PreflightInputs:
    base = PreflightInputs(
        url="udpin:127.0.0.1:14540",
        autopilot=autopilot,
        target=(1, 1),
        heartbeat_age_s=0.2,
        mode_name="POSCTL",
        armed=False,
        clock_synced=True,
        estimate=StateEstimate(
            1.0, np.array([0.5, 0.5, 0.2]), np.zeros(3), np.array([0, 0, 0, 1.0]), np.zeros(3)
        ),
        battery=BatteryReading(1.0, 24.0, 1.0, 0.8),
        params=GOOD_PX4 if autopilot is Autopilot.PX4 else GOOD_APM,
    )
    return dataclasses.replace(base, **kw)  # type: ignore[arg-type]


def by_name(report: PreflightReport, name: str) -> Severity:
    return {c.name: c.severity for c in report.checks}[name]


@pytest.mark.parametrize("autopilot", list(Autopilot))
def test_a_well_set_vehicle_passes(autopilot: Autopilot) -> None:
    report = run_preflight(
        inputs(autopilot),
        PROFILE,
        start_xy_m=(0.5, 0.7),
        bounds_m=((0, 0, 0), (10, 5, 3)),
        external_pose=True,
    )
    assert report.ok, report.text()
    assert by_name(report, "start") is Severity.OK


@pytest.mark.parametrize(
    ("autopilot", "name", "value"),
    [
        (Autopilot.PX4, "COM_OBL_RC_ACT", 0),  # Position mode: needs a pilot
        (Autopilot.PX4, "COM_OBL_RC_ACT", -1),  # disabled
        (Autopilot.PX4, "COM_OBL_RC_ACT", None),  # unreadable
        (Autopilot.PX4, "COM_OF_LOSS_T", 5.0),
        (Autopilot.ARDUPILOT, "GUID_TIMEOUT", 0.0),
        (Autopilot.ARDUPILOT, "FS_GCS_ENABLE", 0),
        (Autopilot.ARDUPILOT, "GUID_OPTIONS", 0),  # thrust would be a climb rate
    ],
)
def test_a_mis_set_failsafe_refuses_arming(autopilot: Autopilot, name: str, value: object) -> None:
    params = dict(GOOD_PX4 if autopilot is Autopilot.PX4 else GOOD_APM)
    params[name] = value  # type: ignore[assignment]
    report = run_preflight(inputs(autopilot, params=params), PROFILE)
    assert not report.ok
    assert [c.name for c in report.failed] == [name]
    assert "REFUSED" in report.text()


def test_land_detector_settings_warn_but_do_not_refuse() -> None:
    # Issue 15 item 6: rollo now sets COM_DISARM_LAND/PRFLT -1 itself while rolling, so the
    # user's values are the ones for the air: COM_DISARM_LAND > 0 is right, <= 0 warns.
    params = {**GOOD_PX4, "COM_DISARM_LAND": 2.0, "COM_DISARM_PRFLT": 10.0, "MPC_THR_HOVER": 0.5}
    report = run_preflight(inputs(params=params), PROFILE)
    assert report.ok
    assert by_name(report, "COM_DISARM_LAND") is Severity.OK
    assert by_name(report, "COM_DISARM_PRFLT") is Severity.OK
    assert by_name(report, "MPC_THR_HOVER") is Severity.WARN
    off = run_preflight(inputs(params={**params, "COM_DISARM_LAND": -1.0}), PROFILE)
    assert off.ok
    assert by_name(off, "COM_DISARM_LAND") is Severity.WARN
    # The rollocopter's adaptive rolling thrust (4 N floor of 62.5 N; the paper's fixed 12.6 N
    # would be 0.2016) rolls below PX4's low-throttle band 0.08 + 0.3·(0.5 − 0.08) = 0.206, so
    # the land detector may call it landed (info).
    assert rolling_throttle(PROFILE) == pytest.approx(4.0 / 62.5)
    text = report.text()
    assert "0.206" in text
    assert by_name(report, "land detector") is Severity.INFO


def test_battery_start_and_geofence_refuse() -> None:
    low = inputs(battery=BatteryReading(1.0, 21.0, None, 0.2))
    assert [c.name for c in run_preflight(low, PROFILE).failed] == ["battery"]
    far = run_preflight(inputs(), PROFILE, start_xy_m=(3.0, 0.5), start_tolerance_m=0.5)
    assert [c.name for c in far.failed] == ["start"]
    out = run_preflight(inputs(), PROFILE, bounds_m=((1, 1, 0), (10, 5, 3)))
    assert [c.name for c in out.failed] == ["geofence"]
    lost = run_preflight(inputs(estimate=None, battery=None), PROFILE)
    assert {c.name for c in lost.failed} == {"local position", "battery"}
    unknown = run_preflight(inputs(battery=BatteryReading(1.0, 16.2, None, None)), PROFILE)
    assert unknown.ok
    assert by_name(unknown, "battery") is Severity.WARN


def test_report_json_and_one_screen_text() -> None:
    report = run_preflight(
        inputs(), PROFILE, start_xy_m=(0.5, 0.5), bounds_m=((0, 0, 0), (10, 5, 3))
    )
    data = json.loads(report.to_json())
    assert data["ok"] is True
    assert data["autopilot"] == "px4"
    assert [c["name"] for c in data["checks"]] == [c.name for c in report.checks]
    assert {c["severity"] for c in data["checks"]} <= {"ok", "info", "warn", "fail"}
    lines = report.text().splitlines()
    assert len(lines) <= 24  # one screen
    assert all(len(line) <= 160 for line in lines)


def test_ardupilot_gcs_failsafe_that_cannot_see_rollo_refuses() -> None:
    # Older firmware: SYSID_MYGCS left at 255 means the GCS failsafe never watches rollo.
    params = {**GOOD_APM, "SYSID_MYGCS": 255}
    report = run_preflight(inputs(Autopilot.ARDUPILOT, params=params), PROFILE)
    assert not report.ok
    check = next(c for c in report.checks if c.name == "MAV_GCS_SYSID")
    assert check.severity is Severity.FAIL
    assert "--param SYSID_MYGCS=245" in check.detail


def test_ardupilot_4_7_names_the_gcs_sysid_mav_gcs_sysid() -> None:
    old = {k: v for k, v in GOOD_APM.items() if k != "SYSID_MYGCS"}
    report = run_preflight(
        inputs(Autopilot.ARDUPILOT, params={**old, "MAV_GCS_SYSID": 255}), PROFILE
    )
    check = next(c for c in report.checks if c.name == "MAV_GCS_SYSID")
    assert check.severity is Severity.FAIL
    assert "--param MAV_GCS_SYSID=245" in check.detail  # the name this firmware has
    report = run_preflight(
        inputs(Autopilot.ARDUPILOT, params={**old, "MAV_GCS_SYSID": 245}), PROFILE
    )
    assert report.ok


def test_advice_is_data_for_the_readme() -> None:
    table = advice_markdown()
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    assert table in readme  # the README's table is the code's, row for row
    for a in PARAM_ADVICE:
        assert a.name in table
        for name in a.parameters:
            assert name in params_to_read(a.autopilot)
    required = {a.name for a in PARAM_ADVICE if a.required}
    assert {
        "COM_OBL_RC_ACT",
        "COM_OF_LOSS_T",
        "GUID_TIMEOUT",
        "FS_GCS_ENABLE",
        "GUID_OPTIONS",
    } <= required


#: Values that break some check of every parameter: missing, zero, negative, huge, odd bits.
_BAD_VALUES: tuple[float | None, ...] = (None, 0, -1, 3, 99, 1e6)


@pytest.mark.parametrize("autopilot", [Autopilot.PX4, Autopilot.ARDUPILOT])
@pytest.mark.parametrize(
    ("rolling", "external_pose"), list(itertools.product([True, False], [True, False]))
)
def test_only_entries_whose_table_row_says_so_refuse_arming(
    autopilot: Autopilot, rolling: bool, external_pose: bool
) -> None:
    good = GOOD_PX4 if autopilot is Autopilot.PX4 else GOOD_APM
    for advice in (a for a in PARAM_ADVICE if a.autopilot is autopilot):
        refuses = advice.refuses is Refuses.ALWAYS or (
            advice.refuses is Refuses.WITH_EXTERNAL_POSE and external_pose
        )
        failed_once = False
        for name in advice.parameters:
            for bad in _BAD_VALUES:
                params = {**good, name: bad}
                report = run_preflight(
                    inputs(autopilot, params=params),
                    PROFILE,
                    rolling=rolling,
                    external_pose=external_pose,
                )
                severity = {c.name: c.severity for c in report.checks}.get(advice.name)
                if not refuses:
                    assert severity is not Severity.FAIL, (advice.name, name, bad)
                failed_once |= severity is Severity.FAIL
        if refuses:
            assert failed_once, advice.name  # a row saying "yes" has a value that refuses


def test_the_report_says_what_happens_if_rollo_dies_in_each_phase() -> None:
    # Issue 15 item 6: with COM_DISARM_LAND=-1 PX4 lands and then idles armed for ever; the
    # report now says, per phase, what the autopilot does with rollo's per-phase values.
    good = {**GOOD_PX4, "COM_DISARM_LAND": 2.0}
    px4 = run_preflight(inputs(Autopilot.PX4, params=good), PROFILE)
    lines = {c.name: c for c in px4.checks if c.name.startswith("if rollo dies")}
    assert list(lines) == [
        f"if rollo dies: {p}" for p in ("ground", "rolling", "flying", "landing")
    ]
    assert "disarms 0.5 s after the last set-point" in lines["if rollo dies: rolling"].detail
    assert "kill -9" in lines["if rollo dies: rolling"].detail
    flying = lines["if rollo dies: flying"]
    assert flying.severity is Severity.INFO
    assert flying.detail == "land 0.5 s after the last set-point, then disarms 2 s after touchdown"
    armed = run_preflight(inputs(Autopilot.PX4), PROFILE)  # COM_DISARM_LAND -1
    flying = next(c for c in armed.checks if c.name == "if rollo dies: flying")
    assert flying.severity is Severity.WARN
    assert "stays armed" in flying.detail
    fly_only = run_preflight(inputs(Autopilot.PX4, params=good), PROFILE, rolling=False)
    names = [c.name for c in fly_only.checks if c.name.startswith("if rollo dies")]
    assert "if rollo dies: rolling" not in names
    ground = next(c for c in fly_only.checks if c.name == "if rollo dies: ground")
    assert ground.detail.startswith("land (it is down) 0.5 s")
    ap = run_preflight(
        inputs(Autopilot.ARDUPILOT, params={**GOOD_APM, "FS_GCS_TIMEOUT": 5.0}), PROFILE
    )
    lines = {c.name: c for c in ap.checks if c.name.startswith("if rollo dies")}
    assert len(lines) == 4
    assert all(c.severity is Severity.INFO for c in lines.values())
    assert "lands 5 s after the last heartbeat" in lines["if rollo dies: flying"].detail
    assert "disarms it 5 s after" in lines["if rollo dies: ground"].detail


def test_a_leftover_disarm_offboard_action_refuses_with_the_fix() -> None:
    # A rollo killed while rolling leaves COM_OBL_RC_ACT 7 (Disarm) on PX4.
    report = run_preflight(inputs(params={**GOOD_PX4, "COM_OBL_RC_ACT": 7}), PROFILE)
    assert [c.name for c in report.failed] == ["COM_OBL_RC_ACT"]
    assert "7 (Disarm)" in report.failed[0].detail
    assert "--param COM_OBL_RC_ACT=4" in report.failed[0].detail
