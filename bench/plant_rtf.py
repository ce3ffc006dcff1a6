"""Real-time factor of the plant + emulated autopilot, and the cost of one lidar scan.

Run: ``python bench/plant_rtf.py`` (headless; about half a minute on one core).

Prints, for 20 s simulated of open-loop hover (and of rolling), the real-time factor without the
lidar and with it at its profile rate, and the time per scan of both ray casters (the numpy slab
test and pybullet's rayTestBatch) in an empty world and in a 30-box course.
"""

from __future__ import annotations

import math
import time

import numpy as np

from rollocli.config import load_profile
from rollocli.geometry import Box, quat_from_euler_xyzw
from rollocli.plant import Plant
from rollocli.plant.vehicle import LidarMethod
from rollocli.timing import Scheduler
from rollocli.vehicle import AttitudeTarget, ControlProfile

SIM_S = 20.0


def course(n: int, seed: int = 0) -> list[Box]:
    """Return ``n`` random yawed boxes in a 20 m square (none on the start) plus four walls."""
    rng = np.random.default_rng(seed)
    boxes = [
        Box((10.0, 0.0, 1.0), (0.2, 20.0, 2.0), name="wall"),
        Box((-10.0, 0.0, 1.0), (0.2, 20.0, 2.0), name="wall"),
        Box((0.0, 10.0, 1.0), (20.0, 0.2, 2.0), name="wall"),
        Box((0.0, -10.0, 1.0), (20.0, 0.2, 2.0), name="wall"),
    ]
    while len(boxes) < n:
        x, y = rng.uniform(-9.0, 9.0, 2)
        if math.hypot(x, y) < 1.5:
            continue
        size = (float(rng.uniform(0.3, 1.5)), float(rng.uniform(0.3, 1.5)), 1.0)
        boxes.append(Box((float(x), float(y), 0.5), size, float(rng.uniform(-3.1, 3.1))))
    return boxes


def rtf(rolling: bool, lidar: bool, method: LidarMethod, boxes: list[Box]) -> float:
    """Simulated seconds per wall-clock second of 20 s with a constant attitude target."""
    profile = load_profile()
    if rolling:
        start = None
        q = quat_from_euler_xyzw(0.0, 0.05, 0.0)
        target = AttitudeTarget(
            0.0, (q[0], q[1], q[2], q[3]), 12.6 / 62.5, profile=ControlProfile.ROLLING
        )
    else:
        start = (0.0, 0.0, 1.0)
        target = AttitudeTarget(0.0, (0.0, 0.0, 0.0, 1.0), profile.hover_throttle)
    plant = Plant(profile, boxes, start_p_world_m=start, lidar=lidar, lidar_method=method)
    scheduler = Scheduler(profile.rates.physics_hz)
    plant.register(scheduler)
    plant.send_attitude_target(target)
    t0 = time.perf_counter()
    scheduler.run_until(SIM_S)
    elapsed = time.perf_counter() - t0
    plant.close()
    return SIM_S / elapsed


def scan_ms(method: LidarMethod, boxes: list[Box], repeats: int = 30) -> float:
    """Median CPU milliseconds of one noise-free scan at 1 m height (``time.process_time``, all of
    this process's threads: other load on the machine does not count, pybullet's threads do)."""
    profile = load_profile()
    plant = Plant(profile, boxes, start_p_world_m=(0.0, 0.0, 1.0), lidar=False)
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        plant.lidar_ranges_m(method)
        times.append(time.process_time() - t0)
    plant.close()
    return float(np.median(times)) * 1e3


def main() -> None:
    """Print the numbers."""
    profile = load_profile()
    lid = profile.sensors.lidar
    rays = lid.beams * lid.azimuth_steps
    world = course(30)
    print(f"plant + emulated autopilot, {SIM_S:.0f} s simulated at {profile.rates.physics_hz:g} Hz")
    print(f"  hover, no lidar                         RTF {rtf(False, False, 'numpy', []):6.1f}x")
    print(f"  rolling, no lidar                       RTF {rtf(True, False, 'numpy', []):6.1f}x")
    methods: tuple[LidarMethod, ...] = ("numpy", "bullet")
    for method in methods:
        value = rtf(False, True, method, world)
        print(
            f"  hover, lidar {lid.rate_hz:g} Hz ({rays} rays, {method:6s}, 30 boxes) "
            f"RTF {value:6.1f}x"
        )
    print(f"lidar scan, {rays} rays, median of 30 (CPU time)")
    for label, boxes in (("empty world", []), ("30 boxes", world)):
        for method in methods:
            print(f"  {label:12s} {method:6s} {scan_ms(method, boxes):7.2f} ms")


if __name__ == "__main__":
    main()
