"""Foxglove well-known schemas (JSON encoding) and builders for the messages rollo writes.

The schemas follow foxglove/schemas (``schemas/jsonschema/*.json``): Foxglove recognises a channel
by the schema *name* (``foxglove.PointCloud``) and decodes the JSON by its field names. Times are
``{"sec", "nsec"}``; binary fields are base64 strings (Foxglove's JSON convention). Only the
primitives rollo draws are spelled out in ``foxglove.SceneUpdate``; the others are listed as arrays
of objects so the schema stays valid for everything Foxglove accepts.

Frames: ``map`` is the world (truth), ``odom`` the estimator's world, ``base_link`` the FLU body.
``map → odom`` is the estimator's error (drift), so a drifting estimate is visible in the 3D panel.
"""

from __future__ import annotations

import base64
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.geometry import Box, quat_multiply_xyzw, quat_rotate_xyzw

__all__ = [
    "FOXGLOVE_SCHEMAS",
    "FRAME_BASE_LINK",
    "FRAME_MAP",
    "FRAME_ODOM",
    "VehicleShape",
    "frame_transforms",
    "point_cloud",
    "pose_in_frame",
    "scene_update",
    "time_of",
    "vehicle_entity",
    "world_entity",
]

FRAME_MAP = "map"
FRAME_ODOM = "odom"
FRAME_BASE_LINK = "base_link"

FLOAT32 = 7  # foxglove.NumericType.FLOAT32

# --- schema building blocks -------------------------------------------------------------------


def _n(description: str) -> dict[str, Any]:
    return {"type": "number", "description": description}


def _time(description: str) -> dict[str, Any]:
    return {
        "type": "object",
        "title": "time",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
        "description": description,
    }


def _duration(description: str) -> dict[str, Any]:
    return {
        "type": "object",
        "title": "duration",
        "properties": {
            "sec": {"type": "integer"},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
        },
        "description": description,
    }


def _xyz(title: str, description: str) -> dict[str, Any]:
    return {
        "title": title,
        "description": description,
        "type": "object",
        "properties": {axis: _n(f"{axis} coordinate") for axis in "xyz"},
    }


def _quaternion(description: str) -> dict[str, Any]:
    return {
        "title": "foxglove.Quaternion",
        "description": description,
        "type": "object",
        "properties": {c: _n(f"{c} value") for c in "xyzw"},
    }


def _pose(description: str) -> dict[str, Any]:
    return {
        "title": "foxglove.Pose",
        "description": description,
        "type": "object",
        "properties": {
            "position": _xyz("foxglove.Vector3", "Point denoting position in 3D space"),
            "orientation": _quaternion("Quaternion denoting orientation in 3D space"),
        },
    }


def _color(description: str) -> dict[str, Any]:
    return {
        "title": "foxglove.Color",
        "description": description,
        "type": "object",
        "properties": {c: _n(f"{c} value between 0 and 1") for c in "rgba"},
    }


def _array(items: dict[str, Any], description: str) -> dict[str, Any]:
    return {"type": "array", "items": items, "description": description}


def _enum(title: str, values: Sequence[str], description: str) -> dict[str, Any]:
    return {
        "title": title,
        "description": description,
        "oneOf": [{"title": name, "const": i} for i, name in enumerate(values)],
    }


def _object(title: str, description: str, properties: dict[str, Any]) -> dict[str, Any]:
    return {"title": title, "description": description, "type": "object", "properties": properties}


def _top(title: str, description: str, properties: dict[str, Any]) -> dict[str, Any]:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        **_object(title, description, properties),
    }


_FRAME_TRANSFORM = _object(
    "foxglove.FrameTransform",
    "A transform between two reference frames in 3D space",
    {
        "timestamp": _time("Timestamp of transform"),
        "parent_frame_id": {"type": "string", "description": "Name of the parent frame"},
        "child_frame_id": {"type": "string", "description": "Name of the child frame"},
        "translation": _xyz("foxglove.Vector3", "Translation component of the transform"),
        "rotation": _quaternion("Rotation component of the transform"),
    },
)

