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
            # Boxes whose bounding sphere is out of range cannot be hit.
            near = np.linalg.norm(self._center - o, axis=1) - self._radius <= max_range_m
            if np.any(near):
                best = np.minimum(best, self._cast_boxes(o, d, near))
        return np.where(best <= max_range_m, best, np.inf)

    def _cast_boxes(
        self, o: NDArray[np.float64], d: NDArray[np.float64], near: NDArray[np.bool_]
    ) -> NDArray[np.float64]:
        cos, sin = self._cos[near], self._sin[near]
        half = self._half[near]
        rel = o - self._center[near]  # (B, 3)
        # Origin and directions rotated by -yaw into each box's frame: (B, 1) and (B, N).
        ox = (cos * rel[:, 0] + sin * rel[:, 1])[:, None]
        oy = (-sin * rel[:, 0] + cos * rel[:, 1])[:, None]
        dx = cos[:, None] * d[:, 0] + sin[:, None] * d[:, 1]
        dy = -sin[:, None] * d[:, 0] + cos[:, None] * d[:, 1]
        near_x, far_x = _slab(ox, dx, half[:, 0:1])
        near_y, far_y = _slab(oy, dy, half[:, 1:2])
        near_z, far_z = _slab(rel[:, 2:3], d[None, :, 2], half[:, 2:3])
        # fmin/fmax ignore the NaN of 0·inf (a ray parallel to and on a slab face).
        t_near = np.fmax(np.fmax(near_x, near_y), near_z)
        t_far = np.fmin(np.fmin(far_x, far_y), far_z)
        hit = (t_far >= t_near) & (t_far >= 0.0)
        t = np.where(hit, np.maximum(t_near, 0.0), np.inf)
        return np.asarray(t.min(axis=0))


def _slab(
    o: NDArray[np.float64], d: NDArray[np.float64], half: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Entry and exit parameters of rays o + t d through the slab |x| <= half (broadcast)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (-half - o) * inv
        t2 = (half - o) * inv
    return np.fmin(t1, t2), np.fmax(t1, t2)
