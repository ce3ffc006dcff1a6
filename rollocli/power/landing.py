"""How a landing descends, and what its end costs: the landed hold with the thrust let down.

The descent (:func:`landing_descent_rate_m_s`): a landing spends hover power for as long as it
is in the air, so it sinks as fast as it can still brake to the profile's touch-down rate
(``controller.mode.landing_descent_rate_m_s``) by the time the wheels touch, in the manner of
PX4's land mode (MPC_Z_VEL_MAX_DN high up, MPC_LAND_SPEED below MPC_LAND_ALT2). The rule is
read from the down clearance, so it holds on any floor or platform.

The paper declares a landing once the down clearance has stayed at the wheel radius for a
second. On the wheels the weight needs no thrust, so the hybrid controller lowers the throttle
from the touch-down to the rolling thrust's floor within :data:`TOUCHDOWN_RAMP_S` (PX4's land
detector lowers the thrust the same way between "ground contact" and "landed"); the planners
price the hold with :func:`landed_hold_j`. Pure functions of the profile.
"""

from __future__ import annotations

import math

import numpy as np

from rollocli.config.profile import Profile
from rollocli.power.rotor import electrical_power_w

__all__ = [
    "DESCENT_BRAKING_M_S2",
    "TOUCHDOWN_RAMP_S",
    "landed_hold_j",
    "landing_descent_rate_m_s",
    "landing_descent_s",
]

#: From touch-down the landing's throttle falls linearly to the rolling floor within this, s.
TOUCHDOWN_RAMP_S = 0.3

#: A descent brakes to the touch-down rate at this deceleration (m/s²): 0.15 g, i.e. 15 % of
#: the weight above hover, far inside the 1.5 × weight the bundled rotors give, so the z loop
#: tracks it without saturating.
DESCENT_BRAKING_M_S2 = 1.5

#: The z velocity loop's lag (s): the descent begins braking this long early (at 1 m/s, 0.2 m
#: above where the braking curve starts).
DESCENT_LAG_S = 0.2


def landing_descent_rate_m_s(profile: Profile, height_m: float | None) -> float:
    """The landing's sink rate at a height of the wheels above the surface, m/s (positive down).

    ``v = √(v_td² + 2 a (h − v_max τ))``, between the touch-down rate ``v_td``
    (``controller.mode.landing_descent_rate_m_s``) and the cascade's ``max_velocity_z_m_s``:
    the fastest sink from which a braking of :data:`DESCENT_BRAKING_M_S2`, begun
    :data:`DESCENT_LAG_S` early, still touches down at ``v_td``. Unknown height (no return):
    ``v_td``.

    Args:
        profile: the vehicle.
        height_m: the wheels' height above the surface below (down clearance − wheel radius),
            or None.
    """
    touchdown = profile.controller.mode.landing_descent_rate_m_s
    top = max(profile.controller.flying.max_velocity_z_m_s, touchdown)
    if height_m is None or not math.isfinite(height_m):
        return touchdown
    room = max(height_m - top * DESCENT_LAG_S, 0.0)
    return min(math.sqrt(touchdown**2 + 2.0 * DESCENT_BRAKING_M_S2 * room), top)


def landing_descent_s(profile: Profile, height_m: float) -> float:
    """Time of a landing's descent from ``height_m`` (wheels above the surface) at the rule's rate.

    Integrated over 1 cm steps of :func:`landing_descent_rate_m_s` (the planners' estimate).
    """
    n = max(math.ceil(max(height_m, 0.0) / 0.01), 1)
    h = (np.arange(n) + 0.5) * (max(height_m, 0.0) / n)
    rates = np.array([landing_descent_rate_m_s(profile, float(x)) for x in h])
    return float(np.sum((max(height_m, 0.0) / n) / rates))


def landed_hold_j(profile: Profile, hover_power_w: float, hold_s: float) -> float:
    """Energy of the landed hold: hover power down to the floor's within the ramp, then the floor.

    Args:
        profile: the vehicle (``controller.rolling.thrust.floor_n``, the wheels' hub height).
        hover_power_w: the power at touch-down (hover).
        hold_s: the landing detector's hold, seconds.
    """
    floor_n = profile.controller.rolling.thrust.floor_n
    hub = profile.wheels.radius_m + profile.frame.rotor_height_m
    floor_w = electrical_power_w(np.full(4, floor_n / 4.0), np.full(4, hub), profile)
    if not profile.has_wheels:
        return hover_power_w * hold_s
    ramp = min(TOUCHDOWN_RAMP_S, hold_s)
    return 0.5 * (hover_power_w + floor_w) * ramp + floor_w * (hold_s - ramp)
