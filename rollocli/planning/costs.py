"""The vehicle as the planners see it: its envelope and the energy of each way of moving.

The collision envelope (a flat cylinder) is :class:`rollocli.config.envelope.VehicleEnvelope`,
re-exported here: the mission checks use the same one.

Energy per metre of a mode is its electrical power over its nominal speed, ``P_mode / v_mode``
(J/m). Power comes from :mod:`rollocli.power` (momentum theory): rolling holds the rolling
controller's collective thrust (fixed, or adaptive's steady thrust, see
:func:`rollocli.planning.speed.rolling_power_w`) in ground effect at the hub height; flying
hovers out of ground effect. With the paper's fixed thrust and 0.3 m/s in both modes that is
≈ 640 J/m rolling and ≈ 3 240 J/m flying (the paper measured 194.5 W and 971.9 W); adaptive
thrust at 0.6 m/s rolls at ≈ 113 J/m. A take-off costs hover power over
the climb, a landing hover power over the descent plus the landed hold (paper: 1 s below the
threshold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rollocli.config.envelope import VehicleEnvelope
from rollocli.config.profile import Profile
from rollocli.planning.speed import rolling_power_w
from rollocli.power.rotor import electrical_power_w

__all__ = ["EnergyModel", "VehicleEnvelope"]


#: The steepest slanting flying primitive of the local planner
#: (``LocalPlannerOptions.elevations_deg``; it also climbs straight up, see ``climb_j``).
FLIGHT_CLIMB_ELEVATION_DEG = 30.0


@dataclass(frozen=True)
class EnergyModel:
    """Power, speed and energy of rolling, flying and the transitions between them.

    Attributes:
        rolling_power_w, flying_power_w: electrical power of each mode.
        rolling_speed_m_s, flying_speed_m_s: nominal speeds the planners use.
        climb_rate_m_s, descent_rate_m_s: take-off climb and landing descent rates.
        landed_hold_s: time the landing detector waits on the ground.
        landed_hold_j: energy of that hold, or None for hover power throughout (the search's
            costs: its hop decisions were set with them; the mission estimate prices the hold
            with the thrust let down, :func:`rollocli.power.landing.landed_hold_j`).
        turn_rate_rad_s: mean yaw rate of a turn on the spot while rolling, measured: the
            10.2 rad a test-course lap turns on the spot take about 15 s (a lap is 75 s for 18 m
            at 0.3 m/s; ``bench/seeds.py``). Rolling yaw is slow, as the paper remarks.
        rolling_start_stop_s: time a rolling stretch loses starting from rest and stopping
            again (before a take-off, after a landing, at the start and the goal): about the
            rise time of the rolling velocity loop (1.0 s for a 0.3 m/s step,
            ``rollo tune step-response``) at each end.
    """

    rolling_power_w: float
    flying_power_w: float
    rolling_speed_m_s: float = 0.3
    flying_speed_m_s: float = 0.3
    climb_rate_m_s: float = 0.5
    descent_rate_m_s: float = 0.3
    landed_hold_s: float = 1.0
    turn_rate_rad_s: float = 0.68
    rolling_start_stop_s: float = 2.0
    landed_hold_j: float | None = None

    @classmethod
    def from_profile(
        cls,
        profile: Profile,
        rolling_speed_m_s: float = 0.3,
        flying_speed_m_s: float = 0.3,
    ) -> EnergyModel:
        """Compute mode powers from the profile (speeds default to the paper's 0.3 m/s)."""
        # The rolling controller's thrust mode (planning/speed.py: fixed, or adaptive's steady
        # thrust) at the rolling speed.
        rolling = rolling_power_w(profile, rolling_speed_m_s)
        flying = electrical_power_w(np.full(4, profile.weight_n / 4.0), None, profile)
        mode = profile.controller.mode
        return cls(
            rolling_power_w=rolling,
            flying_power_w=flying,
            rolling_speed_m_s=rolling_speed_m_s,
            flying_speed_m_s=flying_speed_m_s,
            climb_rate_m_s=mode.takeoff_climb_rate_m_s,
            descent_rate_m_s=mode.landing_descent_rate_m_s,
            landed_hold_s=mode.landed_hold_s,
        )

    @property
    def rolling_j_per_m(self) -> float:
        """Energy per metre rolled, P_roll / v_roll."""
        return self.rolling_power_w / self.rolling_speed_m_s

    @property
    def flying_j_per_m(self) -> float:
        """Energy per metre flown, P_fly / v_fly."""
        return self.flying_power_w / self.flying_speed_m_s

    def turn_j(self, angle_rad: float) -> float:
        """Energy of turning on the spot by ``angle_rad`` while rolling."""
        return self.rolling_power_w * self.turn_s(angle_rad)

    def start_stop_j(self, stretches: int) -> float:
        """Energy lost by ``stretches`` rolling stretches starting and stopping."""
        return self.rolling_power_w * self.rolling_start_stop_s * stretches

    def turn_s(self, angle_rad: float) -> float:
        """Duration of that turn."""
        return abs(angle_rad) / self.turn_rate_rad_s

    def climb_j(self, dz_m: float) -> float:
        """The search's price of climbing ``dz_m`` in flight (hover power over a climb time).

        At :data:`FLIGHT_CLIMB_ELEVATION_DEG` up at the search's flying speed, or the take-off's
        rate if less: 0.3 m/s for a hybrid run's hops, 0.15 m/s flying only. Since the flying
        primitives climb in place (``LocalPlannerOptions.climb_in_place``) the vehicle climbs at
        up to the cascade's ``max_velocity_z_m_s`` (1 m/s), so this over-prices a climb about
        3 times. It stays the search's price because the hop decisions (issue 10: no take-off
        with the obstacles out) were set with it; what a run spends on a climb is the mission
        estimate's business (:func:`rollocli.autonomy.estimate.estimate_mission` flies it).
        """
        rate = min(
            self.climb_rate_m_s,
            self.flying_speed_m_s * math.sin(math.radians(FLIGHT_CLIMB_ELEVATION_DEG)),
        )
        return self.flying_power_w * dz_m / max(rate, 1e-6)

    def descent_j(self, dz_m: float) -> float:
        """Energy of descending ``dz_m`` in flight (hover power over the descent time)."""
        return self.flying_power_w * dz_m / self.descent_rate_m_s

    def takeoff_j(self, climb_m: float) -> float:
        """Energy of a take-off that climbs ``climb_m`` (hover power over the climb time)."""
        return self.flying_power_w * climb_m / self.climb_rate_m_s

    def takeoff_s(self, climb_m: float) -> float:
        """Duration of that take-off."""
        return climb_m / self.climb_rate_m_s

    def landing_j(self, descent_m: float) -> float:
        """Energy of a landing from ``descent_m`` above the surface, hold included.

        The descent at hover power; the hold on the wheels with the thrust let down
        (:func:`rollocli.power.landing.landed_hold_j`, when the model has a profile).
        """
        descent_s = descent_m / self.descent_rate_m_s
        hold_j = self.flying_power_w * self.landed_hold_s
        if self.landed_hold_j is not None:
            hold_j = self.landed_hold_j
        return self.flying_power_w * descent_s + hold_j

    def landing_s(self, descent_m: float) -> float:
        """Duration of that landing, hold included."""
        return descent_m / self.descent_rate_m_s + self.landed_hold_s
