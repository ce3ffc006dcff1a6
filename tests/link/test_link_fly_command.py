"""``rollo fly`` through click's CliRunner against the fake autopilot, and one real subprocess."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from click.testing import CliRunner
from pymavlink.dialects.v20 import ardupilotmega as mav2

from rollocli.cli.main import cli
from rollocli.recording import TOPIC_ATTITUDE_SETPOINT, TOPIC_EVENTS, read_run
from tests.link.fake_autopilot import FakeAutopilot

Factory = Callable[..., FakeAutopilot]
START_NED = (0.6, 0.6, -0.2)  # the mission starts at ENU (0.6, 0.6): the same in NED


#: The fake autopilot has no physics: a mission that starts where it says the vehicle is and
#: ends on its 2 s time limit exercises connect, pre-flight, arming, the autonomy's set-points,
#: landing and disarming quickly.
SHORT_MISSION = """\
schema: rollo.mission/1
name: short
description: two seconds on the fake autopilot
known_map: true
time_limit_s: 2.0
world: {x_m: [-1.0, 4.0], y_m: [-1.0, 2.0], height_m: 3.0}
start: {x_m: 0.6, y_m: 0.6, yaw_deg: 0.0}
goals: [{x_m: 2.5, y_m: 0.6}]
"""
MISSION: list[str] = []


@pytest.fixture(autouse=True)
def short_mission(tmp_path_factory: pytest.TempPathFactory) -> None:
    path = tmp_path_factory.mktemp("missions") / "short.yaml"
    path.write_text(SHORT_MISSION)
    MISSION[:] = [str(path)]


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, ["fly", MISSION[0], *args])
    return result.exit_code, result.stdout, result.stderr


def test_a_wrong_url_is_one_line_and_exit_2() -> None:
    code, out, err = run("--connect", "localhost:14550")
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1
    assert err.startswith("error: cannot use --connect 'localhost:14550': ")


def test_no_heartbeat_is_one_line_and_exit_1(fake_factory: Factory) -> None:
    fake = fake_factory()
    fake.silent.set()
    code, _, err = run("--connect", fake.url, "--timeout", "0.3")
    assert code == 1
    assert err == f"error: no autopilot heartbeat on {fake.url} within 0.3 s\n"


def test_a_mis_set_failsafe_refuses_with_one_line(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(
        position_ned_m=START_NED, params={"COM_OBL_RC_ACT": (0, mav2.MAV_PARAM_TYPE_INT32)}
    )
    code, out, err = run("--connect", fake.url, "--yes", "--out", str(tmp_path / "f.mcap"))
    assert code == 1
    assert "FAIL  COM_OBL_RC_ACT" in out  # the report was shown
    assert err == (
        "error: pre-flight refused to arm: COM_OBL_RC_ACT: 0 (Position); "
        "offboard loss must land (4) or hold (5)\n"
    )
    assert not fake.armed


def test_a_refusal_with_json_still_prints_the_report(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(
        position_ned_m=START_NED, params={"COM_OBL_RC_ACT": (0, mav2.MAV_PARAM_TYPE_INT32)}
    )
    code, out, err = run(
        "--connect", fake.url, "--yes", "--json", "--out", str(tmp_path / "f.mcap")
    )
    assert code == 1
    doc = json.loads(out)  # the report is there exactly when a script needs it
    assert doc["outcome"] == "preflight_refused"
    assert doc["preflight"]["ok"] is False
    failed = [c["name"] for c in doc["preflight"]["checks"] if c["severity"] == "fail"]
    assert failed == ["COM_OBL_RC_ACT"]
    assert err.startswith("error: pre-flight refused to arm: COM_OBL_RC_ACT")
    assert not (tmp_path / "f.mcap").exists()


def test_a_refused_arming_is_one_line(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(
        autopilot="ardupilot", position_ned_m=START_NED, refuse_arm=mav2.MAV_RESULT_DENIED
    )
    code, _, err = run("--connect", fake.url, "--yes", "--out", str(tmp_path / "f.mcap"))
    assert code == 1
    assert err == "error: arming refused by the autopilot: MAV_RESULT_DENIED\n"


def test_without_a_terminal_it_will_not_arm_unasked(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(position_ned_m=START_NED)
    code, _, err = run("--connect", fake.url, "--out", str(tmp_path / "f.mcap"))
    assert code == 2
    assert err.startswith("error: refusing to arm: no terminal to ask on")
    assert not fake.armed


@pytest.mark.slow  # a whole flight in real time
def test_dry_run_json_sends_nothing_and_logs(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(position_ned_m=START_NED)
    out_path = tmp_path / "dry.mcap"
    code, out, _ = run("--connect", fake.url, "--dry-run", "--json", "--out", str(out_path))
    doc = json.loads(out)
    # The fake does not move: the mission runs into its 2 s time limit, which is exit 4.
    assert (code, doc["outcome"], doc["exit_code"]) == (4, "timeout", 4)
    assert doc["dry_run"] is True
    assert doc["preflight"]["ok"] is True
    assert doc["phase"] == "done"
    assert doc["shadow_records"] > 0
    assert fake.of_type("SET_ATTITUDE_TARGET") == []
    assert set(fake.command_ids()) == {mav2.MAV_CMD_SET_MESSAGE_INTERVAL}
    log = read_run(out_path)
    assert TOPIC_EVENTS in log.topics


@pytest.mark.slow  # a whole flight in real time
def test_a_flight_arms_flies_lands_disarms_and_records(
    fake_factory: Factory, tmp_path: Path
) -> None:
    fake = fake_factory(position_ned_m=START_NED, disarm_on_land=False)
    out_path = tmp_path / "fly.mcap"
    code, out, err = run("--connect", fake.url, "--yes", "--out", str(out_path))
    assert code == 4, err  # landed and disarmed, but the mission ran out of time
    assert "ready to arm" in out
    assert "done" in out
    assert "outcome: timeout (exit 4)" in out
    assert not fake.armed
    assert len(fake.of_type("SET_ATTITUDE_TARGET")) > 20
    log = read_run(out_path)
    assert TOPIC_ATTITUDE_SETPOINT in log.topics
    assert not log.partial


def test_help_in_a_real_process() -> None:
    run_ = subprocess.run(
        [sys.executable, "-m", "rollocli", "fly", "--help"],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    assert "--connect URL" in run_.stdout
    assert "--dry-run" in run_.stdout


def test_a_bad_param_setting_is_a_usage_error() -> None:
    code, _, err = run("--connect", "udpin:127.0.0.1:9", "--param", "COM_OBL_RC_ACT")
    assert code == 2
    assert err == "error: --param expects NAME=NUMBER, got 'COM_OBL_RC_ACT'\n"


@pytest.mark.slow  # a whole flight in real time
def test_params_are_set_before_the_pre_flight(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(
        position_ned_m=START_NED, params={"COM_OBL_RC_ACT": (0, mav2.MAV_PARAM_TYPE_INT32)}
    )
    out_args = ["--connect", fake.url, "--out", str(tmp_path / "p.mcap")]
    code, out, _ = run(*out_args, "--yes", "--param", "com_obl_rc_act=5")
    assert code == 4, out  # flown to the short mission's time limit
    assert fake.params["COM_OBL_RC_ACT"] == (5, mav2.MAV_PARAM_TYPE_INT32)
    line = next(x for x in out.splitlines() if "COM_OBL_RC_ACT" in x and "Hold" in x)
    assert line.split()[:3] == ["OK", "COM_OBL_RC_ACT", "5"]


@pytest.mark.slow  # a whole flight in real time
def test_an_external_pose_is_forwarded_to_the_ekf(fake_factory: Factory, tmp_path: Path) -> None:
    import socket as socket_module  # noqa: PLC0415
    import threading  # noqa: PLC0415

    fake = fake_factory(position_ned_m=START_NED)
    with socket_module.socket(socket_module.AF_INET, socket_module.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = int(probe.getsockname()[1])
    stop = threading.Event()

    def bridge() -> None:
        # A VIO bridge: 2 m east, 1 m north, 0.3 m up, facing north (ENU yaw +90°).
        pose = {"p_world_m": [2.0, 1.0, 0.3], "q_wb_xyzw": [0.0, 0.0, 0.7071068, 0.7071068]}
        with socket_module.socket(socket_module.AF_INET, socket_module.SOCK_DGRAM) as out:
            for _ in range(400):
                if stop.wait(0.02):
                    return
                out.sendto(json.dumps(pose).encode(), ("127.0.0.1", port))
                out.sendto(b"not json", ("127.0.0.1", port))

    sender = threading.Thread(target=bridge, daemon=True)
    sender.start()
    try:
        code, out, err = run(
            "--connect", fake.url, "--yes", "--out", str(tmp_path / "f.mcap"),
            "--pose-udp", f"127.0.0.1:{port}",
        )  # fmt: skip
    finally:
        stop.set()
        sender.join()
    assert code == 4, err  # flown to the short mission's time limit
    assert "EKF2_EV_CTRL" in out  # the pre-flight checked that the EKF takes the pose
    sent = fake.of_type("VISION_POSITION_ESTIMATE")
    assert len(sent) > 10
    msg = sent[-1].msg
    # ENU (2, 1, 0.3) is NED (1, 2, -0.3); facing north is NED yaw 0.
    assert (msg.x, msg.y, msg.z) == pytest.approx((1.0, 2.0, -0.3), abs=1e-4)
    assert msg.yaw == pytest.approx(0.0, abs=1e-4)


def test_a_bad_pose_address_is_one_line(fake_factory: Factory) -> None:
    fake = fake_factory(position_ned_m=START_NED)
    code, _, err = run("--connect", fake.url, "--yes", "--pose-udp", "nowhere")
    assert code == 2
    assert err == "error: --pose-udp expects HOST:PORT, got 'nowhere'\n"


def test_mobility_and_obstacles_as_in_sim(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(position_ned_m=START_NED)
    args = ["--connect", fake.url, "--dry-run", "--json", "--out", str(tmp_path / "m.mcap")]
    _, out, err = run(*args, "--mobility", "fly-only", "--no-obstacles")
    doc = json.loads(out)
    names = {c["name"] for c in doc["preflight"]["checks"]}
    # Fly-only: the checks that matter only while rolling are not made.
    assert "if rollo dies: rolling" not in names, err
    assert "land detector" not in names
    _, out, _ = run(*args)
    assert "land detector" in {c["name"] for c in json.loads(out)["preflight"]["checks"]}


#: The user's PX4 values for the air (what the README advises): rollo must give them back.
USER_PX4 = {
    "COM_DISARM_LAND": (2.0, mav2.MAV_PARAM_TYPE_REAL32),
    "COM_DISARM_PRFLT": (10.0, mav2.MAV_PARAM_TYPE_REAL32),
}
ROLLOS_GROUND = {"COM_OBL_RC_ACT": 7.0, "COM_DISARM_LAND": -1.0, "COM_DISARM_PRFLT": -1.0}


def _arm_time(fake: FakeAutopilot) -> float:
    return next(r.t_s for r in fake.commands if r.msg.command == 400 and r.msg.param1 == 1.0)


def _users_values_back(fake: FakeAutopilot) -> bool:
    got = {n: fake.params[n][0] for n in ("COM_OBL_RC_ACT", "COM_DISARM_LAND", "COM_DISARM_PRFLT")}
    return got == {"COM_OBL_RC_ACT": 4, "COM_DISARM_LAND": 2.0, "COM_DISARM_PRFLT": 10.0}


def test_px4_auto_disarm_is_rollos_only_on_the_ground_and_yours_again_after(
    fake_factory: Factory, tmp_path: Path
) -> None:
    # Issue 15 item 6: a rollo that dies while rolling must leave a disarmed vehicle (PX4 then
    # runs COM_OBL_RC_ACT 7, Disarm), and the user's values must come back at the landing.
    fake = fake_factory(position_ned_m=START_NED, params=USER_PX4)
    log = tmp_path / "g.mcap"
    code, out, _ = run("--connect", fake.url, "--yes", "--out", str(log))
    assert code == 4, out  # the short mission's time-out
    sets = fake.param_sets()
    before_arming = {name: value for t, name, value in sets if t < _arm_time(fake)}
    assert before_arming == ROLLOS_GROUND
    assert _users_values_back(fake)
    events = [m["text"] for m in read_run(log).messages(TOPIC_EVENTS)]
    assert any(
        "parameters COM_OBL_RC_ACT" in e and e.split(" [")[0].endswith("restored") for e in events
    )
    # The restore came when the supervisor began the landing (it lands the fake at once).
    land_t = next(r.t_s for r in fake.commands if r.msg.command == 176 and r.msg.param2 == 4.0)
    restored_t = min(t for t, n, v in sets if n == "COM_OBL_RC_ACT" and v == 4.0)
    assert land_t - 0.1 <= restored_t < land_t + 0.5


def test_px4_values_come_back_when_arming_is_refused(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(
        position_ned_m=START_NED, params=USER_PX4, refuse_arm=mav2.MAV_RESULT_DENIED
    )
    code, _, err = run("--connect", fake.url, "--yes", "--out", str(tmp_path / "r.mcap"))
    assert code == 1
    assert "arming refused" in err
    assert {n: v for _, n, v in fake.param_sets()[:3]} == ROLLOS_GROUND
    assert _users_values_back(fake)


def test_fly_only_changes_no_parameter(fake_factory: Factory, tmp_path: Path) -> None:
    fake = fake_factory(position_ned_m=START_NED, params=USER_PX4)
    run("--connect", fake.url, "--yes", "--mobility", "fly-only", "--out", str(tmp_path / "f.mcap"))
    assert fake.param_sets() == []


def test_the_take_off_starts_at_the_autopilots_measured_hover(
    fake_factory: Factory, tmp_path: Path
) -> None:
    # Issue 15 item 12: the profile hovers at 0.664, the autopilot measured 0.50 (MPC_THR_HOVER):
    # the take-off used to open at 0.93 (and about 1.0 for a second on PX4 SIH); it now opens at
    # the measured hover and rollo flies the profile scaled to it.
    hover = {"MPC_THR_HOVER": (0.5, mav2.MAV_PARAM_TYPE_REAL32)}
    fake = fake_factory(position_ned_m=START_NED, params=hover)
    out_file = str(tmp_path / "t.mcap")
    code, out, _ = run("--connect", fake.url, "--yes", "--mobility", "fly-only", "--out", out_file)
    assert code == 4, out
    assert "flying with the autopilot's hover throttle 0.500" in out
    thrusts = [r.msg.thrust for r in fake.of_type("SET_ATTITUDE_TARGET") if r.msg.thrust > 0.0]
    assert thrusts
    assert thrusts[0] == pytest.approx(0.5, abs=0.01)
    assert max(thrusts[:10]) < 0.5 * (1 + 2.5 / 9.80665) + 1e-6  # the ramp's ceiling
