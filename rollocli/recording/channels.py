"""Every channel rollo records: its topic, its typed record and (for Foxglove's) its schema name.

rollo's own messages are the :class:`~rollocli.recording.records.Record` dataclasses below; their
JSON Schemas are generated from them. Field names carry units and frames (``p_world_m`` is the
ENU position in metres, ``q_wb_xyzw`` the body-to-world quaternion, scalar last); an unknown value
is ``null``. Readers rely on these names: change a message only by adding a ``.v2`` record.

The 3D view's channels use Foxglove's well-known schemas, taken from Foxglove's published package
(:mod:`rollocli.recording.foxglove`); :data:`FOXGLOVE_CHANNELS` names them.

This module is the single place where topics and schemas are declared: the writer, the
autonomy's plan channels, the tuner's step channel and every reader take them from here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Annotated, Literal

from rollocli.recording.records import Record, Spread

__all__ = [
    "CHANNELS",
    "FOXGLOVE_CHANNELS",
    "RECORDS",
    "TOPIC_ATTITUDE_SETPOINT",
    "TOPIC_BATTERY",
    "TOPIC_CONTROL_TERMS",
    "TOPIC_EVENTS",
    "TOPIC_HEIGHT_DOWN",
    "TOPIC_HEIGHT_UP",
    "TOPIC_IMU",
    "TOPIC_LIDAR",
    "TOPIC_LOCAL_PLAN",
    "TOPIC_MAP",
    "TOPIC_MODE",
    "TOPIC_MOTION_SETPOINT",
    "TOPIC_MOTORS",
    "TOPIC_PATH",
    "TOPIC_POSE",
    "TOPIC_POSE_ESTIMATE",
    "TOPIC_SCENE",
    "TOPIC_STATE_ESTIMATE",
    "TOPIC_STATE_TRUTH",
    "TOPIC_TF",
    "TOPIC_TUNE_STEP",
    "TOPIC_WHEELS",
    "AttitudeTargetRecord",
    "BatteryRecord",
    "ControlTermsRecord",
    "EventRecord",
    "HybridPathRecord",
    "ImuRecord",
    "LocalPlanRecord",
    "ModeRecord",
    "MotionSetpointRecord",
    "MotorsRecord",
    "RangeRecord",
    "StateRecord",
    "TuneStepRecord",
    "WheelsRecord",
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
TOPIC_PATH = "/rollo/plan/global"
TOPIC_LOCAL_PLAN = "/rollo/plan/local"
TOPIC_TUNE_STEP = "/rollo/tune/step"
# Foxglove well-known schemas (see rollocli.recording.foxglove).
TOPIC_TF = "/tf"
TOPIC_POSE = "/rollo/pose"
TOPIC_POSE_ESTIMATE = "/rollo/pose/estimate"
TOPIC_LIDAR = "/rollo/lidar"
TOPIC_MAP = "/rollo/map"
TOPIC_SCENE = "/rollo/scene"

MobilityMode = Literal["rolling", "taking_off", "flying", "landing"]
Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Vec4 = tuple[float, float, float, float]


class BatteryRecord(Record):
    """Battery pack as a power module reports it."""

    voltage_v: Annotated[float, "pack voltage, V"]
    current_a: Annotated[float | None, "current, A, positive discharging; null if unknown"]
    power_w: Annotated[float | None, "electrical power V·I, W; null if unknown"]
    soc: Annotated[float | None, "state of charge 0..1; null if unknown"]


class ModeRecord(Record):
    """Mobility state of the hybrid mode manager."""

    mode: Annotated[MobilityMode, "the mode manager's state"]


class StateRecord(Record):
    """Vehicle state: FLU body in the ENU world, quaternion scalar last."""

    p_world_m: Annotated[Vec3, "position, ENU world, m"]
    v_world_m_s: Annotated[Vec3, "velocity, ENU world, m/s"]
    q_wb_xyzw: Annotated[Vec4, "attitude, body to world, x y z w"]
    w_body_rad_s: Annotated[Vec3, "angular rate, FLU body, rad/s"]
    valid: Annotated[bool, "false while localization is lost"]


class AttitudeTargetRecord(Record):
    """The set-point sent across the autopilot boundary."""

    q_wb_xyzw: Annotated[Vec4, "desired attitude, body to world, x y z w"]
    throttle: Annotated[float, "collective thrust, 0..1 of full thrust"]
    yaw_rate_rad_s: Annotated[float | None, "yaw-rate feed-forward, rad/s, ENU"]
    profile: Annotated[Literal["flying", "rolling"], "which attitude law the autopilot runs"]


class MotionSetpointRecord(Record):
    """Position, velocity and acceleration the motion controller tracks."""

    p_world_m: Annotated[Vec3, "position, ENU world, m"]
    v_world_m_s: Annotated[Vec3, "velocity, ENU world, m/s"]
    a_world_m_s2: Annotated[Vec3, "acceleration, ENU world, m/s²"]
    yaw_rad: Annotated[float | None, "heading, ENU, rad; null if free"]
    mode: Annotated[MobilityMode, "the mode the set-point is for"]


class ControlTermsRecord(Record):
    """Controller internals: any named numbers (errors, P/I/D terms)."""

    terms: Annotated[Mapping[str, float | None], Spread("a named number (null when not finite)")]


class MotorsRecord(Record):
    """Rotor thrusts (after the motor lag) and the mixer's commands, N, rotors 0..3."""

    thrust_n: Annotated[Vec4, "actual rotor thrust, N"]
    command_n: Annotated[Vec4, "commanded rotor thrust, N"]


