"""The hybrid mode manager: the one owner of the mobility mode (section "Transition between
Rolling and Flying").

States are :class:`rollocli.vehicle.Mode`::

    ROLLING ──take-off wanted──▶ TAKING_OFF ──clearance > takeoff_clearance_m──▶ FLYING
       ▲                           │  ▲                                          │
       │                 ground wanted  air wanted                          ground wanted
       │                           ▼  │                                          ▼
       └──|clearance − R| < tol for landed_hold_s── LANDING ◀────────────────────┘

Transitions are *requested* (``request_takeoff()``, ``request_landing()``, or a change of the
set-point's mode) and *executed* here. Take-off raises the z set-point from the current z at
``takeoff_climb_rate_m_s`` until the down clearance passes ``takeoff_clearance_m`` (paper:
"triggered by increasing the set-point along the z-axis ... finished when the ground clearance is
above a certain threshold"). Landing commands ``−landing_descent_rate_m_s`` along world z and is
declared when the clearance stays within ``landed_clearance_tolerance_m`` of the wheel radius for
``landed_hold_s`` (paper: "lower than a certain threshold for 1 second"); a bounce restarts the
timer.

A vehicle without wheels (``profile.has_wheels`` false) never enters ROLLING: it stays in
LANDING once down (the flying cascade keeps asking for descent, which presses it onto the ground)
until a take-off is requested. It starts in LANDING unless told otherwise.
"""

from __future__ import annotations

import math

import numpy as np

from rollocli.config import Profile
from rollocli.control.flying import FlyingSetpoint
from rollocli.control.setpoint import MotionSetpoint
from rollocli.errors import UsageError
from rollocli.geometry import yaw_from_quat_xyzw
from rollocli.power.landing import landing_descent_rate_m_s
from rollocli.vehicle import Mode, StateEstimate

__all__ = ["ModeManager"]

_NAN3 = np.full(3, math.nan)


