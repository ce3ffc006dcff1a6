"""Latitude/longitude to a local ENU frame (small areas: one flight)."""

from __future__ import annotations

import numpy as np

from rollocli.logs.series import FloatArray

__all__ = ["EARTH_RADIUS_M", "lla_to_local_enu"]

EARTH_RADIUS_M = 6378137.0


def lla_to_local_enu(lat_deg: FloatArray, lon_deg: FloatArray, up_m: FloatArray) -> FloatArray:
    """Project fixes onto the tangent plane at the first valid fix (equirectangular).

    Good to well under 0.1 % over a few kilometres, which is a flight.

    Args:
        lat_deg, lon_deg: (N,) degrees, NaN where there is no fix.
        up_m: (N,) height, m (already relative to home or origin).

    Returns:
        (N, 3) east, north, up in metres; NaN rows where there is no fix.
    """
    ok = np.isfinite(lat_deg) & np.isfinite(lon_deg)
    out = np.full((len(lat_deg), 3), np.nan)
    if not ok.any():
        return out
    first = int(np.flatnonzero(ok)[0])
    lat0 = np.radians(lat_deg[first])
    out[:, 0] = np.radians(lon_deg - lon_deg[first]) * EARTH_RADIUS_M * np.cos(lat0)
    out[:, 1] = np.radians(lat_deg - lat_deg[first]) * EARTH_RADIUS_M
    out[:, 2] = up_m
    out[~ok] = np.nan
    return out
