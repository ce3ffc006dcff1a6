"""The flying cascade above the autopilot boundary, in the manner of PX4's PositionControl.

Position P → velocity PID with feed-forward → acceleration (+ feed-forward) → thrust vector
``F = m (a + g ẑ)`` → tilt limit → collective thrust and attitude (PX4 ``ControlMath::
thrustToAttitude``). World ENU, body FLU: where PX4 writes ``-thr_sp`` in NED, rollo writes the
upward thrust vector in ENU. The attitude P and rate PID loops run below the boundary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.config import GRAVITY_M_S2, Profile
from rollocli.vehicle import AttitudeTarget, ControlProfile, StateEstimate

__all__ = [
    "FlyingController",
    "FlyingSetpoint",
    "FlyingTerms",
    "attitude_from_thrust_xyzw",
    "limit_tilt",
]

Vec = NDArray[np.float64]

_Z_UP = np.array([0.0, 0.0, 1.0])

# PX4 MPC_THR_XY_MARG: horizontal thrust kept free when the vertical axis saturates (fraction of
# full thrust). A property of the cascade, not a gain to tune.
_XY_THRUST_MARGIN = 0.3


@dataclass(frozen=True)
class FlyingSetpoint:
    """What the cascade tracks. NaN in ``p_world_m`` marks an axis without position control.

    The NaN convention is PX4's (``PositionControl::setInputSetpoint``): an axis without a
    position set-point runs velocity control on ``v_world_m_s`` alone.

    Attributes:
        p_world_m: desired position (3,), ENU, metres; NaN per axis = velocity only.
        v_world_m_s: feed-forward velocity (3,), m/s (the whole velocity set-point where p is NaN).
        a_world_m_s2: feed-forward acceleration (3,), m/s².
        yaw_rad: desired heading ψ^d.
        yaw_rate_rad_s: yaw-rate feed-forward, or None.
    """

    p_world_m: Vec
    v_world_m_s: Vec
    a_world_m_s2: Vec
    yaw_rad: float
    yaw_rate_rad_s: float | None = None


@dataclass(frozen=True)
class FlyingTerms:
    """Intermediate values of one cascade step (for the recorder and the tests).

    Attributes:
        v_setpoint_world_m_s: velocity set-point after the position loop and the clamp (3,).
        a_setpoint_world_m_s2: acceleration set-point of the velocity loop (3,), before the tilt
            limit.
        thrust_world_n: thrust vector after tilt limit and saturation (3,), ENU, newtons.
        thrust_n: collective thrust |F|, newtons.
        tilt_rad: angle between the thrust direction and world up.
        yaw_desired_rad: ψ^d used for the attitude.
    """

    v_setpoint_world_m_s: Vec
    a_setpoint_world_m_s2: Vec
    thrust_world_n: Vec
    thrust_n: float
    tilt_rad: float
    yaw_desired_rad: float


def limit_tilt(body_z: ArrayLike, max_angle_rad: float) -> Vec:
    """Tilt a unit vector back towards world up until it is at most ``max_angle_rad`` from it.

    PX4 ``ControlMath::limitTilt``. Args: body_z (3,) unit vector. Returns: (3,) unit vector.
    """
    z = np.asarray(body_z, dtype=float)
    dot = float(np.clip(z @ _Z_UP, -1.0, 1.0))
    angle = min(math.acos(dot), max_angle_rad)
    rejection = z - dot * _Z_UP
    norm = float(np.linalg.norm(rejection))
    if norm < 1e-9:
        # Parallel to up (or down): any horizontal direction will do; PX4 picks x.
        rejection, norm = np.array([1.0, 0.0, 0.0]), 1.0
    return np.asarray(
        math.cos(angle) * _Z_UP + math.sin(angle) * rejection / norm, dtype=np.float64
    )


def _quat_from_matrix_xyzw(R: Vec) -> Vec:
    """Scalar-last unit quaternion of a rotation matrix (Shepperd's method, w ≥ 0)."""
    trace = float(R[0, 0] + R[1, 1] + R[2, 2])
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = np.array(
            [(R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s]
        )
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = np.array(
            [0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s]
        )
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = np.array(
            [(R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s]
        )
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = np.array(
            [(R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s]
        )
    unit: Vec = q / np.linalg.norm(q)
    return -unit if unit[3] < 0 else unit


def attitude_from_thrust_xyzw(thrust_dir: ArrayLike, yaw_rad: float) -> Vec:
    """Attitude whose body z is the thrust direction and whose heading is ``yaw_rad``.

    PX4 ``ControlMath::bodyzToAttitude`` in ENU/FLU: ``y_C = (-sin ψ, cos ψ, 0)``,
    ``x_b = y_C × z_b``, ``y_b = z_b × x_b``.

    Args:
        thrust_dir: desired body z in the world (3,), any length (zero → level).
        yaw_rad: desired heading ψ^d.

    Returns:
        q_wb_xyzw (4,), unit, scalar last, w ≥ 0.
    """
    z_b = np.asarray(thrust_dir, dtype=float)
    norm = float(np.linalg.norm(z_b))
    z_b = _Z_UP.copy() if norm < 1e-9 else z_b / norm
    y_c = np.array([-math.sin(yaw_rad), math.cos(yaw_rad), 0.0])
    x_b = np.cross(y_c, z_b)
    if z_b[2] < 0.0:
        x_b = -x_b  # keep the nose to the front when inverted (PX4)
    if abs(z_b[2]) < 1e-6:
        x_b = np.array([0.0, 0.0, 1.0])  # thrust in the horizontal plane: PX4's fallback
    x_b = x_b / np.linalg.norm(x_b)
    y_b = np.cross(z_b, x_b)
    return _quat_from_matrix_xyzw(np.column_stack([x_b, y_b, z_b]))


class FlyingController:
    """PX4-style position/velocity/acceleration cascade ending at the autopilot boundary.

    Laws (ENU, per axis group xy and z, gains from ``profile.controller.flying``):

    * position P: ``v^sp = k_p (p^d − p̂) + v^ff`` (axes whose p^d is NaN: ``v^sp = v^ff``),
      horizontal norm clamped to ``max_velocity_xy_m_s``, vertical to ``max_velocity_z_m_s``;
    * velocity PID: ``a^sp = a^ff + k_p (v^sp − v̂) + χ − k_d dv̂/dt`` (derivative on the
      measurement, as PX4, so set-point steps do not kick); ``χ`` integrates ``k_i ė`` and is
      clamped to ``i_limit`` (m/s²);
    * thrust vector: direction ``∝ (a_x, a_y, g + a_z)`` tilt-limited to ``tilt_limit_deg``;
      collective thrust ``|F| = m (g + a_z) / cos(tilt)`` (vertical thrust kept when tilting),
      at least ``min_thrust_fraction`` of full;
    * saturation at ``max_thrust_total_n`` with vertical priority and a 30 % horizontal margin
      (PX4 MPC_THR_XY_MARG);
    * anti-windup: vertical integration stops while the thrust is saturated in the direction
      of the error; horizontal tracking anti-windup ``ė_xy −= (2/k_p)(a^sp_xy − a^produced_xy)``
      while saturated (PX4, after Rundqwist 1990);
    * output: ``AttitudeTarget(profile=FLYING)``, attitude from the thrust direction and ψ^d,
      ``throttle = |F| / max_thrust_total_n`` clipped to [0, 1] (at hover:
      ``profile.hover_throttle``).

    Args:
        profile: the vehicle profile (mass, rotors, gains, controller rate).
        velocity_lpf_hz: cut-off of the first-order filter on dv̂/dt for the D term.
    """

    def __init__(self, profile: Profile, velocity_lpf_hz: float = 10.0) -> None:
        self._profile = profile
        self._gains = profile.controller.flying
        self._mass_kg = profile.mass.total_kg
        self._max_thrust_n = profile.rotors.max_thrust_total_n
        self._min_thrust_n = profile.rotors.min_thrust_fraction * self._max_thrust_n
        self._tilt_limit_rad = math.radians(self._gains.tilt_limit_deg)
        self._nominal_dt_s = 1.0 / profile.rates.controller_hz
        self._lpf_hz = velocity_lpf_hz
        g = self._gains
        self._kp_pos = np.array([g.position_xy.kp, g.position_xy.kp, g.position_z.kp])
        self._kp_vel = np.array([g.velocity_xy.kp, g.velocity_xy.kp, g.velocity_z.kp])
        self._ki_vel = np.array([g.velocity_xy.ki, g.velocity_xy.ki, g.velocity_z.ki])
        self._kd_vel = np.array([g.velocity_xy.kd, g.velocity_xy.kd, g.velocity_z.kd])
        self.reset()

    def reset(self) -> None:
        """Zero the velocity integrator and forget the derivative history."""
        self._vel_int = np.zeros(3)
        self._last_t_s: float | None = None
        self._last_v: Vec | None = None
        self._v_dot = np.zeros(3)
        self.last_terms: FlyingTerms | None = None

    @property
    def integrator_m_s2(self) -> Vec:
        """The velocity integrator's contribution χ (3,), m/s² (a copy)."""
        return self._vel_int.copy()

    def _dt(self, t_s: float) -> float:
        if self._last_t_s is None:
            return self._nominal_dt_s
        # A pause longer than a few periods must not dump a large step into the integrator.
        return min(max(t_s - self._last_t_s, 0.0), 5.0 * self._nominal_dt_s)

    def update(self, t_s: float, sp: FlyingSetpoint, state: StateEstimate) -> AttitudeTarget:
        """Run one step of the cascade.

        Args:
            t_s: time of this step, seconds.
            sp: the set-point (NaN position axes are velocity-controlled).
            state: the estimate; only velocity is used where the position set-point is NaN.

        Returns:
            The attitude target (``profile=FLYING``); the step's values are in ``last_terms``.
        """
        g = self._gains
        dt = self._dt(t_s)
        p = np.asarray(state.p_world_m, dtype=float)
        v = np.asarray(state.v_world_m_s, dtype=float)

        # Position P + feed-forward; NaN axes keep v^ff only.
        p_err = np.asarray(sp.p_world_m, dtype=float) - p
        v_sp = np.array(sp.v_world_m_s, dtype=float)
        has_p = np.isfinite(p_err)
        v_sp[has_p] += self._kp_pos[has_p] * p_err[has_p]
        speed_xy = math.hypot(v_sp[0], v_sp[1])
        if speed_xy > g.max_velocity_xy_m_s:
            v_sp[:2] *= g.max_velocity_xy_m_s / speed_xy
        v_sp[2] = min(max(v_sp[2], -g.max_velocity_z_m_s), g.max_velocity_z_m_s)

        # Derivative on the measured velocity, low-passed (PX4 uses the filtered vel_dot).
        if self._last_v is not None and dt > 0.0:
            alpha = dt / (dt + 1.0 / (2.0 * math.pi * self._lpf_hz))
            raw = (v - self._last_v) / dt
            self._v_dot = self._v_dot + alpha * (raw - self._v_dot)
        self._last_v, self._last_t_s = v.copy(), t_s

        vel_err = v_sp - v
        a_sp = (
            np.asarray(sp.a_world_m_s2, dtype=float)
            + self._kp_vel * vel_err
            + self._vel_int
            - self._kd_vel * self._v_dot
        )

        thrust = self._acceleration_to_thrust(a_sp)
        thrust = self._saturate(thrust)

        # Vertical anti-windup: no integration into a saturated vertical thrust.
        if (thrust[2] <= self._min_thrust_n and vel_err[2] <= 0.0) or (
            thrust[2] >= self._max_thrust_n and vel_err[2] >= 0.0
        ):
            vel_err[2] = 0.0
        # Horizontal tracking anti-windup, active only while the output is limited.
        a_produced_xy = thrust[:2] / self._mass_kg
        a_limited_xy = (
            a_produced_xy if a_sp[:2] @ a_sp[:2] > a_produced_xy @ a_produced_xy else a_sp[:2]
        )
        if g.velocity_xy.kp > 0.0:
            vel_err[:2] -= (2.0 / g.velocity_xy.kp) * (a_sp[:2] - a_limited_xy)
        self._vel_int = self._vel_int + self._ki_vel * vel_err * dt
        self._clamp_integrator()

        collective_n = math.hypot(float(thrust[0]), float(thrust[1]), float(thrust[2]))
        q = attitude_from_thrust_xyzw(thrust, sp.yaw_rad)
        tilt = math.acos(min(1.0, max(-1.0, thrust[2] / collective_n))) if collective_n > 0 else 0.0
        self.last_terms = FlyingTerms(v_sp, a_sp, thrust, collective_n, tilt, sp.yaw_rad)
        throttle = min(max(collective_n / self._max_thrust_n, 0.0), 1.0)
        return AttitudeTarget(
            t_s=t_s,
            q_wb_xyzw=(float(q[0]), float(q[1]), float(q[2]), float(q[3])),
            throttle=throttle,
            yaw_rate_rad_s=sp.yaw_rate_rad_s,
            profile=ControlProfile.FLYING,
        )

    def _acceleration_to_thrust(self, a_sp: Vec) -> Vec:
        """Thrust vector (3,), N, of an acceleration set-point: PX4 ``_accelerationControl``."""
        direction = np.array([a_sp[0], a_sp[1], GRAVITY_M_S2 + a_sp[2]])
        norm = float(np.linalg.norm(direction))
        body_z = _Z_UP.copy() if norm < 1e-9 else direction / norm
        body_z = limit_tilt(body_z, self._tilt_limit_rad)
        # Keep the vertical thrust the set-point asks for; the tilt adds the horizontal part.
        thrust_up_n = self._mass_kg * (GRAVITY_M_S2 + float(a_sp[2]))
        cos_tilt = float(body_z[2])
        collective_n = max(thrust_up_n / cos_tilt, self._min_thrust_n)
        thrust: Vec = body_z * collective_n
        return thrust

    def _saturate(self, thrust: Vec) -> Vec:
        """Limit |F| to full thrust, vertical first, keeping a horizontal margin (PX4)."""
        t = thrust.copy()
        f_max = self._max_thrust_n
        xy_norm = math.hypot(float(t[0]), float(t[1]))
        allocated_xy = min(xy_norm, _XY_THRUST_MARGIN * f_max)
        t[2] = min(t[2], math.sqrt(f_max**2 - allocated_xy**2))
        xy_max_sq = f_max**2 - t[2] ** 2
        xy_max = math.sqrt(xy_max_sq) if xy_max_sq > 0.0 else 0.0
        if xy_norm > xy_max:
            t[:2] *= xy_max / xy_norm
        return t

    def _clamp_integrator(self) -> None:
        g = self._gains
        xy = math.hypot(float(self._vel_int[0]), float(self._vel_int[1]))
        if xy > g.velocity_xy.i_limit:
            self._vel_int[:2] *= g.velocity_xy.i_limit / xy
        self._vel_int[2] = min(max(self._vel_int[2], -g.velocity_z.i_limit), g.velocity_z.i_limit)
