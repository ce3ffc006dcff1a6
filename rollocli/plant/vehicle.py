"""The pybullet plant: a :class:`~rollocli.vehicle.Vehicle` simulated below the autopilot boundary.

One physics step (1 / ``rates.physics_hz``) runs the emulated autopilot on the latest
:class:`~rollocli.vehicle.AttitudeTarget`, lags the motors, ray-casts each rotor's height above
the surface below it (ground effect), applies rotor forces and drag torques, body drag and
rolling resistance, and steps pybullet. Sensors are sampled by their own scheduler tasks
(:meth:`Plant.register`). All noise comes from one ``numpy.random.default_rng(seed)``, and
pybullet runs in its own ``BulletClient``, so a run is a function of the profile, world and seed.
"""

from __future__ import annotations

import functools
import math
from collections import deque
from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from rollocli.config.profile import GRAVITY_M_S2, Profile
from rollocli.geometry.frames import quat_multiply_xyzw
from rollocli.geometry.shapes import Box
from rollocli.plant.autopilot import Autopilot, Quat, Vec3
from rollocli.plant.bullet import bullet_client, pybullet, quiet_stdio
from rollocli.plant.model import WORLD_GROUP, build_vehicle, build_world
from rollocli.plant.raycast import BoxRaycaster, lidar_directions
from rollocli.plant.sensors import NoiseStream, OdomDrift, OdomOffset, quantise_angle
from rollocli.power.battery import Battery
from rollocli.power.rotor import K_GE_MIN
from rollocli.timing.scheduler import Scheduler
from rollocli.vehicle.interface import Vehicle
from rollocli.vehicle.types import (
    AttitudeTarget,
    BatteryReading,
    ImuReading,
    PointCloud,
    RangeReading,
    StateEstimate,
    WheelReading,
)

__all__ = ["BATTERY_RATE_HZ", "LidarMethod", "Plant"]

LidarMethod = Literal["numpy", "bullet"]

#: Battery (power module) sample rate.
BATTERY_RATE_HZ = 50.0
#: Rotor-height rays reach this far below each hub; beyond it there is no ground effect.
ROTOR_RAY_LENGTH_M = 3.0
#: pybullet's MAX_RAY_INTERSECTION_BATCH_SIZE.
BULLET_MAX_RAYS = 16384
#: Rolling resistance fades in linearly below this wheel speed (no chatter at rest).
ROLLING_RESISTANCE_SPEED_M_S = 0.05
#: Attitude noise of the autopilot's own estimate: the gyro noise over a 0.1 s EKF time constant.
ATTITUDE_NOISE_TIME_S = 0.1
#: A wheel contact whose normal is at least this vertical is support, not a collision.
SUPPORT_NORMAL_Z = 0.7


def _rot(q: Quat) -> tuple[float, ...]:
    """Row-major rotation matrix (9 floats) of a unit scalar-last quaternion."""
    x, y, z, w = q
    return (
        1 - 2 * (y * y + z * z),
        2 * (x * y - z * w),
        2 * (x * z + y * w),
        2 * (x * y + z * w),
        1 - 2 * (x * x + z * z),
        2 * (y * z - x * w),
        2 * (x * z - y * w),
        2 * (y * z + x * w),
        1 - 2 * (x * x + y * y),
    )


def _mul(r: tuple[float, ...], v: Sequence[float]) -> Vec3:
    return (
        r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
        r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
        r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
    )


def _mul_t(r: tuple[float, ...], v: Sequence[float]) -> Vec3:
    return (
        r[0] * v[0] + r[3] * v[1] + r[6] * v[2],
        r[1] * v[0] + r[4] * v[1] + r[7] * v[2],
        r[2] * v[0] + r[5] * v[1] + r[8] * v[2],
    )


