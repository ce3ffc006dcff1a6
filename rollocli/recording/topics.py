"""rollo's own channels: fixed topic names, versioned schema names and their JSON Schemas.

Every rollo message is a JSON object with ``t_s`` (simulated or vehicle time, seconds) and fields
whose names carry their units and frames. Vectors are JSON arrays (``p_world_m`` has 3 numbers,
``q_wb_xyzw`` 4, scalar last). An unknown value is ``null``. Readers (``rollo analyse``) rely on
these names; change a message only by adding a ``.v2`` schema.
"""

from __future__ import annotations

import json
from typing import Any

__all__ = [
    "ROLLO_SCHEMAS",
    "TOPIC_ATTITUDE_SETPOINT",
    "TOPIC_BATTERY",
    "TOPIC_CONTROL_TERMS",
    "TOPIC_EVENTS",
    "TOPIC_HEIGHT_DOWN",
    "TOPIC_HEIGHT_UP",
    "TOPIC_IMU",
    "TOPIC_LIDAR",
    "TOPIC_MAP",
    "TOPIC_MODE",
    "TOPIC_MOTION_SETPOINT",
    "TOPIC_MOTORS",
    "TOPIC_POSE",
    "TOPIC_POSE_ESTIMATE",
    "TOPIC_SCENE",
    "TOPIC_STATE_ESTIMATE",
    "TOPIC_STATE_TRUTH",
    "TOPIC_TF",
    "TOPIC_WHEELS",
    "schema_text",
]

TOPIC_BATTERY = "/rollo/battery"
TOPIC_MODE = "/rollo/mode"
TOPIC_STATE_TRUTH = "/rollo/state/truth"
TOPIC_STATE_ESTIMATE = "/rollo/state/estimate"
TOPIC_ATTITUDE_SETPOINT = "/rollo/setpoint/attitude"
TOPIC_MOTION_SETPOINT = "/rollo/setpoint/motion"
TOPIC_CONTROL_TERMS = "/rollo/control/terms"
TOPIC_MOTORS = "/rollo/motors"
TOPIC_IMU = "/rollo/sensors/imu"
TOPIC_HEIGHT_DOWN = "/rollo/sensors/height_down"
TOPIC_HEIGHT_UP = "/rollo/sensors/height_up"
TOPIC_WHEELS = "/rollo/sensors/wheels"
TOPIC_EVENTS = "/rollo/events"
# Foxglove well-known schemas (see rollocli.recording.foxglove).
TOPIC_TF = "/tf"
TOPIC_POSE = "/rollo/pose"
TOPIC_POSE_ESTIMATE = "/rollo/pose/estimate"
TOPIC_LIDAR = "/rollo/lidar"
TOPIC_MAP = "/rollo/map"
TOPIC_SCENE = "/rollo/scene"

_MODES = ["rolling", "taking_off", "flying", "landing"]


def _number(description: str) -> dict[str, Any]:
    return {"type": "number", "description": description}


def _nullable(description: str) -> dict[str, Any]:
    return {"type": ["number", "null"], "description": description}


def _vector(n: int, description: str) -> dict[str, Any]:
    return {
        "type": "array",
        "items": {"type": "number"},
        "minItems": n,
        "maxItems": n,
        "description": description,
    }


def _message(name: str, description: str, properties: dict[str, Any]) -> dict[str, Any]:
    properties = {"t_s": _number("time of the sample, seconds"), **properties}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": name,
        "description": description,
        "type": "object",
        "properties": properties,
        "required": list(properties),
    }


def _state(name: str) -> dict[str, Any]:
    return _message(
        name,
        "Vehicle state: FLU body in the ENU world, quaternion scalar last.",
        {
            "p_world_m": _vector(3, "position, ENU world, m"),
            "v_world_m_s": _vector(3, "velocity, ENU world, m/s"),
            "q_wb_xyzw": _vector(4, "attitude, body to world, x y z w"),
            "w_body_rad_s": _vector(3, "angular rate, FLU body, rad/s"),
            "valid": {"type": "boolean", "description": "false while localization is lost"},
        },
    )


