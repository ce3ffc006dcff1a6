"""Benchmark: hybrid A* on the test-course map, and one local planning cycle.

Run: ``python bench/planning_speed.py [--repeat N]``. Prints medians in milliseconds.

A* runs on the serpentine course of ``bench/mapping_speed.py`` (10 m × 8 m at 0.1 m, 1.2 m
corridors, hairpins, ceiling, three 0.4 m obstacles) from the first corridor to the last: the time
includes building the lattice from the map view (the view itself, EDT + support, is the map-rate
work timed in the mapping bench). The local cycle scores every primitive against a KD-tree over a
simulated 5 760-ray scan plus the local map's occupied voxels near the vehicle; the tree build is
timed apart.
"""

from __future__ import annotations

import argparse

import numpy as np
from mapping_speed import BOUNDS, GOAL_M, START_M, median_ms, scan_at, serpentine

from rollocli.config import load_profile
from rollocli.mapping import LocalMap, MapView, OccupancyMap
from rollocli.planning import (
    GlobalPlannerOptions,
    LatticeOptions,
    LocalPlanner,
    Mobility,
    NoPathError,
    VehicleEnvelope,
    cloud_to_world,
    plan,
)
from rollocli.vehicle import Mode


def main() -> None:
    """Run the benchmark and print the medians."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    profile = load_profile()
    envelope = VehicleEnvelope.from_profile(profile)

    print("global planner: A* on the 10 x 8 m serpentine course, 0.1 m map, lattice build included")
    for obstacles in (True, False):
        m = OccupancyMap.from_boxes(serpentine(obstacles), BOUNDS, 0.1)
        view = MapView.build(m, envelope.rolling_radius_m, envelope.rolling_height_m)
        for mobility in Mobility:
            for stride in (2, 1):
                opts = GlobalPlannerOptions(
                    mobility=mobility, lattice=LatticeOptions(stride=stride)
                )
                times: list[float] = []
                try:
                    for _ in range(args.repeat):
                        path = plan(view, START_M, Mode.ROLLING, GOAL_M, profile, options=opts)
                        times.append(path.planning_time_s)
                except NoPathError:
                    label = f"obstacles={obstacles!s:5} {mobility.value:9} {stride * 0.1:.1f} m"
                    print(f"  {label}: no path")
                    continue
                print(
                    f"  obstacles={obstacles!s:5} {mobility.value:9} {stride * 0.1:.1f} m: "
                    f"median {1e3 * float(np.median(times)):6.2f} ms, {path.expanded:5d} expanded, "
                    f"{path.length_m:5.1f} m ({path.rolling_distance_m:4.1f} rolled, "
                    f"{path.flying_distance_m:4.1f} flown, {path.takeoffs} take-offs), "
                    f"{path.estimated_energy_j / 1e3:6.1f} kJ"
                )

    print("local planner: one cycle, KD-tree over one scan + local-map voxels")
    boxes = serpentine(True)
    planner = LocalPlanner(profile)
    q = np.array([0.0, 0.0, 0.0, 1.0])
    for mode, p in ((Mode.ROLLING, (3.0, 0.7, 0.2)), (Mode.FLYING, (4.0, 1.95, 0.9))):
        pose = np.array(p)
        cloud = scan_at(p, boxes, profile.sensors.lidar.mount_height_m)
        world = cloud_to_world(cloud.points_body_m, pose, q)
        local = LocalMap(pose)
        local.add_boxes(boxes)  # a well-observed local window
        build_ms = median_ms(lambda: planner.obstacles(world, local, pose, mode), args.repeat)  # noqa: B023
        obstacles = planner.obstacles(world, local, pose, mode)
        goal = pose + np.array([2.0, 0.3, 0.0])
        v = np.array([0.3, 0.0, 0.0])

        def cycle() -> None:
            planner.select(pose, v, 0.0, mode, goal, obstacles=obstacles)  # noqa: B023

        cycle_ms = median_ms(cycle, args.repeat * 5)
        result = planner.select(pose, v, 0.0, mode, goal, obstacles=obstacles)
        print(
            f"  {mode.value:8}: {result.trajectories.count} primitives × "
            f"{result.query_m.shape[1]} query points, tree over {obstacles.points_m.shape[0]} "
            f"points: build median {build_ms:5.2f} ms, cycle median {cycle_ms:5.2f} ms"
        )


if __name__ == "__main__":
    main()
