"""rollo as a library, without the CLI: load, plan, simulate, read the log back, energy split.

    python examples/python_api.py                      # open_floor, log in runs/api.mcap
    python examples/python_api.py hop_obstacle --out runs/hop.mcap

Every step is the function the CLI calls, so a script can change one part (a profile value, a
mission's obstacles) and keep the rest. Errors are :class:`rollocli.errors.RolloError`
subclasses with a one-line message.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from rollocli.analysis import analyse, hover_power_w
from rollocli.autonomy.estimate import estimate_mission
from rollocli.config import load_mission, load_profile
from rollocli.logs import read_log
from rollocli.simulation.mission import run_mission


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the example; returns the numbers it prints (the test reads them)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mission", nargs="?", default="open_floor", help="bundled name or path")
    parser.add_argument("--profile", default="rollocopter")
    parser.add_argument("--out", type=Path, default=Path("runs/api.mcap"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    profile = load_profile(args.profile)  # validated, frozen dataclasses
    mission = load_mission(args.mission)
    plan = estimate_mission(mission, profile)  # hybrid A* over the mission's known world
    doc = plan.to_json()
    print(
        f"plan: {doc['length_m']:.1f} m, rolled {doc['rolling_distance_m']:.1f} m, flown "
        f"{doc['flying_distance_m']:.1f} m, predicted {plan.energy_j / 1000:.2f} kJ in "
        f"{plan.time_s:.0f} s"
    )

    result = run_mission(profile, mission, seed=args.seed, record_path=args.out)
    print(
        f"sim: {result.outcome.value} after {result.time_s:.1f} s, "
        f"{result.energy_j / 1000:.2f} kJ, {result.distance_m:.2f} m"
    )

    # Read the MCAP back the way `rollo analyse` does and split the energy by mode.
    drone_w = hover_power_w(load_profile("quad-no-wheels"))
    report = analyse(
        read_log(args.out),
        mass_kg=profile.mass.total_kg,
        drone_power_w=drone_w,
        drone_power_source="the quad-no-wheels profile",
    )
    split: dict[str, float] = {}
    for mode, stats in report.per_mode.items():
        split[mode] = stats.energy_j or 0.0
        if stats.time_s:
            print(
                f"  {mode:<10} {stats.time_s:6.1f} s  {split[mode] / 1000:6.2f} kJ  "
                f"{stats.mean_power_w or 0.0:6.1f} W"
            )
    total = report.total.energy_j or 0.0
    print(f"log: {total / 1000:.2f} kJ in all, {report.total.energy_per_metre_j_m or 0.0:.0f} J/m")
    return {
        "outcome": result.outcome.value,
        "sim_energy_j": result.energy_j,
        "log_energy_j": total,
        "split_j": split,
        "predicted_j": plan.energy_j,
    }


if __name__ == "__main__":
    main()