_POINT_CLOUD_FIELD = _object(
    "foxglove.PackedElementField",
    "A field present within each element in a byte array of packed elements.",
    {
        "name": {"type": "string", "description": "Name of the field"},
        "offset": {"type": "integer", "minimum": 0, "description": "Byte offset of the field"},
        "type": _enum(
            "foxglove.NumericType",
            [
                "UNKNOWN",
                "UINT8",
                "INT8",
                "UINT16",
                "INT16",
                "UINT32",
                "INT32",
                "FLOAT32",
                "FLOAT64",
            ],
            "Type of data in the field. Integers are stored using little-endian byte order.",
        ),
    },
)

_CUBE = _object(
    "foxglove.CubePrimitive",
    "A primitive representing a cube or rectangular prism",
    {
        "pose": _pose("Position of the center of the cube and orientation of the cube"),
        "size": _xyz("foxglove.Vector3", "Size of the cube along each axis"),
        "color": _color("Color of the cube"),
    },
)

_CYLINDER = _object(
    "foxglove.CylinderPrimitive",
    "A primitive representing a cylinder, elliptic cylinder, or truncated cone",
    {
        "pose": _pose("Center of the cylinder; the flat faces are perpendicular to the z-axis."),
        "size": _xyz("foxglove.Vector3", "Size of the cylinder's bounding box"),
        "bottom_scale": _n("0-1, ratio of the bottom face diameter to the bounding box"),
        "top_scale": _n("0-1, ratio of the top face diameter to the bounding box"),
        "color": _color("Color of the cylinder"),
    },
)

_SPHERE = _object(
    "foxglove.SpherePrimitive",
    "A primitive representing a sphere or ellipsoid",
    {
        "pose": _pose("Position of the center of the sphere and orientation of the sphere"),
        "size": _xyz("foxglove.Vector3", "Size (diameter) of the sphere along each axis"),
        "color": _color("Color of the sphere"),
    },
)

_ARROW = _object(
    "foxglove.ArrowPrimitive",
    "A primitive representing an arrow",
    {
        "pose": _pose("Position of the arrow's tail and orientation of the arrow (+x)"),
        "shaft_length": _n("Length of the arrow shaft"),
        "shaft_diameter": _n("Diameter of the arrow shaft"),
        "head_length": _n("Length of the arrow head"),
        "head_diameter": _n("Diameter of the arrow head"),
        "color": _color("Color of the arrow"),
    },
)

_LINE = _object(
    "foxglove.LinePrimitive",
    "A primitive representing a series of points connected by lines",
    {
        "type": _enum(
            "foxglove.LineType",
            ["LINE_STRIP", "LINE_LOOP", "LINE_LIST"],
            "Drawing primitive to use for lines",
        ),
        "pose": _pose("Origin of lines relative to reference frame"),
        "thickness": _n("Line thickness"),
        "scale_invariant": {"type": "boolean", "description": "thickness in screen pixels"},
        "points": _array(_xyz("foxglove.Point3", "A point in 3D space"), "Points along the line"),
        "color": _color("Solid color to use for the whole line"),
        "colors": _array(_color("A color in RGBA format"), "Per-point colors"),
        "indices": _array({"type": "integer", "minimum": 0}, "Indices into points and colors"),
    },
)

_TEXT = _object(
    "foxglove.TextPrimitive",
    "A primitive representing a text label",
    {
        "pose": _pose("Position of the center of the text box and orientation of the text"),
        "billboard": {"type": "boolean", "description": "Whether the text always faces the camera"},
        "font_size": _n("Font size (height of one line of text)"),
        "scale_invariant": {"type": "boolean", "description": "font_size in screen pixels"},
        "color": _color("Color of the text"),
        "text": {"type": "string", "description": "Text"},
    },
)

