"""Where a mission's energy goes: per phase of the motion, from the plant's ground truth.

Runs a mission in the plant (``run_mission``, the same run ``rollo sim`` makes) and splits the
controller-rate trace into phases by what the vehicle did, not by what it was told:

* ``straight``: rolling, moving (≥ 0.08 m/s), yaw rate below 0.25 rad/s;
* ``arc``: rolling, moving, turning at ≥ 0.25 rad/s;
* ``spot turn``: rolling, slower than 0.08 m/s, turning at ≥ 0.15 rad/s;
* ``stopped``: rolling, slow and not turning (waiting at a goal, a take-off spot, braking);
* ``take-off``, ``landing`` (the landed hold included), ``flying`` (the hops).

Prints per phase the time, energy, share of the run's energy, mean power and mean collective
thrust, then what the mission estimate (``rollo plan``'s, on the map the run starts with) gives
the same phase — ``rolling`` is straight, arc and stopped together, the estimate's rolling
stretches without their turns on the spot — and the run's error against it, then the totals.
The shares are what to attack first; the per-phase errors say which rule of the estimate is
off. Run:
``nice -n 10 python bench/energy_phases.py [--mission test_course] [--seeds 1] [--no-obstacles]
[--mobility hybrid|fly-only] [--jobs J]``; with several seeds it prints the mean per phase.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from typing import Any, ClassVar

import numpy as np

import rollocli.simulation.mission as sim_mission
from rollocli.autonomy.estimate import estimate_mission
from rollocli.config import load_mission, load_profile
from rollocli.geometry import yaw_from_quat_xyzw
from rollocli.simulation.session import SimSession

PHASES = ("straight", "arc", "spot turn", "stopped", "take-off", "landing", "flying")
#: The estimate's phases (``MissionEstimate.phases``) and the run's phases each one prices.
PLAN_PHASES = {
    "rolling": ("straight", "arc", "stopped"),
    "spot turn": ("spot turn",),
    "take-off": ("take-off",),
    "flying": ("flying",),
    "landing": ("landing",),
}
MOVING_M_S = 0.08
SPOT_RATE_RAD_S = 0.15
ARC_RATE_RAD_S = 0.25


class _KeptSession(SimSession):
    """A SimSession whose trace outlives ``close`` (the bench reads it after the run)."""

    last: ClassVar[dict[str, Any]] = {}

    def close(self) -> None:
        _KeptSession.last = {"arrays": self.trace.arrays(), "mode": list(self.trace.mode)}
        super().close()


def phases(arrays: dict[str, Any], modes: list[str], end_s: float) -> list[str]:
    """The phase of each controller-rate sample (see the module docstring)."""
    t = np.asarray(arrays["t_s"], dtype=float)
    v = np.hypot(arrays["v_world_m_s"][:, 0], arrays["v_world_m_s"][:, 1])
    yaw = np.unwrap([yaw_from_quat_xyzw(q) for q in arrays["q_wb_xyzw"]])
    rate = np.abs(np.gradient(yaw, t)) if len(t) > 1 else np.zeros(len(t))
    # 0.1 s mean: the estimate-free truth is clean, but a yaw wobble is not a turn.
    rate = np.convolve(rate, np.ones(5) / 5.0, mode="same")
    out = []
    for i, mode in enumerate(modes):
        if mode == "taking_off":
            out.append("take-off")
        elif mode == "landing":
            out.append("landing")
        elif mode == "flying":
            out.append("flying")
        elif v[i] < MOVING_M_S:
            out.append("spot turn" if rate[i] >= SPOT_RATE_RAD_S else "stopped")
        else:
            out.append("arc" if rate[i] >= ARC_RATE_RAD_S else "straight")
    del end_s
    return out


def one(job: tuple[str, int, dict[str, Any]]) -> dict[str, Any]:
    """Run one seed; return the per-phase time, energy and thrust, and the run's totals."""
    mission_name, seed, overrides = job
    profile = load_profile()
    mission = load_mission(mission_name, **overrides)
    sim_mission.SimSession = _KeptSession  # type: ignore[attr-defined]
    r = sim_mission.run_mission(profile, mission, seed=seed)
    plan = estimate_mission(mission, profile, boxes_known=False).phases
    kept = _KeptSession.last
    arrays, modes = kept["arrays"], kept["mode"]
    t = np.asarray(arrays["t_s"], dtype=float)
    dt = np.diff(np.append(t, r.time_s))
    power = np.asarray(arrays["power_w"], dtype=float)
    thrust = np.asarray(arrays["thrust_n"], dtype=float).sum(axis=1)
    labels = np.asarray(phases(arrays, modes, r.time_s))
    sampled = float((power * dt).sum())
    per: dict[str, dict[str, float]] = {}
    for name in PHASES:
        m = labels == name
        time_s = float(dt[m].sum())
        energy = float((power * dt)[m].sum()) * (r.energy_j / sampled if sampled > 0 else 1.0)
        mean_f = float((thrust * dt)[m].sum() / time_s) if time_s > 0 else 0.0
        per[name] = {"time_s": time_s, "energy_j": energy, "thrust_n": mean_f}
    return {
        "seed": seed,
        "outcome": r.outcome.value,
        "energy_j": r.energy_j,
        "distance_m": r.distance_m,
        "time_s": r.time_s,
        "takeoffs": r.takeoffs,
        "collisions": r.collisions,
        "predicted_j": r.predicted_energy_j,
        "per": per,
        "plan": {name: list(plan.get(name, (0.0, 0.0))) for name in PLAN_PHASES},
    }


