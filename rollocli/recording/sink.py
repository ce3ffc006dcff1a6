"""rollo's channel calls (``battery``, ``state``, ``imu``, …), written once on top of ``write``.

Each call turns the values at hand (numpy arrays, enums, readings) into the channel's typed
record (:mod:`rollocli.recording.channels`) with
:meth:`~rollocli.recording.records.Record.of`, so the widths and types are the record's own, and
hands it to :meth:`Sink.write`. The 3D view's calls (poses, map, lidar, plan) likewise build
Foxglove messages and hand them to :meth:`Sink.write_foxglove`. A concrete sink supplies only
those two: how messages are stored. :class:`~rollocli.recording.Recorder` writes MCAP; a test
double can keep them in a list.

This module needs neither mcap nor zstandard, so the autonomy, which records through a
:class:`Sink` (:mod:`rollocli.autonomy.sink`), imports without them.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.recording import channels as ch
from rollocli.recording import foxglove
from rollocli.recording.records import Record
from rollocli.vehicle import (
    AttitudeTarget,
    ImuReading,
    Mode,
    PointCloud,
    RangeReading,
    StateEstimate,
    WheelReading,
)

__all__ = ["Sink"]


class Sink(ABC):
    """Where a run's channels go: rollo's typed records and the 3D view's Foxglove messages.

    Raises (every call): :class:`~rollocli.errors.RecordingError` for a vector of the wrong
    length, and whatever the concrete :meth:`write` raises.
    """

    @abstractmethod
    def write(self, topic: str, record: Record) -> None:
        """One typed record on ``topic`` at log time ``record.t_s``."""

    @abstractmethod
    def write_foxglove(
        self, topic: str, t_s: float, build: Callable[..., Mapping[str, Any]], *args: Any
    ) -> None:
        """One Foxglove message on ``topic`` (a :data:`~rollocli.recording.FOXGLOVE_CHANNELS`
        one): its payload is ``build(log_ns, *args)``, whose stamps are the log time in ns."""

    def battery(
        self,
        t_s: float,
        voltage_v: float,
        current_a: float | None,
        power_w: float | None,
        soc: float | None,
    ) -> None:
        """Write ``/rollo/battery``: V, A (positive discharging, None unknown), W, SoC 0..1."""
        self.write(ch.TOPIC_BATTERY, ch.BatteryRecord.of(t_s, voltage_v, current_a, power_w, soc))

    def mode(self, t_s: float, mode: Mode) -> None:
        """Write ``/rollo/mode`` (call every controller cycle, or on change and at 1 Hz)."""
        self.write(ch.TOPIC_MODE, ch.ModeRecord.of(t_s, mode))

    def state(self, topic: str, t_s: float, state: StateEstimate) -> None:
        """Write a ``rollo.State.v1`` on ``topic`` (``/rollo/state/truth`` or ``.../estimate``).

        ``t_s`` is the log time (when the state was known); ``state.t_s`` is not recorded.
        """
        s = state
        record = ch.StateRecord.of(
            t_s, s.p_world_m, s.v_world_m_s, s.q_wb_xyzw, s.w_body_rad_s, s.valid
        )
        self.write(topic, record)

    def attitude_target(self, target: AttitudeTarget) -> None:
        """Write ``/rollo/setpoint/attitude`` at ``target.t_s``."""
        t = target
        record = ch.AttitudeTargetRecord.of(
            t.t_s, t.q_wb_xyzw, t.throttle, t.yaw_rate_rad_s, t.profile
        )
        self.write(ch.TOPIC_ATTITUDE_SETPOINT, record)

    def motion_setpoint(
        self,
        t_s: float,
        p_world_m: ArrayLike,
        v_world_m_s: ArrayLike,
        a_world_m_s2: ArrayLike,
        *,
        yaw_rad: float | None,
        mode: Mode,
    ) -> None:
        """Write ``/rollo/setpoint/motion``: (3,) ENU vectors, heading or None, the mode."""
        record = ch.MotionSetpointRecord.of(
            t_s, p_world_m, v_world_m_s, a_world_m_s2, yaw_rad, Mode(mode)
        )
        self.write(ch.TOPIC_MOTION_SETPOINT, record)

    def terms(self, t_s: float, terms: Mapping[str, float | None]) -> None:
        """Write ``/rollo/control/terms``: any named numbers of the controller's internals."""
        values = {k: None if v is None else float(v) for k, v in terms.items() if k != "t_s"}
        self.write(ch.TOPIC_CONTROL_TERMS, ch.ControlTermsRecord(t_s, values))

    def motors(self, t_s: float, thrust_n: ArrayLike, command_n: ArrayLike) -> None:
        """Write ``/rollo/motors``: actual and commanded thrust of rotors 0..3, N."""
        self.write(ch.TOPIC_MOTORS, ch.MotorsRecord.of(t_s, thrust_n, command_n))

    def imu(self, reading: ImuReading) -> None:
        """Write ``/rollo/sensors/imu`` at ``reading.t_s``."""
        r = reading
        self.write(ch.TOPIC_IMU, ch.ImuRecord.of(r.t_s, r.gyro_body_rad_s, r.accel_body_m_s2))

    def height_down(self, reading: RangeReading) -> None:
        """Write ``/rollo/sensors/height_down`` (range None when out of range)."""
        self.write(ch.TOPIC_HEIGHT_DOWN, ch.RangeRecord.of(reading.t_s, reading.range_m))

    def height_up(self, reading: RangeReading) -> None:
        """Write ``/rollo/sensors/height_up`` (range None when out of range)."""
        self.write(ch.TOPIC_HEIGHT_UP, ch.RangeRecord.of(reading.t_s, reading.range_m))

    def wheels(self, reading: WheelReading) -> None:
        """Write ``/rollo/sensors/wheels``: left and right angle and rate."""
        r = reading
        self.write(ch.TOPIC_WHEELS, ch.WheelsRecord.of(r.t_s, r.angle_rad, r.rate_rad_s))

    def event(self, t_s: float, kind: str, text: str) -> None:
        """Write ``/rollo/events``: ``kind`` is ``mode``, ``failure``, ``collision``, ..."""
        self.write(ch.TOPIC_EVENTS, ch.EventRecord(t_s, kind, text))

    # --- the 3D view (Foxglove's schemas) ---------------------------------------------------

    def poses(self, t_s: float, estimate: StateEstimate, truth: StateEstimate | None) -> None:
        """Write ``/tf`` (map → odom → base_link), ``/rollo/pose`` and ``/rollo/pose/estimate``.

        ``/rollo/pose`` is the truth in map (left out without truth); ``/rollo/pose/estimate`` is
        the estimate in odom, the estimator's own world, so Foxglove draws it through map → odom
        and its offset from the estimate's numbers is the drift.
        """
        truth_p = None if truth is None else truth.p_world_m
        truth_q = None if truth is None else truth.q_wb_xyzw
        self.write_foxglove(
            ch.TOPIC_TF,
            t_s,
            foxglove.frame_transforms,
            estimate.p_world_m,
            estimate.q_wb_xyzw,
            truth_p,
            truth_q,
        )
        if truth is not None:
            self.write_foxglove(
                ch.TOPIC_POSE,
                t_s,
                foxglove.pose_in_frame,
                foxglove.FRAME_MAP,
                truth.p_world_m,
                truth.q_wb_xyzw,
            )
        self.write_foxglove(
            ch.TOPIC_POSE_ESTIMATE,
            t_s,
            foxglove.pose_in_frame,
            foxglove.FRAME_ODOM,
            estimate.p_world_m,
            estimate.q_wb_xyzw,
        )

    def voxel_grid(
        self, t_s: float, origin_m: ArrayLike, resolution_m: float, cells_xyz: NDArray[np.uint8]
    ) -> None:
        """Write ``/rollo/map``: an occupancy grid as ``foxglove.VoxelGrid`` in map.

        Args:
            t_s: time.
            origin_m: (3,) world corner of cell (0, 0, 0).
            resolution_m: cell size.
            cells_xyz: (nx, ny, nz) uint8 values (rollo writes 0 unknown, 1 free, 255 occupied).
        """
        self.write_foxglove(
            ch.TOPIC_MAP, t_s, foxglove.voxel_grid, origin_m, resolution_m, cells_xyz
        )

    def lidar(self, cloud: PointCloud) -> None:
        """Write ``/rollo/lidar``: the scan's body-frame points in base_link, float32."""
        self.write_foxglove(
            ch.TOPIC_LIDAR,
            cloud.t_s,
            foxglove.point_cloud,
            foxglove.FRAME_BASE_LINK,
            cloud.points_body_m,
        )

    def plan_scene(
        self,
        t_s: float,
        *,
        path_m: ArrayLike | None = None,
        path_flying: Sequence[bool] = (),
        primitives_m: ArrayLike | None = None,
        primitive_kind: Sequence[str] = (),
        best: int = 0,
        goal_m: ArrayLike | None = None,
    ) -> None:
        """Draw the global path and/or the local primitives with the local goal on ``/rollo/scene``.

        Args:
            t_s: time.
            path_m, path_flying: (N, 3) path nodes and whether each is flown.
            primitives_m: (P, Q, 3) points along the primitives; ``primitive_kind`` per primitive
                ``collision`` / ``near`` / ``free``, ``best`` the chosen one, ``goal_m`` the goal.
        """

        def build(log_ns: int) -> dict[str, Any]:
            entities = []
            if path_m is not None:
                entities.append(foxglove.path_entity(log_ns, path_m, path_flying))
            if primitives_m is not None and goal_m is not None:
                entities.append(
                    foxglove.primitives_entity(log_ns, primitives_m, primitive_kind, best, goal_m)
                )
            return foxglove.scene_update(*entities)

        if path_m is not None or (primitives_m is not None and goal_m is not None):
            self.write_foxglove(ch.TOPIC_SCENE, t_s, build)
