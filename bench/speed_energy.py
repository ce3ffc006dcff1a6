"""Energy per metre against speed, from the plant: rolling (fixed, adaptive thrust) and flying.

Each point is a short straight run at one reference speed (wheels on the floor, or flying at 1 m):
the mean electrical power over the steady part divided by the mean ground speed there. Rolling
speeds go beyond the profile's 0.6 m/s cap (the cap is lifted for the bench and drawn as a line),
so the curve shows where the cap, not physics, stops the fall of J/m.

Prints the curve and each mode's minimum, writes ``runs/speed_energy.csv`` and
``runs/speed_energy.png`` (``--out DIR`` to change). Run:
``nice -n 10 python bench/speed_energy.py [--quick] [--out DIR]``.

``--course N`` instead runs the test course over seeds 0 … N−1 with the bundled profile's
defaults (adaptive thrust, energy-optimal rolling speed; ``--thrust fixed`` for the paper's
thrust, ``--paper-speed`` for its 0.3 m/s): obstacles out, in (hybrid) and fly-only, printing per
run J/m, take-offs, collisions, rolling mean power against flying power and the plan's energy
against the run's, then the targets of issue 13 (≤ 350 J/m out, fly-only/hybrid ≥ 4×, rolling
≤ 10 % of flying power, plan within 10 %). ``--jobs J`` runs J at a time.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import math
from pathlib import Path
from typing import Literal, TypedDict

import numpy as np

from rollocli.config import Profile, load_profile
from rollocli.simulation import SimSession
from rollocli.simulation.references import PathReference, straight_path
from rollocli.vehicle import Mode

SETTLE_S = 4.0
MEASURE_S = 8.0
ROLL_SPEEDS = (0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0, 1.2)
FLY_SPEEDS = (0.1, 0.3, 0.5, 0.8, 1.0, 1.5, 2.0, 2.5, 3.0)
#: ``controller.rolling.thrust.mode`` (``--thrust``; None keeps the profile's).
ThrustMode = Literal["fixed", "adaptive"]


def _uncapped(profile: Profile, roll_max_m_s: float, fly_max_m_s: float) -> Profile:
    """The profile with the speed caps lifted (the bench measures past them)."""
    c = profile.controller
    rolling = dataclasses.replace(c.rolling, max_velocity_m_s=roll_max_m_s)
    flying = dataclasses.replace(c.flying, max_velocity_xy_m_s=fly_max_m_s)
    return dataclasses.replace(
        profile, controller=dataclasses.replace(c, rolling=rolling, flying=flying)
    )


def measure(
    profile: Profile, mode: Mode, speed_m_s: float, thrust: ThrustMode | None, seed: int
) -> dict[str, float]:
    """Run straight at ``speed_m_s``; return mean power, speed and J/m over the steady part."""
    flying = mode is Mode.FLYING
    z = 1.0 if flying else profile.wheels.radius_m
    session = SimSession(
        profile,
        start_p_world_m=(0.0, 0.0, z) if flying else None,
        initial_mode=mode,
        rolling_thrust_mode=thrust,
        seed=seed,
    )
    length = speed_m_s * (SETTLE_S + MEASURE_S + 2.0) + 2.0
    ref = PathReference(profile, straight_path([0, 0, z], 0.0, length), speed_m_s, mode, t0_s=1.0)
    session.control(ref)
    session.run(1.0 + SETTLE_S + MEASURE_S)
    a = session.trace.arrays()
    session.close()
    steady = a["t_s"] > 1.0 + SETTLE_S
    power = float(a["power_w"][steady].mean())
    speed = float(np.linalg.norm(a["v_world_m_s"][steady, :2], axis=1).mean())
    return {"power_w": power, "speed_m_s": speed, "j_per_m": power / speed}


EXPERIMENTS: dict[str, dict[str, object]] = {
    "obstacles out": {"obstacles": False},
    "obstacles in": {"obstacles": True},
    "fly-only": {"obstacles": True, "mobility": "fly-only"},
}


class CourseRun(TypedDict):
    """One test-course run's figures, as ``course`` prints them."""

    experiment: str
    seed: int
    outcome: str
    j_per_m: float
    energy_j: float
    time_s: float
    takeoffs: int
    collisions: int
    rolling_w: float
    flying_w: float
    predicted_j: float