_SCENE_ENTITY = _object(
    "foxglove.SceneEntity",
    "A visual element in a 3D scene; its primitives share one frame of reference.",
    {
        "timestamp": _time("Timestamp of the entity"),
        "frame_id": {"type": "string", "description": "Frame of reference"},
        "id": {"type": "string", "description": "Replaces any prior entity with the same id"},
        "lifetime": _duration("Time after which the entity is removed; zero keeps it"),
        "frame_locked": {"type": "boolean", "description": "Follow frame_id as it moves"},
        "metadata": _array(
            _object(
                "foxglove.KeyValuePair",
                "A key with its associated value",
                {"key": {"type": "string"}, "value": {"type": "string"}},
            ),
            "Additional user-provided metadata associated with the entity",
        ),
        "arrows": _array(_ARROW, "Arrow primitives"),
        "cubes": _array(_CUBE, "Cube primitives"),
        "spheres": _array(_SPHERE, "Sphere primitives"),
        "cylinders": _array(_CYLINDER, "Cylinder primitives"),
        "lines": _array(_LINE, "Line primitives"),
        "triangles": _array({"type": "object"}, "Triangle list primitives"),
        "texts": _array(_TEXT, "Text primitives"),
        "models": _array({"type": "object"}, "Model primitives"),
    },
)

FOXGLOVE_SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransforms": _top(
        "foxglove.FrameTransforms",
        "An array of FrameTransform messages",
        {"transforms": _array(_FRAME_TRANSFORM, "Array of transforms")},
    ),
    "foxglove.PoseInFrame": _top(
        "foxglove.PoseInFrame",
        "A timestamped pose for an object or reference frame in 3D space",
        {
            "timestamp": _time("Timestamp of pose"),
            "frame_id": {"type": "string", "description": "Frame of reference for the pose"},
            "pose": _pose("Pose in 3D space"),
        },
    ),
    "foxglove.PointCloud": _top(
        "foxglove.PointCloud",
        "A collection of N-dimensional points",
        {
            "timestamp": _time("Timestamp of point cloud"),
            "frame_id": {"type": "string", "description": "Frame of reference"},
            "pose": _pose("The origin of the point cloud relative to the frame of reference"),
            "point_stride": {
                "type": "integer",
                "minimum": 0,
                "description": "Number of bytes between points in the data",
            },
            "fields": _array(_POINT_CLOUD_FIELD, "Fields in data"),
            "data": {
                "type": "string",
                "contentEncoding": "base64",
                "description": "Point data, interpreted using fields",
            },
        },
    ),
    "foxglove.VoxelGrid": _top(
        "foxglove.VoxelGrid",
        "A 3D grid of data",
        {
            "timestamp": _time("Timestamp of grid"),
            "frame_id": {"type": "string", "description": "Frame of reference"},
            "pose": _pose("Origin of grid's corner relative to frame of reference"),
            "row_count": {"type": "integer", "minimum": 0, "description": "Number of grid rows"},
            "column_count": {
                "type": "integer",
                "minimum": 0,
                "description": "Number of grid columns",
            },
            "cell_size": _xyz("foxglove.Vector3", "Size of single grid cell along x, y, z"),
            "slice_stride": {
                "type": "integer",
                "minimum": 0,
                "description": "Number of bytes between depth slices in data",
            },
            "row_stride": {
                "type": "integer",
                "minimum": 0,
                "description": "Number of bytes between rows in data",
            },
            "cell_stride": {
                "type": "integer",
                "minimum": 0,
                "description": "Number of bytes between cells within a row in data",
            },
            "fields": _array(_POINT_CLOUD_FIELD, "Fields in data"),
            "data": {
                "type": "string",
                "contentEncoding": "base64",
                "description": "Grid cell data, interpreted using fields, in depth-major order",
            },
        },
    ),
    "foxglove.SceneUpdate": _top(
        "foxglove.SceneUpdate",
        "An update to the entities displayed in a 3D scene",
        {
            "deletions": _array(
                _object(
                    "foxglove.SceneEntityDeletion",
                    "Command to remove previously published entities",
                    {
                        "timestamp": _time("Only matching entities earlier than this go"),
                        "type": _enum(
                            "foxglove.SceneEntityDeletionType",
                            ["MATCHING_ID", "ALL"],
                            "Type of deletion action to perform",
                        ),
                        "id": {"type": "string", "description": "Identifier for MATCHING_ID"},
                    },
                ),
                "Scene entities to delete",
            ),
            "entities": _array(_SCENE_ENTITY, "Scene entities to add or replace"),
        },
    ),
}
"""JSON Schemas of the Foxglove messages rollo writes, by their well-known names."""

