"""An unexpected disarm in flight ends ``rollo fly`` (issue 15 follow-up).

Against real ArduCopter SITL the crash check disarmed the vehicle mid-mission (``Crash:
Disarming: AngErr=52>30``) and rollo went on streaming set-points for 180 s, until its time
limit. The rule under test: two consecutive autopilot HEARTBEATs without the armed flag while the
supervisor is in an armed phase of its own (active, holding, leveling) end the flight at once:
no more set-points, PX4's parameters back, the reason in the log, ``--json`` and on stderr. One
disarmed heartbeat (stale, reordered) does not; a disarm rollo commanded is no surprise.
"""

from __future__ import annotations

import json
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from pymavlink.dialects.v20 import ardupilotmega as mav2

from rollocli.cli.main import cli
from rollocli.link.protocol import Autopilot, LandedState
from rollocli.link.status import LinkStatus
from rollocli.link.supervisor import Action, Failsafe, Phase, Supervisor, SupervisorConfig
from rollocli.recording import TOPIC_EVENTS, read_run
from rollocli.vehicle import AttitudeTarget, StateEstimate
from tests.link.fake_autopilot import APM_GUIDED, FakeAutopilot
from tests.link.supervisor_inputs import FLYING, ROLLING, link_status

Factory = Callable[..., FakeAutopilot]
START_NED = (0.6, 0.6, -0.2)  # the mission's start, ENU (0.6, 0.6): the same in NED
CRASH = "Crash: Disarming: AngErr=52>30"

#: Long enough that a flight which ignores the disarm visibly runs on (to its 6 s limit).
MISSION = """\
schema: rollo.mission/1
name: disarm
description: a flight the autopilot disarms
known_map: true
time_limit_s: {limit}
world: {{x_m: [-1.0, 4.0], y_m: [-1.0, 2.0], height_m: 3.0}}
start: {{x_m: 0.6, y_m: 0.6, yaw_deg: 0.0}}
goals: [{{x_m: 2.5, y_m: 0.6}}]
"""

# --------------------------------------------------------------------------- the supervisor


def status(**kw: object) -> LinkStatus:
    return link_status(Autopilot.ARDUPILOT, APM_GUIDED, "GUIDED", **kw)


#: A valid estimate inside every bounds used here (else localization-lost holds would fire).
HERE = StateEstimate(
    0.0, np.array([0.5, 0.5, 0.5]), np.zeros(3), np.array([0, 0, 0, 1.0]), np.zeros(3), True
)


def disarmed(count: int, **kw: object) -> LinkStatus:
    """``count`` consecutive disarmed heartbeats, the mode unchanged (ArduCopter's crash check
    leaves GUIDED)."""
    return status(armed=False, disarmed_heartbeats=count, **kw)


def active(wanted: AttitudeTarget = FLYING) -> Supervisor:
    sup = Supervisor()
    sup.engaged(0.0)
    assert sup.step(0.02, status(), HERE, None, wanted).action is Action.SEND_ATTITUDE
    return sup


@pytest.mark.parametrize("wanted", [FLYING, ROLLING], ids=["flying", "rolling"])
def test_two_disarmed_heartbeats_end_the_flight(wanted: AttitudeTarget) -> None:
    sup = active(wanted)
    d = sup.step(0.5, disarmed(2, last_text=CRASH, last_text_age_s=0.4), None, None, wanted)
    assert (d.phase, d.action, d.failsafe) == (Phase.DONE, Action.NONE, Failsafe.AUTOPILOT_DISARMED)
    assert sup.finished
    assert sup.reason is Failsafe.AUTOPILOT_DISARMED
    assert sup.autopilot_disarm == d.text
    where = "rolling" if wanted is ROLLING else "flying"
    assert f"while {where}" in d.text
    assert CRASH in d.text
    # Nothing is sent afterwards, whatever the runner still wants.
    assert sup.step(0.6, disarmed(3), None, None, wanted).action is Action.NONE


def test_one_stale_disarmed_heartbeat_does_not_abort() -> None:
    sup = active()
    d = sup.step(0.5, disarmed(1), HERE, None, FLYING)
    assert (d.phase, d.action) == (Phase.ACTIVE, Action.SEND_ATTITUDE)
    # The next heartbeat is armed again: the count starts over.
    d = sup.step(1.5, status(disarmed_heartbeats=0), HERE, None, FLYING)
    assert (d.phase, d.action) == (Phase.ACTIVE, Action.SEND_ATTITUDE)
    assert sup.step(2.5, disarmed(1), HERE, None, FLYING).phase is Phase.ACTIVE


