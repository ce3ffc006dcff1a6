"""PNG figures of an analysed run (imported only for ``--plot``; Agg backend)."""

from __future__ import annotations

from pathlib import Path

import matplotlib as mpl

mpl.use("Agg")

import matplotlib.pyplot as plt
import numpy as np

from rollocli.analysis.energy import gap_limit_s, power_segments, total_power
from rollocli.analysis.report import Report
from rollocli.plotting.figure import plot_folder, save_in_folder

__all__ = ["plot_compare", "plot_report"]

COLOURS = {
    "rolling": "tab:green",
    "flying": "tab:red",
    "transition": "tab:orange",
    "idle": "tab:blue",
    "": "tab:gray",
}


def plot_report(report: Report, out_dir: str | Path) -> list[Path]:
    """Write power against time by mode, energy and power against distance, and the path.

    Returns:
        The PNG files written (a figure whose data the log lacks is left out).
    """
    folder = plot_folder(out_dir)
    data, modes = report.data, report.modes
    if data is None:
        return []
    stem = Path(data.path).name.replace(".", "_")
    written: list[Path] = []
    t_p, p_w = total_power(data.batteries)
    mode_p = modes.at(t_p) if modes is not None else np.array([""] * len(t_p))
    if np.isfinite(p_w).any():
        fig, ax = plt.subplots(figsize=(9, 4))
        for name, colour in COLOURS.items():
            mask = mode_p == name
            if mask.any():
                ax.scatter(t_p[mask], p_w[mask], s=4, color=colour, label=name or "unknown")
        ax.set(xlabel="time, s", ylabel="power, W", title=f"{data.path}: power by mode")
        ax.legend(loc="best")
        ax.grid(alpha=0.3)
        written.append(save_in_folder(fig, folder / f"{stem}_power_time.png"))
    track = data.track
    if track is not None and np.isfinite(track.p_enu_m[:, :2]).any() and np.isfinite(p_w).any():
        ok = np.isfinite(track.p_enu_m[:, 0]) & np.isfinite(track.p_enu_m[:, 1])
        step = np.hypot(*np.diff(track.p_enu_m[ok, :2], axis=0).T)
        dist = np.concatenate([[0.0], np.cumsum(step)])
        d_at_p = np.interp(t_p, track.t_s[ok], dist)
        seg = power_segments(t_p, p_w, gap_limit_s(t_p))
        e_cum = np.interp(t_p, seg.t1_s, np.cumsum(seg.value)) if len(seg.t1_s) else 0 * t_p
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
        top.plot(d_at_p, e_cum / 3600.0, color="k")
        top.set(ylabel="energy, Wh", title=f"{data.path}: energy and power against distance")
        for name, colour in COLOURS.items():
            mask = mode_p == name
            if mask.any():
                bottom.scatter(d_at_p[mask], p_w[mask], s=4, color=colour, label=name or "unknown")
        bottom.set(xlabel="distance travelled, m", ylabel="power, W")
        bottom.legend(loc="best")
        for axis in (top, bottom):
            axis.grid(alpha=0.3)
        written.append(save_in_folder(fig, folder / f"{stem}_energy_distance.png"))
    if track is not None and np.isfinite(track.p_enu_m[:, :2]).any():
        mode_t = modes.at(track.t_s) if modes is not None else np.array([""] * len(track.t_s))
        fig, ax = plt.subplots(figsize=(6, 6))
        for name, colour in COLOURS.items():
            mask = mode_t == name
            if mask.any():
                ax.scatter(
                    track.p_enu_m[mask, 0],
                    track.p_enu_m[mask, 1],
                    s=3,
                    color=colour,
                    label=name or "unknown",
                )
        ax.set(xlabel="east, m", ylabel="north, m", title=f"{data.path}: path by mode")
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(loc="best")
        ax.grid(alpha=0.3)
        written.append(save_in_folder(fig, folder / f"{stem}_path.png"))
    return written


def plot_compare(reports: list[Report], out_dir: str | Path) -> Path:
    """Write mean power and energy per metre per mode of several runs side by side."""
    folder = plot_folder(out_dir)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    names = [Path(str(r.source["path"])).name for r in reports]
    x = np.arange(len(reports))
    width = 0.27
    panels = (
        (left, "mean_power_w", "mean power, W"),
        (right, "energy_per_metre_j_m", "energy per metre, J/m"),
    )
    for k, mode in enumerate(("rolling", "flying", "transition")):
        for axis, field, _ in panels:
            values = [
                getattr(r.per_mode[mode], field) if mode in r.per_mode else None for r in reports
            ]
            axis.bar(
                x + k * width,
                [np.nan if v is None else v for v in values],
                width,
                color=COLOURS[mode],
                label=mode,
            )
    for axis, _, label in panels:
        axis.set_xticks(x + width, names, rotation=20, ha="right")
        axis.set_ylabel(label)
        axis.grid(alpha=0.3, axis="y")
        axis.legend(loc="best")
    fig.tight_layout()
    return save_in_folder(fig, folder / "compare.png")