class Plant(Vehicle):
    """The simulated Rollocopter (or any profile) in a world of boxes.

    Args:
        profile: the vehicle.
        boxes: static boxes of the world (the floor z = 0 is always there).
        seed: seeds every noise source.
        gui: open the pybullet GUI instead of running headless.
        pin_axle: hold the axle fixed in the world; the frame still pitches about it (the
            paper's stand test for pitch steps).
        start_p_world_m: start position of the centre of mass; default on the floor
            (z = wheel radius).
        start_yaw_rad: start heading.
        lidar: simulate the lidar (off saves time when nothing maps).
        lidar_method: ``"numpy"`` (vectorised slab test on the boxes and floor) or ``"bullet"``
            (pybullet ``rayTestBatch``); they give the same ranges.
        airborne_trim: when the start is more than 5 cm above resting height, start the motors at
            hover thrust (weight / 4 each) as if already flying, instead of spun down.
    """

    def __init__(
        self,
        profile: Profile,
        boxes: Sequence[Box] = (),
        *,
        seed: int = 0,
        gui: bool = False,
        pin_axle: bool = False,
        start_p_world_m: Sequence[float] | None = None,
        start_yaw_rad: float = 0.0,
        lidar: bool = True,
        lidar_method: LidarMethod = "numpy",
        airborne_trim: bool = True,
    ) -> None:
        self.profile = profile
        self.boxes = tuple(boxes)
        self.dt_s = 1.0 / profile.rates.physics_hz
        self._rng = np.random.default_rng(seed)
        self._lidar_on = lidar
        self._lidar_method: LidarMethod = lidar_method
        mode = pybullet.GUI if gui else pybullet.DIRECT
        with quiet_stdio():
            self.client: Any = bullet_client.BulletClient(connection_mode=mode)
        c = self.client
        c.setGravity(0.0, 0.0, -GRAVITY_M_S2)
        c.setPhysicsEngineParameter(
            fixedTimeStep=self.dt_s, numSubSteps=0, deterministicOverlappingPairs=1
        )
        self.world = build_world(c, self.boxes)
        # BulletClient builds a functools.partial on every attribute access; bind the calls of
        # the per-step path once.
        cid = c._client
        self._get_pose = functools.partial(
            pybullet.getBasePositionAndOrientation, physicsClientId=cid
        )
        self._get_velocity = functools.partial(pybullet.getBaseVelocity, physicsClientId=cid)
        self._apply_force = functools.partial(pybullet.applyExternalForce, physicsClientId=cid)
        self._apply_torque = functools.partial(pybullet.applyExternalTorque, physicsClientId=cid)
        self._step_simulation = functools.partial(pybullet.stepSimulation, physicsClientId=cid)
        self._ray_test = functools.partial(pybullet.rayTestBatch, physicsClientId=cid)
        self._contact_points = functools.partial(pybullet.getContactPoints, physicsClientId=cid)
        if start_p_world_m is None:
            start = (0.0, 0.0, profile.wheels.radius_m + 1e-4)
        else:
            start = (
                float(start_p_world_m[0]),
                float(start_p_world_m[1]),
                float(start_p_world_m[2]),
            )
        start_q = (0.0, 0.0, math.sin(start_yaw_rad / 2.0), math.cos(start_yaw_rad / 2.0))
        self.body = build_vehicle(c, profile, start, start_q)
        self._id = self.body.body_id
        if pin_axle:
            for link, offset in zip(self.body.wheel_links, self.body.wheel_offsets_m, strict=True):
                world = _mul(_rot(start_q), offset)
                cid = c.createConstraint(
                    self._id,
                    link,
                    -1,
                    -1,
                    c.JOINT_FIXED,
                    [0.0, 0.0, 0.0],
                    [0.0, 0.0, 0.0],
                    [start[i] + world[i] for i in range(3)],
                    [0.0, 0.0, 0.0, 1.0],
                    list(start_q),
                )
                c.changeConstraint(cid, maxForce=1e5)

        # Rotors and the emulated autopilot.
        self.autopilot = Autopilot(profile, self.dt_s)
        self._autopilot_every = max(1, round(profile.rates.physics_hz / profile.rates.autopilot_hz))
        self._rotor_pos = tuple(tuple(p) for p in profile.rotor_positions_m)
        self._yaw_per_n = tuple(
            -s * profile.rotors.drag_torque_per_thrust_m for s in profile.rotor_spin
        )
        self._motor_alpha = 1.0 - math.exp(-self.dt_s / profile.rotors.motor_time_constant_s)
        resting_z = profile.wheels.radius_m
        airborne = start[2] > resting_z + 0.05
        trim = profile.weight_n / 4.0 if airborne and airborne_trim else 0.0
        self._thrust = [trim] * 4
        self._cmd = [0.0, 0.0, 0.0, 0.0]
        self._target: AttitudeTarget | None = None
        self._prop_r = profile.rotors.prop_diameter_m / 2.0
        self._heights = [math.inf] * 4
        self._gain = [1.0] * 4
        area = profile.prop_disk_area_m2
        self._power_c = (
            profile.power.efficiency * profile.power.wash_blockage * math.sqrt(2 * 1.225 * area)
        )
        self._power_w = profile.power.avionics_w
        self._energy_j = 0.0
        self._energy_since_sample_j = 0.0
        self._time_since_sample_s = 0.0

        # Noise streams (fixed widths, drawn in blocks from one generator in a fixed order).
        self._att_noise = NoiseStream(self._rng, 6)
        self._imu_noise = NoiseStream(self._rng, 6)
        self._est_noise = NoiseStream(self._rng, 10)
        self._range_noise = NoiseStream(self._rng, 2)
        self._drift = OdomDrift(
            profile.sensors.estimator.drift_m_per_sqrt_s,
            profile.sensors.estimator.yaw_drift_rad_per_sqrt_s,
            NoiseStream(self._rng, 4),
        )
        self._sigma_att = profile.sensors.imu.gyro_noise_rad_s * ATTITUDE_NOISE_TIME_S

        # Sensors.
        est = profile.sensors.estimator
        self._delay: deque[tuple[float, Vec3, Quat, Vec3, Vec3]] = deque(
            maxlen=round(est.latency_s * profile.rates.physics_hz) + 1
        )
        self._failures: list[tuple[float, float]] = []
        self._last_valid_p: Vec3 | None = None
        lid = profile.sensors.lidar
        self._lidar_dirs = lidar_directions(
            lid.beams, lid.elevation_min_deg, lid.elevation_max_deg, lid.azimuth_steps
        )
        self._raycaster = BoxRaycaster(self.boxes)
        self.battery_model = Battery(profile.battery)
        self._imu: ImuReading | None = None
        self._estimate: StateEstimate | None = None
        self._down: RangeReading | None = None
        self._up: RangeReading | None = None
        self._wheels: WheelReading | None = None
        self._cloud: PointCloud | None = None
        self._battery: BatteryReading | None = None
        self._enc_prev: tuple[float, float] | None = None

        self._steps = 0
        self._contacts: list[Any] = []
        self._normal_n = [0.0, 0.0]
        self._read_state()
        self._v_prev = self._v
        self._accel_world = (0.0, 0.0, 0.0)
        self._delay.append((0.0, self._p, self._q, self._v, self._w))
        self._cast_rotor_heights()

    # ------------------------------------------------------------------ scheduling
    def register(self, scheduler: Scheduler) -> None:
        """Add the plant's tasks: sensors at their profile rates, then physics + autopilot.

        Register the plant before the controller: at each tick the sensors sample the state at
        the tick's time, the physics advances one step with the set-point it had, and a
        controller registered afterwards sees fresh samples; its set-point acts from the next step.
        """
        s = self.profile.sensors
        scheduler.add("plant.imu", s.imu.rate_hz, self.sample_imu)
        scheduler.add("plant.estimator", s.estimator.rate_hz, self.sample_estimate)
        scheduler.add("plant.height_down", s.height_down.rate_hz, self.sample_height_down)
        scheduler.add("plant.height_up", s.height_up.rate_hz, self.sample_height_up)
        if self.profile.has_wheels:
            scheduler.add("plant.wheels", s.wheel_encoder_rate_hz, self.sample_wheels)
        if self._lidar_on:
            scheduler.add("plant.lidar", s.lidar.rate_hz, self.sample_lidar)
        scheduler.add("plant.battery", BATTERY_RATE_HZ, self.sample_battery)
        scheduler.add("plant.physics", self.profile.rates.physics_hz, self.step)

    # ------------------------------------------------------------------ physics
    def _read_state(self) -> None:
        p, q = self._get_pose(self._id)
        v, w = self._get_velocity(self._id)
        self._p: Vec3 = p
        self._q: Quat = q
        self._v: Vec3 = v
        self._w: Vec3 = w
        self._r = _rot(q)

    def _cast_rotor_heights(self) -> None:
        r, p = self._r, self._p
        starts = []
        ends = []
        for pos in self._rotor_pos:
            hub = _mul(r, pos)
            start = (p[0] + hub[0], p[1] + hub[1], p[2] + hub[2])
            starts.append(start)
            ends.append((start[0], start[1], start[2] - ROTOR_RAY_LENGTH_M))
        hits = self._ray_test(starts, ends, collisionFilterMask=WORLD_GROUP)
        ge = self.profile.power.ground_effect
        quarter_r = self._prop_r / 4.0
        for i, hit in enumerate(hits):
            h = hit[2] * ROTOR_RAY_LENGTH_M if hit[0] >= 0 else math.inf
            self._heights[i] = h
            if not ge or h == math.inf:
                self._gain[i] = 1.0
            else:
                ratio = quarter_r / max(h, 1e-9)
                self._gain[i] = 1.0 / max(K_GE_MIN, 1.0 - ratio * ratio)

    def step(self, t_s: float | None = None) -> None:
        """Advance one physics step (the scheduler's ``plant.physics`` task; ``t_s`` unused)."""
        del t_s
        r = self._r
        if self._steps % self._autopilot_every == 0:
            n = self._att_noise.next()
            sa, sg = self._sigma_att, self.profile.sensors.imu.gyro_noise_rad_s
            q = self._q
            if sa > 0.0:
                dq = (0.5 * sa * n[0], 0.5 * sa * n[1], 0.5 * sa * n[2], 1.0)
                q = _qmul_norm(q, dq)
            w_body = _mul_t(r, self._w)
            gyro = (w_body[0] + sg * n[3], w_body[1] + sg * n[4], w_body[2] + sg * n[5])
            self._cmd = self.autopilot.update(self._target, q, gyro)
        a = self._motor_alpha
        thrust = self._thrust
        for i in range(4):
            thrust[i] += a * (self._cmd[i] - thrust[i])
        self._cast_rotor_heights()

        # Body-frame wrench of the rotors.
        fz = mx = my = mz = 0.0
        power = 0.0
        for i in range(4):
            t = thrust[i]
            f = t * self._gain[i]
            x, y, _ = self._rotor_pos[i]
            fz += f
            mx += y * f
            my -= x * f
            mz += self._yaw_per_n[i] * t
            power += (1.0 / self._gain[i]) * t**1.5
        power = self.profile.power.avionics_w + power / self._power_c
        self._power_w = power
        self._energy_j += power * self.dt_s
        self._energy_since_sample_j += power * self.dt_s
        self._time_since_sample_s += self.dt_s

        # Quadratic body drag, per body axis.
        vb = _mul_t(r, self._v)
        cd = self.profile.frame.drag_coefficient_n_s2_m2
        fb = (
            -cd[0] * vb[0] * abs(vb[0]),
            -cd[1] * vb[1] * abs(vb[1]),
            fz - cd[2] * vb[2] * abs(vb[2]),
        )
        force = list(_mul(r, fb))
        torque = list(_mul(r, (mx, my, mz)))
        if self.profile.has_wheels and (self._normal_n[0] > 0.0 or self._normal_n[1] > 0.0):
            self._add_rolling_resistance(force, torque)
        self._apply_force(self._id, -1, force, self._p, pybullet.WORLD_FRAME)
        self._apply_torque(self._id, -1, torque, pybullet.WORLD_FRAME)
        self._step_simulation()
        self._steps += 1
        self._v_prev = self._v
        self._read_state()
        inv_dt = 1.0 / self.dt_s
        self._accel_world = tuple((self._v[i] - self._v_prev[i]) * inv_dt for i in range(3))  # type: ignore[assignment]
        self._delay.append((self.time_s(), self._p, self._q, self._v, self._w))
        self._update_contacts()

    def _add_rolling_resistance(self, force: list[float], torque: list[float]) -> None:
        """Rolling resistance C_rr·N at each loaded wheel's centre, against its rolling speed."""
        r = self._r
        hx, hy = r[0], r[3]  # body x in the world, projected on the ground
        norm = math.hypot(hx, hy)
        if norm < 1e-6:
            return
        hx, hy = hx / norm, hy / norm
        w = self._w
        c_rr = self.profile.wheels.rolling_resistance
        for i, offset in enumerate(self.body.wheel_offsets_m):
            load = self._normal_n[i]
            if load <= 0.0:
                continue
            arm = _mul(r, offset)
            vx = self._v[0] + w[1] * arm[2] - w[2] * arm[1]
            vy = self._v[1] + w[2] * arm[0] - w[0] * arm[2]
            speed = vx * hx + vy * hy
            scale = max(-1.0, min(1.0, speed / ROLLING_RESISTANCE_SPEED_M_S))
            fx, fy = -c_rr * load * scale * hx, -c_rr * load * scale * hy
            force[0] += fx
            force[1] += fy
            torque[0] += -arm[2] * fy
            torque[1] += arm[2] * fx
            torque[2] += arm[0] * fy - arm[1] * fx

    def _update_contacts(self) -> None:
        contacts = self._contact_points(bodyA=self._id)
        self._contacts = contacts
        n0 = n1 = 0.0
        links = self.body.wheel_links
        for contact in contacts:
            link = contact[3]
            if link == links[0]:
                n0 += contact[9]
            elif link == links[1]:
                n1 += contact[9]
        self._normal_n = [n0, n1]

    # ------------------------------------------------------------------ sensors
    def sample_imu(self, t_s: float | None = None) -> None:
        """Sample the IMU: body rates and specific force with white noise."""
        del t_s
        n = self._imu_noise.next()
        imu = self.profile.sensors.imu
        r = self._r
        w_body = _mul_t(r, self._w)
        a = self._accel_world
        f_body = _mul_t(r, (a[0], a[1], a[2] + GRAVITY_M_S2))
        sg, sa = imu.gyro_noise_rad_s, imu.accel_noise_m_s2
        self._imu = ImuReading(
            self.time_s(),
            np.array([w_body[i] + sg * n[i] for i in range(3)]),
            np.array([f_body[i] + sa * n[3 + i] for i in range(3)]),
        )

    def sample_estimate(self, t_s: float | None = None) -> None:
        """Sample the navigation estimate: delayed truth in the drifting odom frame, plus noise."""
        del t_s
        est = self.profile.sensors.estimator
        self._drift.step(1.0 / est.rate_hz)
        n = self._est_noise.next()
        t, p, q, v, w = self._delay[0]
        p_odom, v_odom = self._drift.to_odom(p, v)
        sp, sv, sy = est.position_noise_m, est.velocity_noise_m_s, est.yaw_noise_rad
        p_est = (p_odom[0] + sp * n[0], p_odom[1] + sp * n[1], p_odom[2] + sp * n[2])
        v_est = np.array([v_odom[i] + sv * n[3 + i] for i in range(3)])
        half = -(self._drift.yaw_rad + sy * n[6]) / 2.0
        q_est = quat_multiply_xyzw((0.0, 0.0, math.sin(half), math.cos(half)), q)
        sg = self.profile.sensors.imu.gyro_noise_rad_s
        w_body = _mul_t(_rot(q), w)
        w_est = np.array([w_body[i] + sg * n[7 + i] for i in range(3)])
        valid = not self._localization_lost(t)
        if valid:
            self._last_valid_p = p_est
        elif self._last_valid_p is not None:
            p_est = self._last_valid_p  # lost: the position freezes, velocity stays good
        self._estimate = StateEstimate(t, np.array(p_est), v_est, q_est, w_est, valid)

    def sample_height_down(self, t_s: float | None = None) -> None:
        """Sample the downward range sensor (along body -z from the centre of mass)."""
        del t_s
        self._down = self._range(self.profile.sensors.height_down, -1.0, 0)

    def sample_height_up(self, t_s: float | None = None) -> None:
        """Sample the upward range sensor (along body +z from the centre of mass)."""
        del t_s
        self._up = self._range(self.profile.sensors.height_up, 1.0, 1)

    def _range(self, sensor: Any, sign: float, noise_index: int) -> RangeReading:
        r, p = self._r, self._p
        d = (sign * r[2], sign * r[5], sign * r[8])
        end = [p[i] + sensor.max_range_m * d[i] for i in range(3)]
        hit = self._ray_test([p], [end], collisionFilterMask=WORLD_GROUP)[0]
        n = self._range_noise.next()[noise_index]
        value: float | None = None
        if hit[0] >= 0:
            value = hit[2] * sensor.max_range_m + sensor.noise_m * n
            if not sensor.min_range_m <= value <= sensor.max_range_m:
                value = None
        return RangeReading(self.time_s(), value)

    def sample_wheels(self, t_s: float | None = None) -> None:
        """Sample the wheel encoders: quantised joint angles and their rate over the period."""
        del t_s
        states = self.client.getJointStates(self._id, list(self.body.wheel_links))
        ticks = self.profile.sensors.wheel_encoder_ticks_per_rev
        angles = (quantise_angle(states[0][0], ticks), quantise_angle(states[1][0], ticks))
        period = 1.0 / self.profile.sensors.wheel_encoder_rate_hz
        prev = self._enc_prev if self._enc_prev is not None else angles
        rates = ((angles[0] - prev[0]) / period, (angles[1] - prev[1]) / period)
        self._enc_prev = angles
        self._wheels = WheelReading(self.time_s(), angles, rates)

    def sample_lidar(self, t_s: float | None = None) -> None:
        """Take one lidar scan (all rings at once, at the current pose)."""
        del t_s
        lid = self.profile.sensors.lidar
        ranges = self.lidar_ranges_m(self._lidar_method)
        ranges = ranges + lid.noise_m * self._rng.standard_normal(ranges.shape[0])
        keep = np.isfinite(ranges) & (ranges >= lid.min_range_m) & (ranges <= lid.max_range_m)
        points = self._lidar_dirs[keep] * ranges[keep, None]
        points[:, 2] += lid.mount_height_m
        self._cloud = PointCloud(self.time_s(), points, int(self._lidar_dirs.shape[0]))

    def lidar_ranges_m(self, method: LidarMethod = "numpy") -> NDArray[np.float64]:
        """Return noise-free lidar ranges at the current pose, (rays,), ``inf`` for no return."""
        lid = self.profile.sensors.lidar
        rmat = np.array(self._r).reshape(3, 3)
        origin = np.array(self._p) + rmat[:, 2] * lid.mount_height_m
        dirs = self._lidar_dirs @ rmat.T
        if method == "numpy":
            return self._raycaster.cast(origin, dirs, lid.max_range_m)
        ends = origin + dirs * lid.max_range_m
        starts = np.broadcast_to(origin, ends.shape)
        out = np.empty(dirs.shape[0])
        for lo in range(0, dirs.shape[0], BULLET_MAX_RAYS):
            hi = min(lo + BULLET_MAX_RAYS, dirs.shape[0])
            hits = self.client.rayTestBatch(
                starts[lo:hi], ends[lo:hi], numThreads=0, collisionFilterMask=WORLD_GROUP
            )
            out[lo:hi] = [h[2] * lid.max_range_m if h[0] >= 0 else math.inf for h in hits]
        return out

    def sample_battery(self, t_s: float | None = None) -> None:
        """Sample the power module: the pack drawn at the mean power since the last sample."""
        del t_s
        elapsed = self._time_since_sample_s
        if elapsed > 0.0:
            state = self.battery_model.step(self._energy_since_sample_j / elapsed, elapsed)
        else:
            state = self.battery_model.step(self._power_w, 0.0)
        self._energy_since_sample_j = 0.0
        self._time_since_sample_s = 0.0
        self._battery = BatteryReading(self.time_s(), state.voltage_v, state.current_a, state.soc)

    # ------------------------------------------------------------------ Vehicle interface
    def time_s(self) -> float:
        """Simulated time: physics steps taken × the step."""
        return self._steps * self.dt_s

    def estimate(self) -> StateEstimate | None:
        """Latest navigation estimate (odom frame, delayed, noisy; see :meth:`truth`)."""
        return self._estimate

    def imu(self) -> ImuReading | None:
        """Latest IMU sample."""
        return self._imu

    def height_down(self) -> RangeReading | None:
        """Latest downward range sample."""
        return self._down

    def height_up(self) -> RangeReading | None:
        """Latest upward range sample."""
        return self._up

    def wheels(self) -> WheelReading | None:
        """Latest wheel-encoder sample (None without wheels)."""
        return self._wheels

    def point_cloud(self) -> PointCloud | None:
        """Latest lidar scan, points in the body frame."""
        return self._cloud

    def battery(self) -> BatteryReading | None:
        """Latest power-module sample."""
        return self._battery

    def send_attitude_target(self, target: AttitudeTarget) -> None:
        """Hand a set-point to the emulated autopilot (used from the next physics step)."""
        self._target = target

    # ------------------------------------------------------------------ truth and faults
    def truth(self) -> StateEstimate:
        """Exact state now (map frame, no delay, no noise)."""
        w_body = _mul_t(self._r, self._w)
        return StateEstimate(
            self.time_s(),
            np.array(self._p),
            np.array(self._v),
            np.array(self._q),
            np.array(w_body),
            True,
        )

    def rotor_thrusts_n(self) -> NDArray[np.float64]:
        """Motor thrusts now, N (4,), before the ground-effect gain; order as the profile's."""
        return np.array(self._thrust)

    def rotor_commands_n(self) -> NDArray[np.float64]:
        """Thrusts the mixer commands now, N (4,), before the motor lag."""
        return np.array(self._cmd)

    def rotor_forces_n(self) -> NDArray[np.float64]:
        """Forces the rotors apply now, N (4,): motor thrust × ground-effect gain."""
        return np.array([self._thrust[i] * self._gain[i] for i in range(4)])

    def rotor_heights_m(self) -> NDArray[np.float64]:
        """Height of each rotor hub above the surface below it (ray cast), ``inf`` beyond 3 m."""
        return np.array(self._heights)

    def electrical_power_w(self) -> float:
        """Electrical power drawn now, W (avionics + rotors)."""
        return self._power_w

    def energy_j(self) -> float:
        """Electrical energy drawn since the start, J."""
        return self._energy_j

    def in_contact(self) -> bool:
        """Whether a wheel (or skid) touches the floor or a box top."""
        links = self.body.wheel_links
        return any(c[3] in links and c[7][2] >= SUPPORT_NORMAL_Z for c in self._contacts)

    def collided(self) -> bool:
        """Whether the frame or a propeller touches anything, or a wheel a box's side."""
        links = self.body.wheel_links
        for c in self._contacts:
            if c[3] not in links:
                return True
            if c[2] != self.world.floor_id and c[7][2] < SUPPORT_NORMAL_Z:
                return True
        return False

    def inject_localization_failure(self, start_s: float, duration_s: float) -> None:
        """Make the estimate invalid (position frozen, velocity good) for a time window."""
        self._failures.append((float(start_s), float(start_s + duration_s)))

    def _localization_lost(self, t_s: float) -> bool:
        return any(lo <= t_s < hi for lo, hi in self._failures)

    def odom_offset(self) -> OdomOffset:
        """The map → odom transform of the drifting estimate now."""
        return OdomOffset(self.time_s(), np.array(self._drift.p_m), self._drift.yaw_rad)

    def wheel_joint_state(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Exact wheel joint angles and rates (left, right), rad and rad/s."""
        states = self.client.getJointStates(self._id, list(self.body.wheel_links))
        return (states[0][0], states[1][0]), (states[0][1], states[1][1])

    def close(self) -> None:
        """Disconnect the pybullet client."""
        if self.client is not None:
            self.client.disconnect()
            self.client = None

    def __enter__(self) -> Plant:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _qmul_norm(a: Quat, b: Quat) -> Quat:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    x = aw * bx + ax * bw + ay * bz - az * by
    y = aw * by - ax * bz + ay * bw + az * bx
    z = aw * bz + ax * by - ay * bx + az * bw
    w = aw * bw - ax * bx - ay * by - az * bz
    n = math.sqrt(x * x + y * y + z * z + w * w)
    return (x / n, y / n, z / n, w / n)