# --- message builders -------------------------------------------------------------------------

Vec = NDArray[np.float64]


def time_of(t_ns: int) -> dict[str, int]:
    """Foxglove time ``{"sec", "nsec"}`` of a time in nanoseconds (non-negative)."""
    sec, nsec = divmod(int(t_ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def voxel_grid(
    t_ns: int,
    origin_m: ArrayLike,
    resolution_m: float,
    cells_xyz: NDArray[np.uint8],
    field: str = "occupancy",
) -> dict[str, Any]:
    """Make a ``foxglove.VoxelGrid`` in ``map`` of a (nx, ny, nz) uint8 grid.

    x runs along columns, y along rows, z along slices.

    Foxglove's layout is depth-major: slice (z), then row (y), then column (x).
    """
    nx, ny, _ = cells_xyz.shape
    data = np.ascontiguousarray(np.transpose(cells_xyz, (2, 1, 0)), dtype=np.uint8)
    return {
        "timestamp": time_of(t_ns),
        "frame_id": FRAME_MAP,
        "pose": _pose_of(origin_m, _IDENTITY),
        "row_count": int(ny),
        "column_count": int(nx),
        "cell_size": {"x": resolution_m, "y": resolution_m, "z": resolution_m},
        "slice_stride": int(nx * ny),
        "row_stride": int(nx),
        "cell_stride": 1,
        "fields": [{"name": field, "offset": 0, "type": 1}],  # 1 = UINT8
        "data": base64.b64encode(data.tobytes()).decode("ascii"),
    }


def _vector3(v: ArrayLike) -> dict[str, float]:
    x, y, z = (float(c) for c in np.asarray(v, dtype=float))
    return {"x": x, "y": y, "z": z}


def _quat(q_xyzw: ArrayLike) -> dict[str, float]:
    x, y, z, w = (float(c) for c in np.asarray(q_xyzw, dtype=float))
    return {"x": x, "y": y, "z": z, "w": w}


def _pose_of(p_m: ArrayLike, q_xyzw: ArrayLike) -> dict[str, Any]:
    return {"position": _vector3(p_m), "orientation": _quat(q_xyzw)}


def _conjugate(q_xyzw: ArrayLike) -> Vec:
    q = np.asarray(q_xyzw, dtype=float)
    return np.array([-q[0], -q[1], -q[2], q[3]])


def _transform(
    t_ns: int, parent: str, child: str, p_m: ArrayLike, q_xyzw: ArrayLike
) -> dict[str, Any]:
    return {
        "timestamp": time_of(t_ns),
        "parent_frame_id": parent,
        "child_frame_id": child,
        "translation": _vector3(p_m),
        "rotation": _quat(q_xyzw),
    }


def frame_transforms(
    t_ns: int,
    estimate_p_m: ArrayLike,
    estimate_q_xyzw: ArrayLike,
    truth_p_m: ArrayLike | None = None,
    truth_q_xyzw: ArrayLike | None = None,
) -> dict[str, Any]:
    """Build the ``/tf`` tree map → odom → base_link.

    odom → base_link is the estimate; map → odom is ``T_truth · T_estimate⁻¹`` (the estimator's
    error), so base_link sits at the true pose in map. Without truth (hardware) map → odom is
    the identity.

    Args:
        t_ns: time stamp, ns.
        estimate_p_m, estimate_q_xyzw: estimated pose (3,), (4,) scalar last.
        truth_p_m, truth_q_xyzw: true pose, or None.
    """
    q_est = np.asarray(estimate_q_xyzw, dtype=float)
    q_est = q_est / np.linalg.norm(q_est)
    p_est = np.asarray(estimate_p_m, dtype=float)
    if truth_p_m is None or truth_q_xyzw is None:
        q_mo = np.array([0.0, 0.0, 0.0, 1.0])
        p_mo = np.zeros(3)
    else:
        q_true = np.asarray(truth_q_xyzw, dtype=float)
        q_mo = quat_multiply_xyzw(q_true / np.linalg.norm(q_true), _conjugate(q_est))
        p_mo = np.asarray(truth_p_m, dtype=float) - quat_rotate_xyzw(q_mo, p_est)
    return {
        "transforms": [
            _transform(t_ns, FRAME_MAP, FRAME_ODOM, p_mo, q_mo),
            _transform(t_ns, FRAME_ODOM, FRAME_BASE_LINK, p_est, q_est),
        ]
    }


def pose_in_frame(t_ns: int, frame_id: str, p_m: ArrayLike, q_xyzw: ArrayLike) -> dict[str, Any]:
    """Build a ``foxglove.PoseInFrame``: position (3,) m and attitude (4,) scalar last."""
    return {"timestamp": time_of(t_ns), "frame_id": frame_id, "pose": _pose_of(p_m, q_xyzw)}


def point_cloud(t_ns: int, frame_id: str, points_m: ArrayLike) -> dict[str, Any]:
    """Build a ``foxglove.PointCloud`` of (N, 3) points: packed float32 x, y, z, stride 12."""
    points = np.asarray(points_m, dtype="<f4").reshape(-1, 3)
    return {
        "timestamp": time_of(t_ns),
        "frame_id": frame_id,
        "pose": _pose_of((0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0)),
        "point_stride": 12,
        "fields": [
            {"name": "x", "offset": 0, "type": FLOAT32},
            {"name": "y", "offset": 4, "type": FLOAT32},
            {"name": "z", "offset": 8, "type": FLOAT32},
        ],
        "data": base64.b64encode(np.ascontiguousarray(points).tobytes()).decode("ascii"),
    }


@dataclass(frozen=True)
class VehicleShape:
    """What the 3D scene draws of the vehicle: the body box and (optionally) two wheels.

    Attributes:
        body_size_m: body box x, y, z, centred on base_link.
        wheel_radius_m, wheel_width_m: wheel size; radius 0 draws no wheels.
        track_m: distance between the wheel mid-planes, along body y.
    """

    body_size_m: tuple[float, float, float]
    wheel_radius_m: float = 0.0
    wheel_width_m: float = 0.0
    track_m: float = 0.0

    @classmethod
    def from_profile(cls, profile: Any) -> VehicleShape:
        """Take the shape from a :class:`rollocli.config.Profile` (frame and wheels)."""
        body = tuple(float(v) for v in profile.frame.body_size_m)
        if not profile.has_wheels:
            return cls((body[0], body[1], body[2]))
        wheels = profile.wheels
        return cls(
            (body[0], body[1], body[2]),
            float(wheels.radius_m),
            float(wheels.width_m),
            float(wheels.track_m),
        )


_IDENTITY = (0.0, 0.0, 0.0, 1.0)
# Cylinders stand along z; the wheel axle is body y: turn them 90° about x.
_Q_AXLE_Y = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))
_ZERO_DURATION = {"sec": 0, "nsec": 0}


