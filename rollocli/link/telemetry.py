"""Telemetry: the estimate, IMU, ranges, obstacles, battery and state, in rollo's frames.

Every conversion from NED/FRD and MAVLink's units and sentinels is in :mod:`rollocli.link.convert`
(through :mod:`rollocli.geometry.frames`); this part only picks the messages. The readers never
block: each returns the latest reading (None before the first).
"""

from __future__ import annotations

import abc
import contextlib
import math
from typing import Any

import numpy as np

from rollocli.link.clock import Clock
from rollocli.link.connection import Connection, Stamped
from rollocli.link.convert import (
    battery_from_battery_status,
    battery_from_sys_status,
    estimate_from_ned,
    quat_ned_frd_wxyz_from_euler,
    range_from_distance_sensor,
    ring_from_obstacle_distance,
    yaw_enu_to_ned,
)
from rollocli.link.protocol import FlightMode, LandedState, in_mode, mode_name
from rollocli.link.sources import PointCloudSource
from rollocli.link.status import LinkStatus
from rollocli.mavlink import dialect as mav
from rollocli.vehicle import (
    BatteryReading,
    ImuReading,
    PointCloud,
    RangeReading,
    StateEstimate,
    Vehicle,
    WheelReading,
)

__all__ = ["POSITION_TIMEOUT_S", "ForwardedReadings", "Telemetry"]

#: Position older than this is not a valid estimate (localization lost, or the stream stopped).
POSITION_TIMEOUT_S = 0.5
# EKF "horizontal position relative" flag: PX4 ESTIMATOR_STATUS ESTIMATOR_POS_HORIZ_REL and
# ArduPilot EKF_STATUS_REPORT EKF_POS_HORIZ_REL are both 8.
_EKF_POS_HORIZ_REL = 8
_POSE_KINDS = ("LOCAL_POSITION_NED", "ODOMETRY", "ATTITUDE_QUATERNION", "ATTITUDE")


