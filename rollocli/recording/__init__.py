"""MCAP recording of a run: the writer, the reader and the channel schemas.

One run writes one MCAP file (:class:`Recorder`); :func:`read_run` reads it back, also after the
run was killed. rollo's own channels are JSON with JSON Schemas named ``rollo.<Name>.v1`` (see
:mod:`rollocli.recording.topics`); the 3D view uses Foxglove's well-known schemas
(:mod:`rollocli.recording.foxglove`).
"""

from rollocli.recording.foxglove import FOXGLOVE_SCHEMAS, VehicleShape
from rollocli.recording.reader import RunLog, read_run
from rollocli.recording.topics import (
    ROLLO_SCHEMAS,
    TOPIC_ATTITUDE_SETPOINT,
    TOPIC_BATTERY,
    TOPIC_CONTROL_TERMS,
    TOPIC_EVENTS,
    TOPIC_HEIGHT_DOWN,
    TOPIC_HEIGHT_UP,
    TOPIC_IMU,
    TOPIC_LIDAR,
    TOPIC_MAP,
    TOPIC_MODE,
    TOPIC_MOTION_SETPOINT,
    TOPIC_MOTORS,
    TOPIC_POSE,
    TOPIC_POSE_ESTIMATE,
    TOPIC_SCENE,
    TOPIC_STATE_ESTIMATE,
    TOPIC_STATE_TRUTH,
    TOPIC_TF,
    TOPIC_WHEELS,
)
from rollocli.recording.writer import MCAP_PROFILE, Recorder

__all__ = [
    "FOXGLOVE_SCHEMAS",
    "MCAP_PROFILE",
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
    "Recorder",
    "RunLog",
    "VehicleShape",
    "read_run",
]
