"""Real-time factor of the closed loop (plant + emulated autopilot + hybrid controller) on one core.

Prints the factor without the lidar and with the 16-beam lidar at 10 Hz (ray count stated), over a
rolling run in the test course's boxes, and the time per scheduler task. Targets: ≥ 20× without
lidar, ≥ 5× with. Run: ``python bench/realtime.py``.
"""

from __future__ import annotations

import time
from collections import defaultdict

from rollocli.config import load_mission, load_profile
from rollocli.simulation import SimSession
from rollocli.simulation.references import PathReference, as_path

DURATION_S = 30.0


def run(lidar: bool) -> tuple[float, dict[str, float]]:
    profile = load_profile()
    mission = load_mission("test_course", obstacles=False)
    x, y, _ = mission.start_p_world_m
    session = SimSession(
        profile,
        mission.boxes(),
        lidar=lidar,
        start_p_world_m=(x, y, profile.wheels.radius_m),
        start_yaw_rad=mission.start_yaw_rad,
    )
    points = [(x, y, profile.wheels.radius_m)] + [
        (wx, wy, profile.wheels.radius_m) for wx, wy, _ in mission.waypoints()
    ]
    session.control(PathReference(profile, as_path(points), 0.3, t0_s=0.5))
    spent: dict[str, float] = defaultdict(float)
    for task in session.scheduler.tasks:
        inner = task.callback

        def timed(t_s: float, inner=inner, name=task.name) -> None:  # type: ignore[no-untyped-def]
            start = time.perf_counter()
            inner(t_s)
            spent[name] += time.perf_counter() - start

        task.callback = timed
    wall = time.perf_counter()
    session.run(DURATION_S)
    wall = time.perf_counter() - wall
    session.close()
    return DURATION_S / wall, {k: v / wall * 100 for k, v in spent.items()}


def main() -> None:
    profile = load_profile()
    lidar = profile.sensors.lidar
    rays = lidar.beams * lidar.azimuth_steps
    for on in (False, True):
        rtf, shares = run(on)
        label = f"with lidar ({rays} rays/scan, {lidar.rate_hz:g} Hz)" if on else "without lidar"
        target = 5 if on else 20
        print(f"real-time factor {label}: {rtf:.1f}× (target ≥ {target}×)")
        top = sorted(shares.items(), key=lambda kv: -kv[1])[:6]
        print("  time per task: " + ", ".join(f"{k} {v:.0f} %" for k, v in top))


if __name__ == "__main__":
    main()
