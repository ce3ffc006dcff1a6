"""Electrical power of the rotors (momentum theory) and the LiPo battery (pure numpy).

No pybullet here: the plant ray-casts the rotor heights and passes them in, and the analysis and
planners use the same functions on logged or planned thrusts.
"""

from rollocli.power.battery import Battery, BatteryState, current_for_power_a
from rollocli.power.landing import TOUCHDOWN_RAMP_S, landed_hold_j
from rollocli.power.rotor import (
    electrical_power_w,
    ground_effect_power_factor,
    ground_effect_thrust_gain,
    rotor_power_w,
    thrust_for_power_n,
)

__all__ = [
    "TOUCHDOWN_RAMP_S",
    "Battery",
    "BatteryState",
    "current_for_power_a",
    "electrical_power_w",
    "ground_effect_power_factor",
    "ground_effect_thrust_gain",
    "landed_hold_j",
    "rotor_power_w",
    "thrust_for_power_n",
]
