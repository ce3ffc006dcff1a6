"""PNG figures of a sweep (``rollo sweep report --plot DIR``; Agg backend).

Two kinds: the energy-per-metre distribution of each group (every run a dot, over a box plot), and
the energy of every run against each swept value, so a trend and its scatter show together.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib as mpl

mpl.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from rollocli.plotting.figure import plot_folder, save_in_folder

__all__ = ["plot_sweep"]


def plot_sweep(
    rows: Sequence[Mapping[str, Any]], reports: Sequence[Any], out_dir: Path
) -> list[Path]:
    """Write ``energy_per_metre.png`` and one ``energy_vs_<param>.png`` per swept value.

    Args:
        rows: the results table's rows.
        reports: the groups (:class:`rollocli.sweep.GroupReport`), for their order.
        out_dir: the folder (created).

    Returns:
        The files written (none when no run reached its goal).
    """
    plot_folder(out_dir)
    ok = [r for r in rows if r["status"] == "ok" and r["energy_per_metre_j_m"] is not None]
    written: list[Path] = []
    names = [g.group for g in reports]
    data = [[float(r["energy_per_metre_j_m"]) for r in ok if r["group"] == n] for n in names]
    if any(data):
        fig, ax = plt.subplots(figsize=(max(6.0, 1.2 * len(names) + 2), 4.5))
        kept = [(n, d) for n, d in zip(names, data, strict=True) if d]
        ax.boxplot([d for _, d in kept], showfliers=False)
        rng = np.random.default_rng(0)  # jitter only: the same picture every time
        for i, (_, d) in enumerate(kept, start=1):
            ax.scatter(i + rng.uniform(-0.12, 0.12, len(d)), d, s=10, alpha=0.7)
        ax.set_xticks(range(1, len(kept) + 1), [n for n, _ in kept], rotation=20, ha="right")
        ax.set(ylabel="energy per metre, J/m", title="energy per metre per group (every run)")
        fig.tight_layout()
        written.append(save_in_folder(fig, out_dir / "energy_per_metre.png"))
    params: dict[str, list[tuple[Any, float, bool]]] = {}
    for r in rows:
        if r["status"] != "ok" or r["energy_j"] is None:
            continue
        for name, value in json.loads(r["params"] or "{}").items():
            params.setdefault(name, []).append(
                (value, float(r["energy_j"]), r["outcome"] == "goal_reached")
            )
    for name, points in params.items():
        fig, ax = plt.subplots(figsize=(6.5, 4.5))
        labels = sorted({str(v) for v, _, _ in points})
        numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v, _, _ in points)

        def x_of(v: Any, numeric: bool = numeric, labels: list[str] = labels) -> float:
            return float(v) if numeric else float(labels.index(str(v)))

        for reached, colour, label in (
            (True, "tab:blue", "goal reached"),
            (False, "tab:red", "not"),
        ):
            pts = [(x_of(v), e / 1000) for v, e, g in points if g is reached]
            if pts:
                xs, ys = zip(*pts, strict=True)
                ax.scatter(xs, ys, s=12, color=colour, label=label, alpha=0.8)
        if not numeric:
            ax.set_xticks(range(len(labels)), labels)
        ax.set(xlabel=name, ylabel="energy, kJ", title=f"energy against {name}")
        ax.legend()
        fig.tight_layout()
        safe = "".join(c if c.isalnum() or c in "._-" else "_" for c in name)
        written.append(save_in_folder(fig, out_dir / f"energy_vs_{safe}.png"))
    return written
