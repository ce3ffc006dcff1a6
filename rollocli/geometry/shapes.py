"""Shapes of the world: axis-aligned-in-yaw boxes (walls, obstacles, platforms, ceilings)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Box"]


@dataclass(frozen=True)
class Box:
    """A solid box standing in the world (ENU).

    Attributes:
        center_m: centre of the box (x, y, z), metres.
        size_m: full extents along the box's own x, y, z, metres.
        yaw_rad: rotation about world z.
        name: what it is (``wall``, ``obstacle-1``, ``ceiling``), for logs and pictures.
        removable: one of the mission's removable obstacles.
    """

    center_m: tuple[float, float, float]
    size_m: tuple[float, float, float]
    yaw_rad: float = 0.0
    name: str = "box"
    removable: bool = False