def _geofence_breach(sup: Supervisor) -> None:
    out = StateEstimate(
        0.0, np.array([5.0, 0.5, 0.5]), np.zeros(3), np.array([0, 0, 0, 1.0]), np.zeros(3), True
    )
    sup.step(0.5, status(), out, None, FLYING)


def test_a_disarm_during_a_hold_ends_it_too() -> None:
    sup = Supervisor(SupervisorConfig(bounds_m=((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))))
    sup.engaged(0.0)
    _geofence_breach(sup)
    assert sup.phase is Phase.HOLDING
    d = sup.step(1.0, disarmed(2), None, None, None)
    assert (d.phase, d.action, d.failsafe) == (Phase.DONE, Action.NONE, Failsafe.AUTOPILOT_DISARMED)
    assert "while holding" in d.text
    assert "no message from the autopilot" in d.text
    # The first failsafe stays the reason of record (the geofence ended the mission); the
    # disarm is told apart.
    assert sup.reason is Failsafe.GEOFENCE
    assert sup.autopilot_disarm == d.text


def test_the_disarm_rollo_commands_after_landing_is_expected() -> None:
    sup = active()
    sup.finish()
    assert sup.step(0.1, status(), None, None, None).action is Action.SET_LAND_MODE
    land = {"in_rollo_mode": False, "in_land_mode": True, "mode_name": "LAND"}
    assert sup.step(0.2, status(**land), None, None, None).phase is Phase.LANDING
    on_ground = status(landed_state=LandedState.ON_GROUND, **land)
    assert sup.step(0.3, on_ground, None, None, None).action is Action.DISARM
    d = sup.step(0.4, disarmed(2, landed_state=LandedState.ON_GROUND, **land), None, None, None)
    assert d.phase is Phase.DONE
    assert sup.reason is Failsafe.MISSION_END  # not AUTOPILOT_DISARMED


def test_a_dry_run_does_not_watch_the_arming() -> None:
    sup = Supervisor(SupervisorConfig(dry_run=True))
    sup.engaged(0.0)
    d = sup.step(0.5, disarmed(5), None, None, FLYING)
    assert (d.phase, d.action) == (Phase.ACTIVE, Action.SEND_ATTITUDE)


# --------------------------------------------------------------------------- end to end


@pytest.fixture
def mission_file(tmp_path: Path) -> Callable[[float], str]:
    def make(limit_s: float) -> str:
        path = tmp_path / f"disarm_{limit_s:g}.yaml"
        path.write_text(MISSION.format(limit=limit_s))
        return str(path)

    return make


def _after_setpoints(fake: FakeAutopilot, stop: threading.Event, count: int = 50) -> bool:
    """Wait until the fake is armed and has had ``count`` set-points since (about a second at
    50 Hz: rollo has seen the arming and flies)."""
    armed_at: int | None = None
    while not stop.is_set():
        with fake.lock:
            armed = fake.armed
        sent = len(fake.of_type("SET_ATTITUDE_TARGET"))
        if armed and armed_at is None:
            armed_at = sent
        if armed_at is not None and sent >= armed_at + count:
            return True
        time.sleep(0.01)
    return False


def _crash_disarm(fake: FakeAutopilot, stop: threading.Event, when: list[float]) -> None:
    """Mid-flight: the autopilot says why (STATUSTEXT) and disarms, staying in its mode."""
    if not _after_setpoints(fake, stop):
        return
    with fake.lock:
        fake.mav.statustext_send(mav2.MAV_SEVERITY_EMERGENCY, CRASH.encode())
        fake.armed = False
        when.append(time.monotonic())


def _fly(
    fake: FakeAutopilot, mission: str, out: Path, action: Callable[..., None], *args: object
) -> tuple[int, str, str]:
    stop = threading.Event()
    worker = threading.Thread(target=action, args=(fake, stop, *args), daemon=True)
    worker.start()
    try:
        result = CliRunner().invoke(
            cli, ["fly", mission, "--connect", fake.url, "--yes", "--json", "--out", str(out)]
        )
    finally:
        stop.set()
        worker.join()
    return result.exit_code, result.stdout, result.stderr


#: A realistic heartbeat (real autopilots send 1 Hz; 2 Hz keeps the test short) so that the
#: two-heartbeat rule is exercised with a gap between them.
HEARTBEAT_HZ = 2.0