def _rgba(r: float, g: float, b: float, a: float) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def vehicle_entity(t_ns: int, shape: VehicleShape) -> dict[str, Any]:
    """Build the scene entity of the vehicle in base_link (frame-locked, so it follows /tf)."""
    cylinders = []
    if shape.wheel_radius_m > 0.0:
        diameter = 2.0 * shape.wheel_radius_m
        for side in (1.0, -1.0):
            cylinders.append(
                {
                    "pose": _pose_of((0.0, side * shape.track_m / 2.0, 0.0), _Q_AXLE_Y),
                    "size": _vector3((diameter, diameter, shape.wheel_width_m)),
                    "bottom_scale": 1.0,
                    "top_scale": 1.0,
                    "color": _rgba(0.15, 0.15, 0.15, 0.8),
                }
            )
    return {
        "timestamp": time_of(t_ns),
        "frame_id": FRAME_BASE_LINK,
        "id": "vehicle",
        "lifetime": _ZERO_DURATION,
        "frame_locked": True,
        "metadata": [],
        "cubes": [
            {
                "pose": _pose_of((0.0, 0.0, 0.0), _IDENTITY),
                "size": _vector3(shape.body_size_m),
                "color": _rgba(0.9, 0.45, 0.1, 0.9),
            }
        ],
        "cylinders": cylinders,
    }


