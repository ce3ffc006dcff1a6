"""The take-off ramp: lift off from the hover throttle, and arrive at the take-off height slowly.

Why: the take-off used to hand the flying cascade a z reference running up at
``takeoff_climb_rate_m_s`` from the first step. On the ground the velocity error is the whole climb
rate, so the first set-point asked for ``m (g + k_v · 1 m/s)`` — 0.93 throttle where 0.66 hovers in
``rollo sim``, ≈ 1.0 for a second on PX4 SIH, whose hover throttle differs from the profile's
(issue 15, item 12: 2.55 m reached for a 0.55 m hop). And the climb reached the end of the
take-off at the full climb rate, which the cascade then had to brake: 0.14 m above the flight
height in ``rollo sim``.

What it does instead, in the manner of PX4's ``TakeoffHandling`` (``mc_pos_control/Takeoff``,
which ramps the upward velocity limit from the value that gives zero thrust over MPC_TKO_RAMP_T):

* a throttle ceiling that starts at the hover throttle — the autopilot's own, MPC_THR_HOVER or
  MOT_THST_HOVER, when ``rollo fly`` read it; the profile's otherwise — and rises linearly over
  :attr:`TakeoffShape.ramp_s` to ``hover · (1 + max_accel / g)``: the vehicle lifts as soon as
  the thrust passes its weight, never with more than ``max_accel`` to spare;
* a vertical velocity set-point instead of a running z reference: the climb rate, scaled by the
  same ramp, so that the velocity error on the ground is not the whole climb rate. The climb is
  not braked towards the take-off height: braking it was tried and made the local planner, which
  needs the take-off's upward speed to climb to a window, time out (issue 15's note).

A take-off that starts in the air (a landing turned back) is not capped: the ceiling would drop it.

**Under a ceiling** the climb is braked by the room that is measured, not towards a fixed height:
the autonomy hands the ramp the down clearance its centre must stay under at the take-off spot
(:meth:`TakeoffRamp.limit_room`, from the map: the lowest obstacle above the vehicle's disc less
its half height), and the climb rate is capped at :func:`stopping_speed_m_s` of the room left, the
speed from which the flying cascade, lagging :attr:`TakeoffShape.lag_s` behind its set-point, stops
in that room at :attr:`TakeoffShape.brake_m_s2`. Under an open sky nothing changes (the window
climbs that a fixed braking height starved keep the full rate); under a 1.2 m ceiling the take-off
no longer arrives at its end height at 1 m/s with 0.45 m left (issue 10, failure J). The pipeline
caps its own climb set-points in flight with the same function.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from rollocli.config import GRAVITY_M_S2, Profile
from rollocli.control.flying import FlyingSetpoint
from rollocli.errors import ConfigError
from rollocli.vehicle import AttitudeTarget

__all__ = ["TakeoffRamp", "TakeoffShape", "profile_with_hover", "stopping_speed_m_s"]


@dataclass(frozen=True)
class TakeoffShape:
    """How a take-off rises (module constants, not profile gains: they shape, they do not tune).

    Attributes:
        ramp_s: the throttle ceiling rises from hover to its top over this time.
        max_accel_m_s2: the ceiling's top, as the upward acceleration it allows above hover.
        brake_m_s2: under a ceiling, the climb slows so as to stop in the room left braking at
            this rate (the cascade's z velocity loop, kp 4 /s, tracks 1 m/s² with 0.25 m/s of
            error; it brakes at about 2 m/s² when asked for more).
        lag_s: how long the vehicle goes on climbing at its speed before the braking bites
            (the z velocity loop's time constant, 1 / kp = 0.25 s, and the rotors' lag).
    """

    ramp_s: float = 0.5
    max_accel_m_s2: float = 2.5
    brake_m_s2: float = 1.0
    lag_s: float = 0.3


def stopping_speed_m_s(room_m: float, brake_m_s2: float, lag_s: float) -> float:
    """The highest speed from which a vehicle stops within ``room_m`` (m/s; 0 with no room).

    It goes on at its speed v for ``lag_s``, then brakes at ``brake_m_s2``:
    ``v τ + v² / (2 a) = d``, so ``v = -a τ + √((a τ)² + 2 a d)``. With τ = 0 this is the
    familiar ``√(2 a d)``.
    """
    if not room_m > 0.0 or brake_m_s2 <= 0.0:
        return 0.0
    a_tau = brake_m_s2 * max(lag_s, 0.0)
    return -a_tau + math.sqrt(a_tau * a_tau + 2.0 * brake_m_s2 * room_m)


class TakeoffRamp:
    """Shape one take-off at a time (see the module).

    Args:
        profile: the vehicle (take-off clearance and climb rate, wheel radius, hover throttle).
        hover_throttle: the throttle that hovers this vehicle (the autopilot's measured value);
            None takes the profile's.
        shape: the ramp's constants.
    """

    def __init__(
        self,
        profile: Profile,
        hover_throttle: float | None = None,
        shape: TakeoffShape | None = None,
    ) -> None:
        self.shape = shape or TakeoffShape()
        self.hover_throttle = profile.hover_throttle if hover_throttle is None else hover_throttle
        self._cfg = profile.controller.mode
        self._ground_clearance_m = (
            profile.wheels.radius_m + 2 * self._cfg.landed_clearance_tolerance_m
        )
        self._t0_s: float | None = None
        self._from_ground = True
        self._top_clearance_m: float | None = None

    @property
    def active(self) -> bool:
        """Whether a take-off is being shaped."""
        return self._t0_s is not None

    def reset(self) -> None:
        """The take-off is over (or never began): the next one starts a new ramp.

        The room above is forgotten too: it was measured at this take-off's spot, and a stale
        room elsewhere would stall a take-off under an open sky.
        """
        self._t0_s = None
        self._top_clearance_m = None

    def limit_room(self, top_clearance_m: float | None) -> None:
        """Keep the climb under a ceiling: the down clearance the centre must stay under, m.

        ``top_clearance_m`` is the height above the take-off's surface that the vehicle's centre
        may reach (the lowest obstacle over its disc less its half height); None: nothing above
        is known. The autonomy sets it from its map while rolling towards a take-off and during
        it; it holds until :meth:`reset`.
        """
        self._top_clearance_m = top_clearance_m

    @property
    def top_clearance_m(self) -> float | None:
        """The room set by :meth:`limit_room` (None: not capped)."""
        return self._top_clearance_m

    def _start(self, t_s: float, clearance_m: float | None) -> None:
        self._t0_s = t_s
        self._from_ground = clearance_m is None or clearance_m <= self._ground_clearance_m

    def setpoint(
        self,
        t_s: float,
        sp: FlyingSetpoint,
        clearance_down_m: float | None,
    ) -> FlyingSetpoint:
        """The take-off's set-point: ``sp``'s x, y and heading, z by velocity (see the module).

        ``clearance_down_m`` is the down sensor's clearance (None: no return); under a room set
        by :meth:`limit_room` it measures the room left.
        """
        if self._t0_s is None:
            self._start(t_s, clearance_down_m)
        speed = self._cfg.takeoff_climb_rate_m_s * self._rise(t_s)
        top = self._top_clearance_m
        if top is not None and clearance_down_m is not None:
            shape = self.shape
            speed = min(
                speed, stopping_speed_m_s(top - clearance_down_m, shape.brake_m_s2, shape.lag_s)
            )
        p = np.array(sp.p_world_m, dtype=float)
        p[2] = math.nan
        v = np.array(sp.v_world_m_s, dtype=float)
        v[2] = speed
        return dataclasses.replace(sp, p_world_m=p, v_world_m_s=v)

    def _rise(self, t_s: float) -> float:
        """How far up the ramp (0 at the start of a take-off from the ground, then 1)."""
        if self._t0_s is None or not self._from_ground or self.shape.ramp_s <= 0:
            return 1.0
        return min(max(t_s - self._t0_s, 0.0) / self.shape.ramp_s, 1.0)

    def ceiling(self, t_s: float) -> float:
        """The throttle allowed ``t_s`` into the take-off (1.0 when not capped)."""
        if self._t0_s is None or not self._from_ground:
            return 1.0
        top = self._rise(t_s) * self.shape.max_accel_m_s2 / GRAVITY_M_S2
        return min(1.0, self.hover_throttle * (1.0 + top))

    def limit(self, target: AttitudeTarget) -> AttitudeTarget:
        """The cascade's target with its throttle under the ceiling (attitude unchanged)."""
        top = self.ceiling(target.t_s)
        if target.throttle <= top:
            return target
        return dataclasses.replace(target, throttle=top)


def profile_with_hover(profile: Profile, hover_throttle: float) -> Profile:
    """The profile as the autopilot measured the vehicle: full thrust is weight / hover throttle.

    rollo's throttle is thrust over the profile's full thrust, so a profile whose hover throttle is
    not the vehicle's asks the wrong thrust everywhere — at the take-off most visibly (issue 15,
    item 12). The autopilot's hover throttle (PX4 MPC_THR_HOVER, ArduPilot MOT_THST_HOVER, which
    it learns) is the vehicle's; scaling the profile's full thrust to it makes every throttle
    rollo sends the autopilot's own normalisation, as PX4's position controller does with it.

    Raises:
        ConfigError: ``hover_throttle`` is not in (0, 1).
    """
    where, field = f"profile {profile.name!r}", "hover throttle (the autopilot's)"
    if not 0.0 < hover_throttle < 1.0:
        raise ConfigError(where, field, f"expected a value in (0, 1), got {hover_throttle:g}")
    full_n = profile.weight_n / hover_throttle
    rotors = dataclasses.replace(profile.rotors, max_thrust_total_n=full_n)
    return dataclasses.replace(profile, rotors=rotors)