def _build() -> dict[str, dict[str, Any]]:
    return {
        "rollo.Battery.v1": _message(
            "rollo.Battery.v1",
            "Battery pack as a power module reports it.",
            {
                "voltage_v": _number("pack voltage, V"),
                "current_a": _nullable("current, A, positive discharging; null if unknown"),
                "power_w": _nullable("electrical power V·I, W; null if unknown"),
                "soc": _nullable("state of charge 0..1; null if unknown"),
            },
        ),
        "rollo.Mode.v1": _message(
            "rollo.Mode.v1",
            "Mobility state of the hybrid mode manager.",
            {"mode": {"type": "string", "enum": _MODES}},
        ),
        "rollo.State.v1": _state("rollo.State.v1"),
        "rollo.AttitudeTarget.v1": _message(
            "rollo.AttitudeTarget.v1",
            "The set-point sent across the autopilot boundary.",
            {
                "q_wb_xyzw": _vector(4, "desired attitude, body to world, x y z w"),
                "throttle": _number("collective thrust, 0..1 of full thrust"),
                "yaw_rate_rad_s": _nullable("yaw-rate feed-forward, rad/s, ENU"),
                "profile": {"type": "string", "enum": ["flying", "rolling"]},
            },
        ),
        "rollo.MotionSetpoint.v1": _message(
            "rollo.MotionSetpoint.v1",
            "Position, velocity and acceleration the motion controller tracks.",
            {
                "p_world_m": _vector(3, "position, ENU world, m"),
                "v_world_m_s": _vector(3, "velocity, ENU world, m/s"),
                "a_world_m_s2": _vector(3, "acceleration, ENU world, m/s²"),
                "yaw_rad": _nullable("heading, ENU, rad; null if free"),
                "mode": {"type": "string", "enum": _MODES},
            },
        ),
        "rollo.ControlTerms.v1": {
            "$schema": "https://json-schema.org/draft/2020-12/schema",
            "title": "rollo.ControlTerms.v1",
            "description": "Controller internals: any named numbers (errors, P/I/D terms).",
            "type": "object",
            "properties": {"t_s": _number("time of the sample, seconds")},
            "required": ["t_s"],
            "additionalProperties": {"type": ["number", "null"]},
        },
        "rollo.Motors.v1": _message(
            "rollo.Motors.v1",
            "Rotor thrusts (after the motor lag) and the mixer's commands, N, rotors 0..3.",
            {
                "thrust_n": _vector(4, "actual rotor thrust, N"),
                "command_n": _vector(4, "commanded rotor thrust, N"),
            },
        ),
        "rollo.Imu.v1": _message(
            "rollo.Imu.v1",
            "Body-frame gyro and specific force.",
            {
                "gyro_body_rad_s": _vector(3, "angular rate, FLU body, rad/s"),
                "accel_body_m_s2": _vector(3, "specific force, FLU body, m/s²"),
            },
        ),
        "rollo.Range.v1": _message(
            "rollo.Range.v1",
            "One height-sensor sample.",
            {"range_m": _nullable("range, m; null when out of range")},
        ),
        "rollo.Wheels.v1": _message(
            "rollo.Wheels.v1",
            "Wheel encoders, left then right.",
            {
                "angle_rad": _vector(2, "accumulated wheel angle, rad"),
                "rate_rad_s": _vector(2, "wheel rate, rad/s"),
            },
        ),
        "rollo.Event.v1": _message(
            "rollo.Event.v1",
            "Something that happened once: a mode change, a failure, a collision.",
            {
                "kind": {"type": "string", "description": "mode, failure, collision, ..."},
                "text": {"type": "string"},
            },
        ),
    }


ROLLO_SCHEMAS: dict[str, dict[str, Any]] = _build()
"""JSON Schemas of rollo's own messages, by schema name (``rollo.<Name>.v1``)."""


def schema_text(schema: dict[str, Any]) -> bytes:
    """Serialise a JSON Schema the way it is stored in the MCAP schema record."""
    return json.dumps(schema, separators=(",", ":"), ensure_ascii=False).encode()
