"""Benchmark: one full lap of the test course with the whole stack, as real-time factor on one core.

Run: ``python bench/lap_speed.py [--seed 0] [--only "obstacles in"] [--repeat N]``. For each of
the paper's three experiments (``rollo sim test_course`` with the obstacles out, in — the hybrid
lap: lidar, mapping, A* at 2 Hz, primitives at 10 Hz — and fly-only) it prints the simulated time,
the CPU time of this process (``time.process_time``: other load on the machine does not count,
although a loaded machine still slows a process through shared caches), their ratio (the
real-time factor on one core; issue 10's target for the hybrid lap is ≥ 10×), the outcome and
energy (so that a speed change can be checked to leave the run bit for bit alone), and the CPU
milliseconds per simulated second of each scheduler task, largest first; for the hybrid lap,
whether the target is met (on the least CPU of the repeats).
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict

from rollocli.config import load_mission, load_profile
from rollocli.simulation.mission import run_mission
from rollocli.timing import Scheduler

#: Issue 10 item 4: the hybrid lap (obstacles in) at least this many times real time on one core.
HYBRID_TARGET = 10.0

EXPERIMENTS: dict[str, dict[str, object]] = {
    "obstacles out": {"obstacles": False},
    "obstacles in": {"obstacles": True},
    "fly-only": {"obstacles": True, "mobility": "fly-only"},
}


class _TimedScheduler:
    """Scheduler.step with each task's CPU time added up (patched in for one run)."""

    def __init__(self) -> None:
        self.spent: dict[str, float] = defaultdict(float)
        self._original = Scheduler.step

    def __enter__(self) -> _TimedScheduler:
        spent = self.spent

        def step(scheduler: Scheduler) -> None:
            t_s = scheduler.time_s
            for task in scheduler.tasks:
                if scheduler.tick % task.period_ticks == task.offset_ticks:
                    start = time.process_time()
                    task.callback(t_s)
                    spent[task.name] += time.process_time() - start
                    task.calls += 1
            scheduler.tick += 1

        Scheduler.step = step  # type: ignore[method-assign, assignment]
        return self

    def __exit__(self, *exc: object) -> None:
        Scheduler.step = self._original  # type: ignore[method-assign]


def main() -> None:
    """Run the laps and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--only", choices=sorted(EXPERIMENTS), default=None)
    parser.add_argument(
        "--repeat",
        type=int,
        default=1,
        help="run each lap N times and keep the least CPU, in all and per task (the machine's "
        "other load only ever adds to a process's CPU time)",
    )
    args = parser.parse_args()
    profile = load_profile()
    for name, overrides in EXPERIMENTS.items():
        if args.only is not None and name != args.only:
            continue
        mission = load_mission("test_course", **overrides)  # type: ignore[arg-type]
        cpus: list[float] = []
        least: dict[str, float] = {}
        for _ in range(max(1, args.repeat)):
            with _TimedScheduler() as timed:
                cpu0 = time.process_time()
                result = run_mission(profile, mission, seed=args.seed)
                cpus.append(time.process_time() - cpu0)
            for task, spent in timed.spent.items():
                least[task] = min(least.get(task, spent), spent)
        cpu = min(cpus)
        runs = (
            ""
            if len(cpus) == 1
            else f" (least of {len(cpus)} runs: " + ", ".join(f"{c:.2f}" for c in cpus) + " s)"
        )
        print(
            f"{name}: {result.time_s:.1f} s simulated in {cpu:.2f} s CPU = "
            f"{result.time_s / cpu:.2f}x real time on one core ({result.outcome.value}, "
            f"{result.takeoffs} take-offs, {result.energy_j!r} J){runs}"
        )
        shares = sorted(least.items(), key=lambda kv: -kv[1])
        print(
            "  CPU ms per simulated second: "
            + ", ".join(f"{task} {1e3 * s / result.time_s:.1f}" for task, s in shares if s > 0)
        )
        if name == "obstacles in":
            factor = result.time_s / cpu
            met = "met" if factor >= HYBRID_TARGET else "NOT met"
            print(f"  target >= {HYBRID_TARGET:g}x for the hybrid lap (issue 10 item 4): {met}")


if __name__ == "__main__":
    main()
