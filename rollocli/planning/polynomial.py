"""Polynomials in the flat outputs with position and velocity fixed at both ends.

Each axis of a primitive is a degree-9 polynomial on ``t ∈ [0, T]`` that meets ten conditions
(paper, "Hybrid Differential Flatness Planning"): ``z(0) = p0``, ``ż(0) = v0``,
``z(T) = p1``, ``ż(T) = v1``, and acceleration, jerk and snap zero at both ends. In normalised time
``τ = t / T`` the polynomial is a fixed combination of four Hermite-like basis functions::

    z(τ) = h0(τ) p0 + h1(τ) T v0 + h2(τ) p1 + h3(τ) T v1,     d^r z/dt^r = (1/T^r) d^r z/dτ^r

so all primitives are evaluated at once as a (P, Q, D) array: P primitives, Q query times, D axes
(2 rolling, 3 + yaw flying).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["DEGREE", "FlatPolynomials", "hermite_weights"]

#: Ten boundary conditions: degree 9.
DEGREE = 9
_N = DEGREE + 1


def _basis(tau: NDArray[np.float64], derivative: int) -> NDArray[np.float64]:
    """d^r/dτ^r of [1, τ, …, τ^9] at each τ: (Q, 10)."""
    n = np.arange(_N)
    coef = np.array(
        [math.perm(int(k), derivative) if k >= derivative else 0 for k in n], dtype=float
    )
    power = np.maximum(n - derivative, 0)
    return np.asarray(coef * tau[:, None] ** power, dtype=float)


@cache
def _inverse() -> NDArray[np.float64]:
    """Inverse of the 10×10 map from τ-coefficients to the boundary values."""
    rows = [_basis(np.array([end]), r)[0] for end in (0.0, 1.0) for r in range(5)]
    return np.linalg.inv(np.array(rows))


def hermite_weights(tau: ArrayLike, derivative: int = 0) -> NDArray[np.float64]:
    """Return the weights (Q, 4) of (p0, T·v0, p1, T·v1) in d^r z/dτ^r at each τ.

    Args:
        tau: (Q,) normalised times in [0, 1].
        derivative: r, 0 (position) to 4 (snap).
    """
    t = np.atleast_1d(np.asarray(tau, dtype=float))
    inv = _inverse()
    # Boundary vector order: p(0), ṗ(0), p̈(0), p⃛(0), p⁗(0), p(1), ṗ(1), …
    return np.asarray(_basis(t, derivative) @ inv[:, [0, 1, 5, 6]], dtype=float)


@dataclass(frozen=True)
class FlatPolynomials:
    """A set of P polynomial trajectories in D flat outputs.

    Attributes:
        p0, v0: (P, D) start position and velocity (per second).
        p1, v1: (P, D) end position and velocity.
        duration_s: (P,) durations T.
    """

    p0: NDArray[np.float64]
    v0: NDArray[np.float64]
    p1: NDArray[np.float64]
    v1: NDArray[np.float64]
    duration_s: NDArray[np.float64]

    @classmethod
    def make(
        cls,
        p0: ArrayLike,
        v0: ArrayLike,
        p1: ArrayLike,
        v1: ArrayLike,
        duration_s: ArrayLike,
    ) -> FlatPolynomials:
        """Broadcast the boundary values to (P, D) and the durations to (P,)."""
        P1 = np.atleast_2d(np.asarray(p1, dtype=float))
        shape = P1.shape
        T = np.broadcast_to(np.asarray(duration_s, dtype=float), (shape[0],)).copy()
        if np.any(T <= 0):
            msg = "durations must be positive"
            raise ValueError(msg)
        return cls(
            p0=np.broadcast_to(np.asarray(p0, dtype=float), shape).copy(),
            v0=np.broadcast_to(np.asarray(v0, dtype=float), shape).copy(),
            p1=P1.copy(),
            v1=np.broadcast_to(np.asarray(v1, dtype=float), shape).copy(),
            duration_s=T,
        )

    @property
    def count(self) -> int:
        """Number of polynomials P."""
        return int(self.p1.shape[0])

    def evaluate(self, tau: ArrayLike, derivative: int = 0) -> NDArray[np.float64]:
        """Return the r-th time derivative at normalised times τ: (P, Q, D).

        Args:
            tau: (Q,) normalised times in [0, 1] (shared by all polynomials).
            derivative: 0 position, 1 velocity, 2 acceleration, 3 jerk, 4 snap.
        """
        H = hermite_weights(tau, derivative)  # (Q, 4)
        T = self.duration_s[:, None, None]
        out = (
            H[None, :, 0, None] * self.p0[:, None, :]
            + H[None, :, 1, None] * (T * self.v0[:, None, :])
            + H[None, :, 2, None] * self.p1[:, None, :]
            + H[None, :, 3, None] * (T * self.v1[:, None, :])
        )
        return np.asarray(out / T**derivative, dtype=float)

    def at_time(self, t_s: float, derivative: int = 0) -> NDArray[np.float64]:
        """Return the r-th derivative (P, D) at time ``t_s`` (clipped to each duration)."""
        tau = np.clip(t_s / self.duration_s, 0.0, 1.0)
        H = hermite_weights(tau, derivative)  # (P, 4): one row per polynomial's own τ
        T = self.duration_s[:, None]
        out = (
            H[:, 0, None] * self.p0
            + H[:, 1, None] * T * self.v0
            + H[:, 2, None] * self.p1
            + H[:, 3, None] * T * self.v1
        )
        return np.asarray(out / T**derivative, dtype=float)

    def coefficients(self) -> NDArray[np.float64]:
        """Return the coefficients (P, 10, D) of each axis in powers of t (ascending)."""
        inv = _inverse()[:, [0, 1, 5, 6]]  # (10, 4)
        T = self.duration_s[:, None]
        b = np.stack([self.p0, T * self.v0, self.p1, T * self.v1], axis=1)  # (P, 4, D)
        c_tau = np.einsum("nk,pkd->pnd", inv, b)
        scale = self.duration_s[:, None] ** -np.arange(_N)[None, :]  # τ^n = t^n / T^n
        return np.asarray(c_tau * scale[:, :, None], dtype=float)