class ModeManager:
    """Own the mobility mode and run take-off and landing.

    Args:
        profile: the vehicle profile (``controller.mode``, ``wheels.radius_m``, ``has_wheels``).
        initial_mode: where to start; None means ROLLING with wheels, LANDING without.

    Raises:
        UsageError: ROLLING asked for on a vehicle without wheels.
    """

    def __init__(self, profile: Profile, initial_mode: Mode | None = None) -> None:
        self._profile = profile
        self._cfg = profile.controller.mode
        if initial_mode is None:
            initial_mode = Mode.ROLLING if profile.has_wheels else Mode.LANDING
        if initial_mode is Mode.ROLLING and not profile.has_wheels:
            msg = f"profile {profile.name!r} has no wheels and cannot start rolling"
            raise UsageError(msg)
        self._mode = initial_mode
        self._want_air = initial_mode in (Mode.TAKING_OFF, Mode.FLYING)
        self._last_setpoint_air = self._want_air
        self._t_enter_s: float | None = None
        self._p_enter_m: np.ndarray | None = None
        self._yaw_enter_rad: float | None = None
        self._low_since_s: float | None = None

    @property
    def mode(self) -> Mode:
        """The current mobility mode."""
        return self._mode

    @property
    def low_clearance_since_s(self) -> float | None:
        """While landing: when the clearance came within tolerance of the wheel radius."""
        return self._low_since_s

    def request_takeoff(self) -> None:
        """Ask to fly; executed on the next :meth:`update`."""
        self._want_air = True

    def request_landing(self) -> None:
        """Ask to land (and roll, with wheels); executed on the next :meth:`update`."""
        self._want_air = False

    def update(
        self,
        t_s: float,
        setpoint: MotionSetpoint | None,
        state: StateEstimate,
        clearance_down_m: float | None,
    ) -> bool:
        """Take requests, run the transition checks and return whether the mode changed.

        At most one transition happens per call. A set-point's mode counts as a request only
        when it changes, so an explicit request is not undone by the next unchanged set-point.

        Args:
            t_s: time, seconds.
            setpoint: the planner's set-point (its ``mode`` is a request), or None.
            state: the estimate (z where a take-off starts, heading held while transitioning).
            clearance_down_m: the down height sensor's clearance, or None (no return).

        Returns:
            True when the mode changed in this call.
        """
        if setpoint is not None:
            air = not setpoint.wants_ground
            if air != self._last_setpoint_air:
                self._want_air = air
                self._last_setpoint_air = air

        mode = self._mode
        if mode in (Mode.ROLLING, Mode.LANDING) and self._want_air:
            self._enter(Mode.TAKING_OFF, t_s, state)
        elif mode in (Mode.TAKING_OFF, Mode.FLYING) and not self._want_air:
            self._enter(Mode.LANDING, t_s, state)
        elif mode is Mode.TAKING_OFF:
            self._check_takeoff(t_s, state, clearance_down_m)
        elif mode is Mode.LANDING:
            self._check_landed(t_s, clearance_down_m)
        return self._mode is not mode

    def _enter(self, mode: Mode, t_s: float, state: StateEstimate) -> None:
        self._mode = mode
        self._t_enter_s = t_s
        self._p_enter_m = np.array(state.p_world_m, dtype=float) if state.valid else None
        self._yaw_enter_rad = yaw_from_quat_xyzw(state.q_wb_xyzw)
        self._low_since_s = None

    def _check_takeoff(self, t_s: float, state: StateEstimate, clearance: float | None) -> None:
        threshold = self._cfg.takeoff_clearance_m
        if clearance is not None:
            done = clearance > threshold
        else:
            # No return (beyond the sensor's range, or none yet): fall back on the climb so far.
            done = (
                state.valid
                and self._p_enter_m is not None
                and float(state.p_world_m[2]) - float(self._p_enter_m[2]) >= threshold
            )
        if done:
            self._mode = Mode.FLYING
            self._t_enter_s = t_s

    def _check_landed(self, t_s: float, clearance: float | None) -> None:
        low = (
            clearance is not None
            and abs(clearance - self._profile.wheels.radius_m)
            < self._cfg.landed_clearance_tolerance_m
        )
        if not low:
            self._low_since_s = None
            return
        if self._low_since_s is None:
            self._low_since_s = t_s
        # The tolerance absorbs sums of 1/50 s that fall a hair short of the hold time.
        if self._profile.has_wheels and t_s - self._low_since_s >= self._cfg.landed_hold_s - 1e-9:
            self._mode = Mode.ROLLING
            self._t_enter_s = t_s
            self._low_since_s = None

    def transition_setpoint(
        self, t_s: float, state: StateEstimate, clearance_down_m: float | None = None
    ) -> FlyingSetpoint | None:
        """The flying set-point of a take-off or a landing; None in ROLLING and FLYING.

        Take-off: hold x, y and the heading where it began, z ramps up from the starting z at
        ``takeoff_climb_rate_m_s`` with that rate as feed-forward. Landing: hold x, y and the
        heading, z velocity down at :func:`rollocli.power.landing.landing_descent_rate_m_s` of
        the wheels' height (``clearance_down_m`` − wheel radius): fast high up, the profile's
        ``landing_descent_rate_m_s`` at the touch-down, and that rate when the clearance is
        unknown (no z position). Without a valid estimate the position terms are dropped
        (velocity hold, still climbing or sinking).
        """
        if self._mode not in (Mode.TAKING_OFF, Mode.LANDING):
            return None
        if self._p_enter_m is None and state.valid:
            # Localization came back: start the hold (and the ramp) from here.
            self._p_enter_m = np.array(state.p_world_m, dtype=float)
            self._t_enter_s = t_s
        yaw = self._yaw_enter_rad
        if yaw is None:
            yaw = yaw_from_quat_xyzw(state.q_wb_xyzw)
        p = _NAN3.copy()
        v = np.zeros(3)
        t0 = t_s if self._t_enter_s is None else self._t_enter_s
        if self._mode is Mode.TAKING_OFF:
            rate = self._cfg.takeoff_climb_rate_m_s
            v[2] = rate
            if state.valid and self._p_enter_m is not None:
                p = self._p_enter_m.copy()
                p[2] += rate * max(t_s - t0, 0.0)
        else:
            height = None
            if clearance_down_m is not None:
                height = clearance_down_m - self._profile.wheels.radius_m
            v[2] = -landing_descent_rate_m_s(self._profile, height)
            if state.valid and self._p_enter_m is not None:
                p[:2] = self._p_enter_m[:2]
        return FlyingSetpoint(p, v, np.zeros(3), yaw, None)
