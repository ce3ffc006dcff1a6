"""What the end of a landing costs: the landed hold on the wheels with the thrust let down.

The paper declares a landing once the down clearance has stayed at the wheel radius for a
second. On the wheels the weight needs no thrust, so the hybrid controller lowers the throttle
from the touch-down to the rolling thrust's floor within :data:`TOUCHDOWN_RAMP_S` (PX4's land
detector lowers the thrust the same way between "ground contact" and "landed"); the planners
price the hold with :func:`landed_hold_j`. Pure functions of the profile.
"""

from __future__ import annotations

import numpy as np

from rollocli.config.profile import Profile
from rollocli.power.rotor import electrical_power_w

__all__ = ["TOUCHDOWN_RAMP_S", "landed_hold_j"]

#: From touch-down the landing's throttle falls linearly to the rolling floor within this, s.
TOUCHDOWN_RAMP_S = 0.3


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
