"""The pybullet plant against hand-derived physics and sensor values."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence

import numpy as np
import pytest
from numpy.testing import assert_allclose

from rollocli.config import GRAVITY_M_S2, Profile, load_profile
from rollocli.geometry import Box, euler_from_quat_xyzw, quat_from_euler_xyzw, rotation_matrix_xyzw
from rollocli.plant import Plant
from rollocli.timing import Scheduler
from rollocli.vehicle import AttitudeTarget, ControlProfile, Vehicle

PROFILE = load_profile()
LEVEL = (0.0, 0.0, 0.0, 1.0)
ROLLING_THROTTLE = 12.6 / PROFILE.rotors.max_thrust_total_n

MakePlant = Callable[..., Plant]


def _quat(roll: float, pitch: float, yaw: float) -> tuple[float, float, float, float]:
    q = quat_from_euler_xyzw(roll, pitch, yaw)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def _run(plant: Plant, seconds: float) -> Scheduler:
    scheduler = Scheduler(plant.profile.rates.physics_hz)
    plant.register(scheduler)
    scheduler.run_until(seconds)
    return scheduler


@pytest.fixture
def make_plant() -> Iterator[MakePlant]:
    plants: list[Plant] = []

    def make(boxes: Sequence[Box] = (), *, profile: Profile = PROFILE, **kwargs: object) -> Plant:
        kwargs.setdefault("lidar", False)
        plant = Plant(profile, boxes, **kwargs)  # type: ignore[arg-type]
        plants.append(plant)
        return plant

    yield make
    for plant in plants:
        plant.close()


def test_plant_is_a_vehicle(make_plant: MakePlant) -> None:
    assert isinstance(make_plant(), Vehicle)


def test_drop_follows_gravity_with_quadratic_drag(make_plant: MakePlant) -> None:
    plant = make_plant(start_p_world_m=(0.0, 0.0, 5.0), airborne_trim=False)
    for _ in range(125):  # 0.5 s, motors off
        plant.step()
    truth = plant.truth()
    # m dv/dt = -m g + c v²: v = -v_t tanh(g t / v_t), z = z0 - v_t²/g · ln cosh(g t / v_t).
    c_z = PROFILE.frame.drag_coefficient_n_s2_m2[2]
    v_t = math.sqrt(PROFILE.mass.total_kg * GRAVITY_M_S2 / c_z)
    t = 0.5
    v = -v_t * math.tanh(GRAVITY_M_S2 * t / v_t)
    z = 5.0 - v_t**2 / GRAVITY_M_S2 * math.log(math.cosh(GRAVITY_M_S2 * t / v_t))
    assert_allclose(truth.v_world_m_s[2], v, atol=0.01)  # semi-implicit Euler at 250 Hz
    assert_allclose(truth.p_world_m[2], z, atol=0.01)
    assert_allclose(truth.p_world_m[:2], [0.0, 0.0], atol=1e-9)


def test_open_loop_hover_holds_altitude(make_plant: MakePlant) -> None:
    plant = make_plant(start_p_world_m=(0.0, 0.0, 1.0))
    plant.send_attitude_target(AttitudeTarget(0.0, LEVEL, PROFILE.hover_throttle))
    _run(plant, 2.0)
    truth = plant.truth()
    # Only the ground effect at 1.05 m (+0.11 % thrust) moves it: ½ · 0.011 m/s² · 4 s² = 2 cm.
    assert abs(truth.p_world_m[2] - 1.0) < 0.04
    assert np.linalg.norm(truth.p_world_m[:2]) < 0.02
    roll, pitch, _ = euler_from_quat_xyzw(truth.q_wb_xyzw)
    assert abs(roll) < 0.01
    assert abs(pitch) < 0.01
    assert not plant.in_contact()
    assert_allclose(plant.rotor_thrusts_n(), np.full(4, PROFILE.weight_n / 4), rtol=0.02)
    # Power at hover: the paper's 971.9 W (hand-checked in tests/power).
    assert_allclose(plant.electrical_power_w(), 971.9, rtol=0.015)
    battery = plant.battery()
    assert battery is not None
    assert battery.power_w is not None
    assert_allclose(battery.power_w, 971.9, rtol=0.015)


def test_pinned_axle_pitch_step_settles(make_plant: MakePlant) -> None:
    plant = make_plant(pin_axle=True)
    target = AttitudeTarget(
        0.0, _quat(0.0, 0.2, 0.0), ROLLING_THROTTLE, profile=ControlProfile.ROLLING
    )
    plant.send_attitude_target(target)
    _run(plant, 3.0)
    truth = plant.truth()
    _, pitch, _ = euler_from_quat_xyzw(truth.q_wb_xyzw)
    assert_allclose(pitch, 0.2, atol=0.02)
    assert_allclose(truth.p_world_m, [0.0, 0.0, PROFILE.wheels.radius_m], atol=2e-3)


def test_rolling_forward_without_lateral_slip(make_plant: MakePlant) -> None:
    plant = make_plant()
    target = AttitudeTarget(
        0.0, _quat(0.0, 0.1, 0.0), ROLLING_THROTTLE, profile=ControlProfile.ROLLING
    )
    plant.send_attitude_target(target)
    scheduler = Scheduler(PROFILE.rates.physics_hz)
    plant.register(scheduler)
    worst_slip = 0.0
    for k in range(1, 16):
        scheduler.run_until(0.2 * k)
        truth = plant.truth()
        v_body = rotation_matrix_xyzw(truth.q_wb_xyzw).T @ truth.v_world_m_s
        worst_slip = max(worst_slip, abs(v_body[1]))
        assert plant.in_contact()
        assert not plant.collided()
    truth = plant.truth()
    # Net forward force 12.6 sin 0.1 - C_rr (m g - 12.6 cos 0.1) = 0.68 N: it must roll forward.
    assert truth.v_world_m_s[0] > 0.2
    assert truth.p_world_m[0] > 0.2
    assert worst_slip < 0.02
    assert_allclose(truth.p_world_m[2], PROFILE.wheels.radius_m, atol=2e-3)
    wheels = plant.wheels()
    assert wheels is not None
    # Rolling forward turns both wheels positively about body +y; v = ω R.
    assert min(wheels.rate_rad_s) > 0.0
    assert_allclose(
        np.mean(wheels.rate_rad_s) * PROFILE.wheels.radius_m, truth.v_world_m_s[0], rtol=0.1
    )


def test_runs_are_deterministic_per_seed(make_plant: MakePlant) -> None:
    def run(seed: int) -> tuple[np.ndarray, np.ndarray]:
        plant = make_plant(seed=seed, lidar=True)
        target = AttitudeTarget(
            0.0, _quat(0.0, 0.1, 0.3), ROLLING_THROTTLE, profile=ControlProfile.ROLLING
        )
        plant.send_attitude_target(target)
        _run(plant, 0.5)
        estimate = plant.estimate()
        cloud = plant.point_cloud()
        assert estimate is not None
        assert cloud is not None
        return np.concatenate([plant.truth().p_world_m, estimate.p_world_m]), cloud.points_body_m

    a, cloud_a = run(3)
    b, cloud_b = run(3)
    c, _ = run(4)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(cloud_a, cloud_b)
    assert not np.array_equal(a[3:], c[3:])


def test_lidar_sees_a_box_at_the_hand_computed_range(make_plant: MakePlant) -> None:
    wall = Box((3.0, 0.0, 1.0), (1.0, 4.0, 2.0), name="wall")
    plant = make_plant([wall], lidar=True)
    lid = PROFILE.sensors.lidar
    # Sensor at x = 0, h = R + 0.12 = 0.32 m up; the wall's face at x = 2.5. Azimuth 0, elevation
    # e: the wall at 2.5 / cos e (0.32 + 2.5 tan e < 2 for all of ±15°), unless a downward ring
    # meets the floor first, at h / sin(-e) (for e below -atan(0.32 / 2.5) = -7.3°).
    elevations = np.radians(np.linspace(lid.elevation_min_deg, lid.elevation_max_deg, lid.beams))
    h = PROFILE.wheels.radius_m + lid.mount_height_m
    with np.errstate(divide="ignore"):
        floor_hit = np.where(elevations < 0, h / np.sin(-elevations), np.inf)
    expected = np.minimum(2.5 / np.cos(elevations), floor_hit)
    assert_allclose(expected[:4], h / np.sin(np.radians([15, 13, 11, 9])))
    for method in ("numpy", "bullet"):
        ranges = plant.lidar_ranges_m(method).reshape(lid.beams, lid.azimuth_steps)
        assert_allclose(ranges[:, 0], expected, atol=2e-3)  # 2 mm: the start pose is 0.1 mm up
        # Straight back (azimuth 180°): only the floor, for the downward rings.
        back = ranges[:, lid.azimuth_steps // 2]
        floor = (PROFILE.wheels.radius_m + lid.mount_height_m) / np.sin(-elevations[:7])
        assert_allclose(back[:7], floor, rtol=2e-3)
        assert np.all(np.isinf(back[8:]))
    _run(plant, 0.1)
    cloud = plant.point_cloud()
    assert cloud is not None
    assert cloud.ray_count == lid.beams * lid.azimuth_steps
    ahead = cloud.points_body_m[
        np.abs(np.arctan2(cloud.points_body_m[:, 1], cloud.points_body_m[:, 0])) < 1e-3
    ]
    assert ahead.shape[0] == lid.beams
    # Rings 4 and up hit the wall face x = 2.5 (noise along the ray, < 4σ).
    assert_allclose(ahead[4:, 0], 2.5, atol=4 * lid.noise_m)
    assert_allclose(ahead[:4, 2], -PROFILE.wheels.radius_m, atol=4 * lid.noise_m)  # the floor


def test_numpy_and_bullet_lidar_agree(make_plant: MakePlant) -> None:
    rng = np.random.default_rng(7)
    boxes = [
        Box((float(x), float(y), 0.5), (0.6, 1.2, 1.0), yaw_rad=float(yaw))
        for x, y, yaw in zip(
            rng.uniform(-8, 8, 12),
            rng.uniform(-8, 8, 12),
            rng.uniform(-math.pi, math.pi, 12),
            strict=True,
        )
        if math.hypot(x, y) > 1.5
    ]
    plant = make_plant(boxes, start_p_world_m=(0.0, 0.0, 1.0), start_yaw_rad=0.4)
    a = plant.lidar_ranges_m("numpy")
    b = plant.lidar_ranges_m("bullet")
    np.testing.assert_array_equal(np.isinf(a), np.isinf(b))
    finite = np.isfinite(a)
    assert finite.sum() > 1000
    # Bullet's ray-convex test stops within a few millimetres at grazing incidence.
    assert_allclose(a[finite], b[finite], atol=5e-3)
    assert np.median(np.abs(a[finite] - b[finite])) < 1e-4


def test_height_sensors_on_the_floor_and_under_a_ceiling(make_plant: MakePlant) -> None:
    ceiling = Box((0.0, 0.0, 2.05), (4.0, 4.0, 0.1), name="ceiling")
    plant = make_plant([ceiling])
    _run(plant, 0.1)
    down, up = plant.height_down(), plant.height_up()
    assert down is not None
    assert up is not None
    assert down.range_m is not None
    assert up.range_m is not None
    noise = PROFILE.sensors.height_down.noise_m
    assert_allclose(down.range_m, PROFILE.wheels.radius_m, atol=4 * noise)
    assert_allclose(up.range_m, 2.0 - PROFILE.wheels.radius_m, atol=4 * noise)
    assert plant.in_contact()


def test_rotor_heights_from_ray_cast_over_a_platform(make_plant: MakePlant) -> None:
    # A 0.3 m platform under the front rotors only (x from 0.1 to 1.0 m).
    platform = Box((0.55, 0.0, 0.15), (0.9, 2.0, 0.3), name="platform")
    plant = make_plant([platform], start_p_world_m=(0.0, 0.0, 0.6))
    hub = 0.6 + PROFILE.frame.rotor_height_m
    heights = plant.rotor_heights_m()
    assert_allclose(heights, [hub - 0.3, hub - 0.3, hub, hub], atol=1e-6)
    # Cheeseman–Bennett gain 1 / (1 - (R / 4h)²) on the force, k_ge on the power.
    plant.send_attitude_target(AttitudeTarget(0.0, LEVEL, PROFILE.hover_throttle))
    plant.step()
    r = PROFILE.rotors.prop_diameter_m / 2
    gain = 1.0 / (1.0 - (r / (4.0 * np.array([hub - 0.3, hub - 0.3, hub, hub]))) ** 2)
    assert_allclose(plant.rotor_forces_n(), plant.rotor_thrusts_n() * gain, rtol=1e-9)


def test_estimate_is_delayed_drifting_odometry(make_plant: MakePlant) -> None:
    plant = make_plant(seed=1, start_p_world_m=(0.0, 0.0, 1.0))
    plant.send_attitude_target(AttitudeTarget(0.0, LEVEL, PROFILE.hover_throttle))
    plant.inject_localization_failure(1.0, 0.5)
    scheduler = Scheduler(PROFILE.rates.physics_hz)
    plant.register(scheduler)
    scheduler.run_until(0.9)
    estimate = plant.estimate()
    assert estimate is not None
    assert estimate.valid
    # Latency: the estimate describes the state 0.02 s before the latest sample.
    assert_allclose(plant.time_s() - estimate.t_s, 0.02 + 0.004, atol=1e-9)
    offset = plant.odom_offset()
    yaw = offset.yaw_map_odom_rad
    rz = np.array(
        [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    )
    p_map = offset.p_map_odom_m + rz @ estimate.p_world_m
    assert_allclose(p_map, plant.truth().p_world_m, atol=0.03)
    scheduler.run_until(1.4)
    lost = plant.estimate()
    assert lost is not None
    assert not lost.valid
    scheduler.run_until(1.45)
    still = plant.estimate()
    assert still is not None
    np.testing.assert_array_equal(still.p_world_m, lost.p_world_m)
    assert_allclose(still.v_world_m_s, rz.T @ plant.truth().v_world_m_s, atol=0.05)
    scheduler.run_until(1.6)
    back = plant.estimate()
    assert back is not None
    assert back.valid


def test_imu_at_rest_reads_gravity_up(make_plant: MakePlant) -> None:
    plant = make_plant()
    _run(plant, 0.5)
    imu = plant.imu()
    assert imu is not None
    assert_allclose(imu.accel_body_m_s2, [0.0, 0.0, GRAVITY_M_S2], atol=0.15)
    assert_allclose(imu.gyro_body_rad_s, [0.0, 0.0, 0.0], atol=0.015)


def test_collision_with_a_box_under_the_frame(make_plant: MakePlant) -> None:
    # A block narrower than the track: the frame lands on it, the wheels never touch the floor.
    block = Box((0.0, 0.0, 0.15), (0.3, 0.3, 0.3), name="block")
    plant = make_plant([block], start_p_world_m=(0.0, 0.0, 0.45), airborne_trim=False)
    _run(plant, 0.5)
    assert plant.collided()
    assert not plant.in_contact()


def test_landing_on_a_platform_is_support_not_collision(make_plant: MakePlant) -> None:
    platform = Box((0.0, 0.0, 0.15), (2.0, 2.0, 0.3), name="platform")
    plant = make_plant([platform], start_p_world_m=(0.0, 0.0, 0.55), airborne_trim=False)
    _run(plant, 0.6)
    assert plant.in_contact()
    assert not plant.collided()
    assert_allclose(plant.truth().p_world_m[2], 0.3 + PROFILE.wheels.radius_m, atol=3e-3)


def test_quad_without_wheels_stands_on_skids(make_plant: MakePlant) -> None:
    profile = load_profile("quad-no-wheels")
    plant = make_plant(profile=profile)
    _run(plant, 0.5)
    assert plant.wheels() is None
    assert plant.in_contact()
    assert not plant.collided()
    assert_allclose(plant.truth().p_world_m[2], profile.wheels.radius_m, atol=3e-3)
    # A pitch target cannot roll it: it stays where it is.
    target = AttitudeTarget(0.0, _quat(0.0, 0.1, 0.0), 0.2, profile=ControlProfile.ROLLING)
    plant.send_attitude_target(target)
    _run(plant, 1.0)
    assert abs(plant.truth().p_world_m[0]) < 0.02


def test_flying_yaw_step_converges(make_plant: MakePlant) -> None:
    plant = make_plant(start_p_world_m=(0.0, 0.0, 2.0))
    plant.send_attitude_target(AttitudeTarget(0.0, _quat(0.0, 0.0, 0.3), PROFILE.hover_throttle))
    _run(plant, 2.0)
    roll, pitch, yaw = euler_from_quat_xyzw(plant.truth().q_wb_xyzw)
    assert_allclose(yaw, 0.3, atol=0.02)
    assert abs(roll) < 0.01
    assert abs(pitch) < 0.01


def test_rolling_yaw_step_while_pitched_converges(make_plant: MakePlant) -> None:
    plant = make_plant()
    target = AttitudeTarget(
        0.0, _quat(0.0, 0.15, 0.4), ROLLING_THROTTLE, profile=ControlProfile.ROLLING
    )
    plant.send_attitude_target(target)
    _run(plant, 4.0)
    roll, pitch, yaw = euler_from_quat_xyzw(plant.truth().q_wb_xyzw)
    assert_allclose(yaw, 0.4, atol=0.04)
    assert_allclose(pitch, 0.15, atol=0.02)
    assert abs(roll) < 0.01
    assert plant.in_contact()
