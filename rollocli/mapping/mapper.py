"""The mapper: one scan or height reading updates the run's map and the local window."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from rollocli.config.profile import Profile
from rollocli.geometry.frames import rotation_matrix_xyzw
from rollocli.mapping.local import LocalMap
from rollocli.mapping.occupancy import Bounds, OccupancyMap
from rollocli.vehicle.types import PointCloud

__all__ = ["Mapper"]


class Mapper:
    """Keep the map accumulated over the run and the paper's local window around the vehicle.

    Attributes:
        global_map: the accumulated map over the mission bounds (seeded by the prior, if any),
            for the global planner.
        local_map: the 5 m × 5 m × 3 m window around the vehicle, for the local planner; cleared
            on localization failure (paper, section "Mapping"). None before the first pose.
    """

    def __init__(
        self,
        bounds: Bounds,
        profile: Profile,
        resolution_m: float = 0.1,
        prior: OccupancyMap | None = None,
        local_size_m: tuple[float, float, float] = (5.0, 5.0, 3.0),
    ) -> None:
        """Start from ``prior`` (copied) or from an unknown map over ``bounds``.

        ``bounds`` are the mission's world: its sides are walls for the planners (the map is
        walled, :attr:`OccupancyMap.walls_m`), as they are for the mission checks.
        """
        self.profile = profile
        self.resolution_m = resolution_m
        self.global_map = (
            prior.copy() if prior is not None else OccupancyMap(bounds, resolution_m, walled=True)
        )
        if prior is not None:
            # A known map's solids are there: rays add to them, never carve them.
            self.global_map.keep_known()
        self.local_size_m = local_size_m
        self.local_map: LocalMap | None = None

    def _local(self, p_world_m: ArrayLike) -> LocalMap:
        if self.local_map is None:
            self.local_map = LocalMap(
                p_world_m,
                self.local_size_m,
                self.resolution_m,
                grid_origin_m=self.global_map.origin_m,
            )
            self.local_map.world_walls_m = self.global_map.walls_m
        else:
            self.local_map.follow(p_world_m)
        return self.local_map

    def integrate_scan(
        self,
        cloud: PointCloud,
        p_world_m: ArrayLike,
        q_wb_xyzw: ArrayLike,
        no_return_dirs_body: ArrayLike | None = None,
    ) -> None:
        """Integrate a lidar scan (body-frame points) taken at the estimated pose into both maps."""
        lidar = self.profile.sensors.lidar
        local = self._local(p_world_m)

        def trace(grid: OccupancyMap) -> None:
            grid.integrate_scan(
                cloud.points_body_m,
                p_world_m,
                q_wb_xyzw,
                lidar.mount_height_m,
                no_return_dirs_body=no_return_dirs_body,
                max_range_m=lidar.max_range_m,
            )

        trace(self.global_map)
        # The window shares the run map's voxels: it takes the same scan's outcome for the
        # voxels it covers instead of tracing the rays again (the window is inside the world;
        # what lies outside the run map's bounds is not mapped by either).
        if not local.mirror(self.global_map):
            trace(local)

    def integrate_heights(
        self,
        down_m: float | None,
        up_m: float | None,
        p_world_m: ArrayLike,
        q_wb_xyzw: ArrayLike,
    ) -> None:
        """Integrate the down and up clearance sensors (mounted at the body origin) as single rays.

        Args:
            down_m: range along body -z, or None for no return.
            up_m: range along body +z, or None for no return.
            p_world_m, q_wb_xyzw: the pose they were read at.
        """
        R = rotation_matrix_xyzw(q_wb_xyzw)
        p = np.asarray(p_world_m, dtype=float).reshape(3)
        sensors = self.profile.sensors
        readings = (
            (down_m, -R[:, 2], sensors.height_down.max_range_m),
            (up_m, R[:, 2], sensors.height_up.max_range_m),
        )
        # Both rays in one update of the run map, mirrored into the window (one traversal).
        ends = np.array([p + u * (max_m if r is None else r) for r, u, max_m in readings])
        hit = np.array([r is not None for r, _, _ in readings])
        local = self._local(p)
        self.global_map.integrate_rays(p, ends, hit)
        if not local.mirror(self.global_map):
            local.integrate_rays(p, ends, hit)

    def localization_lost(self) -> None:
        """Clear the local window (the paper clears its local map on localization failure)."""
        if self.local_map is not None:
            self.local_map.clear()
