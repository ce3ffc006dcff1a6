"""Energy per metre against speed, one curve per way of moving (``bench/speed_energy.py``).

The picture users expect of a hybrid vehicle: J/m falls with speed while the constant
avionics power is spread over more metres, then rises (flying: drag) or stops at a limit
(rolling: the profile's speed cap). Each curve's least point is marked.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib as mpl

mpl.use("Agg")
import matplotlib.pyplot as plt

from rollocli.plotting.figure import save

__all__ = ["plot_speed_energy"]


def plot_speed_energy(
    path: Path,
    curves: Mapping[str, Sequence[tuple[float, float]]],
    *,
    title: str = "energy per metre against speed",
    limits_m_s: Mapping[str, float] | None = None,
) -> Path:
    """Write a PNG of J/m against speed, a log-scaled J/m axis, minima marked.

    Args:
        path: the PNG to write.
        curves: label → (speed m/s, energy per metre J/m) points, in speed order.
        title: the figure's title.
        limits_m_s: label → a speed limit drawn as a dotted vertical line (the profile's caps).

    Returns:
        ``path``.
    """
    fig, ax = plt.subplots(figsize=(8.0, 5.0), dpi=110)
    for label, points in curves.items():
        if not points:
            continue
        v = [p[0] for p in points]
        e = [p[1] for p in points]
        (line,) = ax.plot(v, e, marker="o", ms=3, label=label)
        i = min(range(len(e)), key=e.__getitem__)
        ax.plot([v[i]], [e[i]], marker="*", ms=14, color=line.get_color())
        ax.annotate(
            f"{e[i]:.0f} J/m at {v[i]:.2f} m/s",
            (v[i], e[i]),
            textcoords="offset points",
            xytext=(6, -14),
            fontsize=8,
            color=line.get_color(),
        )
    for label, speed in (limits_m_s or {}).items():
        ax.axvline(speed, ls=":", color="0.4")
        ax.annotate(
            label,
            (speed, 0.98),
            xycoords=("data", "axes fraction"),
            fontsize=7,
            rotation=90,
            va="top",
            ha="right",
            color="0.3",
        )
    ax.set_yscale("log")
    ax.set_xlabel("speed, m/s")
    ax.set_ylabel("energy per metre, J/m")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return save(fig, path)
