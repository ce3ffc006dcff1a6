"""Break-even rolling fraction against a wheel-less reference drone (the paper's 41.4 %)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rollocli.config import GRAVITY_M_S2, Profile
from rollocli.power import electrical_power_w

__all__ = ["BreakEven", "break_even", "hover_power_w"]


def hover_power_w(profile: Profile) -> float:
    """Return the electrical power of a profile hovering out of ground effect, W.

    P = avionics_w + 4 · (W/4)^1.5 / (efficiency · wash_blockage · sqrt(2 ρ A)), A = π (d/2)²:
    the plant's momentum-theory model (:func:`rollocli.power.electrical_power_w`) at hover thrust.
    For ``quad-no-wheels`` ≈ 650 W, the paper's estimate for the wheel-less drone.
    """
    thrust_per_rotor_n = profile.mass.total_kg * GRAVITY_M_S2 / 4.0
    return float(electrical_power_w(np.full(4, thrust_per_rotor_n), None, profile))


@dataclass(frozen=True)
class BreakEven:
    """The break-even rolling fraction and whether this run beat it.

    Attributes:
        roll_power_w, fly_power_w: mean power rolling and flying (from the log or given).
        drone_power_w: the reference drone's flying power, and ``drone_power_source`` where from.
        time_fraction: f* = (P_fly − P_drone)/(P_fly − P_roll): the share of time spent rolling
            above which the hybrid uses less energy than the drone over the same time.
        distance_fraction: the same from energy per metre, e = P/v, the drone flying at this
            run's flying speed: the share of distance rolled above which the hybrid uses less
            energy per metre.
        rolling_time_fraction, rolling_distance_fraction: this run's own shares.
        verdict: one sentence, or None when unknown.
    """

    roll_power_w: float | None
    fly_power_w: float | None
    drone_power_w: float
    drone_power_source: str
    time_fraction: float | None
    distance_fraction: float | None
    rolling_time_fraction: float | None
    rolling_distance_fraction: float | None
    verdict: str | None


def _fraction(fly: float | None, drone: float | None, roll: float | None) -> float | None:
    if fly is None or drone is None or roll is None or math.isclose(fly, roll):
        return None
    return (fly - drone) / (fly - roll)


def break_even(
    *,
    roll_power_w: float | None,
    fly_power_w: float | None,
    drone_power_w: float,
    drone_power_source: str,
    roll_energy_per_metre_j_m: float | None = None,
    fly_energy_per_metre_j_m: float | None = None,
    fly_speed_m_s: float | None = None,
    rolling_time_fraction: float | None = None,
    rolling_distance_fraction: float | None = None,
) -> BreakEven:
    """Compute f* by time (the paper's) and by distance, and a verdict on the run.

    Args:
        roll_power_w, fly_power_w: mean power per mode, W (None unknown).
        drone_power_w: the wheel-less drone's flying power, W.
        drone_power_source: where it came from (for the report).
        roll_energy_per_metre_j_m, fly_energy_per_metre_j_m: J/m per mode (None unknown).
        fly_speed_m_s: mean flying ground speed, m/s, for the drone's J/m.
        rolling_time_fraction, rolling_distance_fraction: this run's shares, 0..1.
    """
    f_time = _fraction(fly_power_w, drone_power_w, roll_power_w)
    drone_j_m = drone_power_w / fly_speed_m_s if fly_speed_m_s else None
    f_dist = _fraction(fly_energy_per_metre_j_m, drone_j_m, roll_energy_per_metre_j_m)
    verdict: str | None = None
    if f_time is not None:
        if f_time <= 0.0:
            verdict = "the hybrid flies on no more power than the drone: it pays off at any share"
        elif f_time >= 1.0:
            verdict = "rolling draws at least the drone's flying power: the wheels never pay off"
        elif rolling_time_fraction is None:
            verdict = f"the wheels pay off when rolling more than {f_time:.1%} of the time"
        elif rolling_time_fraction > f_time:
            verdict = (
                f"pays off: rolled {rolling_time_fraction:.1%} of the time, "
                f"above the break-even {f_time:.1%}"
            )
        else:
            verdict = (
                f"does not pay off: rolled {rolling_time_fraction:.1%} of the time, "
                f"below the break-even {f_time:.1%}"
            )
    return BreakEven(
        roll_power_w=roll_power_w,
        fly_power_w=fly_power_w,
        drone_power_w=drone_power_w,
        drone_power_source=drone_power_source,
        time_fraction=f_time,
        distance_fraction=f_dist,
        rolling_time_fraction=rolling_time_fraction,
        rolling_distance_fraction=rolling_distance_fraction,
        verdict=verdict,
    )
