"""The hybrid controller: mode manager + flying cascade + rolling law, one call per 50 Hz step."""

from __future__ import annotations

import dataclasses
import math
from typing import Literal

import numpy as np

from rollocli.config import Profile
from rollocli.control.flying import FlyingController, FlyingSetpoint, FlyingTerms
from rollocli.control.modes import ModeManager
from rollocli.control.rolling import RollingController, RollingTerms
from rollocli.control.setpoint import MotionSetpoint
from rollocli.control.takeoff import TakeoffRamp
from rollocli.geometry import yaw_from_quat_xyzw
from rollocli.power.landing import TOUCHDOWN_RAMP_S
from rollocli.vehicle import AttitudeTarget, Mode, StateEstimate

__all__ = ["HybridController"]


class HybridController:
    """Track a :class:`MotionSetpoint` in either mobility mode, down to the autopilot boundary.

    The paper's hybrid controller: the set-point carries ``^w p^d, ^w v^ff, ^w a^ff, ^w ψ^d`` and
    the mobility mode ``s``; the :class:`ModeManager` decides the mode, and the step runs

    * ROLLING: :class:`RollingController` (θ^d, ψ^d, |F|; ``profile=ROLLING``);
    * TAKING_OFF, LANDING: :class:`FlyingController` on the mode manager's ramp/descent;
    * FLYING: :class:`FlyingController` on the set-point (ψ^d None → hold the heading it had).

    Both controllers' integrators are reset on every mode change. Localization-free
    (``state.valid`` False or ``setpoint.velocity_only``): position terms are dropped; rolling
    tracks ``^r v_x^ff``, the set-point velocity projected on the heading; flying holds the
    set-point velocity.

    It must be called at ``profile.rates.controller_hz`` (50 Hz), in simulation and on hardware.

    Args:
        profile: the vehicle profile; every gain comes from it.
        initial_mode: see :class:`ModeManager`.
        reverse_when_behind: rolling drives backwards to a goal behind (off: the paper's law).
        rolling_thrust_mode: ``fixed`` or ``adaptive``; None takes the profile's.
    """

    def __init__(
        self,
        profile: Profile,
        initial_mode: Mode | None = None,
        *,
        reverse_when_behind: bool = False,
        rolling_thrust_mode: Literal["fixed", "adaptive"] | None = None,
    ) -> None:
        self._profile = profile
        self._modes = ModeManager(profile, initial_mode)
        self._flying = FlyingController(profile)
        self._rolling = RollingController(
            profile, reverse_when_behind=reverse_when_behind, thrust_mode=rolling_thrust_mode
        )
        self._takeoff = TakeoffRamp(profile)
        self._yaw_hold_rad: float | None = None
        self._last_terms: RollingTerms | FlyingTerms | None = None

    @property
    def mode(self) -> Mode:
        """The current mobility mode."""
        return self._modes.mode

    @property
    def last_terms(self) -> RollingTerms | FlyingTerms | None:
        """The intermediate values of the last step (rolling or flying), None before the first."""
        return self._last_terms

    @property
    def modes(self) -> ModeManager:
        """The mode manager."""
        return self._modes

    @property
    def flying(self) -> FlyingController:
        """The flying cascade."""
        return self._flying

    @property
    def rolling(self) -> RollingController:
        """The rolling law."""
        return self._rolling

    @property
    def takeoff(self) -> TakeoffRamp:
        """The take-off ramp (the autonomy hands it the room above: ``limit_room``)."""
        return self._takeoff

    def request_takeoff(self) -> None:
        """Ask to fly (executed on the next update)."""
        self._modes.request_takeoff()

    def request_landing(self) -> None:
        """Ask to land (executed on the next update)."""
        self._modes.request_landing()

    def update(
        self,
        t_s: float,
        setpoint: MotionSetpoint,
        state: StateEstimate,
        clearance_down_m: float | None,
    ) -> AttitudeTarget:
        """Run one controller step.

        Args:
            t_s: time of this step, seconds.
            setpoint: the planner's motion set-point (its mode is a transition request).
            state: the navigation estimate.
            clearance_down_m: down height-sensor clearance, metres, or None (no return).

        Returns:
            The attitude target for the autopilot below the boundary.
        """
        if self._modes.update(t_s, setpoint, state, clearance_down_m):
            self._flying.reset()
            self._rolling.reset()
            self._yaw_hold_rad = None

        mode = self._modes.mode
        if mode is Mode.ROLLING:
            target = self._rolling.update(t_s, setpoint, state)
            self._last_terms = self._rolling.last_terms
            return target

        flying_sp = self._modes.transition_setpoint(t_s, state, clearance_down_m)
        if flying_sp is None:
            flying_sp = self._flying_setpoint(setpoint, state)
        taking_off = mode is Mode.TAKING_OFF  # the ramp shapes it (control/takeoff.py)
        if taking_off:
            flying_sp = self._takeoff.setpoint(t_s, flying_sp, clearance_down_m)
        else:
            self._takeoff.reset()
        target = self._flying.update(t_s, flying_sp, state)
        self._last_terms = self._flying.last_terms
        if taking_off:
            return self._takeoff.limit(target)
        return self._touchdown(t_s, mode, target)

    def _touchdown(self, t_s: float, mode: Mode, target: AttitudeTarget) -> AttitudeTarget:
        """Lower the thrust once a landing is on its wheels (PX4's land detector does the same).

        The paper declares a landing after the clearance has stayed at the wheel radius for
        ``landed_hold_s``; the flying cascade meanwhile keeps asking to sink at the descent rate
        and holds most of the hover thrust while its z integrator winds down: about 0.8 kW for a
        second per hop. On the wheels the weight needs no thrust, so from the touch-down the
        throttle falls linearly within :data:`TOUCHDOWN_RAMP_S` to the rolling thrust's floor.
        A bounce ends the touch-down (the mode manager restarts its timer) and the cascade's
        own throttle is back at once.
        """
        since = self._modes.low_clearance_since_s
        if mode is not Mode.LANDING or since is None or not self._profile.has_wheels:
            return target
        floor = self._profile.controller.rolling.thrust.floor_n
        floor_throttle = floor / self._profile.rotors.max_thrust_total_n
        share = max(1.0 - (t_s - since) / TOUCHDOWN_RAMP_S, 0.0)
        cap = floor_throttle + (target.throttle - floor_throttle) * share
        if target.throttle <= cap:
            return target
        return dataclasses.replace(target, throttle=cap)

    def _flying_setpoint(self, setpoint: MotionSetpoint, state: StateEstimate) -> FlyingSetpoint:
        if setpoint.yaw_rad is not None:
            self._yaw_hold_rad = setpoint.yaw_rad
        elif self._yaw_hold_rad is None:
            self._yaw_hold_rad = yaw_from_quat_xyzw(state.q_wb_xyzw)
        use_position = state.valid and not setpoint.velocity_only
        p = np.array(setpoint.p_world_m) if use_position else np.full(3, math.nan)
        return FlyingSetpoint(
            p_world_m=p,
            v_world_m_s=np.array(setpoint.v_world_m_s),
            a_world_m_s2=np.array(setpoint.a_world_m_s2),
            yaw_rad=self._yaw_hold_rad,
            yaw_rate_rad_s=setpoint.yaw_rate_rad_s,
        )