class Telemetry:
    """What the autopilot tells (MAVSDK's Telemetry plugin), as rollo's types.

    Args:
        connection: the link's connection.
        clock: the vehicle's clock (time stamps of messages that carry none).
        point_cloud_source: a lidar driver; without it OBSTACLE_DISTANCE makes a ring.
    """

    def __init__(
        self,
        connection: Connection,
        clock: Clock,
        point_cloud_source: PointCloudSource | None = None,
    ) -> None:
        self._c = connection
        self._clock = clock
        self.point_cloud_source = point_cloud_source
        self._ranges: dict[int, Stamped] = {}
        self._seq = 0
        self._disarmed_heartbeats = 0
        connection.subscribe("DISTANCE_SENSOR", self._on_range)
        connection.subscribe("HEARTBEAT", self._on_heartbeat)
        for kind in _POSE_KINDS:
            connection.subscribe(kind, self._on_pose)

    def _on_range(self, msg: Any, rx_s: float) -> None:
        self._ranges[msg.orientation] = Stamped(msg, rx_s)

    def _on_heartbeat(self, msg: Any, rx_s: float) -> None:
        del rx_s
        if msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED:
            self._disarmed_heartbeats = 0
        else:
            self._disarmed_heartbeats += 1

    def _on_pose(self, msg: Any, rx_s: float) -> None:
        del msg, rx_s
        self._seq += 1

    def time_s(self) -> float:
        """The autopilot's time now."""
        return self._clock.time_s()

    def latest_rx_s(self, kind: str) -> float:
        """When (rollo's clock) the latest message of a type arrived (-inf if never)."""
        stamped = self._c.get(kind)
        return -math.inf if stamped is None else stamped.rx_s

    def latest_message(self, kind: str) -> Any | None:
        """The latest message of a type from the autopilot (for reports and tests)."""
        stamped = self._c.get(kind)
        return None if stamped is None else stamped.msg

    def estimate(self) -> StateEstimate | None:
        """Latest EKF estimate: LOCAL_POSITION_NED + ATTITUDE_QUATERNION (or ATTITUDE), or ODOMETRY.

        ``valid`` is False when the position is older than 0.5 s or the EKF's status
        (ESTIMATOR_STATUS on PX4, EKF_STATUS_REPORT on ArduPilot, when streamed) lacks a
        horizontal position.
        """
        pos = self._c.get("LOCAL_POSITION_NED")
        odo = self._c.get("ODOMETRY")
        att = self._c.get("ATTITUDE_QUATERNION") or self._c.get("ATTITUDE")
        now = self._c.clock()
        if pos is not None and att is not None and (odo is None or pos.rx_s >= odo.rx_s):
            p, a = pos.msg, att.msg
            if att.msg.get_type() == "ATTITUDE_QUATERNION":
                q = (a.q1, a.q2, a.q3, a.q4)
            else:
                q = tuple(quat_ned_frd_wxyz_from_euler(a.roll, a.pitch, a.yaw))
            return estimate_from_ned(
                p.time_boot_ms / 1000.0,
                (p.x, p.y, p.z),
                (p.vx, p.vy, p.vz),
                q,
                (a.rollspeed, a.pitchspeed, a.yawspeed),
                valid=self._position_valid(now - pos.rx_s),
            )
        if odo is not None:
            o = odo.msg
            if o.frame_id not in (mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_LOCAL_FRD):
                return None
            return estimate_from_ned(
                o.time_usec / 1e6,
                (o.x, o.y, o.z),
                (o.vx, o.vy, o.vz),
                tuple(o.q),
                (o.rollspeed, o.pitchspeed, o.yawspeed),
                valid=self._position_valid(now - odo.rx_s),
                velocity_in_body=o.child_frame_id == mav.MAV_FRAME_BODY_FRD,
            )
        return None

    def _position_valid(self, age_s: float) -> bool:
        if age_s > POSITION_TIMEOUT_S:
            return False
        status = self._c.get("ESTIMATOR_STATUS") or self._c.get("EKF_STATUS_REPORT")
        if status is None or self._c.clock() - status.rx_s > 2.0:
            return True
        return bool(status.msg.flags & _EKF_POS_HORIZ_REL)

    def imu(self) -> ImuReading | None:
        """Latest HIGHRES_IMU (or SCALED_IMU) if the autopilot streams one, body FLU."""
        from rollocli.geometry.frames import frd_to_flu  # noqa: PLC0415

        hi = self._c.get("HIGHRES_IMU")
        if hi is not None:
            m = hi.msg
            return ImuReading(
                t_s=m.time_usec / 1e6,
                gyro_body_rad_s=frd_to_flu([m.xgyro, m.ygyro, m.zgyro]),
                accel_body_m_s2=frd_to_flu([m.xacc, m.yacc, m.zacc]),
            )
        sc = self._c.get("SCALED_IMU")
        if sc is not None:
            m = sc.msg
            g = 9.80665 / 1000.0  # mG → m/s²
            return ImuReading(
                t_s=m.time_boot_ms / 1000.0,
                gyro_body_rad_s=frd_to_flu(np.array([m.xgyro, m.ygyro, m.zgyro]) / 1000.0),
                accel_body_m_s2=frd_to_flu(np.array([m.xacc, m.yacc, m.zacc]) * g),
            )
        return None

    def _range(self, orientation: int) -> RangeReading | None:
        with self._c.lock:
            stamped = self._ranges.get(orientation)
        if stamped is None:
            return None
        m = stamped.msg
        return range_from_distance_sensor(
            m.time_boot_ms / 1000.0, m.current_distance, m.min_distance, m.max_distance
        )

    def height_down(self) -> RangeReading | None:
        """Latest DISTANCE_SENSOR looking down (MAV_SENSOR_ROTATION_PITCH_270)."""
        return self._range(mav.MAV_SENSOR_ROTATION_PITCH_270)

    def height_up(self) -> RangeReading | None:
        """Latest DISTANCE_SENSOR looking up (MAV_SENSOR_ROTATION_PITCH_90)."""
        return self._range(mav.MAV_SENSOR_ROTATION_PITCH_90)

    def wheels(self) -> WheelReading | None:
        """No wheel encoders reach the autopilot: always None."""
        return None

    def point_cloud(self) -> PointCloud | None:
        """The lidar driver's latest scan, else OBSTACLE_DISTANCE as a ring, else None."""
        if self.point_cloud_source is not None:
            return self.point_cloud_source.latest_scan()
        stamped = self._c.get("OBSTACLE_DISTANCE")
        if stamped is None:
            return None
        m = stamped.msg
        yaw_ned = 0.0
        att = self.estimate()
        if att is not None:
            from rollocli.geometry.frames import yaw_from_quat_xyzw  # noqa: PLC0415

            yaw_ned = yaw_enu_to_ned(yaw_from_quat_xyzw(att.q_wb_xyzw))
        increment = m.increment_f if m.increment_f > 0 else float(m.increment)
        points = ring_from_obstacle_distance(
            m.distances,
            increment,
            m.angle_offset,
            m.min_distance,
            m.max_distance,
            m.frame,
            yaw_ned,
        )
        return PointCloud(self._clock.at(stamped.rx_s), points, len(m.distances))

    def battery(self) -> BatteryReading | None:
        """Latest BATTERY_STATUS, else SYS_STATUS (sentinels decoded, current in A)."""
        bs = self._c.get("BATTERY_STATUS")
        if bs is not None:
            m = bs.msg
            reading = battery_from_battery_status(
                self._clock.at(bs.rx_s),
                m.voltages,
                m.current_battery,
                m.battery_remaining,
                getattr(m, "voltages_ext", ()) or (),
            )
            if reading is not None:
                return reading
        ss = self._c.get("SYS_STATUS")
        if ss is None:
            return None
        m = ss.msg
        return battery_from_sys_status(
            self._clock.at(ss.rx_s),
            m.voltage_battery,
            m.current_battery,
            m.battery_remaining,
        )

    def status(self) -> LinkStatus:
        """Mode, arming, landed state and message ages, for the supervisor."""
        hb = self._c.get("HEARTBEAT")
        ext = self._c.get("EXTENDED_SYS_STATE")
        autopilot = self._c.autopilot
        custom_mode = 0 if hb is None else int(hb.msg.custom_mode)
        armed = hb is not None and bool(hb.msg.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)
        landed = LandedState.UNDEFINED
        if ext is not None:
            with contextlib.suppress(ValueError):
                landed = LandedState(int(ext.msg.landed_state))
        telemetry_age_s, heartbeat_age_s = self._c.ages_s()
        text = self._c.get("STATUSTEXT")
        return LinkStatus(
            t_s=self._clock.time_s(),
            autopilot=autopilot,
            telemetry_age_s=telemetry_age_s,
            heartbeat_age_s=heartbeat_age_s,
            armed=armed,
            custom_mode=custom_mode,
            mode_name=mode_name(autopilot, custom_mode) if hb is not None else "none",
            in_rollo_mode=hb is not None and in_mode(autopilot, custom_mode, FlightMode.ROLLO),
            in_land_mode=hb is not None and in_mode(autopilot, custom_mode, FlightMode.LAND),
            landed_state=landed,
            disarmed_heartbeats=self._disarmed_heartbeats,
            last_text="" if text is None else str(text.msg.text).rstrip("\x00"),
            last_text_age_s=math.inf if text is None else self._c.clock() - text.rx_s,
        )

    def wait_telemetry(self, after_seq: int, timeout_s: float) -> int:
        """Block until a position/attitude message newer than ``after_seq`` arrives; return the
        new sequence number (unchanged on timeout)."""
        deadline = self._c.clock() + timeout_s
        with self._c.lock:
            while self._seq <= after_seq:
                left = deadline - self._c.clock()
                if left <= 0:
                    break
                self._c.changed.wait(left)
            return self._seq


