"""Each failsafe end to end: a FlightSession on a Link to the fake autopilot over loopback."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mav2

from rollocli.config import load_profile
from rollocli.link import (
    CommandRefusedError,
    Failsafe,
    FlightSession,
    Link,
    Phase,
    PreflightRefusedError,
    Supervisor,
    SupervisorConfig,
    gather_inputs,
    run_preflight,
)
from rollocli.link.preflight import PreflightReport
from rollocli.link.safety import ParamGuard
from rollocli.mavlink.vocabulary import LandedState
from rollocli.vehicle import AttitudeTarget, ControlProfile
from tests.link.fake_autopilot import APM_GUIDED, PX4_LAND, PX4_OFFBOARD, PX4_POSCTL, FakeAutopilot

Factory = Callable[..., FakeAutopilot]
PROFILE = load_profile("rollocopter")
TARGET = AttitudeTarget(0.0, (0.0, 0.0, 0.70710678, 0.70710678), 0.5, profile=ControlProfile.FLYING)

#: Failsafes over loopback, in real time: deselect with -m 'not slow'.
pytestmark = pytest.mark.slow


def wait_for(predicate: Callable[[], bool], timeout_s: float = 3.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


class Driver:
    """The autonomy loop's stand-in: the controller's target to the session at 50 Hz."""

    def __init__(self, session: FlightSession) -> None:
        self.session = session
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        while not self.stop.is_set() and not self.session.finished:
            self.session.send_attitude_target(TARGET)
            time.sleep(0.02)

    def __enter__(self) -> Driver:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        self.thread.join(timeout=2.0)


@pytest.fixture
def flight(fake_factory: Factory) -> Iterator[Callable[..., tuple[FakeAutopilot, FlightSession]]]:
    """Start a fake, connect, pass pre-flight and engage; everything closed afterwards."""
    made: list[Link] = []

    def make(
        autopilot: str = "px4", dry_run: bool = False, engage: bool = True, **cfg: object
    ) -> tuple[FakeAutopilot, FlightSession]:
        sup_kw = {k[4:]: cfg.pop(k) for k in list(cfg) if k.startswith("sup_")}
        fake = fake_factory(autopilot=autopilot, disarm_on_land=False, **cfg)
        link = Link.connect(fake.url, timeout_s=2.0, dry_run=dry_run)
        made.append(link)
        assert wait_for(lambda: link.estimate() is not None and link.battery() is not None)
        config = SupervisorConfig(
            reserve_soc=PROFILE.battery.reserve_soc,
            hover_throttle=PROFILE.hover_throttle,
            dry_run=dry_run,
            **sup_kw,  # type: ignore[arg-type]
        )
        session = FlightSession(link, Supervisor(config))
        if engage:
            session.engage(PreflightReport(link.url, link.autopilot, ()))
        return fake, session

    yield make
    for link in made:
        link.close()


def test_px4_streams_set_points_before_offboard_then_arms(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("px4")
    assert session.supervisor.phase is Phase.ACTIVE
    with fake.lock:
        cmds = [(r.t_s, r.msg) for r in fake.commands if r.msg.command != 511]
    (t_mode, mode), (_t_arm, arm) = cmds[0], cmds[1]
    assert mode.command == mav2.MAV_CMD_DO_SET_MODE
    assert (mode.param2, mode.param3) == (6.0, 0.0)
    assert arm.command == mav2.MAV_CMD_COMPONENT_ARM_DISARM
    assert arm.param1 == 1.0
    before = [r.t_s for r in fake.of_type("SET_ATTITUDE_TARGET") if r.t_s < t_mode]
    assert len(before) >= 20  # about a second at > 2 Hz (50 Hz here)
    assert max(np.diff(before)) < 0.5
    assert fake.custom_mode == PX4_OFFBOARD
    assert fake.armed


def test_ardupilot_enters_guided_then_arms(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("ardupilot")
    assert session.supervisor.phase is Phase.ACTIVE
    assert fake.custom_mode == APM_GUIDED
    assert fake.armed


def test_refused_arming_is_one_line(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    _, session = flight("ardupilot", engage=False, refuse_arm=mav2.MAV_RESULT_DENIED)
    with pytest.raises(CommandRefusedError) as info:
        session.engage(PreflightReport(session.link.url, session.link.autopilot, ()))
    assert str(info.value) == "arming refused by the autopilot: MAV_RESULT_DENIED"
    assert info.value.exit_code == 1


def test_mis_set_failsafe_refuses_to_arm(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight(
        "px4", engage=False, params={"COM_OBL_RC_ACT": (0, mav2.MAV_PARAM_TYPE_INT32)}
    )
    report = run_preflight(gather_inputs(session.link), PROFILE)
    with pytest.raises(PreflightRefusedError) as info:
        session.engage(report)
    assert str(info.value) == (
        "pre-flight refused to arm: COM_OBL_RC_ACT: 0 (Position); "
        "offboard loss must land (4) or hold (5)"
    )
    assert not fake.armed
    assert mav2.MAV_CMD_COMPONENT_ARM_DISARM not in fake.command_ids()


def test_telemetry_silent_stops_set_points_and_lands_when_back(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("px4")
    with Driver(session):
        time.sleep(0.2)
        fake.silent.set()
        t_silent = time.monotonic()
        assert wait_for(lambda: session.supervisor.phase is Phase.LINK_LOST)
        time.sleep(0.3)
        last_sent = fake.of_type("SET_ATTITUDE_TARGET")[-1].t_s
        assert 0.9 < last_sent - t_silent < 1.2  # kept sending only until 1 s of silence
        fake.silent.clear()
        assert wait_for(lambda: fake.custom_mode == PX4_LAND)
        t_land = time.monotonic()
        time.sleep(0.3)
    assert session.supervisor.reason is Failsafe.TELEMETRY_LOST
    assert not [r for r in fake.of_type("SET_ATTITUDE_TARGET") if r.t_s > last_sent]
    assert t_land > last_sent


def test_pilot_mode_change_stops_commanding_and_never_reengages(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("px4")
    with Driver(session):
        time.sleep(0.2)
        fake.set_mode(PX4_POSCTL)
        t_change = time.monotonic()
        assert wait_for(lambda: session.supervisor.phase is Phase.PILOT)
        time.sleep(0.2)
        fake.set_mode(PX4_OFFBOARD)  # even back in OFFBOARD rollo stays out
        time.sleep(0.3)
    after = [r for r in fake.of_type("SET_ATTITUDE_TARGET") if r.t_s > t_change + 0.25]
    assert after == []
    assert session.supervisor.reason is Failsafe.PILOT_TAKEOVER
    assert fake.custom_mode == PX4_OFFBOARD  # rollo commanded no mode either


def test_interrupt_lands_waits_for_ground_then_disarms(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("ardupilot")
    with Driver(session):
        time.sleep(0.1)
        session.interrupt()
        assert wait_for(lambda: session.finished)
    assert session.supervisor.phase is Phase.DONE
    phases = [p for _, p, _ in session.supervisor.history]
    assert phases[-3:] == [Phase.LANDING, Phase.DISARMING, Phase.DONE]
    disarms = [r.msg for r in fake.commands if r.msg.command == 400 and r.msg.param1 == 0.0]
    assert disarms
    assert disarms[0].param2 == 0.0
    assert not fake.armed


def test_second_interrupt_in_the_air_leaves_and_ctrl_backslash_kills(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("px4", land_time_s=30.0)  # a landing that takes long
    with Driver(session):
        # In the air first (a stale ON_GROUND from before arming would read as landed).
        assert wait_for(lambda: session.link.status().landed_state is LandedState.IN_AIR)
        session.interrupt()
        assert wait_for(lambda: fake.custom_mode == PX4_LAND)
        time.sleep(1.2)  # well after the first: still no kill in the air
        session.interrupt()
        assert wait_for(lambda: session.finished)
    assert session.supervisor.phase is Phase.LEFT
    assert fake.armed
    fake, session = flight("px4", land_time_s=30.0)
    with Driver(session):
        time.sleep(0.1)
        session.kill()  # Ctrl-\: the deliberate kill
        assert wait_for(lambda: session.finished)
    assert session.supervisor.phase is Phase.KILLED
    kills = [r.msg for r in fake.commands if r.msg.command == 400 and r.msg.param2 == 21196.0]
    assert kills
    assert not fake.armed


def test_battery_below_reserve_holds_position_then_lands(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight(
        "px4",
        battery_remaining_pct=10,
        position_ned_m=(1.0, 2.0, -1.5),
        sup_hold_s=0.3,
        sup_battery_grace_s=0.1,
    )
    with Driver(session):
        assert wait_for(lambda: fake.custom_mode == PX4_LAND)
    holds = fake.of_type("SET_POSITION_TARGET_LOCAL_NED")
    assert holds
    h = holds[0].msg
    assert (h.x, h.y, h.z) == pytest.approx((1.0, 2.0, -1.5))
    assert h.coordinate_frame == mav2.MAV_FRAME_LOCAL_NED
    assert h.type_mask == 2552
    assert h.yaw == pytest.approx(0.0, abs=1e-6)  # facing north (the fake's attitude)
    assert holds[-1].t_s - holds[0].t_s == pytest.approx(0.3, abs=0.1)
    assert session.supervisor.reason is Failsafe.BATTERY_LOW


def test_geofence_breach_holds_then_lands(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight(
        "ardupilot",
        position_ned_m=(20.0, 2.0, -1.0),
        sup_bounds_m=((0, 0, 0), (10, 10, 3)),
        sup_hold_s=0.2,
    )
    with Driver(session):
        assert wait_for(lambda: fake.custom_mode == 9)
    assert fake.of_type("SET_POSITION_TARGET_LOCAL_NED")
    assert session.supervisor.reason is Failsafe.GEOFENCE


def test_localization_lost_while_flying_holds_level_then_lands(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("px4", sup_hold_s=0.3)
    with Driver(session):
        time.sleep(0.1)
        fake.no_position.set()
        assert wait_for(lambda: fake.custom_mode == PX4_LAND)
    assert session.supervisor.reason is Failsafe.LOCALIZATION_LOST
    assert not fake.of_type("SET_POSITION_TARGET_LOCAL_NED")  # nothing to hold a position with
    levels = [
        r.msg
        for r in fake.of_type("SET_ATTITUDE_TARGET")
        if r.msg.thrust == pytest.approx(PROFILE.hover_throttle, abs=1e-6)
    ]
    assert levels  # the level hover at the profile's hover throttle


def test_dry_run_sends_nothing_and_logs_what_it_would(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    fake, session = flight("px4", dry_run=True)
    with Driver(session):
        time.sleep(0.3)
        session.finish()
        assert wait_for(lambda: session.finished)
    assert fake.of_type("SET_ATTITUDE_TARGET") == []
    assert fake.of_type("SET_POSITION_TARGET_LOCAL_NED") == []
    assert set(fake.command_ids()) <= {mav2.MAV_CMD_SET_MESSAGE_INTERVAL}
    assert not fake.armed
    kinds = [r.kind for r in session.link.dry]
    assert kinds.count("attitude") >= 10
    assert "command" in kinds  # the LAND it would have commanded
    with pytest.raises(CommandRefusedError):
        session.link.commands.arm()


def test_one_time_base_and_recording_until_disarm(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]], tmp_path: Path
) -> None:
    """Issue 15 items 5 and 10: the session's records are on the runner's time base (here 2 s
    behind the autopilot), with the autopilot's time in the event; the estimate and the
    battery go on being recorded while it lands and disarms after the mission."""
    from rollocli.recording import (  # noqa: PLC0415
        TOPIC_BATTERY,
        TOPIC_EVENTS,
        TOPIC_STATE_ESTIMATE,
        Recorder,
        read_run,
    )

    _, session = flight("px4")
    path = tmp_path / "session.mcap"
    session.recorder = Recorder(path)
    lag_s = 2.0
    t_runner = session.link.time_s() - lag_s
    session.send_attitude_target(AttitudeTarget(t_runner, (0.0, 0.0, 0.0, 1.0), 0.5))
    session.finish()
    session.run_until_done(timeout_s=5.0)
    assert session.finished
    session.recorder.close()
    log = read_run(path)
    events = log.messages(TOPIC_EVENTS)
    landing = next(i for i, e in enumerate(events) if e["text"].startswith("phase landing"))
    autopilot_t = float(events[landing]["text"].split("[autopilot ")[1].split(" s]")[0])
    t_log = log.times_s(TOPIC_EVENTS)[landing]
    assert t_log == pytest.approx(autopilot_t - lag_s, abs=0.05)
    states = log.times_s(TOPIC_STATE_ESTIMATE)
    assert len(states) > 5
    assert states[0] >= t_runner - 0.05  # no record on the autopilot's (2 s later) clock
    assert states[-1] >= log.times_s(TOPIC_EVENTS)[-1] - 0.1  # recorded until disarmed
    assert TOPIC_BATTERY in log.topics


def test_a_take_off_waits_on_the_wheels_until_px4_confirms_the_offboard_loss_action(
    flight: Callable[..., tuple[FakeAutopilot, FlightSession]],
) -> None:
    # Issue 15 item 6: COM_OBL_RC_ACT 7 (Disarm) is rollo's on the ground; in the air it would
    # be a fall, so no flying set-point may pass before PX4 echoes the user's value back.
    fake, session = flight(
        "px4",
        params={"COM_OBL_RC_ACT": (7, mav2.MAV_PARAM_TYPE_INT32)},
        ignore_param_sets=("COM_OBL_RC_ACT",),
        air_when_engaged=False,
    )
    session.link.params.read(["COM_OBL_RC_ACT", "COM_DISARM_LAND", "COM_DISARM_PRFLT"])
    user = {"COM_OBL_RC_ACT": 4.0, "COM_DISARM_LAND": 2.0, "COM_DISARM_PRFLT": 10.0}
    session.guard = ParamGuard(session.link.params, user)
    with Driver(session):  # TARGET flies: throttle 0.5
        time.sleep(0.8)
        held = [r.msg.thrust for r in fake.of_type("SET_ATTITUDE_TARGET")]
        assert held
        assert max(held) == 0.0  # held on the wheels, motors idle
        assert fake.params["COM_DISARM_LAND"][0] == -1.0  # not before the air (see safety.py)
        fake.cfg.ignore_param_sets = ()  # PX4 answers: the resent PARAM_SET gets its echo
        assert wait_for(lambda: fake.params["COM_OBL_RC_ACT"][0] == 4)
        assert wait_for(lambda: fake.of_type("SET_ATTITUDE_TARGET")[-1].msg.thrust == 0.5)
        assert fake.params["COM_DISARM_LAND"][0] == -1.0  # still on the ground
        with fake.lock:
            fake.landed_state = mav2.MAV_LANDED_STATE_IN_AIR
        assert wait_for(lambda: fake.params["COM_DISARM_LAND"][0] == 2.0)
    assert session.guard.restore() == []
    assert fake.params["COM_DISARM_PRFLT"][0] == 10.0
