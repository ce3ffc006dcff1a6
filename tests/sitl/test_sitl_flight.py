"""Flying the MAVLink plant: thrust semantics, land detectors, auto-disarm and failsafes.

Times are the autopilot's (simulated) clock, read from the SITL's status; the plant runs at
``SPEED`` × real time, so every bound below is a simulated-time bound from the autopilots'
parameters.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rollocli.sitl import MavlinkPlant, Px4Stack
from tests.sitl.sitl_support import (
    AP_GUIDED,
    AP_LAND,
    MAV_CMD_COMPONENT_ARM_DISARM,
    MAV_CMD_DO_SET_MODE,
    MAV_CMD_NAV_TAKEOFF,
    PROFILE,
    PX4_AUTO_LAND,
    Client,
    Timeline,
    sitl_session,
    wait_sim,
    wait_until,
)

#: Real time on loopback: simulated seconds at a fixed wall-clock pace.
pytestmark = pytest.mark.slow

HOVER = PROFILE.hover_throttle
R = PROFILE.wheels.radius_m


def _sim_wait(sitl: MavlinkPlant, duration_s: float) -> None:
    """Wait ``duration_s`` of simulated time."""
    t_end = sitl.status().t_s + duration_s
    assert wait_sim(sitl, lambda: sitl.status().t_s >= t_end, duration_s + 1.0)


def _external_and_armed(sitl: MavlinkPlant, client: Client, autopilot: str, thrust: float) -> None:
    client.start_stream(thrust)
    # Generous wall bounds: these wait for "eventually", not for a timing (CI's load).
    assert wait_until(lambda: sitl.status().setpoints >= 3, 10.0)
    mode = (1, 6) if autopilot == "px4" else (1, AP_GUIDED)
    assert client.command(MAV_CMD_DO_SET_MODE, *mode) == 0
    assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
    assert wait_until(lambda: sitl.status().armed, 10.0)


def _altitudes(sitl: MavlinkPlant, duration_s: float) -> np.ndarray[Any, np.dtype[np.float64]]:
    """Sample (t, z) of the truth every 10 ms of wall time for ``duration_s`` simulated seconds."""
    samples = []
    t_end = sitl.status().t_s + duration_s
    while (status := sitl.status()).t_s < t_end:
        samples.append((status.t_s, status.p_world_m[2]))
        wait_until(lambda: False, 0.01)
    return np.asarray(samples)


def _acceleration_m_s2(samples: np.ndarray[Any, np.dtype[np.float64]]) -> float:
    """Vertical acceleration of a least-squares parabola through (t, z)."""
    t, z = samples[:, 0] - samples[0, 0], samples[:, 1]
    return float(2.0 * np.polyfit(t, z, 2)[0])


@pytest.mark.parametrize("autopilot", ["px4", "ardupilot"])
def test_level_attitude_at_hover_throttle_keeps_altitude(autopilot: str) -> None:
    with sitl_session(autopilot) as (sitl, client):
        if autopilot == "ardupilot":
            assert client.param_set("GUID_OPTIONS", 8.0, 6).param_value == 8.0  # thrust = throttle
        _external_and_armed(sitl, client, autopilot, 0.0)
        # A little above hover: (0.05 / hover) g = 0.74 m/s² up until 0.3 m off the ground.
        client.thrust = HOVER + 0.05
        assert wait_sim(sitl, lambda: sitl.status().p_world_m[2] > R + 0.3, 6.0)
        climbing = _altitudes(sitl, 0.5)
        client.thrust = HOVER
        _sim_wait(sitl, 0.3)
        hovering = _altitudes(sitl, 2.0)
        a_up = _acceleration_m_s2(climbing)
        a_hover = _acceleration_m_s2(hovering)
        assert a_up == pytest.approx(0.05 / HOVER * 9.80665, abs=0.25)
        # At hover throttle the thrust is the weight: only drag (≈ 0.05 m/s² at 0.7 m/s) is left,
        # plus the fit's noise of real-time sampling on a loaded host (seen up to 0.125): 0.25 is
        # still a third of the 0.74 m/s² above hover.
        assert abs(a_hover) < 0.25, f"{a_hover:.3f} m/s² at hover throttle"
        assert hovering[-1, 1] > hovering[0, 1]  # still climbing with the speed it had


def test_ardupilot_thrust_is_a_climb_rate_unless_guid_options_8() -> None:
    with sitl_session("ardupilot") as (sitl, client):
        _external_and_armed(sitl, client, "ardupilot", 0.5)
        _sim_wait(sitl, 1.0)
        # 0.5 is "hold altitude": on the ground it is no take-off at all.
        assert sitl.status().landed_state == "ON_GROUND"
        client.thrust = 0.7  # (0.7 − 0.5)·2·WPNAV_SPEED_UP 2.5 m/s = 1.0 m/s up
        _sim_wait(sitl, 2.0)
        # One snapshot for both (two calls straddle however long the test thread waited).
        s0 = sitl.status()
        _sim_wait(sitl, 1.0)
        s1 = sitl.status()
        z0, t0, z1, t1 = s0.p_world_m[2], s0.t_s, s1.p_world_m[2], s1.t_s
        assert (z1 - z0) / (t1 - t0) == pytest.approx(1.0, abs=0.2)
        client.thrust = 0.5
        _sim_wait(sitl, 1.5)
        zs = _altitudes(sitl, 1.5)[:, 1]
        assert np.ptp(zs) < 0.1, f"0.5 did not hold the altitude: moved {np.ptp(zs):.3f} m"
    with sitl_session("ardupilot") as (sitl, client):
        client.param_set("GUID_OPTIONS", 8.0, 6)
        _external_and_armed(sitl, client, "ardupilot", 0.5)
        # Throttle 0.5 < hover: it stays on its wheels, but any thrust > 0 clears the landed flag.
        assert wait_sim(sitl, lambda: sitl.status().landed_state == "IN_AIR", 1.5)
        _sim_wait(sitl, 1.0)
        assert sitl.status().p_world_m[2] < R + 0.05
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 0) == 4  # "flying": FAILED


def test_px4_land_detector_declares_landed_and_disarms_at_low_thrust() -> None:
    with sitl_session("px4") as (sitl, client):
        timeline = Timeline(sitl)
        _external_and_armed(sitl, client, "px4", 0.2)  # rolling thrust: 30 % of the weight
        _sim_wait(sitl, 2.5)
        # 0.2 ≤ MPC_THR_MIN + 0.3 (hover − MPC_THR_MIN) = 0.283: ground contact; but 0.2 >
        # MPC_MANTHR_MIN + 0.01 = 0.09: never maybe-landed, so "taken off", armed, in the air.
        assert sitl.status().armed
        assert sitl.status().landed_state == "IN_AIR"
        stack = sitl.stack
        assert isinstance(stack, Px4Stack)
        assert stack.px4_land_state.ground_contact
        assert not stack.px4_land_state.maybe_landed
        t_on = sitl.status().t_s
        client.thrust = 0.0
        # The cut's time is when the autopilot got the first thrust 0 (the stream runs at 50 Hz
        # of wall time); every time here is the tick the SITL's thread saw it at (Timeline).
        t_cut = timeline.wait("thrust", 0.0, 2.0, after_s=t_on)
        t_landed = timeline.wait("landed_state", "ON_GROUND", 3.0, after_s=t_cut)
        t_disarmed = timeline.wait("armed", False, 4.0, after_s=t_landed)
        # Ground contact already held: two stages of LNDMC_TRIG_TIME / 3 remain (0.667 s, plus
        # one land-detector update), then COM_DISARM_LAND 2 s. All three stages would take 1 s.
        assert 0.62 <= t_landed - t_cut <= 0.95
        assert t_disarmed - t_landed == pytest.approx(2.0, abs=0.15)
        ext = client.wait_for("EXTENDED_SYS_STATE", lambda e: e.landed_state == 1, 10.0)
        assert ext is not None


def test_px4_offboard_loss_lands_and_disarms() -> None:
    with sitl_session("px4") as (sitl, client):
        timeline = Timeline(sitl)
        _external_and_armed(sitl, client, "px4", HOVER + 0.12)
        _sim_wait(sitl, 1.0)
        client.thrust = HOVER - 0.12
        _sim_wait(sitl, 0.8)
        assert sitl.status().p_world_m[2] > R + 0.4
        t_stop = sitl.status().t_s
        client.stop_stream()
        t_land = timeline.wait("mode", "AUTO.LAND", 3.0)
        # Read once LAND is in: no set-point comes after the stop, so this is the stream's last.
        t_last = timeline.latest("setpoint_t_s")
        assert isinstance(t_last, float)
        hb = client.wait_for("HEARTBEAT", lambda h: h.custom_mode == PX4_AUTO_LAND, 10.0)
        assert hb is not None
        # OFFBOARD held while the stream ran; LAND COM_OF_LOSS_T = 1 s after the last set-point
        # (on the SITL's clock: a poll from this thread would add the wait for a core × SPEED).
        assert t_land > t_stop
        assert t_land - t_last == pytest.approx(1.0, abs=0.02)
        assert "offboard" in sitl.status().failsafe
        timeline.wait("armed", False, 12.0, after_s=t_land)
        assert sitl.status().p_world_m[2] < R + 0.03


def test_ardupilot_land_mode_disarms_soon_after_touchdown() -> None:
    with sitl_session("ardupilot") as (sitl, client):
        plant = sitl.plant
        timeline = Timeline(sitl, {"down": lambda: plant.truth().p_world_m[2] < R + 0.02})
        assert client.command(MAV_CMD_DO_SET_MODE, 1, AP_GUIDED) == 0
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
        assert client.command(MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0.8) == 0
        assert wait_sim(sitl, lambda: sitl.status().p_world_m[2] > 0.7, 6.0)
        t_up = sitl.status().t_s
        assert client.command(MAV_CMD_DO_SET_MODE, 1, AP_LAND) == 0
        t_touch = timeline.wait("down", True, 6.0, after_s=t_up)
        t_disarmed = timeline.wait("armed", False, 4.0, after_s=t_touch)
        assert t_disarmed - t_touch < 2.6  # "lands and disarms within about 2 s"


def test_ardupilot_disarm_delay_disarms_a_vehicle_that_never_took_off() -> None:
    with sitl_session("ardupilot") as (sitl, client):
        assert client.command(MAV_CMD_DO_SET_MODE, 1, AP_GUIDED) == 0
        timeline = Timeline(sitl)
        assert client.command(MAV_CMD_COMPONENT_ARM_DISARM, 1) == 0
        t_armed = timeline.wait("armed", True, 2.0)
        t_disarmed = timeline.wait("armed", False, 12.0, after_s=t_armed)
        assert t_disarmed - t_armed == pytest.approx(10.0, abs=0.2)  # DISARM_DELAY
