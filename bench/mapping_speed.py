"""Benchmark: one lidar scan into the occupancy map, and the distance transform at map rate.

Run: ``python bench/mapping_speed.py [--repeat N]``. Prints medians in milliseconds of CPU time,
and for the scan into the maps as a run does it (window still) also the least, against issue 10
item 4's target of 3 ms (met or NOT met).
``--scans N`` only integrates N scans (for instruction counts under callgrind, see its help).

The world is a serpentine test course (10 m × 8 m, six 1.2 m corridors joined by hairpins, 1.5 m
walls under a ceiling, three 0.4 m obstacles), built from boxes; the scan is a VLP-16-like
16 × 360 = 5 760-ray scan cast analytically against those boxes (no pybullet). The distance
transform is compared with the optional libraries ``edt`` and ``octomap-python`` (dynamicEDT3D)
when they are importable; rollo depends on neither.
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from rollocli.config import load_profile
from rollocli.geometry import Box
from rollocli.mapping import Bounds, Mapper, MapView, OccupancyMap, obstacle_distance_m
from rollocli.planning import VehicleEnvelope
from rollocli.vehicle import PointCloud

BOUNDS: Bounds = ((0.0, 0.0, 0.0), (10.0, 8.0, 2.0))
START_M = (0.8, 0.7, 0.2)
GOAL_M = (0.8, 7.2, 0.2)


def serpentine(obstacles: bool = True) -> list[Box]:
    """Six 1.2 m corridors joined by hairpins, 1.5 m walls, a ceiling; 0.4 m obstacles if asked."""
    t, h = 0.1, 1.5
    boxes = [
        Box((5.0, 0.05, h / 2), (10.0, t, h), name="wall-south"),
        Box((5.0, 7.85, h / 2), (10.0, t, h), name="wall-north"),
        Box((0.05, 3.95, h / 2), (t, 7.9, h), name="wall-west"),
        Box((9.95, 3.95, h / 2), (t, 7.9, h), name="wall-east"),
        Box((5.0, 3.95, h + 0.05), (10.0, 7.9, 0.1), name="ceiling"),
    ]
    for k in range(1, 6):
        y = t + 1.3 * k - t / 2  # the wall between corridors k - 1 and k
        x = 4.4 if k % 2 else 5.6  # open at the east end, then at the west end, …
        boxes.append(Box((x, y, h / 2), (8.8, t, h), name=f"wall-{k}"))
    if obstacles:
        for n, k in enumerate((1, 3, 5)):
            y = t + 1.3 * k + 0.6
            boxes.append(Box((5.0, y, 0.2), (0.2, 1.2, 0.4), name=f"obstacle-{n}", removable=True))
    return boxes


def lidar_directions(beams: int = 16, azimuths: int = 360) -> NDArray[np.float64]:
    """Unit ray directions (beams × azimuths, 3) of a VLP-16-like lidar, ±15°."""
    el = np.radians(np.linspace(-15.0, 15.0, beams))
    az = np.radians(np.arange(azimuths) * 360.0 / azimuths)
    E, A = np.meshgrid(el, az, indexing="ij")
    return np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], -1).reshape(-1, 3)


def cast(
    origin: NDArray[np.float64], dirs: NDArray[np.float64], boxes: list[Box]
) -> NDArray[np.float64]:
    """Ranges of rays against the floor (z = 0) and axis-aligned boxes (inf: no return)."""
    t_best = np.full(dirs.shape[0], np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = -origin[2] / dirs[:, 2]
        t_best = np.where(t_floor > 0, t_floor, t_best)
        inv = 1.0 / dirs
        for b in boxes:
            lo = np.asarray(b.center_m) - 0.5 * np.asarray(b.size_m)
            hi = np.asarray(b.center_m) + 0.5 * np.asarray(b.size_m)
            t1 = (lo - origin) * inv
            t2 = (hi - origin) * inv
            t_near = np.nanmax(np.minimum(t1, t2), axis=1)
            t_far = np.nanmin(np.maximum(t1, t2), axis=1)
            hit = (t_near <= t_far) & (t_far > 0) & (t_near > 0)
            t_best = np.where(hit & (t_near < t_best), t_near, t_best)
    return t_best


def scan_at(
    p_world_m: tuple[float, float, float],
    boxes: list[Box],
    mount_height_m: float = 0.12,
    noise_m: float = 0.03,
    seed: int = 0,
) -> PointCloud:
    """A 5 760-ray scan in the body frame (level, yaw 0) with ±3 cm range noise."""
    rng = np.random.default_rng(seed)
    dirs = lidar_directions()
    origin = np.asarray(p_world_m) + np.array([0.0, 0.0, mount_height_m])
    r = cast(origin, dirs, boxes)
    ok = np.isfinite(r) & (r > 0.3) & (r < 100.0)
    r = r[ok] + rng.uniform(-noise_m, noise_m, int(ok.sum()))
    pts = dirs[ok] * r[:, None] + np.array([0.0, 0.0, mount_height_m])
    return PointCloud(0.0, pts, ray_count=dirs.shape[0])


#: Issue 10 item 4: one 5 760-ray scan into the run map and the local window, CPU ms.
SCAN_TARGET_MS = 3.0


def times_ms(fn: Callable[[], object], repeat: int) -> list[float]:
    """CPU times of ``repeat`` calls of ``fn`` in milliseconds (one warm-up call first).

    CPU time of this process, not wall time: the machine's other load does not count (though a
    loaded machine still slows a process through shared caches: the least of the runs is the
    figure least touched by it).
    """
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(1e3 * (time.process_time() - t0))
    return times


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    """Median CPU time of ``fn`` in milliseconds (see :func:`times_ms`)."""
    return statistics.median(times_ms(fn, repeat))


def verdict(value: float, target: float, *, at_most: bool = True) -> str:
    """``met`` or ``NOT met`` for a figure against its target."""
    return "met" if (value <= target if at_most else value >= target) else "NOT met"


def main() -> None:
    """Run the benchmark and print the medians."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=50)
    parser.add_argument(
        "--scans",
        type=int,
        default=None,
        help="only integrate this many scans into the run map + local window, print nothing: "
        "run under valgrind --tool=callgrind with 40 and with 0, the difference / 40 is the "
        "instructions per scan, whatever the machine's load",
    )
    args = parser.parse_args()
    profile = load_profile()
    envelope = VehicleEnvelope.from_profile(profile)
    boxes = serpentine()
    q = np.array([0.0, 0.0, 0.0, 1.0])
    poses = [(0.8, 0.7, 0.2), (5.0, 3.3, 0.2), (9.2, 6.0, 0.2), (4.0, 7.2, 0.8)]
    clouds = [scan_at(p, boxes, profile.sensors.lidar.mount_height_m) for p in poses]
    if args.scans is not None:
        counted = Mapper(BOUNDS, profile)
        for k in range(args.scans):
            counted.integrate_scan(clouds[k % len(poses)], poses[k % len(poses)], q)
        return
    n_rays = clouds[0].ray_count
    n_pts = statistics.median(c.points_body_m.shape[0] for c in clouds)

    grid = OccupancyMap(BOUNDS, 0.1)
    i = [0]

    def one_scan() -> None:
        k = i[0] % len(poses)
        i[0] += 1
        grid.integrate_scan(clouds[k].points_body_m, poses[k], q, 0.12)

    print(f"scan: {n_rays} rays ({n_pts:.0f} returns), grid {grid.shape} at 0.1 m")
    print(
        f"  one scan into the 10x8x2 m map      median {median_ms(one_scan, args.repeat):6.2f} ms"
    )
    mapper = Mapper(BOUNDS, profile)

    def both() -> None:
        k = i[0] % len(poses)
        i[0] += 1
        mapper.integrate_scan(clouds[k], poses[k], q)

    print(
        f"  one scan into run map + local window median {median_ms(both, args.repeat):6.2f} ms "
        "(the poses are metres apart: the window re-centres on every scan)"
    )
    # One mapper per pose: the window stays where it is, as it does between scans of a run
    # (it re-centres once the vehicle is a metre off its centre).
    still = [Mapper(BOUNDS, profile) for _ in poses]

    def window_still() -> None:
        k = i[0] % len(poses)
        i[0] += 1
        still[k].integrate_scan(clouds[k], poses[k], q)

    still_ms = times_ms(window_still, args.repeat)
    print(
        f"  the same, window still (as in a run)  median {statistics.median(still_ms):6.2f} ms, "
        f"least {min(still_ms):.2f} ms: target <= {SCAN_TARGET_MS:g} ms "
        f"{verdict(min(still_ms), SCAN_TARGET_MS)} (on the least; the median "
        f"{verdict(statistics.median(still_ms), SCAN_TARGET_MS)})"
    )

    def step() -> None:  # what the pipeline's map task does at 10 Hz
        both()
        k = i[0] % len(poses)
        mapper.integrate_heights(poses[k][2], 1.5 - poses[k][2], poses[k], q)

    print(f"  map step (scan + height sensors)     median {median_ms(step, args.repeat):6.2f} ms")

    known = OccupancyMap.from_boxes(boxes, BOUNDS, 0.1)
    print(f"distance transform on the course grid {known.shape} ({known.size} voxels):")
    edt_ms = median_ms(lambda: obstacle_distance_m(known), args.repeat)
    print(f"  scipy.ndimage.distance_transform_edt  median {edt_ms:6.2f} ms")
    view_ms = median_ms(
        lambda: (
            MapView.build(
                known,
                envelope.rolling_radius_m,
                envelope.rolling_height_m,
                0.15,
                envelope.half_height_m,
            ).flight_distance_m
        ),
        args.repeat,
    )
    print(f"  MapView.build (support + envelope band) median {view_ms:6.2f} ms")
    _compare_libraries(known, args.repeat)


