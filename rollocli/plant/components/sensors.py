"""The plant's sensors as components: each samples the shared body state at its own rate.

Noise is white and Gaussian, drawn through :class:`~rollocli.plant.sensors.NoiseStream` blocks of
the run's one generator. The two height sensors share one 2-wide stream (column 0 down, 1 up), and
the lidar draws straight from the generator, as the plant always has: the interleaving of draws is
part of what makes a seeded run reproduce its recorded figures exactly.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from rollocli.config.profile import GRAVITY_M_S2, Profile
from rollocli.plant.components.base import Component
from rollocli.plant.model import WORLD_GROUP, VehicleBody
from rollocli.plant.raycast import BoxRaycaster, lidar_directions
from rollocli.plant.sensors import NoiseStream, OdomDrift, OdomOffset, quantise_angle
from rollocli.plant.state import BodyState, Quat, Vec3, mul_t, qmul_norm, rot
from rollocli.plant.world import World
from rollocli.power.battery import Battery
from rollocli.vehicle.types import (
    BatteryReading,
    ImuReading,
    PointCloud,
    RangeReading,
    StateEstimate,
    WheelReading,
)

__all__ = [
    "ATTITUDE_NOISE_TIME_S",
    "BULLET_MAX_RAYS",
    "AttitudeSensor",
    "Estimator",
    "Imu",
    "Lidar",
    "LidarMethod",
    "PowerModule",
    "RangeSensor",
    "WheelEncoders",
]

LidarMethod = Literal["numpy", "bullet"]

#: Attitude noise of the autopilot's own estimate: the gyro noise over a 0.1 s EKF time constant.
ATTITUDE_NOISE_TIME_S = 0.1
#: pybullet's MAX_RAY_INTERSECTION_BATCH_SIZE.
BULLET_MAX_RAYS = 16384


class AttitudeSensor(Component):
    """The emulated autopilot's own attitude estimate and gyro (sampled at the autopilot rate).

    After :meth:`update`: ``q`` (the true attitude turned by a small random rotation) and
    ``gyro_rad_s`` (body rates plus white noise).
    """

    def __init__(self, profile: Profile, rng: np.random.Generator) -> None:
        super().__init__(rng)
        self._noise = NoiseStream(rng, 6)
        self._sigma_gyro = profile.sensors.imu.gyro_noise_rad_s
        self._sigma_att = self._sigma_gyro * ATTITUDE_NOISE_TIME_S
        self.q: Quat = (0.0, 0.0, 0.0, 1.0)
        self.gyro_rad_s: Vec3 = (0.0, 0.0, 0.0)

    def update(self, state: BodyState) -> None:
        """Sample attitude and rates with noise."""
        n = self._noise.next()
        sa, sg = self._sigma_att, self._sigma_gyro
        q = state.q
        if sa > 0.0:
            dq = (0.5 * sa * n[0], 0.5 * sa * n[1], 0.5 * sa * n[2], 1.0)
            q = qmul_norm(q, dq)
        w_body = mul_t(state.r, state.w)
        self.q = q
        self.gyro_rad_s = (w_body[0] + sg * n[3], w_body[1] + sg * n[4], w_body[2] + sg * n[5])


class Imu(Component):
    """Body rates and specific force with white noise."""

    def __init__(self, profile: Profile, rng: np.random.Generator) -> None:
        super().__init__(rng)
        self._noise = NoiseStream(rng, 6)
        self._imu = profile.sensors.imu
        self.reading: ImuReading | None = None

    def update(self, state: BodyState) -> None:
        """Sample the IMU."""
        n = self._noise.next()
        r = state.r
        w_body = mul_t(r, state.w)
        a = state.accel_world
        f_body = mul_t(r, (a[0], a[1], a[2] + GRAVITY_M_S2))
        sg, sa = self._imu.gyro_noise_rad_s, self._imu.accel_noise_m_s2
        self.reading = ImuReading(
            state.t_s,
            np.array((w_body[0] + sg * n[0], w_body[1] + sg * n[1], w_body[2] + sg * n[2])),
            np.array((f_body[0] + sa * n[3], f_body[1] + sa * n[4], f_body[2] + sa * n[5])),
        )


class Estimator(Component):
    """The navigation estimate: delayed truth in the drifting odom frame, plus noise.

    The truth of every physics step goes into a delay line (:meth:`record`); a sample takes the
    oldest entry, ``estimator.latency_s`` ago. During an injected localization failure the
    estimate is invalid and its position frozen at the last valid one; velocity stays good.
    """

    def __init__(self, profile: Profile, rng: np.random.Generator) -> None:
        super().__init__(rng)
        est = profile.sensors.estimator
        self._est = est
        self._sigma_gyro = profile.sensors.imu.gyro_noise_rad_s
        self._noise = NoiseStream(rng, 10)
        self.drift = OdomDrift(
            est.drift_m_per_sqrt_s, est.yaw_drift_rad_per_sqrt_s, NoiseStream(rng, 4)
        )
        self._delay: deque[tuple[float, Vec3, Quat, Vec3, Vec3]] = deque(
            maxlen=round(est.latency_s * profile.rates.physics_hz) + 1
        )
        self._failures: list[tuple[float, float]] = []
        self._last_valid_p: Vec3 | None = None
        self.reading: StateEstimate | None = None

    def record(self, state: BodyState) -> None:
        """Push the state of a physics step into the delay line."""
        self._delay.append((state.t_s, state.p, state.q, state.v, state.w))

    def inject_failure(self, start_s: float, duration_s: float) -> None:
        """Make the estimate invalid for ``[start_s, start_s + duration_s)``."""
        self._failures.append((float(start_s), float(start_s + duration_s)))

    def lost(self, t_s: float) -> bool:
        """Whether localization is failed at ``t_s``."""
        return any(lo <= t_s < hi for lo, hi in self._failures)

    def odom_offset(self, t_s: float) -> OdomOffset:
        """The map → odom transform of the drift now."""
        return OdomOffset(t_s, np.array(self.drift.p_m), self.drift.yaw_rad)

    def update(self, state: BodyState) -> None:
        """Sample the estimate (``state`` is unused: the delay line holds the truth it reports)."""
        del state
        est = self._est
        self.drift.step(1.0 / est.rate_hz)
        n = self._noise.next()
        t, p, q, v, w = self._delay[0]
        p_odom, v_odom = self.drift.to_odom(p, v)
        sp, sv, sy = est.position_noise_m, est.velocity_noise_m_s, est.yaw_noise_rad
        p_est = (p_odom[0] + sp * n[0], p_odom[1] + sp * n[1], p_odom[2] + sp * n[2])
        v_est = np.array((v_odom[0] + sv * n[3], v_odom[1] + sv * n[4], v_odom[2] + sv * n[5]))
        half = -(self.drift.yaw_rad + sy * n[6]) / 2.0
        # quat_multiply_xyzw((0, 0, sin, cos), q) in Python floats (its every product and sum,
        # in its order: the same quaternion bit for bit, without numpy scalars at 125 Hz).
        az, aw = math.sin(half), math.cos(half)
        bx, by, bz, bw = q
        q_est = np.array(
            [
                aw * bx + 0.0 * bw + 0.0 * bz - az * by,
                aw * by - 0.0 * bz + 0.0 * bw + az * bx,
                aw * bz + 0.0 * by - 0.0 * bx + az * bw,
                aw * bw - 0.0 * bx - 0.0 * by - az * bz,
            ]
        )
        sg = self._sigma_gyro
        w_body = mul_t(rot(q), w)
        w_est = np.array((w_body[0] + sg * n[7], w_body[1] + sg * n[8], w_body[2] + sg * n[9]))
        valid = not self.lost(t)
        if valid:
            self._last_valid_p = p_est
        elif self._last_valid_p is not None:
            p_est = self._last_valid_p  # lost: the position freezes, velocity stays good
        self.reading = StateEstimate(t, np.array(p_est), v_est, q_est, w_est, valid)


class RangeSensor(Component):
    """A single-beam range finder along body ±z from the centre of mass (TeraRanger-style).

    Args:
        world: ray tests.
        spec: the profile's sensor entry (``min_range_m``, ``max_range_m``, ``noise_m``).
        sign: -1 looks down (body -z), +1 up.
        rng: the run's generator.
        noise: a shared noise stream and its column (the plant's two height sensors share one);
            default a stream of its own.
    """

    def __init__(
        self,
        world: World,
        spec: Any,
        sign: float,
        rng: np.random.Generator,
        *,
        noise: tuple[NoiseStream, int] | None = None,
    ) -> None:
        super().__init__(rng)
        self._ray_test = world.ray_test
        self.spec = spec
        self.sign = sign
        self._noise, self._column = noise if noise is not None else (NoiseStream(rng, 1), 0)
        self.reading: RangeReading | None = None

    def update(self, state: BodyState) -> None:
        """Sample the range (None outside the sensor's limits or with no return)."""
        r, p, spec, sign = state.r, state.p, self.spec, self.sign
        reach = spec.max_range_m
        end = (
            p[0] + reach * (sign * r[2]),
            p[1] + reach * (sign * r[5]),
            p[2] + reach * (sign * r[8]),
        )
        hit = self._ray_test([p], [end], collisionFilterMask=WORLD_GROUP)[0]
        n = self._noise.next()[self._column]
        value: float | None = None
        if hit[0] >= 0:
            value = hit[2] * spec.max_range_m + spec.noise_m * n
            if not spec.min_range_m <= value <= spec.max_range_m:
                value = None
        self.reading = RangeReading(state.t_s, value)


class WheelEncoders(Component):
    """Incremental wheel encoders: quantised joint angles and their rate over the period."""

    def __init__(
        self, world: World, body: VehicleBody, profile: Profile, rng: np.random.Generator
    ) -> None:
        super().__init__(rng)
        self._joint_states = world.joint_states
        self._body_id = body.body_id
        self._links = list(body.wheel_links)
        self._ticks = profile.sensors.wheel_encoder_ticks_per_rev
        self._period_s = 1.0 / profile.sensors.wheel_encoder_rate_hz
        self._prev: tuple[float, float] | None = None
        self.reading: WheelReading | None = None

    def joint_state(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Exact wheel joint angles and rates (left, right), rad and rad/s."""
        s = self._joint_states(self._body_id, self._links)
        return (s[0][0], s[1][0]), (s[0][1], s[1][1])

    def update(self, state: BodyState) -> None:
        """Sample the encoders."""
        states = self._joint_states(self._body_id, self._links)
        ticks = self._ticks
        angles = (quantise_angle(states[0][0], ticks), quantise_angle(states[1][0], ticks))
        prev = self._prev if self._prev is not None else angles
        period = self._period_s
        rates = ((angles[0] - prev[0]) / period, (angles[1] - prev[1]) / period)
        self._prev = angles
        self.reading = WheelReading(state.t_s, angles, rates)


class Lidar(Component):
    """The spinning lidar: all rings at once at the current pose, points in the body frame.

    Args:
        world: the boxes (numpy slab test) and ray tests (``"bullet"``).
        profile: ``sensors.lidar``.
        rng: the run's generator (range noise).
        method: ``"numpy"`` (vectorised slab test) or ``"bullet"`` (``rayTestBatch``); they
            give the same ranges (``bench/plant_rtf.py``).
    """

    def __init__(
        self,
        world: World,
        profile: Profile,
        rng: np.random.Generator,
        method: LidarMethod = "numpy",
    ) -> None:
        super().__init__(rng)
        self._world = world
        self.spec = profile.sensors.lidar
        lid = self.spec
        self.method: LidarMethod = method
        self.directions = lidar_directions(
            lid.beams, lid.elevation_min_deg, lid.elevation_max_deg, lid.azimuth_steps
        )
        self._raycaster = BoxRaycaster(world.boxes)
        self.reading: PointCloud | None = None

    def update(self, state: BodyState) -> None:
        """Take one scan."""
        lid = self.spec
        ranges = self.ranges_m(state, self.method)
        ranges = ranges + lid.noise_m * self.rng.standard_normal(ranges.shape[0])
        keep = np.flatnonzero(
            np.isfinite(ranges) & (ranges >= lid.min_range_m) & (ranges <= lid.max_range_m)
        )
        # np.take gathers rows several times faster than fancy indexing; the same values.
        points = np.take(self.directions, keep, axis=0) * ranges.take(keep)[:, None]
        points[:, 2] += lid.mount_height_m
        self.reading = PointCloud(state.t_s, points, int(self.directions.shape[0]))

    def ranges_m(self, state: BodyState, method: LidarMethod = "numpy") -> NDArray[np.float64]:
        """Noise-free ranges at ``state``, (rays,), ``inf`` for no return."""
        lid = self.spec
        rmat = np.array(state.r).reshape(3, 3)
        origin = np.array(state.p) + rmat[:, 2] * lid.mount_height_m
        dirs = self.directions @ rmat.T
        if method == "numpy":
            return self._raycaster.cast(origin, dirs, lid.max_range_m)
        ends = origin + dirs * lid.max_range_m
        starts = np.broadcast_to(origin, ends.shape)
        out = np.empty(dirs.shape[0])
        for lo in range(0, dirs.shape[0], BULLET_MAX_RAYS):
            hi = min(lo + BULLET_MAX_RAYS, dirs.shape[0])
            hits = self._world.ray_test(
                starts[lo:hi], ends[lo:hi], numThreads=0, collisionFilterMask=WORLD_GROUP
            )
            out[lo:hi] = [h[2] * lid.max_range_m if h[0] >= 0 else math.inf for h in hits]
        return out


class PowerModule(Component):
    """The power module: avionics plus rotor power into the battery model, sampled.

    :meth:`draw` integrates every physics step; a sample steps the battery at the mean power since
    the previous sample, so the pack sees the energy the rotors really drew between samples.
    """

    def __init__(self, profile: Profile, rng: np.random.Generator) -> None:
        super().__init__(rng)
        self._avionics_w = profile.power.avionics_w
        self.battery = Battery(profile.battery)
        self.power_w = profile.power.avionics_w
        self.energy_j = 0.0
        self._energy_since_sample_j = 0.0
        self._time_since_sample_s = 0.0
        self.reading: BatteryReading | None = None

    def draw(self, rotor_power_w: float, dt_s: float) -> None:
        """Add one physics step of avionics + rotor power."""
        power = self._avionics_w + rotor_power_w
        self.power_w = power
        self.energy_j += power * dt_s
        self._energy_since_sample_j += power * dt_s
        self._time_since_sample_s += dt_s

    def update(self, state: BodyState) -> None:
        """Sample the pack."""
        elapsed = self._time_since_sample_s
        if elapsed > 0.0:
            pack = self.battery.step(self._energy_since_sample_j / elapsed, elapsed)
        else:
            pack = self.battery.step(self.power_w, 0.0)
        self._energy_since_sample_j = 0.0
        self._time_since_sample_s = 0.0
        self.reading = BatteryReading(state.t_s, pack.voltage_v, pack.current_a, pack.soc)