class ImuRecord(Record):
    """Body-frame gyro and specific force."""

    gyro_body_rad_s: Annotated[Vec3, "angular rate, FLU body, rad/s"]
    accel_body_m_s2: Annotated[Vec3, "specific force, FLU body, m/s²"]


class RangeRecord(Record):
    """One height-sensor sample."""

    range_m: Annotated[float | None, "range, m; null when out of range"]


class WheelsRecord(Record):
    """Wheel encoders, left then right."""

    angle_rad: Annotated[Vec2, "accumulated wheel angle, rad"]
    rate_rad_s: Annotated[Vec2, "wheel rate, rad/s"]


class EventRecord(Record):
    """Something that happened once: a mode change, a failure, a collision."""

    kind: Annotated[str, "mode, failure, collision, supervisor, autonomy, ..."]
    text: Annotated[str, "what happened, one line"]


class HybridPathRecord(Record):
    """The global planner's path: nodes with the mode each is reached in, and its estimates."""

    points_m: Annotated[tuple[tuple[float, ...], ...], "path nodes x, y, z, ENU world, m"]
    modes: Annotated[tuple[str, ...], "mode of each node"]
    estimated_energy_j: Annotated[float, "energy at the nominal speeds, J"]
    length_m: Annotated[float, "path length, m"]
    planning_time_s: Annotated[float, "wall time the planner took, s"]


class LocalPlanRecord(Record):
    """One local-planner cycle: the goal, each primitive's end point and cost, the chosen one."""

    mode: Annotated[str, "mode the primitives were made for"]
    goal_m: Annotated[tuple[float, ...], "local goal, ENU world, m"]
    goal_mode: Annotated[str, "mode at the local goal"]
    end_points_m: Annotated[tuple[tuple[float, ...], ...], "end point of each primitive, m"]
    cost: Annotated[tuple[float, ...], "cost of each primitive (capped at 1e6)"]
    best: Annotated[int, "index of the chosen primitive"]


class TuneStepRecord(Record):
    """The set-point of a ``rollo tune step-response`` experiment, every controller cycle."""

    axis: Annotated[Literal["pitch", "velocity", "yaw", "altitude"], "the stepped axis"]
    setpoint: Annotated[float, "set-point in the axis's SI unit (rad, m/s, m)"]


CHANNELS: dict[str, type[Record]] = {
    TOPIC_BATTERY: BatteryRecord,
    TOPIC_MODE: ModeRecord,
    TOPIC_STATE_TRUTH: StateRecord,
    TOPIC_STATE_ESTIMATE: StateRecord,
    TOPIC_ATTITUDE_SETPOINT: AttitudeTargetRecord,
    TOPIC_MOTION_SETPOINT: MotionSetpointRecord,
    TOPIC_CONTROL_TERMS: ControlTermsRecord,
    TOPIC_MOTORS: MotorsRecord,
    TOPIC_IMU: ImuRecord,
    TOPIC_HEIGHT_DOWN: RangeRecord,
    TOPIC_HEIGHT_UP: RangeRecord,
    TOPIC_WHEELS: WheelsRecord,
    TOPIC_EVENTS: EventRecord,
    TOPIC_PATH: HybridPathRecord,
    TOPIC_LOCAL_PLAN: LocalPlanRecord,
    TOPIC_TUNE_STEP: TuneStepRecord,
}
"""rollo's own channels: topic → the record its messages are."""

RECORDS: dict[str, type[Record]] = {r.SCHEMA_NAME: r for r in CHANNELS.values()}
"""rollo's records by schema name (``rollo.State.v1``)."""

FOXGLOVE_CHANNELS: dict[str, str] = {
    TOPIC_TF: "foxglove.FrameTransforms",
    TOPIC_POSE: "foxglove.PoseInFrame",
    TOPIC_POSE_ESTIMATE: "foxglove.PoseInFrame",
    TOPIC_LIDAR: "foxglove.PointCloud",
    TOPIC_MAP: "foxglove.VoxelGrid",
    TOPIC_SCENE: "foxglove.SceneUpdate",
}
"""The 3D view's channels: topic → Foxglove well-known schema name."""
