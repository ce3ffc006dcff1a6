"""The planning figure: the world from above and from the side, rolling blue and flying red."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib as mpl

mpl.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.patches import Polygon, Rectangle
from numpy.typing import NDArray

from rollocli.geometry import Box
from rollocli.plotting.figure import save

__all__ = ["plot_paths"]


def _footprint(box: Box) -> NDArray[np.float64]:
    sx, sy, _ = box.size_m
    c, s = math.cos(box.yaw_rad), math.sin(box.yaw_rad)
    corners = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy]]) / 2.0
    return np.asarray(corners @ np.array([[c, s], [-s, c]]) + np.array(box.center_m[:2]))


def plot_paths(
    path: Path,
    title: str,
    boxes: Sequence[Box],
    tracks: Sequence[tuple[NDArray[np.float64], Sequence[str]]],
    waypoints: Sequence[tuple[float, float]] = (),
) -> Path:
    """Write a PNG: top view and side view (x–z) of the boxes and each track coloured by mode.

    Args:
        path: the PNG to write.
        title: the figure's title.
        boxes: the world (the ceiling is drawn only in the side view).
        tracks: (points (N, 3), modes (N,) "rolling"/"flying"/…) pairs: plans or flown paths.
        waypoints: goals, drawn as circles.
    """
    fig, (top, side) = plt.subplots(
        2, 1, figsize=(8.0, 9.0), dpi=110, gridspec_kw={"height_ratios": [3, 1]}
    )
    # One collection per view (not a patch or a line per box and segment): a 64-tile course
    # has 1 400 boxes, and matplotlib's per-artist cost dominated `rollo plan`.
    tops: list[Polygon] = []
    top_colours: list[str] = []
    sides: list[Rectangle] = []
    side_colours: list[str] = []
    for box in boxes:
        colour = "tab:red" if box.removable else ("0.75" if box.name == "ceiling" else "0.3")
        if box.name != "ceiling":
            tops.append(Polygon(_footprint(box)))
            top_colours.append(colour)
        xs = _footprint(box)[:, 0]
        z0 = box.center_m[2] - box.size_m[2] / 2
        sides.append(Rectangle((xs.min(), z0), xs.max() - xs.min(), box.size_m[2]))
        side_colours.append(colour)
    top.add_collection(PatchCollection(tops, facecolors=top_colours, alpha=0.6, lw=0))
    side.add_collection(PatchCollection(sides, facecolors=side_colours, alpha=0.3, lw=0))
    for points, modes in tracks:
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        flying = np.array([m != "rolling" for m in modes], dtype=bool)
        if len(pts) < 2:
            continue
        colours = ["tab:red" if f else "tab:blue" for f in flying[:-1] | flying[1:]]
        for ax, (i, j) in ((top, (0, 1)), (side, (0, 2))):
            segments = np.stack([pts[:-1][:, [i, j]], pts[1:][:, [i, j]]], axis=1)
            ax.add_collection(LineCollection(list(segments), colors=colours, lw=2))
    for x, y in waypoints:
        top.plot(x, y, "o", color="magenta", ms=6, mfc="none")
    top.set_aspect("equal")
    top.set_title(title)
    top.set_xlabel("x east [m]")
    top.set_ylabel("y north [m]")
    side.set_xlabel("x east [m]")
    side.set_ylabel("z [m]")
    top.plot([], [], color="tab:blue", lw=2, label="rolling")
    top.plot([], [], color="tab:red", lw=2, label="flying")
    top.legend(loc="upper right", fontsize=8)
    side.autoscale()
    top.autoscale()
    top.set_aspect("equal")
    fig.tight_layout()
    return save(fig, path)