def test_a_crash_disarm_ends_rollo_fly_at_once(
    fake_factory: Factory, mission_file: Callable[[float], str], tmp_path: Path
) -> None:
    fake = fake_factory(autopilot="ardupilot", position_ned_m=START_NED, heartbeat_hz=HEARTBEAT_HZ)
    log = tmp_path / "crash.mcap"
    when: list[float] = []
    t0 = time.monotonic()
    code, out, err = _fly(fake, mission_file(6.0), log, _crash_disarm, when)
    took_s = time.monotonic() - t0
    assert when, err  # the disarm happened mid-flight
    assert out, err
    doc = json.loads(out)
    assert (code, doc["outcome"], doc["exit_code"]) == (1, "autopilot_disarmed", 1), err
    assert doc["reason"] == Failsafe.AUTOPILOT_DISARMED.value
    assert doc["phase"] == "done"
    assert CRASH in doc["warning"]
    # One line on stderr names it, with the autopilot's own message.
    lines = [x for x in err.splitlines() if x.startswith("warning: the autopilot disarmed")]
    assert len(lines) == 1, err
    assert CRASH in lines[0]
    # The set-points stopped within about a second of the armed flag dropping: two heartbeats
    # at 2 Hz are 0.5-1.0 s after the disarm; the margin is for a loaded machine.
    last = fake.of_type("SET_ATTITUDE_TARGET")[-1].t_s
    assert last - when[0] < 1.0 + 1.0, f"set-points went on {last - when[0]:.2f} s"
    assert took_s < 6.0  # not the mission's time limit
    # Nothing was commanded to a disarmed vehicle (no LAND, no disarm).
    assert mav2.MAV_CMD_DO_SET_MODE not in [r.msg.command for r in fake.commands if r.t_s > when[0]]
    events = [m["text"] for m in read_run(log).messages(TOPIC_EVENTS)]
    assert any(Failsafe.AUTOPILOT_DISARMED.value in e and CRASH in e for e in events), events


def _stale_heartbeat(fake: FakeAutopilot, stop: threading.Event, sent: list[float]) -> None:
    """One disarmed HEARTBEAT mid-flight (a reordered or stale packet); the fake stays armed."""
    if not _after_setpoints(fake, stop):
        return
    with fake.lock:
        fake.mav.heartbeat_send(
            mav2.MAV_TYPE_QUADROTOR,
            mav2.MAV_AUTOPILOT_ARDUPILOTMEGA,
            mav2.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            fake.custom_mode,
            4,
        )
        sent.append(time.monotonic())


def test_one_stale_disarmed_heartbeat_does_not_end_the_flight(
    fake_factory: Factory, mission_file: Callable[[float], str], tmp_path: Path
) -> None:
    fake = fake_factory(autopilot="ardupilot", position_ned_m=START_NED, heartbeat_hz=HEARTBEAT_HZ)
    sent: list[float] = []
    code, out, err = _fly(fake, mission_file(2.5), tmp_path / "stale.mcap", _stale_heartbeat, sent)
    assert sent, err
    assert out, err
    doc = json.loads(out)
    # The fake does not move: the mission runs to its time limit, lands and disarms (exit 4).
    assert (code, doc["outcome"]) == (4, "timeout"), err
    assert "autopilot disarmed" not in err


USER_PX4 = {
    "COM_DISARM_LAND": (2.0, mav2.MAV_PARAM_TYPE_REAL32),
    "COM_DISARM_PRFLT": (10.0, mav2.MAV_PARAM_TYPE_REAL32),
}


def test_px4_parameters_come_back_after_an_unexpected_disarm(
    fake_factory: Factory, mission_file: Callable[[float], str], tmp_path: Path
) -> None:
    # Rolling on PX4, rollo holds COM_OBL_RC_ACT 7 and COM_DISARM_* -1 (link/safety.py): an exit
    # through a disarm by the autopilot must give the user's values back like every other exit.
    fake = fake_factory(position_ned_m=START_NED, params=USER_PX4, heartbeat_hz=HEARTBEAT_HZ)
    when: list[float] = []
    code, out, err = _fly(fake, mission_file(6.0), tmp_path / "px4.mcap", _crash_disarm, when)
    assert when, err
    assert out, err
    doc = json.loads(out)
    assert (code, doc["outcome"]) == (1, "autopilot_disarmed"), err
    sets = [(n, v) for t, n, v in fake.param_sets() if t < when[0]]
    assert ("COM_OBL_RC_ACT", 7.0) in sets  # rollo's on-the-ground value was in force
    got = {n: fake.params[n][0] for n in ("COM_OBL_RC_ACT", "COM_DISARM_LAND", "COM_DISARM_PRFLT")}
    assert got == {"COM_OBL_RC_ACT": 4, "COM_DISARM_LAND": 2.0, "COM_DISARM_PRFLT": 10.0}