def world_entity(t_ns: int, boxes: Sequence[Box]) -> dict[str, Any]:
    """Build the scene entity of the world's boxes in map (removable obstacles in red)."""
    cubes = []
    for box in boxes:
        half = box.yaw_rad / 2.0
        color = _rgba(0.8, 0.2, 0.2, 0.6) if box.removable else _rgba(0.6, 0.6, 0.65, 0.5)
        cubes.append(
            {
                "pose": _pose_of(box.center_m, (0.0, 0.0, math.sin(half), math.cos(half))),
                "size": _vector3(box.size_m),
                "color": color,
            }
        )
    return {
        "timestamp": time_of(t_ns),
        "frame_id": FRAME_MAP,
        "id": "world",
        "lifetime": _ZERO_DURATION,
        "frame_locked": False,
        "metadata": [{"key": "names", "value": ",".join(box.name for box in boxes)}],
        "cubes": cubes,
    }


_ROLLING_BLUE = (0.1, 0.35, 0.95, 1.0)
_FLYING_RED = (0.9, 0.15, 0.15, 1.0)


def path_entity(t_ns: int, points_m: ArrayLike, flying: Sequence[bool]) -> dict[str, Any]:
    """Build the global path as a line strip in map: rolling blue, flying red (the paper's)."""
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    colors = [_rgba(*(_FLYING_RED if f else _ROLLING_BLUE)) for f in flying]
    return {
        "timestamp": time_of(t_ns),
        "frame_id": FRAME_MAP,
        "id": "global_path",
        "lifetime": _ZERO_DURATION,
        "frame_locked": False,
        "metadata": [],
        "lines": [
            {
                "type": 0,  # LINE_STRIP
                "pose": _pose_of((0.0, 0.0, 0.0), _IDENTITY),
                "thickness": 0.04,
                "scale_invariant": False,
                "points": [_vector3(p) for p in pts],
                "color": _rgba(*_ROLLING_BLUE),
                "colors": colors,
                "indices": [],
            }
        ],
    }


def primitives_entity(
    t_ns: int,
    curves_m: ArrayLike,
    kind: Sequence[str],
    best: int,
    goal_m: ArrayLike,
) -> dict[str, Any]:
    """Build the local planner's primitives and local goal in map, coloured as the paper's figure.

    Args:
        t_ns: time.
        curves_m: (P, Q, 3) points along each primitive.
        kind: per primitive ``collision`` (red), ``near`` (dark red) or ``free`` (dark green);
            the best one is bright green.
        best: index of the chosen primitive.
        goal_m: (3,) the local goal (a pink sphere).
    """
    curves = np.asarray(curves_m, dtype=float)
    palette = {
        "collision": (0.95, 0.1, 0.1, 0.5),
        "near": (0.5, 0.05, 0.05, 0.6),
        "free": (0.05, 0.45, 0.1, 0.6),
    }
    lines = []
    for i, curve in enumerate(curves):
        color = (0.2, 1.0, 0.2, 1.0) if i == best else palette.get(kind[i], palette["free"])
        lines.append(
            {
                "type": 0,  # LINE_STRIP
                "pose": _pose_of((0.0, 0.0, 0.0), _IDENTITY),
                "thickness": 0.03 if i == best else 0.01,
                "scale_invariant": False,
                "points": [_vector3(p) for p in curve],
                "color": _rgba(*color),
                "colors": [],
                "indices": [],
            }
        )
    return {
        "timestamp": time_of(t_ns),
        "frame_id": FRAME_MAP,
        "id": "local_plan",
        "lifetime": _ZERO_DURATION,
        "frame_locked": False,
        "metadata": [],
        "lines": lines,
        "spheres": [
            {
                "pose": _pose_of(goal_m, _IDENTITY),
                "size": {"x": 0.15, "y": 0.15, "z": 0.15},
                "color": _rgba(1.0, 0.4, 0.8, 0.9),
            }
        ],
    }


def scene_update(*entities: dict[str, Any]) -> dict[str, Any]:
    """Wrap scene entities into a ``foxglove.SceneUpdate`` (no deletions)."""
    return {"deletions": [], "entities": list(entities)}
