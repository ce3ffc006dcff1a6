"""Benchmark: hybrid A* on the test-course map, and one local planning cycle.

Run: ``python bench/planning_speed.py [--repeat N]``. Prints medians in milliseconds (CPU time
of this process, so that other load on the machine does not count).

A* runs on the serpentine course of ``bench/mapping_speed.py`` (10 m × 8 m at 0.1 m, 1.2 m
corridors, hairpins, ceiling, three 0.4 m obstacles) from the first corridor to the last: the time
includes building the lattice from the map view (the view itself, EDT + support, is the map-rate
work timed in the mapping bench). The local cycle scores every primitive against a KD-tree over a
simulated 5 760-ray scan plus the local map's occupied voxels near the vehicle; the tree build is
timed apart. Then A* on a 40 × 40 m map (the serpentine tiled 4 × 5), and ``rollo plan`` on the
paper's test course tiled 8 × 8 (36 × 42 m, 64 × 11 solids and the cover: mission checks, map,
A* on every lap leg and the picture), as a separate process: wall and CPU seconds. Each of issue
10 item 4's three targets is printed with ``met`` or ``NOT met``: A* <= 20 ms (the slowest of the
course's medians on the default 0.2 m lattice), A* <= 200 ms on the 40 x 40 m map, the tiled
``rollo plan`` <= 2 s of CPU.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from rollocli.config import load_profile
from rollocli.geometry import Box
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

ROOT = Path(__file__).resolve().parent.parent
# The repo root, so that the mapping bench's scene imports as bench.mapping_speed (run as a script,
# only bench/ itself would be on the path).
sys.path.insert(0, str(ROOT))

from bench.mapping_speed import (  # noqa: E402
    BOUNDS,
    GOAL_M,
    START_M,
    median_ms,
    scan_at,
    serpentine,
)

#: Issue 10 item 4's targets (CPU time): A* on a course-sized map, A* on a 40 x 40 m map, and
#: ``rollo plan`` on the test course tiled 8 x 8, the whole process.
ASTAR_TARGET_MS = 20.0
BIG_ASTAR_TARGET_MS = 200.0
TILED_PLAN_TARGET_S = 2.0


def _verdict(value: float, target: float) -> str:
    return "met" if value <= target else "NOT met"


def main() -> None:
    """Run the benchmark and print the medians."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=30)
    args = parser.parse_args()
    profile = load_profile()
    envelope = VehicleEnvelope.from_profile(profile)

    print("global planner: A* on the 10 x 8 m serpentine course, 0.1 m map, lattice build included")
    worst_ms = 0.0
    for with_obstacles in (True, False):
        m = OccupancyMap.from_boxes(serpentine(with_obstacles), BOUNDS, 0.1)
        view = MapView.build(m, envelope.rolling_radius_m, envelope.rolling_height_m)
        for mobility in Mobility:
            for stride in (2, 1):
                opts = GlobalPlannerOptions(
                    mobility=mobility, lattice=LatticeOptions(stride=stride)
                )
                times: list[float] = []
                try:
                    for _ in range(args.repeat):
                        t0 = time.process_time()
                        path = plan(view, START_M, Mode.ROLLING, GOAL_M, profile, options=opts)
                        times.append(time.process_time() - t0)
                except NoPathError:
                    label = (
                        f"obstacles={with_obstacles!s:5} {mobility.value:9} {stride * 0.1:.1f} m"
                    )
                    print(f"  {label}: no path")
                    continue
                median = 1e3 * float(np.median(times))
                if stride == LatticeOptions().stride:
                    worst_ms = max(worst_ms, median)
                print(
                    f"  obstacles={with_obstacles!s:5} {mobility.value:9} {stride * 0.1:.1f} m: "
                    f"median {median:6.2f} ms, {path.expanded:5d} expanded, "
                    f"{path.length_m:5.1f} m ({path.rolling_distance_m:4.1f} rolled, "
                    f"{path.flying_distance_m:4.1f} flown, {path.takeoffs} take-offs), "
                    f"{path.estimated_energy_j / 1e3:6.1f} kJ"
                )
    print(
        f"  slowest median on the default lattice ({0.1 * LatticeOptions().stride:.1f} m) "
        f"{worst_ms:.2f} ms: target <= {ASTAR_TARGET_MS:g} ms "
        f"{_verdict(worst_ms, ASTAR_TARGET_MS)}"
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

    print("A* on a 40 x 40 m map (the serpentine tiled 4 x 5), lattice build included")
    big = [
        Box(
            (b.center_m[0] + 10.0 * i, b.center_m[1] + 8.0 * j, b.center_m[2]),
            b.size_m,
            name=f"{b.name}-{i}-{j}",
            removable=b.removable,
        )
        for i in range(4)
        for j in range(5)
        for b in serpentine(True)
        if b.name not in ("wall-south", "wall-north", "wall-west", "wall-east")
    ]  # without the tiles' outer walls: one maze of 20 serpentines, open between them
    big_bounds = ((0.0, 0.0, 0.0), (40.0, 40.0, 2.0))
    m = OccupancyMap.from_boxes(big, big_bounds, 0.1)
    view = MapView.build(
        m, envelope.rolling_radius_m, envelope.rolling_height_m, 0.15, envelope.half_height_m
    )
    # Corridor 1 of tile (0, 0) to the last corridor of tile (3, 4): across the whole map.
    goal = (39.2, 39.2, 0.2)
    times = []
    for _ in range(max(3, args.repeat // 10)):
        t0 = time.process_time()
        path = plan(view, START_M, Mode.ROLLING, goal, profile)
        times.append(time.process_time() - t0)
    big_ms = 1e3 * float(np.median(times))
    print(
        f"  hybrid: median {big_ms:6.1f} ms, least {1e3 * min(times):6.1f} ms, {path.expanded} "
        f"expanded, {path.length_m:5.1f} m, {path.takeoffs} take-offs: target <= "
        f"{BIG_ASTAR_TARGET_MS:g} ms {_verdict(big_ms, BIG_ASTAR_TARGET_MS)} (median; on the "
        f"least {_verdict(1e3 * min(times), BIG_ASTAR_TARGET_MS)})"
    )
    tiled_plan()


def tiled_plan() -> None:
    """``rollo plan`` on the test course tiled 8 × 8, as a user runs it (a fresh process)."""
    src = yaml.safe_load((ROOT / "missions" / "test_course.yaml").read_text())
    world = src["world"]
    dx, dy, n = 4.5, 5.2, 8
    walls, obstacles = [], []
    for i in range(n):
        for j in range(n):
            for w in world["walls"]:
                walls.append(
                    {
                        **w,
                        "from_m": [w["from_m"][0] + i * dx, w["from_m"][1] + j * dy],
                        "to_m": [w["to_m"][0] + i * dx, w["to_m"][1] + j * dy],
                    }
                )
            for o in world["obstacles"]:
                obstacles.append(
                    {**o, "center_m": [o["center_m"][0] + i * dx, o["center_m"][1] + j * dy]}
                )
    src["world"] = {
        **world,
        "x_m": [-0.3, n * dx + 0.2],
        "y_m": [-0.3, n * dy + 0.2],
        "walls": walls,
        "obstacles": obstacles,
    }
    src["name"] = "tiled_test_course"
    with tempfile.TemporaryDirectory() as tmp:
        mission = Path(tmp) / "tiled.yaml"
        mission.write_text(yaml.safe_dump(src))
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "rollocli",
                "plan",
                str(mission),
                "--json",
                "--out",
                str(Path(tmp) / "plan.png"),
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    doc = json.loads(out.stdout)
    print(
        f"rollo plan on the test course tiled 8 x 8 ({len(walls) + len(obstacles)} solids): "
        f"{wall:.2f} s wall, {cpu:.2f} s CPU: target <= {TILED_PLAN_TARGET_S:g} s CPU "
        f"{_verdict(cpu, TILED_PLAN_TARGET_S)}; A* and lattices "
        f"{doc['planning_time_s']:.2f} s, {doc['takeoffs']} take-offs"
    )


if __name__ == "__main__":
    main()
