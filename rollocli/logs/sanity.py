"""Units, sentinels and signs, handled where they arise (called by every reader).

Each function returns the cleaned values and, when it changed something, a note for the report.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from rollocli.logs.series import FloatArray

__all__ = [
    "charge_scale",
    "clean_current",
    "integrate_charge_mah",
    "sentinel_to_nan",
]


def sentinel_to_nan(values: Iterable[float] | FloatArray, sentinels: Iterable[float]) -> FloatArray:
    """Return ``values`` as floats with every sentinel (and every non-finite value) set to NaN."""
    out = np.array(values, dtype=float)
    for sentinel in sentinels:
        out[out == sentinel] = np.nan
    out[~np.isfinite(out)] = np.nan
    return out


def integrate_charge_mah(t_s: FloatArray, current_a: FloatArray) -> float:
    """Return ∫I dt in mAh over the samples with a known current (trapezoid)."""
    ok = np.isfinite(current_a)
    if ok.sum() < 2:
        return 0.0
    return float(np.trapezoid(current_a[ok], t_s[ok]) / 3.6)


def charge_scale(
    t_s: FloatArray,
    current_raw: FloatArray,
    consumed_mah: FloatArray | None,
    candidates: tuple[float, ...] = (1.0, 0.01),
) -> float | None:
    """Pick the current scale that makes ∫I dt agree with the log's consumed-charge counter.

    Old ArduPilot ``CURR`` logs centiamps while newer ones log amperes; the counter (mAh) tells.

    Args:
        t_s: (N,) seconds.
        current_raw: (N,) current in unknown units.
        consumed_mah: (N,) the counter, or None.
        candidates: scales to try (1 = already amperes, 0.01 = centiamps).

    Returns:
        The scale whose integral is closest to the counter's rise (in log ratio), or None when the
        counter cannot tell (missing, or it did not move).
    """
    if consumed_mah is None:
        return None
    ok = np.isfinite(consumed_mah)
    if ok.sum() < 2:
        return None
    counted = float(consumed_mah[ok][-1] - consumed_mah[ok][0])
    integral = integrate_charge_mah(t_s, current_raw)
    if abs(counted) < 1e-6 or abs(integral) < 1e-9:
        return None
    ratios = [abs(np.log(abs(integral * s) / abs(counted))) for s in candidates]
    return candidates[int(np.argmin(ratios))]


def clean_current(current_a: FloatArray, name: str) -> tuple[FloatArray, list[str]]:
    """Fix the sign convention and drop an all-zero current (no sensor), with notes.

    A current that is negative in most samples is read as discharging with the opposite sign
    (ROS ``BatteryState`` is negative while discharging; some ArduPilot setups invert the sensor).
    A current that reads exactly 0 A in every sample is no sensor, not 0 W.
    """
    notes: list[str] = []
    out = np.array(current_a, dtype=float)
    known = out[np.isfinite(out)]
    if known.size == 0:
        return out, notes
    if np.all(known == 0.0):
        notes.append(f"{name}: current reads 0 A in every sample: no current sensor in this log")
        return np.full_like(out, np.nan), notes
    if np.mean(known < 0.0) > 0.5 and np.median(known) < 0.0:
        notes.append(
            f"{name}: current negative in most samples: sign flipped (positive = discharging)"
        )
        out = -out
    return out, notes
