"""Rotor power from momentum theory, with Cheeseman–Bennett ground effect.

Per rotor (thrust T_i, height h_i of the hub above the surface below it)::

    P_i = k_ge(h_i) · T_i^1.5 / (η · β · sqrt(2 ρ A))
    P   = P_avionics + Σ_i P_i

with η = ``power.efficiency`` (figure of merit × motor × ESC), β = ``power.wash_blockage`` and A the
disk area of one propeller. Cheeseman–Bennett gives, at constant power, a thrust ratio
T_IGE / T_OGE = 1 / (1 - (R / 4h)²); rollo uses ``k_ge = 1 - (R / 4h)²`` as the power factor and
its inverse as the thrust gain, both clamped so that ``k_ge ∈ [0.5, 1]`` (the formula diverges at
h = R/4, far outside its validity; the clamp holds below h = R / (4 √0.5) ≈ 0.35 R).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.config.profile import AIR_DENSITY_KG_M3, Profile

__all__ = [
    "K_GE_MIN",
    "electrical_power_w",
    "ground_effect_power_factor",
    "ground_effect_thrust_gain",
    "rotor_power_w",
    "thrust_for_power_n",
]

#: Least ground-effect power factor (largest thrust gain is its inverse, 2).
K_GE_MIN = 0.5


def _power_constant(profile: Profile) -> float:
    """η · β · sqrt(2 ρ A): rotor power is T^1.5 divided by this (W per N^1.5)."""
    area = profile.prop_disk_area_m2
    return (
        profile.power.efficiency
        * profile.power.wash_blockage
        * math.sqrt(2.0 * AIR_DENSITY_KG_M3 * area)
    )


def ground_effect_power_factor(
    height_m: ArrayLike | None, prop_radius_m: float, enabled: bool = True
) -> NDArray[np.float64]:
    """Return Cheeseman–Bennett's k_ge = 1 - (R / 4h)², clamped to [0.5, 1].

    Args:
        height_m: hub height(s) above the surface below, metres; NaN or +inf means nothing below
            within range (k_ge = 1); ``None`` means out of ground effect for all.
        prop_radius_m: propeller radius R.
        enabled: False gives 1 everywhere.

    Returns:
        k_ge with the shape of ``height_m`` (a 0-d array for a scalar or ``None``).
    """
    if height_m is None or not enabled:
        shape = () if height_m is None else np.shape(height_m)
        return np.ones(shape)
    h = np.asarray(height_m, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = prop_radius_m / (4.0 * np.maximum(h, 1e-9))
        k = 1.0 - ratio * ratio
    k = np.where(np.isfinite(h), k, 1.0)
    return np.clip(k, K_GE_MIN, 1.0)


def ground_effect_thrust_gain(
    height_m: ArrayLike | None, prop_radius_m: float, enabled: bool = True
) -> NDArray[np.float64]:
    """Return the thrust gain 1 / k_ge ∈ [1, 2] at the same power (Cheeseman–Bennett)."""
    return 1.0 / ground_effect_power_factor(height_m, prop_radius_m, enabled)


def rotor_power_w(
    thrust_n: ArrayLike, height_m: ArrayLike | None, profile: Profile
) -> NDArray[np.float64]:
    """Return the electrical power of each rotor, W.

    Args:
        thrust_n: rotor thrust(s), N (negative values count as zero).
        height_m: hub height(s) above the surface below (same shape or broadcastable), or
            ``None`` out of ground effect.
        profile: supplies efficiency, wash blockage, disk area and whether ground effect is on.

    Returns:
        P_i with the broadcast shape of the inputs.
    """
    t = np.maximum(np.asarray(thrust_n, dtype=float), 0.0)
    k = ground_effect_power_factor(
        height_m, profile.rotors.prop_diameter_m / 2.0, profile.power.ground_effect
    )
    return np.asarray(k * t**1.5 / _power_constant(profile), dtype=float)


def electrical_power_w(thrust_n: ArrayLike, height_m: ArrayLike | None, profile: Profile) -> float:
    """Return the total electrical power P = P_avionics + Σ P_i, W.

    Args:
        thrust_n: (4,) rotor thrusts, N.
        height_m: (4,) hub heights above the surface below, metres, or ``None``.
        profile: the vehicle.
    """
    return profile.power.avionics_w + float(np.sum(rotor_power_w(thrust_n, height_m, profile)))


def thrust_for_power_n(
    power_w: ArrayLike, height_m: ArrayLike | None, profile: Profile
) -> NDArray[np.float64]:
    """Return the rotor thrust that draws ``power_w`` of rotor power (inverse of rotor_power_w).

    Args:
        power_w: rotor power(s), W, without avionics (negative values count as zero).
        height_m: hub height(s) above the surface, or ``None`` out of ground effect.
        profile: the vehicle.
    """
    p = np.maximum(np.asarray(power_w, dtype=float), 0.0)
    k = ground_effect_power_factor(
        height_m, profile.rotors.prop_diameter_m / 2.0, profile.power.ground_effect
    )
    return np.asarray((p * _power_constant(profile) / k) ** (2.0 / 3.0), dtype=float)