class ForwardedReadings(Vehicle, abc.ABC):
    """A :class:`Vehicle` whose readings are another's (the link's telemetry, the session's link).

    Subclasses say where from (:meth:`_readings`) and send set-points their own way.
    """

    @abc.abstractmethod
    def _readings(self) -> Vehicle | Telemetry:
        """Where the readings come from."""

    def time_s(self) -> float:
        """The autopilot's time."""
        return self._readings().time_s()

    def estimate(self) -> StateEstimate | None:
        """The EKF's estimate (see :meth:`Telemetry.estimate`)."""
        return self._readings().estimate()

    def imu(self) -> ImuReading | None:
        """HIGHRES_IMU or SCALED_IMU, when streamed."""
        return self._readings().imu()

    def height_down(self) -> RangeReading | None:
        """The downward DISTANCE_SENSOR."""
        return self._readings().height_down()

    def height_up(self) -> RangeReading | None:
        """The upward DISTANCE_SENSOR."""
        return self._readings().height_up()

    def wheels(self) -> WheelReading | None:
        """No wheel encoders reach the autopilot: always None."""
        return self._readings().wheels()

    def point_cloud(self) -> PointCloud | None:
        """The lidar driver's scan, else OBSTACLE_DISTANCE as a ring."""
        return self._readings().point_cloud()

    def battery(self) -> BatteryReading | None:
        """BATTERY_STATUS, else SYS_STATUS."""
        return self._readings().battery()
