"""Step-response figures like the paper's Fig. "Step responses for the pitch, velocity and yaw"."""

from __future__ import annotations

from pathlib import Path

import matplotlib as mpl

mpl.use("Agg")
import matplotlib.pyplot as plt
from numpy.typing import ArrayLike

from rollocli.plotting.figure import save

__all__ = ["plot_step"]


def plot_step(
    path: Path,
    title: str,
    t_s: ArrayLike,
    setpoint: ArrayLike,
    response: ArrayLike,
    unit: str,
    metrics: dict[str, float | None],
) -> Path:
    """Write one PNG: set-point and response against time, with the metrics in the legend."""
    fig, ax = plt.subplots(figsize=(7.0, 3.6), dpi=110)
    ax.plot(t_s, setpoint, "--", color="black", linewidth=1.2, label="set-point")
    ax.plot(t_s, response, color="tab:blue", linewidth=1.6, label="response")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(unit)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    text = "\n".join(
        f"{k.replace('_', ' ')}: {'—' if v is None else f'{v:.3g}'}" for k, v in metrics.items()
    )
    ax.text(
        0.99,
        0.03,
        text,
        transform=ax.transAxes,
        ha="right",
        va="bottom",
        fontsize=8,
        bbox={"boxstyle": "round", "facecolor": "white", "alpha": 0.8},
    )
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return save(fig, path)