def course_run(job: tuple[str, int, ThrustMode | None, bool]) -> CourseRun:
    """One test-course experiment on one seed (a process of its own)."""
    from rollocli.config import load_mission  # noqa: PLC0415
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415

    experiment, seed, thrust, paper_speed = job
    profile = load_profile()
    if thrust is not None:
        c = profile.controller
        rolling = dataclasses.replace(
            c.rolling, thrust=dataclasses.replace(c.rolling.thrust, mode=thrust)
        )
        profile = dataclasses.replace(profile, controller=dataclasses.replace(c, rolling=rolling))
    mission = load_mission("test_course", **EXPERIMENTS[experiment])  # type: ignore[arg-type]
    if paper_speed:
        mission = dataclasses.replace(mission, rolling_speed_m_s=0.3)
    r = run_mission(profile, mission, seed=seed)
    roll = r.per_mode["rolling"]
    fly = r.per_mode["flying"]
    return {
        "experiment": experiment,
        "seed": seed,
        "outcome": r.outcome.value,
        "j_per_m": r.energy_per_metre_j_m or float("nan"),
        "energy_j": r.energy_j,
        "time_s": r.time_s,
        "takeoffs": r.takeoffs,
        "collisions": r.collisions,
        "rolling_w": roll.mean_power_w or float("nan"),
        "flying_w": fly.mean_power_w or float("nan"),
        "predicted_j": r.predicted_energy_j or float("nan"),
    }


