"""Vectorised ray casting against the world's boxes and the floor (numpy, no pybullet).

The world of a rollo mission is a floor plane at z = 0 plus boxes rotated about z only
(:class:`rollocli.geometry.Box`), so a slab test in each box's own frame is exact. This is the
alternative to pybullet's ``rayTestBatch`` for the lidar; ``bench/plant_rtf.py`` times both.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.geometry.shapes import Box

__all__ = ["BoxRaycaster", "lidar_directions"]


def lidar_directions(
    beams: int, elevation_min_deg: float, elevation_max_deg: float, azimuth_steps: int
) -> NDArray[np.float64]:
    """Return the unit ray directions of one lidar scan in the sensor frame, (beams·steps, 3).

    Rings are evenly spaced from ``elevation_min_deg`` to ``elevation_max_deg`` (one ring at their
    mean if ``beams == 1``); azimuth starts at the sensor's +x and turns counter-clockwise.
    """
    if beams == 1:
        elevations = np.radians([(elevation_min_deg + elevation_max_deg) / 2.0])
    else:
        elevations = np.radians(np.linspace(elevation_min_deg, elevation_max_deg, beams))
    azimuths = np.arange(azimuth_steps) * (2.0 * math.pi / azimuth_steps)
    el, az = np.meshgrid(elevations, azimuths, indexing="ij")
    dirs = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=-1)
    return np.ascontiguousarray(dirs.reshape(-1, 3))


class BoxRaycaster:
    """First-hit distances of rays from one origin against yawed boxes and the floor z = 0.

    Args:
        boxes: the world's boxes.
        floor: include the floor plane z = 0 (hit from above only).
    """

    def __init__(self, boxes: Sequence[Box], floor: bool = True) -> None:
        self.floor = floor
        self._center = np.array([b.center_m for b in boxes], dtype=float).reshape(-1, 3)
        self._half = np.array([b.size_m for b in boxes], dtype=float).reshape(-1, 3) / 2.0
        yaw = np.array([b.yaw_rad for b in boxes], dtype=float)
        self._cos = np.cos(yaw)
        self._sin = np.sin(yaw)
        self._radius = np.linalg.norm(self._half, axis=1)

    def cast(
        self, origin_m: ArrayLike, directions: NDArray[np.float64], max_range_m: float
    ) -> NDArray[np.float64]:
        """Return the distance to the first hit along each ray, ``inf`` where nothing is in range.

        Args:
            origin_m: (3,) ray origin, world.
            directions: (N, 3) unit directions, world.
            max_range_m: rays end here.

        Returns:
            (N,) distances in metres; an origin inside a box gives 0 for every ray.
        """
        o = np.asarray(origin_m, dtype=float)
        d = directions
        best = np.full(d.shape[0], np.inf)
        if self.floor and o[2] > 0.0:
            with np.errstate(divide="ignore", invalid="ignore"):
                t_floor = np.where(d[:, 2] < 0.0, -o[2] / d[:, 2], np.inf)
            best = np.minimum(best, t_floor)
        if self._center.shape[0]:
            best = self._cast_boxes(o, d, best, max_range_m)
        return np.where(best <= max_range_m, best, np.inf)

    def _cast_boxes(
        self,
        o: NDArray[np.float64],
        d: NDArray[np.float64],
        best: NDArray[np.float64],
        max_range_m: float,
    ) -> NDArray[np.float64]:
        """Lower ``best`` to each ray's first hit on a box, nearest box first.

        A box can only shorten the rays whose current first hit lies beyond the box's distance
        from the origin, so the slab test runs on those rays alone: in a maze most rays end on a
        near wall and are never tested against the far ones. Each ray-box pair that is tested
        is computed exactly as a test of every pair would, so the ranges are the same bit for bit.
        """
        cos, sin, half = self._cos, self._sin, self._half
        rel = o - self._center  # (B, 3)
        # The origin in each box's frame (rotated by -yaw), and its distance to the box.
        ox = cos * rel[:, 0] + sin * rel[:, 1]
        oy = -sin * rel[:, 0] + cos * rel[:, 1]
        gap = np.maximum(np.abs(np.stack([ox, oy, rel[:, 2]], axis=1)) - half, 0.0)
        distance = np.sqrt(np.einsum("ij,ij->i", gap, gap))
        # A margin far above rounding, so that a pair skipped could never have won by an ulp.
        reach = distance * (1.0 + 1e-9) + 1e-9
        d0_all = d[:, 0]
        d1_all = d[:, 1]
        # 1 / the direction in each box's frame, for every ray, once per distinct yaw (a course
        # of walls has two to four): the same arithmetic as per box, on all rays at once.
        inv_by_yaw: dict[tuple[float, float], tuple[NDArray[np.float64], ...]] = {}
        # fmin/fmax ignore the NaN of 0·inf (a ray parallel to and on a slab face).
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_z = 1.0 / d[:, 2]
            for b in np.argsort(distance, kind="stable").tolist():
                if reach[b] > max_range_m:
                    break
                rays = np.flatnonzero(best > reach[b])
                if rays.shape[0] == 0:
                    continue
                key = (float(cos[b]), float(sin[b]))
                inv = inv_by_yaw.get(key)
                if inv is None:
                    inv = (
                        1.0 / (cos[b] * d0_all + sin[b] * d1_all),
                        1.0 / (-sin[b] * d0_all + cos[b] * d1_all),
                    )
                    inv_by_yaw[key] = inv
                near_x, far_x = _slab(ox[b], inv[0].take(rays), half[b, 0])
                near_y, far_y = _slab(oy[b], inv[1].take(rays), half[b, 1])
                near_z, far_z = _slab(rel[b, 2], inv_z.take(rays), half[b, 2])
                t_far = np.fmin(np.fmin(far_x, far_y), far_z)
                # A hit when the exit is at or past both the entry and the origin, at the later
                # of the two: t_far >= max(t_near, 0) is (t_far >= t_near) & (t_far >= 0).
                t = np.maximum(np.fmax(np.fmax(near_x, near_y), near_z), 0.0)
                t = np.where(t_far >= t, t, np.inf)
                best[rays] = np.minimum(best.take(rays), t)
        return best


def _slab(
    o: float, inv: NDArray[np.float64], half: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Entry and exit parameters of rays o + t d through the slab |x| <= half, given 1 / d.

    Call under ``np.errstate(invalid="ignore")`` (0 · inf is NaN for a ray on a slab face).
    """
    t1 = (-half - o) * inv
    t2 = (half - o) * inv
    return np.fmin(t1, t2), np.fmax(t1, t2)
