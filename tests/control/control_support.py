"""Helpers shared by the control tests: the default profile, states and toy plants."""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache

import numpy as np

from rollocli.config import GRAVITY_M_S2, Profile, load_profile
from rollocli.geometry import quat_from_euler_xyzw, rotation_matrix_xyzw
from rollocli.vehicle import AttitudeTarget, StateEstimate

DT_S = 0.02  # the profile's 50 Hz controller period


@cache
def profile() -> Profile:
    """The bundled rollocopter profile (loaded once)."""
    return load_profile("rollocopter")


def state(
    p: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
    v: Sequence[float] | np.ndarray = (0.0, 0.0, 0.0),
    *,
    roll: float = 0.0,
    pitch: float = 0.0,
    yaw: float = 0.0,
    w: Sequence[float] = (0.0, 0.0, 0.0),
    valid: bool = True,
    t_s: float = 0.0,
) -> StateEstimate:
    """A state estimate from Euler angles (Z-Y-X, positive pitch nose down)."""
    return StateEstimate(
        t_s=t_s,
        p_world_m=np.array(p, dtype=float),
        v_world_m_s=np.array(v, dtype=float),
        q_wb_xyzw=quat_from_euler_xyzw(roll, pitch, yaw),
        w_body_rad_s=np.array(w, dtype=float),
        valid=valid,
    )


def point_mass_step(
    p: np.ndarray, v: np.ndarray, target: AttitudeTarget, prof: Profile, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Advance a flying point mass whose attitude is reached at once (sign-sanity plant)."""
    thrust_n = target.throttle * prof.rotors.max_thrust_total_n
    body_z = rotation_matrix_xyzw(target.q_wb_xyzw)[:, 2]
    a = thrust_n * body_z / prof.mass.total_kg - np.array([0.0, 0.0, GRAVITY_M_S2])
    v = v + a * dt
    return p + v * dt, v


def rolling_step(
    x: float, v: float, pitch: float, thrust_n: float, *, prof: Profile, dt: float
) -> tuple[float, float]:
    """Advance a 1-D rolling vehicle: m v̇ = F sinθ − C_rr (m g − F cosθ) (smoothed sign of v)."""
    m = prof.mass.total_kg
    normal = max(m * GRAVITY_M_S2 - thrust_n * math.cos(pitch), 0.0)
    resistance = prof.wheels.rolling_resistance * normal * math.tanh(v / 0.01)
    a = (thrust_n * math.sin(pitch) - resistance) / m
    v = v + a * dt
    return x + v * dt, v