def course(
    seeds: int,
    jobs: int,
    thrust: ThrustMode | None,
    paper_speed: bool,
    fly_seeds: int | None = None,
    jsonl: Path | None = None,
) -> None:
    """The test-course experiments over seeds, and issue 13's targets.

    ``fly_seeds`` runs fly-only on fewer seeds (its decisions are the same on every seed and
    it takes twice a rolling lap's CPU); ``jsonl`` appends every run as it ends.
    """
    import json  # noqa: PLC0415
    from concurrent.futures import ProcessPoolExecutor  # noqa: PLC0415

    def count(e: str) -> int:
        return seeds if e != "fly-only" or fly_seeds is None else min(fly_seeds, seeds)

    work = [(e, s, thrust, paper_speed) for s in range(seeds) for e in EXPERIMENTS if s < count(e)]
    runs = []
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        for r in pool.map(course_run, work):
            runs.append(r)
            if jsonl is not None:
                with jsonl.open("a") as f:
                    f.write(json.dumps(r) + "\n")
    runs.sort(key=lambda r: (list(EXPERIMENTS).index(str(r["experiment"])), int(r["seed"])))
    print(
        f"{'experiment':14s}{'seed':>5s} {'outcome':13s}{'J/m':>7s}{'kJ':>7s}{'s':>6s}"
        f"{'take-offs':>10s}{'coll.':>6s}{'roll W':>8s}{'fly W':>7s}{'plan':>7s}"
    )
    for r in runs:
        plan_err = (float(r["predicted_j"]) - float(r["energy_j"])) / float(r["energy_j"])
        print(
            f"{r['experiment']:14s}{r['seed']:5d} {r['outcome']:13s}{r['j_per_m']:7.0f}"
            f"{float(r['energy_j']) / 1000:7.2f}{r['time_s']:6.1f}{r['takeoffs']:10d}"
            f"{r['collisions']:6d}{r['rolling_w']:8.1f}{r['flying_w']:7.1f}{plan_err:+7.0%}"
        )

    def per(name: str, key: Literal["j_per_m", "takeoffs", "rolling_w", "flying_w"]) -> list[float]:
        return [float(r[key]) for r in runs if r["experiment"] == name]

    out, hybrid, fly = (per(e, "j_per_m") for e in EXPERIMENTS)

    def mean(xs: list[float]) -> float:
        return sum(xs) / len(xs)

    print()
    print(
        f"obstacles out: {mean(out):.0f} J/m mean, worst {max(out):.0f} (target ≤ 350); "
        f"take-offs {sum(int(t) for t in per('obstacles out', 'takeoffs'))} (target 0)"
    )
    print(
        f"fly-only / hybrid: {mean(fly) / mean(hybrid):.2f}× (target ≥ 4×; "
        f"fly-only {mean(fly):.0f}, hybrid {mean(hybrid):.0f} J/m)"
    )
    flying_w = mean([w for w in per("fly-only", "flying_w") if not math.isnan(w)])
    rolling_w = mean(per("obstacles out", "rolling_w"))
    print(
        f"rolling mean power {rolling_w:.1f} W = {rolling_w / flying_w:.1%} of flying "
        f"{flying_w:.1f} W (target ≤ 10 %)"
    )
    errs = [(float(r["predicted_j"]) - float(r["energy_j"])) / float(r["energy_j"]) for r in runs]
    print(f"plan vs run: {min(errs):+.0%} … {max(errs):+.0%} (target within ±10 %)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="every other speed")
    parser.add_argument("--out", type=Path, default=Path("runs"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--course", type=int, default=0, help="test course over N seeds")
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--thrust", choices=["fixed", "adaptive"], default=None)
    parser.add_argument("--paper-speed", action="store_true", help="roll at the paper's 0.3 m/s")
    parser.add_argument("--fly-seeds", type=int, help="with --course: fly-only on fewer seeds")
    parser.add_argument("--jsonl", type=Path, help="with --course: append every run to this file")
    args = parser.parse_args()
    if args.course:
        course(args.course, args.jobs, args.thrust, args.paper_speed, args.fly_seeds, args.jsonl)
        return
    base = load_profile()
    roll_cap = base.controller.rolling.max_velocity_m_s
    fly_cap = base.controller.flying.max_velocity_xy_m_s
    profile = _uncapped(base, max(ROLL_SPEEDS), max(FLY_SPEEDS))
    step = 2 if args.quick else 1
    series: list[tuple[str, Mode, ThrustMode | None, tuple[float, ...]]] = [
        ("rolling, fixed thrust", Mode.ROLLING, "fixed", ROLL_SPEEDS[::step]),
        ("rolling, adaptive thrust", Mode.ROLLING, "adaptive", ROLL_SPEEDS[::step]),
        ("flying", Mode.FLYING, None, FLY_SPEEDS[::step]),
    ]
    rows: list[dict[str, object]] = []
    curves: dict[str, list[tuple[float, float]]] = {}
    print(f"{'mode':26s}{'ref m/s':>9s}{'speed m/s':>11s}{'power W':>10s}{'J/m':>9s}")
    for label, mode, thrust, speeds in series:
        curves[label] = []
        for v in speeds:
            r = measure(profile, mode, v, thrust, args.seed)
            rows.append({"mode": label, "reference_m_s": v, **r})
            curves[label].append((r["speed_m_s"], r["j_per_m"]))
            print(
                f"{label:26s}{v:9.2f}{r['speed_m_s']:11.3f}{r['power_w']:10.1f}{r['j_per_m']:9.1f}"
            )
    print()
    for label, points in curves.items():
        v, e = min(points, key=lambda p: p[1])
        cap = fly_cap if label == "flying" else roll_cap
        capped = [p for p in points if p[0] <= cap + 0.02]
        vc, ec = min(capped, key=lambda p: p[1]) if capped else (float("nan"), float("nan"))
        print(
            f"{label:26s} minimum {e:7.1f} J/m at {v:.2f} m/s; "
            f"within the profile's {cap:.1f} m/s cap {ec:7.1f} J/m at {vc:.2f} m/s"
        )
    args.out.mkdir(parents=True, exist_ok=True)
    csv_path = args.out / "speed_energy.csv"
    with csv_path.open("w", newline="") as f:
        writer = csv.DictWriter(
            f, fieldnames=["mode", "reference_m_s", "speed_m_s", "power_w", "j_per_m"]
        )
        writer.writeheader()
        writer.writerows(rows)
    from rollocli.plotting.speed import plot_speed_energy  # noqa: PLC0415  (matplotlib on demand)

    png = plot_speed_energy(
        args.out / "speed_energy.png",
        curves,
        title=f"{base.name}: energy per metre against speed (plant, straight runs)",
        limits_m_s={"rolling cap": roll_cap, "flying cap": fly_cap},
    )
    print(f"wrote {csv_path} and {png}")


if __name__ == "__main__":
    main()