def main() -> None:
    """Run the seeds and print the per-phase table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mission", default="test_course")
    parser.add_argument("--seeds", type=int, default=1, help="seeds 0 … N-1 (default 1)")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--no-obstacles", action="store_true", help="remove the obstacles")
    parser.add_argument("--mobility", choices=("hybrid", "fly-only", "roll-only"))
    args = parser.parse_args()
    overrides: dict[str, Any] = {}
    if args.no_obstacles:
        overrides["obstacles"] = False
    if args.mobility:
        overrides["mobility"] = args.mobility
    jobs = [
        (args.mission, s, overrides) for s in range(args.first_seed, args.first_seed + args.seeds)
    ]
    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            runs = list(pool.map(one, jobs))
    else:
        runs = [one(j) for j in jobs]
    for r in runs:
        err = ""
        if r["predicted_j"]:
            err = f", plan {100 * (r['energy_j'] - r['predicted_j']) / r['predicted_j']:+.0f} %"
        print(
            f"seed {r['seed']}: {r['outcome']}, {r['energy_j'] / r['distance_m']:.0f} J/m, "
            f"{r['energy_j'] / 1e3:.2f} kJ, {r['distance_m']:.1f} m, {r['time_s']:.1f} s, "
            f"take-offs {r['takeoffs']}, collisions {r['collisions']}{err}"
        )
    n = len(runs)
    total = sum(r["energy_j"] for r in runs) / n
    print(f"\n{args.mission} {overrides or ''}: mean over {n} seed(s)")
    print(f"{'phase':10s} {'time s':>8s} {'energy J':>9s} {'share':>6s} {'W':>6s} {'thrust N':>8s}")
    for name in PHASES:
        time_s = sum(r["per"][name]["time_s"] for r in runs) / n
        energy = sum(r["per"][name]["energy_j"] for r in runs) / n
        thrust = sum(r["per"][name]["thrust_n"] * r["per"][name]["time_s"] for r in runs)
        thrust /= max(sum(r["per"][name]["time_s"] for r in runs), 1e-9)
        power = energy / time_s if time_s > 0 else 0.0
        print(
            f"{name:10s} {time_s:8.1f} {energy:9.0f} {100 * energy / total:5.1f}% "
            f"{power:6.0f} {thrust:8.1f}"
        )
    dist = sum(r["distance_m"] for r in runs) / n
    time_s = sum(r["time_s"] for r in runs) / n
    print(f"{'total':10s} {time_s:8.1f} {total:9.0f}  {total / dist:.0f} J/m")
    print(
        f"\n{'phase':10s} {'run s':>7s} {'plan s':>7s} {'run J':>8s} {'plan J':>8s} "
        f"{'run/plan':>9s}"
    )
    for name, members in PLAN_PHASES.items():
        run_s = sum(r["per"][m]["time_s"] for r in runs for m in members) / n
        run_j = sum(r["per"][m]["energy_j"] for r in runs for m in members) / n
        plan_s = sum(r["plan"][name][0] for r in runs) / n
        plan_j = sum(r["plan"][name][1] for r in runs) / n
        err = f"{100 * (run_j - plan_j) / plan_j:+8.0f}%" if plan_j > 0 else f"{'-':>9s}"
        print(f"{name:10s} {run_s:7.1f} {plan_s:7.1f} {run_j:8.0f} {plan_j:8.0f} {err}")
    plan_total = sum(sum(j for _, j in r["plan"].values()) for r in runs) / n
    plan_time = sum(sum(t for t, _ in r["plan"].values()) for r in runs) / n
    print(
        f"{'total':10s} {time_s:7.1f} {plan_time:7.1f} {total:8.0f} {plan_total:8.0f} "
        f"{100 * (total - plan_total) / plan_total:+8.0f}%"
    )


if __name__ == "__main__":
    main()
