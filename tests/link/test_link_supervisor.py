"""The supervisor's state machine, cycle by cycle, without any network."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rollocli.geometry.frames import (
    euler_from_quat_xyzw,
    quat_from_euler_xyzw,
    yaw_from_quat_xyzw,
)
from rollocli.link.protocol import Autopilot, LandedState
from rollocli.link.status import LinkStatus
from rollocli.link.supervisor import Action, Failsafe, Phase, Supervisor, SupervisorConfig
from rollocli.vehicle import AttitudeTarget, BatteryReading, ControlProfile, StateEstimate
from tests.link.supervisor_inputs import FLYING, ROLLING, link_status

DT = 0.02
BOUNDS = ((0.0, 0.0, 0.0), (10.0, 5.0, 3.0))


def status(**kw: object) -> LinkStatus:
    return link_status(Autopilot.PX4, 6 << 16, "OFFBOARD", **kw)


LAND_MODE = {"in_rollo_mode": False, "in_land_mode": True, "mode_name": "AUTO.LAND"}


def est(p: tuple[float, float, float] = (1.0, 1.0, 1.0), *, valid: bool = True) -> StateEstimate:
    return StateEstimate(
        0.0,
        np.array(p),
        np.zeros(3),
        np.array([0.0, 0.0, math.sin(0.3), math.cos(0.3)]),
        np.zeros(3),
        valid,
    )


BAT = BatteryReading(0.0, 24.0, 10.0, 0.8)


def phase_of(sup: Supervisor) -> Phase:
    """``sup.phase`` read through a call: mypy keeps the narrowing of an earlier
    ``assert sup.phase is ...`` across ``sup.step()``, which does change it."""
    return sup.phase


def active(**cfg: object) -> Supervisor:
    sup = Supervisor(SupervisorConfig(bounds_m=BOUNDS, reserve_soc=0.25, **cfg))  # type: ignore[arg-type]
    sup.engaged(0.0)
    assert sup.phase is Phase.ACTIVE
    return sup


def test_active_passes_the_wanted_target_through() -> None:
    sup = active()
    d = sup.step(0.0, status(), est(), BAT, FLYING)
    assert (d.phase, d.action, d.attitude) == (Phase.ACTIVE, Action.SEND_ATTITUDE, FLYING)


def test_idle_sends_nothing() -> None:
    sup = Supervisor()
    assert sup.step(0.0, status(), est(), BAT, FLYING).action is Action.NONE


def test_telemetry_silent_stops_then_lands_and_never_resumes() -> None:
    sup = active()
    assert (
        sup.step(0.0, status(telemetry_age_s=0.9), est(), BAT, FLYING).action
        is Action.SEND_ATTITUDE
    )
    d = sup.step(0.02, status(telemetry_age_s=1.01), est(), BAT, FLYING)
    assert (d.phase, d.action, d.failsafe) == (
        Phase.LINK_LOST,
        Action.NONE,
        Failsafe.TELEMETRY_LOST,
    )
    for i in range(100):  # stays silent while the link is
        d = sup.step(0.04 + i * DT, status(telemetry_age_s=2.0 + i * DT), est(), BAT, FLYING)
        assert d.action is Action.NONE
    d = sup.step(3.0, status(telemetry_age_s=0.01, in_rollo_mode=False), est(), BAT, FLYING)
    assert (d.phase, d.action) == (Phase.LANDING, Action.SET_LAND_MODE)
    for i in range(200):  # whatever the controller wants, no set-point is ever sent again
        d = sup.step(3.02 + i * DT, status(**LAND_MODE), est(), BAT, FLYING)
        assert d.action not in (Action.SEND_ATTITUDE, Action.SEND_POSITION_HOLD)
    assert sup.reason is Failsafe.TELEMETRY_LOST


def test_pilot_mode_change_stops_commanding_for_good() -> None:
    sup = active()
    d = sup.step(0.0, status(in_rollo_mode=False, mode_name="POSCTL"), est(), BAT, FLYING)
    assert (d.phase, d.action, d.failsafe) == (Phase.PILOT, Action.NONE, Failsafe.PILOT_TAKEOVER)
    # Even back in OFFBOARD, rollo does not re-engage.
    for i in range(50):
        assert sup.step(i * DT, status(), est(), BAT, FLYING).action is Action.NONE
    assert sup.phase is Phase.PILOT
    sup.step(2.0, status(armed=False), est(), BAT, None)
    assert phase_of(sup) is Phase.DONE


def test_interrupt_lands_waits_for_ground_then_disarms() -> None:
    sup = active(command_retry_s=0.5)
    sup.interrupt()
    d = sup.step(0.0, status(), est(), BAT, FLYING)
    assert (d.phase, d.action, d.failsafe) == (
        Phase.LANDING,
        Action.SET_LAND_MODE,
        Failsafe.INTERRUPT,
    )
    # Not yet in LAND: the command is repeated every retry period, not every cycle.
    actions = [sup.step(0.02 + i * DT, status(), est(), BAT, FLYING).action for i in range(50)]
    assert actions.count(Action.SET_LAND_MODE) == 2
    assert sup.step(1.1, status(**LAND_MODE), est(), BAT, None).action is Action.NONE
    d = sup.step(1.2, status(**LAND_MODE, landed_state=LandedState.ON_GROUND), est(), BAT, None)
    assert (d.phase, d.action) == (Phase.DISARMING, Action.DISARM)
    d = sup.step(
        1.3, status(**LAND_MODE, landed_state=LandedState.ON_GROUND, armed=False), est(), BAT, None
    )
    assert d.phase is Phase.DONE
    assert sup.finished


def test_a_second_ctrl_c_in_the_air_never_kills_it_leaves() -> None:
    # Issue 15 item 6: two Ctrl-C 0.16 s apart force-disarmed a vehicle at 0.6 m; a 1 s gap is
    # no better evidence of a deliberate kill, so in the air a second Ctrl-C leaves instead.
    for gap_s in (0.16, 1.2, 5.0):
        sup = active()
        sup.interrupt()
        sup.step(0.0, status(), est(), BAT, FLYING)
        assert sup.phase is Phase.LANDING
        sup.interrupt()
        d = sup.step(gap_s, status(**LAND_MODE), est(), BAT, None)
        assert d.action is not Action.FORCE_DISARM
        assert (d.phase, sup.finished) == (Phase.LEFT, True)
        assert any("not killing" in text for _, _, text in sup.history)


def test_two_ctrl_c_before_a_cycle_in_the_air_land_and_leave() -> None:
    sup = active()
    sup.step(0.0, status(), est(), BAT, FLYING)
    sup.interrupt()
    sup.interrupt()
    d = sup.step(0.02, status(), est(), BAT, FLYING)
    assert (d.phase, d.action) == (Phase.LEFT, Action.SET_LAND_MODE)


def test_ctrl_backslash_kills_in_the_air_the_deliberate_key() -> None:
    sup = active()
    sup.step(0.0, status(), est(), BAT, FLYING)
    sup.kill()
    d = sup.step(0.02, status(), est(), BAT, FLYING)
    assert (d.phase, d.action, d.failsafe) == (Phase.KILLED, Action.FORCE_DISARM, Failsafe.KILL)
    assert sup.finished


def test_a_second_ctrl_c_while_rolling_kills_the_wheels_are_down() -> None:
    # PX4 may report a rolling vehicle IN_AIR; rollo's own last set-point says it is down.
    sup = active()
    sup.step(0.0, status(), est(), BAT, ROLLING)
    sup.interrupt()
    sup.step(0.02, status(), est(), BAT, ROLLING)
    assert sup.phase is Phase.LEVELING
    sup.interrupt()
    d = sup.step(0.04, status(), est(), BAT, None)
    assert (d.phase, d.action) == (Phase.KILLED, Action.FORCE_DISARM)


def test_a_second_ctrl_c_on_the_ground_kills_at_once() -> None:
    sup = active()
    sup.interrupt()
    sup.step(0.0, status(), est(), BAT, FLYING)
    sup.interrupt()
    d = sup.step(0.1, status(landed_state=LandedState.ON_GROUND), est(), BAT, None)
    assert (d.phase, d.action) == (Phase.KILLED, Action.FORCE_DISARM)


def test_ctrl_c_while_landing_stops_waiting_and_leaves_land_mode_on() -> None:
    # Issue 15 item 8: a SIGTERM during a landing that never completes must end rollo.
    sup = active()
    sup.finish()
    sup.step(0.0, status(), est(), BAT, FLYING)
    sup.step(0.1, status(**LAND_MODE), est(), BAT, None)
    sup.interrupt()
    d = sup.step(0.2, status(**LAND_MODE), est(), BAT, None)
    assert (d.phase, d.action) == (Phase.LEFT, Action.NONE)
    assert sup.finished


def test_landing_interrupted_by_a_pilot_hands_off() -> None:
    sup = active()
    sup.finish()
    sup.step(0.0, status(), est(), BAT, FLYING)
    sup.step(0.1, status(**LAND_MODE), est(), BAT, None)
    d = sup.step(0.2, status(in_rollo_mode=False, mode_name="POSCTL"), est(), BAT, None)
    assert (d.phase, d.action) == (Phase.PILOT, Action.NONE)


def test_geofence_breach_holds_position_then_lands() -> None:
    sup = active(hold_s=1.0)
    d = sup.step(0.0, status(), est((10.6, 1.0, 1.0)), BAT, FLYING)  # 0.6 m past x max (margin 0.5)
    assert (d.phase, d.action, d.failsafe) == (
        Phase.HOLDING,
        Action.SEND_POSITION_HOLD,
        Failsafe.GEOFENCE,
    )
    assert d.hold_p_world_m == (10.6, 1.0, 1.0)
    assert d.hold_yaw_rad == pytest.approx(yaw_from_quat_xyzw(est().q_wb_xyzw))
    for i in range(1, 49):
        assert (
            sup.step(i * DT, status(), est((10.6, 1.0, 1.0)), BAT, FLYING).action
            is Action.SEND_POSITION_HOLD
        )
    d = sup.step(1.0, status(), est(), BAT, FLYING)
    assert (d.phase, d.action) == (Phase.LANDING, Action.SET_LAND_MODE)


def test_the_mission_ending_during_a_hold_does_not_cut_the_hold() -> None:
    # The mission loop ends because the phase left ACTIVE and then calls finish(); the hold must
    # still last hold_s before the landing (issue 15, item 9).
    sup = active(hold_s=1.0)
    breach = est((10.6, 1.0, 1.0))
    assert sup.step(0.0, status(), breach, BAT, FLYING).phase is Phase.HOLDING
    sup.finish()
    d = sup.step(DT, status(), breach, BAT, None)
    assert (d.phase, d.action) == (Phase.HOLDING, Action.SEND_POSITION_HOLD)
    for i in range(2, 50):
        assert sup.step(i * DT, status(), breach, BAT, None).phase is Phase.HOLDING
    d = sup.step(1.0, status(), breach, BAT, None)
    assert (d.phase, d.action, sup.reason) == (
        Phase.LANDING,
        Action.SET_LAND_MODE,
        Failsafe.GEOFENCE,
    )


def test_ctrl_c_during_a_hold_lands_at_once() -> None:
    sup = active(hold_s=1.0)
    assert sup.step(0.0, status(), est((10.6, 1.0, 1.0)), BAT, FLYING).phase is Phase.HOLDING
    sup.interrupt()
    assert sup.step(DT, status(), est(), BAT, None).action is Action.SET_LAND_MODE


def test_inside_the_margin_is_not_a_breach() -> None:
    sup = active()
    assert sup.step(0.0, status(), est((10.4, -0.4, 3.4)), BAT, FLYING).phase is Phase.ACTIVE


def test_battery_below_reserve_for_the_grace_time_holds() -> None:
    sup = active(battery_grace_s=1.0)
    low = BatteryReading(0.0, 21.0, 30.0, 0.2)
    t = 0.0
    while t < 1.0:  # a sag shorter than the grace time is flown through
        assert sup.step(t, status(), est(), low, FLYING).phase is Phase.ACTIVE
        t += DT
    sup.step(t, status(), est(), BAT, FLYING)  # recovered: the timer restarts
    t += DT
    phases = []
    for _ in range(60):
        phases.append(sup.step(t, status(), est(), low, FLYING).phase)
        t += DT
    assert Phase.HOLDING in phases
    assert sup.reason is Failsafe.BATTERY_LOW


def test_localization_lost_while_flying_holds_level_at_hover() -> None:
    sup = active(localization_grace_s=0.1, hover_throttle=0.66)
    decisions = [sup.step(i * DT, status(), est(valid=False), BAT, FLYING) for i in range(10)]
    hold = [d for d in decisions if d.phase is Phase.HOLDING]
    assert hold
    assert hold[0].failsafe is Failsafe.LOCALIZATION_LOST
    assert hold[0].action is Action.SEND_ATTITUDE  # no position to hold
    assert hold[0].attitude is not None
    assert hold[0].attitude.throttle == 0.66
    assert yaw_from_quat_xyzw(hold[0].attitude.q_wb_xyzw) == pytest.approx(0.6)  # heading kept


def test_localization_lost_while_rolling_is_not_a_failsafe() -> None:
    sup = active(localization_grace_s=0.1)
    for i in range(50):
        d = sup.step(i * DT, status(), est(valid=False), BAT, ROLLING)
        assert (d.phase, d.action) == (Phase.ACTIVE, Action.SEND_ATTITUDE)


def test_failsafe_while_rolling_levels_then_lands_without_a_hover_hold() -> None:
    sup = active(level_s=0.5)
    d = sup.step(0.0, status(), est((-1.0, 1.0, 0.2)), BAT, ROLLING)
    assert (d.phase, d.action, d.failsafe) == (
        Phase.LEVELING,
        Action.SEND_ATTITUDE,
        Failsafe.GEOFENCE,
    )
    d = sup.step(0.5, status(), est((-1.0, 1.0, 0.2)), BAT, None)
    assert (d.phase, d.action) == (Phase.LANDING, Action.SET_LAND_MODE)


def test_after_rolling_the_landing_starts_level() -> None:
    # Issue 15 item 8: ArduCopter's LAND kept the rolling lean (-25°) and never detected the
    # landing; rollo levels at the rolling throttle first.
    sup = active(level_s=0.5)
    leaning = AttitudeTarget(
        0.0,
        tuple(float(c) for c in quat_from_euler_xyzw(0.0, math.radians(-25.0), 0.7)),  # type: ignore[arg-type]
        0.2,
        profile=ControlProfile.ROLLING,
    )
    assert sup.step(0.0, status(), est(), BAT, leaning).action is Action.SEND_ATTITUDE
    sup.finish()
    d = sup.step(0.02, status(), est(), BAT, None)
    assert (d.phase, d.action) == (Phase.LEVELING, Action.SEND_ATTITUDE)
    assert d.attitude is not None
    roll, pitch, yaw = euler_from_quat_xyzw(d.attitude.q_wb_xyzw)
    assert (roll, pitch) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert yaw == pytest.approx(0.7)
    assert d.attitude.throttle == pytest.approx(0.2)
    for i in range(2, 25):
        assert sup.step(i * DT, status(), est(), BAT, None).phase is Phase.LEVELING
    d = sup.step(0.53, status(), est(), BAT, None)
    assert (d.phase, d.action) == (Phase.LANDING, Action.SET_LAND_MODE)


def test_pilot_change_during_hold() -> None:
    sup = active()
    sup.step(0.0, status(), est((11.0, 1.0, 1.0)), BAT, FLYING)
    d = sup.step(0.02, status(in_rollo_mode=False), est(), BAT, FLYING)
    assert d.phase is Phase.PILOT


def test_dry_run_ignores_mode_and_arming() -> None:
    sup = active(dry_run=True)
    d = sup.step(0.0, status(in_rollo_mode=False, armed=False), est(), BAT, FLYING)
    assert (d.phase, d.action) == (Phase.ACTIVE, Action.SEND_ATTITUDE)
    sup.finish()
    sup.step(0.02, status(in_rollo_mode=False, armed=False), est(), BAT, FLYING)
    sup.step(0.04, status(in_rollo_mode=False, armed=False), est(), BAT, None)
    assert sup.phase is Phase.DONE


def test_a_stale_position_during_silence_is_the_link_not_localization() -> None:
    sup = active(localization_grace_s=0.1)
    for i in range(60):  # 1.2 s of silence: the position goes stale too
        d = sup.step(i * DT, status(telemetry_age_s=i * DT), est(valid=i * DT < 0.5), BAT, FLYING)
    assert d.phase is Phase.LINK_LOST
    assert sup.reason is Failsafe.TELEMETRY_LOST


@pytest.mark.parametrize(
    ("autonomy", "reason", "phase", "outcome", "code"),
    [
        ("goal_reached", Failsafe.MISSION_END, Phase.DONE, "goal_reached", 0),
        ("goal_reached", Failsafe.MISSION_END, Phase.LANDING, "not_landed", 1),
        ("running", Failsafe.GEOFENCE, Phase.DONE, "geofence", 3),
        ("collision", Failsafe.MISSION_END, Phase.DONE, "collision", 3),
        ("timeout", Failsafe.MISSION_END, Phase.DONE, "timeout", 4),
        ("no_path", Failsafe.MISSION_END, Phase.DONE, "no_path", 5),
        ("running", Failsafe.INTERRUPT, Phase.DONE, "interrupted", 130),
        ("running", Failsafe.KILL, Phase.KILLED, "interrupted", 130),
        ("goal_reached", Failsafe.MISSION_END, Phase.LEFT, "interrupted", 130),
        ("running", Failsafe.BATTERY_LOW, Phase.DONE, "battery_low", 1),
    ],
)
def test_every_way_a_flight_ends_has_its_outcome_and_exit_code(
    autonomy: str, reason: Failsafe, phase: Phase, outcome: str, code: int
) -> None:
    from rollocli.link.flight import EXIT_CODES, flight_outcome  # noqa: PLC0415

    got = flight_outcome(autonomy, reason, phase)
    assert got == outcome
    assert EXIT_CODES.get(got, 1) == code
