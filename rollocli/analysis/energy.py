"""Time-weighted integrals that do not bridge gaps, and the combined power of several packs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rollocli.logs.series import Battery, FloatArray

__all__ = ["Segments", "gap_limit_s", "path_segments", "power_segments", "total_power"]

#: A gap is at least this long, and at least ``GAP_FACTOR`` median sample intervals.
MIN_GAP_S = 1.0
GAP_FACTOR = 5.0


def gap_limit_s(t_s: FloatArray, max_gap_s: float | None = None) -> float:
    """Return the longest interval an integral bridges: ``max_gap_s`` or max(1 s, 5 × median dt)."""
    if max_gap_s is not None:
        return max_gap_s
    dt = np.diff(t_s)
    dt = dt[dt > 0]
    if dt.size == 0:
        return MIN_GAP_S
    return max(MIN_GAP_S, GAP_FACTOR * float(np.median(dt)))


@dataclass(frozen=True)
class Segments:
    """Intervals between consecutive samples that an integral uses.

    Args:
        t0_s, t1_s: (M,) start and end of each used interval, s.
        value: (M,) the interval's contribution (trapezoid area, or length).
        mid_s: (M,) the interval's midpoint, s (its mode is the mode there).
        gaps: (start_s, length_s) of each interval not bridged.
    """

    t0_s: FloatArray
    t1_s: FloatArray
    value: FloatArray
    gaps: tuple[tuple[float, float], ...]

    @property
    def mid_s(self) -> FloatArray:
        """(M,) interval midpoints, s."""
        return 0.5 * (self.t0_s + self.t1_s)

    @property
    def dt_s(self) -> FloatArray:
        """(M,) interval lengths, s."""
        return self.t1_s - self.t0_s


def power_segments(t_s: FloatArray, power_w: FloatArray, gap_s: float) -> Segments:
    """Split ∫P dt into trapezoids between known samples, leaving out gaps longer than ``gap_s``.

    Args:
        t_s: (N,) ascending seconds.
        power_w: (N,) W, NaN where unknown (an unknown sample ends the interval on either side).
        gap_s: the longest interval bridged.

    Returns:
        The trapezoids, J each; their sum is the energy.
    """
    ok = np.isfinite(power_w) & np.isfinite(t_s)
    t, p = t_s[ok], power_w[ok]
    dt = np.diff(t)
    bridged = (dt > 0) & (dt <= gap_s)
    gaps = tuple(
        (float(a), float(d)) for a, d in zip(t[:-1][dt > gap_s], dt[dt > gap_s], strict=True)
    )
    area = 0.5 * (p[:-1] + p[1:]) * dt
    return Segments(t[:-1][bridged], t[1:][bridged], area[bridged], gaps)


def path_segments(t_s: FloatArray, p_enu_m: FloatArray) -> Segments:
    """Split the horizontal path into the steps between consecutive valid positions.

    Distance is ground distance (east/north), as in the paper's energy figure. Steps across a
    gap are kept: the straight line is a lower bound of the travel.
    """
    ok = np.isfinite(p_enu_m[:, 0]) & np.isfinite(p_enu_m[:, 1])
    t, p = t_s[ok], p_enu_m[ok, :2]
    step = np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))
    return Segments(t[:-1], t[1:], step, ())


def total_power(batteries: tuple[Battery, ...]) -> tuple[FloatArray, FloatArray]:
    """Return (t_s, power_w) of all packs together.

    One pack: its own samples. Several: on the time stamps of the pack with the most known
    samples, the other packs' power interpolated in time (NaN outside their span).
    """
    usable = [b for b in batteries if b.has_current]
    if not usable:
        return np.zeros(0), np.zeros(0)
    base = max(usable, key=lambda b: int(np.isfinite(b.power_w).sum()))
    t = base.t_s
    total = base.power_w.copy()
    for pack in usable:
        if pack is base:
            continue
        p = pack.power_w
        ok = np.isfinite(p)
        if not ok.any():
            continue
        # Packs sampled by one logger tick a few µs apart: allow half an interval at the ends.
        tol = 0.5 * float(np.median(np.diff(pack.t_s[ok]))) if ok.sum() > 1 else 0.0
        inside = (t >= pack.t_s[ok][0] - tol) & (t <= pack.t_s[ok][-1] + tol)
        other = np.full_like(t, np.nan)
        other[inside] = np.interp(t[inside], pack.t_s[ok], p[ok])
        total = total + other
    return t, total
