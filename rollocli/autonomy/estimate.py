"""What a mission's plan predicts: its energy and time, leg by leg, as the vehicle will fly it.

``rollo plan`` prints this and ``rollo sim`` compares its run with it (issue 10, item 3). It
lives apart from the pipeline because it runs no autonomy: it plans the whole mission once on the
mission's own map and prices what the vehicle does on that plan (rolling stretches at their
planned speeds, turns on the spot, take-offs, hops as flown, landings and their hold).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rollocli.autonomy.pipeline import (
    FLIGHT_ACCEL_M_S2,
    _mission_view,
    flight_cruise_m_s,
    flying_speed_m_s,
    lateral_clearance_m,
    plan_mission,
    rolling_limits,
    rolling_speed_m_s,
)
from rollocli.config import Mission, Mobility, Profile
from rollocli.control.takeoff import TakeoffShape
from rollocli.planning import EnergyModel, HybridPath
from rollocli.planning.speed import (
    RollingSpeedPlan,
    rolling_speed_plan,
    rolling_stretches,
)
from rollocli.power.landing import landed_hold_j, landing_descent_s
from rollocli.vehicle import Mode

__all__ = ["MissionEstimate", "estimate_mission"]


@dataclass(frozen=True)
class MissionEstimate:
    """The plan's prediction for a whole mission.

    Attributes:
        legs: the planned legs, goal to goal.
        energy_j, time_s: the legs' flying and transition energy and time at the nominal
            speeds, plus the rolling stretches' at the speeds planning/speed.py chose for them,
            turns on the spot included (the legs meet at the goals, where most of the course's
            hairpins are, so the stretches are taken over the joined path).
        turn_rad: the heading change rolled on the spot.
        rolling: the rolling stretches' speed plans.
    """

    legs: list[HybridPath]
    energy_j: float
    time_s: float
    turn_rad: float
    rolling: tuple[RollingSpeedPlan, ...] = ()

    @property
    def takeoffs(self) -> int:
        """Take-offs the plan flies: the legs' mode changes, plus one when the first leg starts
        in the air (fly-only: the vehicle starts on the ground and takes off there), as the
        sim counts them (simulation/mission.py)."""
        first = self.legs[0].nodes[0][3] if self.legs and self.legs[0].nodes else Mode.ROLLING
        return sum(leg.takeoffs for leg in self.legs) + int(first is Mode.FLYING)

    def to_json(self) -> dict[str, object]:
        """The ``rollo plan --json`` document."""
        nodes = [n for leg in self.legs for n in leg.nodes]
        return {
            "length_m": sum(leg.length_m for leg in self.legs),
            "rolling_distance_m": sum(leg.rolling_distance_m for leg in self.legs),
            "flying_distance_m": sum(leg.flying_distance_m for leg in self.legs),
            "takeoffs": self.takeoffs,
            "estimated_energy_j": self.energy_j,
            "estimated_time_s": self.time_s,
            "turn_on_spot_rad": self.turn_rad,
            "rolling_stretches": [r.to_json() for r in self.rolling],
            "planning_time_s": sum(leg.planning_time_s for leg in self.legs),
            "path": [[x, y, z, mode.value] for x, y, z, mode in nodes],
        }


def estimate_mission(
    mission: Mission, profile: Profile, boxes_known: bool = True
) -> MissionEstimate:
    """Plan a mission (:func:`plan_mission`) and add up its predicted energy and time."""
    legs = plan_mission(mission, profile, boxes_known)
    energy = EnergyModel.from_profile(
        profile,
        rolling_speed_m_s=rolling_speed_m_s(mission, profile),
        flying_speed_m_s=flying_speed_m_s(mission),
    )
    limits = rolling_limits(mission, profile)
    view = _mission_view(mission, profile, boxes_known)
    nodes = [n for leg in legs for n in leg.nodes]
    stretches = rolling_stretches(nodes)
    # The first stretch starts from the mission's start heading when the mission starts rolling.
    starts_rolling = bool(nodes) and nodes[0][3] is Mode.ROLLING
    # Every stretch but the last ends in a take-off, which is asked for while still rolling
    # (AutonomyOptions.transition_distance_m short of the spot): it does not stop first.
    rolling = tuple(
        rolling_speed_plan(
            s,
            profile,
            limits,
            clearance_m=lateral_clearance_m(view, _axle_points(s, profile)).tolist(),
            end_speed_m_s=math.inf if k < len(stretches) - 1 else 0.0,
            start_heading_rad=mission.start_yaw_rad if k == 0 and starts_rolling else None,
        )
        for k, s in enumerate(stretches)
    )
    rolled = sum(leg.rolling_distance_m for leg in legs)
    other_j = sum(leg.estimated_energy_j for leg in legs) - rolled * energy.rolling_j_per_m
    other_s = sum(leg.estimated_time_s for leg in legs) - rolled / energy.rolling_speed_m_s
    turn = sum(float(r.corner_rad[r.spot_turn].sum()) + r.start_turn_rad for r in rolling)
    cruise = flight_cruise_m_s(mission, profile)
    for leg in legs:
        dj, ds = _flight_as_flown(leg.nodes, profile, energy, cruise)
        other_j += dj
        other_s += ds
    # The search prices a landing's hold at hover power; the vehicle lets its thrust down on the
    # wheels (control/hybrid.py): the estimate says what the hold really costs.
    hold_s = profile.controller.mode.landed_hold_s
    landings = sum(leg.takeoffs for leg in legs) if profile.has_wheels else 0
    if mission.mobility is not Mobility.FLY_ONLY:
        hover = energy.flying_power_w * hold_s - landed_hold_j(
            profile, energy.flying_power_w, hold_s
        )
        other_j -= landings * hover
    return MissionEstimate(
        legs,
        other_j + sum(r.energy_j for r in rolling),
        other_s + sum(r.time_s for r in rolling),
        turn,
        rolling,
    )


#: The take-off's z velocity loop lags its ramp by about 1 / k_p (velocity_z kp 4: 0.25 s).
TAKEOFF_LAG_S = 0.25


def _trapezoid_s(length_m: float, cruise_m_s: float, accel_m_s2: float) -> float:
    """Time to cover ``length_m`` from rest to rest, speeding up and braking at ``accel_m_s2``."""
    if length_m <= 0.0:
        return 0.0
    if length_m >= cruise_m_s**2 / accel_m_s2:
        return length_m / cruise_m_s + cruise_m_s / accel_m_s2
    return 2.0 * math.sqrt(length_m / accel_m_s2)


def _flight_as_flown(
    nodes: list[tuple[float, float, float, Mode]],
    profile: Profile,
    energy: EnergyModel,
    cruise_m_s: float,
) -> tuple[float, float]:
    """What the search's pricing of a leg's flights misses, as (energy J, time s) to add.

    The search prices a flight's horizontal part at :func:`flying_speed_m_s` with no speeding
    up or braking, and its descents at the touch-down rate. The vehicle flies each run of
    flying nodes from rest to rest at :func:`flight_cruise_m_s`, ramping at
    :data:`FLIGHT_ACCEL_M_S2` (``Autonomy._flying_speed``: a trapezoid over the run's
    horizontal length), and lands from the flight's level at the landing's descent rule
    (``Autonomy._landing_from_here``, :func:`rollocli.power.landing.landing_descent_s`) where the
    path's last flying nodes stand over its landing spot. Climbs and take-offs keep the search's
    price. Every second is hover power.
    """
    hover_w = energy.flying_power_w
    add_s = add_j = 0.0
    k = 0
    while k < len(nodes):
        if nodes[k][3] is not Mode.FLYING:
            k += 1
            continue
        end = k
        while end + 1 < len(nodes) and nodes[end + 1][3] is Mode.FLYING:
            end += 1
        run = nodes[k : end + 1]
        horizontal = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(run))
        add_s += _trapezoid_s(horizontal, cruise_m_s, FLIGHT_ACCEL_M_S2)
        add_s -= horizontal / energy.flying_speed_m_s
        if k > 0 and nodes[k - 1][3] is Mode.ROLLING:
            # The take-off's throttle and climb-rate ramp (control/takeoff.py) and the z loop's
            # lag behind it. The take-off ends climbing at its rate, and the climb up the nodes
            # above the spot coasts on while the flight speeds up: it overlaps the horizontal
            # trapezoid (the search prices it apart, at the primitives' 30° slope).
            add_s += TakeoffShape().ramp_s / 2.0 + TAKEOFF_LAG_S
            j = k
            while (
                j < end
                and math.hypot(run[j + 1 - k][0] - run[0][0], run[j + 1 - k][1] - run[0][1]) < 1e-6
            ):
                dz = run[j + 1 - k][2] - run[j - k][2]
                if dz > 0:
                    add_j -= energy.climb_j(dz) - hover_w * dz / energy.climb_rate_m_s
                    add_s -= dz / energy.climb_rate_m_s
                j += 1
        landing = end + 1 < len(nodes) and nodes[end + 1][3] is Mode.ROLLING
        if landing:
            spot = nodes[end + 1]
            # The flying nodes straight above the spot: the level landing descends them all.
            i = end
            while (
                i > k
                and math.hypot(run[i - k - 1][0] - spot[0], run[i - k - 1][1] - spot[1]) < 1e-6
            ):
                i -= 1
            searched = (
                sum(max(a[2] - b[2], 0.0) for a, b in itertools.pairwise(nodes[i : end + 2]))
                / energy.descent_rate_m_s
            )
            add_s += landing_descent_s(profile, nodes[i][2] - spot[2]) - searched
        k = end + 1
    return add_j + hover_w * add_s, add_s


def _axle_points(stretch: NDArray[np.float64], profile: Profile) -> NDArray[np.float64]:
    """(K, 3) axle-height points over a stretch's (K, 2) floor positions."""
    z = np.full((len(stretch), 1), profile.wheels.radius_m)
    return np.hstack([stretch, z])
