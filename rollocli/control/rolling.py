"""The paper's rolling controller above the autopilot boundary (section "Rolling Controller").

Above the boundary it computes the desired pitch θ^d, the desired heading ψ^d and the collective
thrust |F|; below it the autopilot runs the paper's pitch PID on θ, the yaw PD on S¹ (``^r M_z``
rotated into ``^b M_x, ^b M_z`` by the pitch) and holds roll level. Positive pitch tips the nose
down, so the thrust tilts forward (+x body) and pushes the vehicle forward.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from rollocli.config import GRAVITY_M_S2, Profile
from rollocli.control.setpoint import MotionSetpoint
from rollocli.geometry import (
    RollingFrame,
    d_s1,
    euler_from_quat_xyzw,
    quat_from_euler_xyzw,
    rotation_matrix_xyzw,
    wrap_pi,
)
from rollocli.power.turns import YAW_SHARE, best_spot_turn
from rollocli.vehicle import AttitudeTarget, ControlProfile, StateEstimate

__all__ = [
    "ARC_SMALL_ERROR_RAD",
    "ARC_YAW_ACCEL_RAD_S2",
    "RollingController",
    "RollingTerms",
    "pitch_from_acceleration",
]

Vec = NDArray[np.float64]

#: Yaw acceleration an arc may ask of the thrust, rad/s² (entering a 0.4 m arc at 0.4 m/s takes
#: 1 rad/s of yaw rate within a second).
ARC_YAW_ACCEL_RAD_S2 = 0.4
#: Heading errors up to this are steering corrections, whose yaw thrust is capped by
#: ARC_YAW_ACCEL_RAD_S2 (the test course's straights: median 9°, 90 % below 17°); larger ones
#: are a corner the heading must follow now, and get all the yaw PD asks (up to fixed_n).
ARC_SMALL_ERROR_RAD = math.radians(15.0)
#: The force rule holds thrust for at most this acceleration (m/s²). The velocity PI asks for
#: more in steps (a slowing at a corner, the heading turning off the carrot); the pitch then
#: saturates and the speed follows at this rate plus the rolling resistance's 0.1 m/s², which is
#: what the speed planner's ramps assume (0.4 m/s²), instead of the full rolling thrust for it.
FORCE_ACCEL_CAP_M_S2 = 0.5
#: The yaw rate an arc's heading profile asks for at most, rad/s.
ARC_RATE_MAX_RAD_S = 0.8
#: A turn on the spot is over (the thrust falls back to the arc rule) within this error.
_SPOT_DONE_RAD = math.radians(3.0)

# Below this feed-forward speed (m/s) its direction is noise and does not set a heading.
_FF_HEADING_MIN_M_S = 0.05


@dataclass(frozen=True)
class RollingTerms:
    """Intermediate values of one rolling step, in the paper's symbols.

    Attributes:
        e_rolling_m: ``^r e_g`` (2,), position error in the rolling frame (zeros without
            position).
        v_desired_m_s: ``^r v_x^d``, the position loop's output (clamped).
        v_feedforward_m_s: ``^r v_x^ff``, the set-point velocity projected on the heading.
        v_estimate_m_s: ``^r v̂_x``, the estimated velocity projected on the heading.
        a_x_m_s2: ``^r a_x``, the velocity PI's output.
        pitch_desired_rad: ``^b θ^d``.
        yaw_desired_rad: ``^w ψ^d``.
        thrust_n: collective thrust |F|.
        pitch_saturated: True when ``a_x m / |F|`` asked for more than the pitch limit.
    """

    e_rolling_m: Vec
    v_desired_m_s: float
    v_feedforward_m_s: float
    v_estimate_m_s: float
    a_x_m_s2: float
    pitch_desired_rad: float
    yaw_desired_rad: float
    thrust_n: float
    pitch_saturated: bool = False


def pitch_from_acceleration(
    a_x_m_s2: float, mass_kg: float, thrust_n: float, pitch_limit_rad: float
) -> tuple[float, bool]:
    """Return the paper's acceleration mixer ``θ^d = asin(a_x m / |F|)``, saturated.

    The asin argument is clipped to [-1, 1] (no NaN for any a_x) and θ^d to ±``pitch_limit_rad``.

    Returns:
        (θ^d in radians, True when the limit or the clip acted).
    """
    ratio = a_x_m_s2 * mass_kg / thrust_n if thrust_n > 0.0 else math.copysign(math.inf, a_x_m_s2)
    saturated = abs(ratio) > math.sin(pitch_limit_rad)
    pitch = math.asin(min(1.0, max(-1.0, ratio)))
    return min(max(pitch, -pitch_limit_rad), pitch_limit_rad), saturated


class RollingController:
    """The paper's rolling law: position P, heading on S¹, velocity PI, acceleration mixer.

    Laws (gains from ``profile.controller.rolling``; m is ``profile.mass.total_kg``):

    * position: ``^w e_g = ^w p_g^d − ^w p̂_g``, ``^r e_g = R(ψ)ᵀ ^w e_g`` (the paper writes
      R(ψ); the rotation meant is world → rolling), ``^r v_x^d = pos_k_p · ^r e_x`` clamped to
      ±``max_velocity_m_s``. Inside ``position_dead_band_m`` (|^w e_g| below it) ``v_x^d = 0``.
    * heading: ``ψ^d = atan2(^w e_y, ^w e_x)``; an explicit set-point yaw wins (yaw steps);
      inside the dead band, or without position, ψ^d holds the explicit or the current yaw.
      Refinement (not in the paper): in the dead band or without position, a set-point
      velocity above 0.05 m/s sets ψ^d to its direction so a path can be followed with the
      error near zero. Optional refinement (``reverse_when_behind``): when the goal is behind
      (``|d_S1(ψ^d, ψ)| > 90°``) ψ^d turns by π and the vehicle drives backwards instead of
      turning round (``v_x^d`` is then negative by itself, since ``^r e_x < 0``).
      The yaw PD ``^r M_z = ψk_p d_S1(ψ^d, ψ) + ψk_d ė_ψ`` runs below the boundary.
    * velocity PI: ``ė = (v_x^d + v_x^ff) − ^r v̂_x`` (the sum clamped to ±max_velocity),
      ``a_x = vel_k_d · ė + vel_k_I · χ₁`` (the paper names the P gain k_d). ``χ₁`` integrates
      ė; its contribution is clamped to ``i_limit`` and it stops integrating while the pitch is
      saturated in the error's direction (anti-windup).
    * mixer: ``θ^d = asin(a_x m / |F|)``, clipped as :func:`pitch_from_acceleration` says, at
      ``profile.rolling_pitch_limit_rad``.
    * thrust |F|: ``fixed`` holds ``thrust.fixed_n`` (the paper's way); ``adaptive`` (the
      paper's future work) holds the least thrust the motion needs, see :meth:`adaptive_thrust_n`.

    Output: ``AttitudeTarget(profile=ROLLING)`` with ``q = quat_from_euler_xyzw(0, θ^d, ψ^d)``,
    ``throttle = |F| / max_thrust_total_n`` and the set-point's yaw-rate feed-forward.

    Args:
        profile: the vehicle profile.
        reverse_when_behind: drive backwards to a goal behind instead of turning (off: paper).
        thrust_mode: ``fixed`` or ``adaptive``; None takes ``controller.rolling.thrust.mode``.
        thrust_release_s: adaptive only: time constant with which the thrust falls to a lower
            need (it rises at once), so the set-point does not chatter with the yaw error.
            0.5 s: 0.2 s rolls the test course for less (obstacles out, seeds 40–45, with the
            pitch rule below and no margin on the force rule: 280 J/m against 303) but the
            thrust, and with it the rotors' yaw authority, falls between the heading's
            corrections: the heading overshot on straights and hybrid runs hit a wall at a
            hop's landing on 3 of 12 seeds (40–51; 2 of 12 with the force margin kept).
    """

    def __init__(
        self,
        profile: Profile,
        *,
        reverse_when_behind: bool = False,
        thrust_mode: Literal["fixed", "adaptive"] | None = None,
        thrust_release_s: float = 0.5,
    ) -> None:
        self._profile = profile
        self._gains = profile.controller.rolling
        self._mass_kg = profile.mass.total_kg
        self._pitch_limit_rad = profile.rolling_pitch_limit_rad
        self._nominal_dt_s = 1.0 / profile.rates.controller_hz
        self._reverse = reverse_when_behind
        self.thrust_mode: Literal["fixed", "adaptive"] = thrust_mode or self._gains.thrust.mode
        self._release_s = thrust_release_s
        t = self._gains.thrust
        #: The yaw acceleration an arc gets at most, rad/s²: what the floor thrust's drag torque
        #: gives the heading when the pitch loop takes its whole share, 1 / margin, of the
        #: rotors' room (the force and pitch rules hold thrust for that share): on an arc the
        #: thrust is then never raised for yaw. See :meth:`adaptive_thrust_n`.
        #: Measured (obstacles out, seeds 40–45): 0.4 rad/s² held 5 N on every arc and lagged
        #: into turns on the spot anyway; this, 0.15 rad/s², rolls the course at 336 J/m
        #: against 396, with fewer turns on the spot (the heading no longer overshoots).
        self.arc_yaw_accel_rad_s2 = (
            profile.rotors.drag_torque_per_thrust_m
            * t.floor_n
            * max(1.0 - 1.0 / t.margin, 0.0)
            / profile.mass.izz_kg_m2
        )
        self.reset()

    def reset(self) -> None:
        """Zero the velocity integrator χ₁ and forget the held heading and thrust."""
        self._chi1_m = 0.0
        self._last_t_s: float | None = None
        self._yaw_hold_rad: float | None = None
        self._thrust_n: float | None = None
        self._pitch_desired_rad = 0.0
        self._spot_table: tuple[Vec, Vec] | None = getattr(self, "_spot_table", None)
        self.last_terms: RollingTerms | None = None

    @property
    def integrator_m(self) -> float:
        """χ₁, the integral of the velocity error, metres."""
        return self._chi1_m

    def _dt(self, t_s: float) -> float:
        if self._last_t_s is None:
            return self._nominal_dt_s
        return min(max(t_s - self._last_t_s, 0.0), 5.0 * self._nominal_dt_s)

    def _maybe_reverse(self, yaw_d: float, yaw: float) -> float:
        if self._reverse and abs(d_s1(yaw_d, yaw)) > math.pi / 2:
            return wrap_pi(yaw_d + math.pi)
        return yaw_d

    def _hold(self, yaw: float) -> float:
        if self._yaw_hold_rad is None:
            self._yaw_hold_rad = yaw
        return self._yaw_hold_rad

    def update(
        self,
        t_s: float,
        setpoint: MotionSetpoint,
        state: StateEstimate,
        *,
        use_position: bool | None = None,
    ) -> AttitudeTarget:
        """Run one step of the rolling law.

        Args:
            t_s: time of this step, seconds.
            setpoint: the motion set-point (x, y of ``p_world_m`` are ``^w p_g^d``).
            state: the estimate (heading ψ from the body x axis projected on the ground).
            use_position: track the position; None means ``state.valid and not
                setpoint.velocity_only`` (localization-free otherwise: only ``^r v_x^ff``).

        Returns:
            The attitude target (``profile=ROLLING``); the step's values are in ``last_terms``.
        """
        g = self._gains
        dt = self._dt(t_s)
        self._last_t_s = t_s
        if use_position is None:
            use_position = state.valid and not setpoint.velocity_only

        frame = RollingFrame.from_body(state.p_world_m, state.q_wb_xyzw)
        yaw = frame.yaw_rad
        v_est = float(frame.world_to_rolling(np.asarray(state.v_world_m_s)[:2])[0])
        v_ff_world = np.asarray(setpoint.v_world_m_s, dtype=float)[:2]
        v_ff = float(frame.world_to_rolling(v_ff_world)[0])

        e_world = np.zeros(2)
        e_rolling = np.zeros(2)
        tracking = False
        if use_position:
            e_world = (
                np.asarray(setpoint.p_world_m, dtype=float)[:2]
                - np.asarray(state.p_world_m, dtype=float)[:2]
            )
            e_rolling = frame.world_to_rolling(e_world)
            tracking = float(np.hypot(e_world[0], e_world[1])) >= g.position_dead_band_m

        # Heading ψ^d.
        if setpoint.yaw_rad is not None:
            yaw_d = setpoint.yaw_rad
            self._yaw_hold_rad = yaw_d
        elif tracking:
            yaw_d = self._maybe_reverse(math.atan2(e_world[1], e_world[0]), yaw)
            self._yaw_hold_rad = None
        elif math.hypot(v_ff_world[0], v_ff_world[1]) > _FF_HEADING_MIN_M_S:
            yaw_d = self._maybe_reverse(math.atan2(v_ff_world[1], v_ff_world[0]), yaw)
            self._yaw_hold_rad = None
        else:
            yaw_d = self._hold(yaw)

        # Position P (paper eq. 3) and velocity PI (eqs. 7-8).
        v_max = g.max_velocity_m_s
        v_d = min(max(g.position.kp * float(e_rolling[0]), -v_max), v_max) if tracking else 0.0
        v_cmd = min(max(v_d + v_ff, -v_max), v_max)
        e_dot = v_cmd - v_est
        a_x = g.velocity.kp * e_dot + g.velocity.ki * self._chi1_m

        on_spot = setpoint.yaw_rad is not None and not tracking
        yaw_rate_d = setpoint.yaw_rate_rad_s
        arc_accel = setpoint.arc_yaw_accel_rad_s2
        if arc_accel is not None:
            arc_accel = min(arc_accel, self.arc_yaw_accel_rad_s2)
        if (
            self.thrust_mode == "adaptive"
            and arc_accel is not None
            and yaw_rate_d is None
            and not on_spot
        ):
            yaw_d, yaw_rate_d = self._arc_heading(yaw_d, yaw, arc_accel)
        thrust_n = self._thrust(
            a_x,
            yaw_d,
            state,
            dt,
            on_spot=on_spot,
            yaw_rate_d=yaw_rate_d or 0.0,
            arc_accel=arc_accel,
        )
        pitch_d, saturated = pitch_from_acceleration(
            a_x, self._mass_kg, thrust_n, self._pitch_limit_rad
        )

        # Anti-windup: do not integrate further into a saturated pitch.
        if not (saturated and e_dot * a_x > 0.0):
            self._chi1_m += e_dot * dt
        if g.velocity.ki > 0.0:
            chi_max = g.velocity.i_limit / g.velocity.ki
            self._chi1_m = min(max(self._chi1_m, -chi_max), chi_max)
        self._pitch_desired_rad = pitch_d

        yaw_d = wrap_pi(yaw_d)
        self.last_terms = RollingTerms(
            e_rolling_m=e_rolling,
            v_desired_m_s=v_d,
            v_feedforward_m_s=v_ff,
            v_estimate_m_s=v_est,
            a_x_m_s2=a_x,
            pitch_desired_rad=pitch_d,
            yaw_desired_rad=yaw_d,
            thrust_n=thrust_n,
            pitch_saturated=saturated,
        )
        q = quat_from_euler_xyzw(0.0, pitch_d, yaw_d)
        throttle = min(max(thrust_n / self._profile.rotors.max_thrust_total_n, 0.0), 1.0)
        return AttitudeTarget(
            t_s=t_s,
            q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            throttle=throttle,
            yaw_rate_rad_s=yaw_rate_d,
            profile=ControlProfile.ROLLING,
        )

    def _arc_heading(self, yaw_d: float, yaw: float, accel: float) -> tuple[float, float]:
        """Heading and yaw rate that turn onto ``yaw_d`` within a yaw acceleration ``accel``.

        Rolling, the heading turns with the rotors' drag torque only (``k_m`` ≈ 1.6 cm per
        newton of thrust): an arc's thrust holds ``I_zz · accel``, and a yaw PD asked for more
        saturates, overshoots and weaves between the walls (each swing asking for thrust again).
        So the heading error is turned into a yaw-rate profile that stops on the heading at that
        acceleration, ``ψ̇^d = sign(e) min(√(2 accel |e|), ω_max)``, sent as the yaw-rate
        feed-forward, and the heading set-point leads the heading by no more than the error
        whose P term that acceleration holds, ``I_zz accel / ψk_p``.
        """
        error = d_s1(yaw_d, yaw)
        rate = math.copysign(min(math.sqrt(2.0 * accel * abs(error)), ARC_RATE_MAX_RAD_S), error)
        lead = self._profile.mass.izz_kg_m2 * accel / max(self._gains.yaw.kp, 1e-9)
        return yaw + min(max(error, -lead), lead), rate

    def _thrust(
        self,
        a_x: float,
        yaw_d: float,
        state: StateEstimate,
        dt: float,
        *,
        on_spot: bool,
        yaw_rate_d: float,
        arc_accel: float | None,
    ) -> float:
        fixed = self._gains.thrust.fixed_n
        if self.thrust_mode == "fixed":
            self._thrust_n = fixed
            return fixed
        _, pitch, yaw = euler_from_quat_xyzw(state.q_wb_xyzw)
        w_body = np.asarray(state.w_body_rad_s, dtype=float)
        yaw_rate = float((rotation_matrix_xyzw(state.q_wb_xyzw) @ w_body)[2])
        target = self.adaptive_thrust_n(
            a_x,
            yaw_error_rad=d_s1(yaw_d, yaw),
            yaw_rate_rad_s=yaw_rate,
            yaw_rate_desired_rad_s=yaw_rate_d,
            pitch_error_rad=self._pitch_desired_rad - pitch,
            pitch_rate_rad_s=float(w_body[1]),
            pitch_rad=pitch,
            on_spot=on_spot,
            arc_yaw_accel_rad_s2=arc_accel,
        )
        previous = self._thrust_n
        if previous is None or target >= previous or self._release_s <= 0.0:
            thrust = target
        else:
            thrust = previous + (target - previous) * (1.0 - math.exp(-dt / self._release_s))
        self._thrust_n = thrust
        return thrust

    def spot_turn_thrust_n(self, angle_rad: float) -> float:
        """The thrust of the least-energy turn on the spot through ``angle_rad`` (model, cached).

        :func:`rollocli.power.turns.best_spot_turn` over a 5° table: time costs avionics power, so
        the cheapest thrust is well above the least that beats the wheels' resistance.
        """
        if self._spot_table is None:
            angles = np.radians(np.arange(0.0, 181.0, 5.0))
            best = [float(best_spot_turn(self._profile, float(a)).thrust_n) for a in angles[1:]]
            self._spot_table = (angles, np.array([best[0], *best]))
        table_rad, table_n = self._spot_table
        return float(np.interp(abs(angle_rad), table_rad, table_n))

    def adaptive_thrust_n(
        self,
        a_x_m_s2: float,
        *,
        yaw_error_rad: float = 0.0,
        yaw_rate_rad_s: float = 0.0,
        yaw_rate_desired_rad_s: float = 0.0,
        pitch_error_rad: float = 0.0,
        pitch_rate_rad_s: float = 0.0,
        pitch_rad: float = 0.0,
        on_spot: bool = False,
        arc_yaw_accel_rad_s2: float | None = None,
    ) -> float:
        """Return the least collective thrust that gives the commanded motion its authority.

        Model (flat ground, axle through the centre of mass, X quadrotor with rotors at
        ``(±a, ±a)``, ``a = arm_length / √2``, yaw drag ``k_m`` N·m per N):

        * Force: at the pitch limit θ_max the thrust must push ``m |a_x|`` plus the rolling
          resistance ``C_rr N`` with the normal force ``N = m g − |F| cos θ_max``:
          ``|F| sin θ_max ≥ m |a_x| + C_rr (m g − |F| cos θ_max)``, i.e.
          ``F_force = (m |a_x| + C_rr m g) / (sin θ_max + C_rr cos θ_max)``, |a_x| capped at
          :data:`FORCE_ACCEL_CAP_M_S2`. In steady
          rolling the integrator already carries the resistance in a_x, so this counts it
          twice: a deliberate reserve for starting and slopes.
        * Pitch (and the roll share of the yaw moment): ``^b M_y = |θk_p e_θ − θk_d θ̇|``, the
          moment the pitch PD below the boundary asks (its P and D terms cancel while the pitch
          closes on θ^d; their magnitudes' sum, the old rule, held up to 11 N through every
          swing of the pitch that was already coming back), ``^b M_x = sin θ ^r M_z``; the X
          mixer moves each rotor by ``M/(4a)`` and none may drop below idle:
          ``F_pitch = (|M_x| + |M_y|)/a + min_thrust_fraction · F_max``.
        * Yaw: the heading needs moment only for what physics asks, not for all the yaw PD
          asks (the PD's demand on a 90° error would want 59 N; the mixer gives yaw what room is
          left, so a smaller thrust only turns more slowly):

          - turning on the spot (``on_spot``: an explicit heading with no position to go to) the
            rotors must beat the wheels' rolling resistance, which on the spot is a Coulomb
            moment (the wheels roll in opposite directions): the thrust of the least-energy turn
            through the remaining error, :meth:`spot_turn_thrust_n`;
          - rolling (an arc) both wheels roll forwards and their resistances cancel in yaw: the
            moment is the yaw PD's own demand ``|ψk_p e_ψ + ψk_d (ψ̇^d − ψ̇)|`` over the usable
            share of the authority ``YAW_SHARE · k_m``, capped at ``I_zz`` times the set-point's
            ``arc_yaw_accel_rad_s2`` (the follower's arcs; :meth:`update` passes the lesser of
            it and :attr:`arc_yaw_accel_rad_s2`, so on an arc this term stays below the floor),
            or without one at
            ``I_zz · ARC_YAW_ACCEL_RAD_S2`` while the error is a steering correction
            (≤ ``ARC_SMALL_ERROR_RAD``; a larger one is a corner to follow now);
            the follower rolls no arc tighter than half the track and a margin
            (:class:`~rollocli.control.setpoint.ArcFollowing`).
        * ``|F| = clip(max(margin · F_force, margin · F_pitch, F_yaw), floor_n, fixed_n)``.

        The pitch and yaw integrators below the boundary are not counted: they hold small
        steady moments (bearings) that the margin covers.

        Args:
            a_x_m_s2: the velocity PI's ``^r a_x``.
            yaw_error_rad: ``d_S1(ψ^d, ψ̂)``.
            yaw_rate_rad_s: ψ̇ (world z rate).
            yaw_rate_desired_rad_s: the set-point's yaw-rate feed-forward (0 without).
            pitch_error_rad: θ^d − θ̂ the pitch loop is chasing.
            pitch_rate_rad_s: θ̇.
            pitch_rad: θ̂ (for the rotation of ^r M_z into the body).
            on_spot: the law is turning on the spot.
            arc_yaw_accel_rad_s2: the set-point's arc yaw acceleration (caps the yaw thrust at
                any error), or None.

        Returns:
            Collective thrust, newtons, in [floor_n, fixed_n].
        """
        p = self._profile
        g = self._gains
        mass, c_rr = self._mass_kg, p.wheels.rolling_resistance
        s_max, c_max = math.sin(self._pitch_limit_rad), math.cos(self._pitch_limit_rad)
        accel = min(abs(a_x_m_s2), FORCE_ACCEL_CAP_M_S2)
        f_force = (mass * accel + c_rr * mass * GRAVITY_M_S2) / (s_max + c_rr * c_max)

        m_pd = g.yaw.kp * yaw_error_rad + g.yaw.kd * (yaw_rate_desired_rad_s - yaw_rate_rad_s)
        m_x = abs(math.sin(pitch_rad) * m_pd)
        m_y = abs(g.pitch.kp * pitch_error_rad - g.pitch.kd * pitch_rate_rad_s)
        a = p.frame.arm_length_m / math.sqrt(2.0)
        idle = p.rotors.min_thrust_fraction * p.rotors.max_thrust_total_n
        f_pitch = (m_x + m_y) / a + idle

        authority = YAW_SHARE * p.rotors.drag_torque_per_thrust_m
        if on_spot and abs(yaw_error_rad) > _SPOT_DONE_RAD:
            f_yaw = self.spot_turn_thrust_n(yaw_error_rad)
        else:
            m_z = abs(m_pd)
            if arc_yaw_accel_rad_s2 is not None:
                m_z = min(m_z, p.mass.izz_kg_m2 * arc_yaw_accel_rad_s2)
            elif abs(yaw_error_rad) <= ARC_SMALL_ERROR_RAD:
                m_z = min(m_z, p.mass.izz_kg_m2 * ARC_YAW_ACCEL_RAD_S2)
            f_yaw = m_z / authority + idle

        need = max(g.thrust.margin * f_force, g.thrust.margin * f_pitch, f_yaw)
        return min(max(need, g.thrust.floor_n), g.thrust.fixed_n)