def _compare_libraries(known: OccupancyMap, repeat: int) -> None:
    obstacle = known.obstacle_mask()
    try:
        import edt  # noqa: PLC0415 (optional, comparison only)
    except ImportError:
        print("  edt (seung-lab)                       not installed")
    else:
        ms = median_ms(lambda: edt.edt(~obstacle, anisotropy=(0.1, 0.1, 0.1)), repeat)
        print(f"  edt.edt (seung-lab, C++)              median {ms:6.2f} ms")
    try:
        import octomap  # noqa: PLC0415 (optional, comparison only)
    except ImportError:
        print("  octomap-python (dynamicEDT3D)         not installed")
        return
    tree = octomap.OcTree(0.1)
    pts = known.voxel_centers_m(np.argwhere(obstacle))
    for p in pts:
        tree.updateNode(p, True)
    tree.updateInnerOccupancy()
    lo, hi = known.bounds
    max_dist = 2.0
    gen_ms = median_ms(
        lambda: tree.dynamicEDT_generate(max_dist, np.array(lo), np.array(hi)), max(3, repeat // 10)
    )
    tree.dynamicEDT_generate(max_dist, np.array(lo), np.array(hi))
    # Incremental: a 0.4 m obstacle (a few dozen voxels) appears and disappears.
    block = known.voxel_centers_m(
        np.argwhere(np.ones((2, 12, 4), dtype=bool)) + np.array([20, 20, 1])
    )
    toggle = [True]

    def incremental() -> None:
        for p in block:
            tree.updateNode(p, toggle[0])
        toggle[0] = not toggle[0]
        tree.dynamicEDT_update(True)

    upd_ms = median_ms(incremental, max(6, repeat // 5))
    # Reading the whole grid back, as a planner would need: one query per voxel.
    centres = known.voxel_centers_m(np.argwhere(np.ones(known.shape, dtype=bool)))
    sample = centres[:: max(1, centres.shape[0] // 20000)]
    t0 = time.perf_counter()
    for c in sample:
        tree.dynamicEDT_getDistance(c)
    per_query = (time.perf_counter() - t0) / sample.shape[0]
    full_read_ms = 1e3 * per_query * centres.shape[0]
    print(
        f"  octomap-python dynamicEDT3D generate  median {gen_ms:6.2f} ms, incremental update "
        f"(96 voxels) {upd_ms:.2f} ms, reading every voxel {full_read_ms:.0f} ms "
        f"({1e6 * per_query:.1f} µs each)"
    )


if __name__ == "__main__":
    main()
