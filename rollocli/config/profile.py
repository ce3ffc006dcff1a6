"""The vehicle profile: mass, geometry, rotors, wheels, power, battery, sensors and gains.

A profile is a YAML file (``profiles/rollocopter.yaml``) validated into :class:`Profile`, a tree of
frozen dataclasses. Every value has its unit in its name. Which values are measured in the paper and
which are assumed is written beside each value in the YAML files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from rollocli.config import bounds
from rollocli.config.schema import fraction, nonneg, positive, spec, within
from rollocli.errors import ConfigError

__all__ = [
    "AIR_DENSITY_KG_M3",
    "GRAVITY_M_S2",
    "Battery",
    "Controller",
    "EmulatedAutopilot",
    "Estimator",
    "FlyingGains",
    "Frame",
    "HeightSensor",
    "Imu",
    "Lidar",
    "Mass",
    "Power",
    "Profile",
    "Rates",
    "RollingGains",
    "RollingThrust",
    "Rotors",
    "Sensors",
    "Wheels",
]

GRAVITY_M_S2 = 9.80665
AIR_DENSITY_KG_M3 = 1.225


@dataclass(frozen=True)
class Mass:
    """Mass and inertia. The inertia is about the centre of mass in body FLU axes."""

    total_kg: float = spec(positive)
    wheels_kg: float = spec(nonneg, doc="wheels, bearings, shaft and mounts (included in total)")
    ixx_kg_m2: float = spec(positive)
    iyy_kg_m2: float = spec(positive)
    izz_kg_m2: float = spec(positive)

    def _validate(self, path: str, prefix: str) -> None:
        if self.wheels_kg >= self.total_kg:
            raise ConfigError(
                path,
                f"{prefix}.wheels_kg",
                f"expected less than total_kg ({self.total_kg:g}), got {self.wheels_kg:g}",
            )


@dataclass(frozen=True)
class Frame:
    """Airframe geometry (X configuration, body FLU, origin at the centre of mass)."""

    arm_length_m: float = spec(positive, doc="centre to rotor axis")
    rotor_height_m: float = spec(doc="rotor plane above the centre of mass")
    body_size_m: tuple[float, float, float] = spec(positive, doc="collision box x, y, z")
    drag_coefficient_n_s2_m2: tuple[float, float, float] = spec(
        nonneg, doc="quadratic body drag per axis, F = -c v|v|"
    )


@dataclass(frozen=True)
class Rotors:
    """Rotors, propellers and motors (four, X layout, front-left spinning counter-clockwise)."""

    prop_diameter_m: float = spec(positive)
    max_thrust_total_n: float = spec(positive, doc="all four rotors at full throttle")
    drag_torque_per_thrust_m: float = spec(positive, doc="yaw drag torque / thrust, k_m")
    motor_time_constant_s: float = spec(positive)
    min_thrust_fraction: float = spec(fraction, doc="idle thrust as a fraction of max")


@dataclass(frozen=True)
class Wheels:
    """Two passive wheels on a shaft along body y through the centre of mass."""

    radius_m: float = spec(positive)
    width_m: float = spec(positive)
    track_m: float = spec(positive, doc="distance between the wheel mid-planes")
    friction: float = spec(positive, doc="lateral/rolling Coulomb coefficient with the floor")
    rolling_resistance: float = spec(nonneg, doc="rolling resistance coefficient C_rr")
    bearing_damping_n_m_s: float = spec(nonneg, doc="viscous torque in the wheel bearings")
    prop_ground_clearance_m: float = spec(
        nonneg, doc="least distance from a propeller tip to the ground that rolling keeps"
    )


@dataclass(frozen=True)
class Power:
    """Electrical power model: P = P_avionics + Σ rotor power (momentum theory / efficiency)."""

    avionics_w: float = spec(nonneg)
    efficiency: float = spec(within(0.05, 1.0), doc="figure of merit × motor × ESC")
    wash_blockage: float = spec(
        within(0.3, 1.0), doc="fraction of ideal efficiency left by the wheels in the slipstream"
    )
    ground_effect: bool = spec(default=True)


@dataclass(frozen=True)
class Battery:
    """A LiPo pack: series cells, capacity, internal resistance and open-circuit voltage curve."""

    cells: int = spec(positive)
    capacity_ah: float = spec(positive)
    internal_resistance_ohm: float = spec(nonneg, doc="whole pack")
    ocv_soc: tuple[float, ...] = spec(fraction, doc="state of charge points, ascending")
    ocv_cell_v: tuple[float, ...] = spec(within(2.5, 4.5), doc="cell voltage at each point")
    initial_soc: float = spec(fraction)
    reserve_soc: float = spec(fraction, doc="land/abort below this state of charge")

    def _validate(self, path: str, prefix: str) -> None:
        if len(self.ocv_soc) != len(self.ocv_cell_v) or len(self.ocv_soc) < 2:
            raise ConfigError(
                path,
                f"{prefix}.ocv_cell_v",
                f"expected as many values as ocv_soc ({len(self.ocv_soc)}, at least 2), "
                f"got {len(self.ocv_cell_v)}",
            )
        if any(b <= a for a, b in zip(self.ocv_soc, self.ocv_soc[1:], strict=False)):
            raise ConfigError(path, f"{prefix}.ocv_soc", "expected ascending values")


@dataclass(frozen=True)
class Imu:
    """IMU (the Pixhawk's)."""

    rate_hz: float = spec(positive)
    gyro_noise_rad_s: float = spec(nonneg)
    accel_noise_m_s2: float = spec(nonneg)


@dataclass(frozen=True)
class Estimator:
    """State estimate in the manner of VIO fused with the IMU in an EKF."""

    rate_hz: float = spec(positive)
    latency_s: float = spec(nonneg)
    position_noise_m: float = spec(nonneg)
    velocity_noise_m_s: float = spec(nonneg)
    yaw_noise_rad: float = spec(nonneg)
    drift_m_per_sqrt_s: float = spec(nonneg, doc="random-walk drift of the odom frame")
    yaw_drift_rad_per_sqrt_s: float = spec(nonneg)


@dataclass(frozen=True)
class HeightSensor:
    """A TeraRanger-like single-beam range sensor."""

    rate_hz: float = spec(positive)
    min_range_m: float = spec(nonneg)
    max_range_m: float = spec(positive)
    noise_m: float = spec(nonneg)


@dataclass(frozen=True)
class Lidar:
    """A VLP-16-like spinning lidar."""

    rate_hz: float = spec(positive)
    beams: int = spec(positive)
    elevation_min_deg: float = spec(within(-90, 90))
    elevation_max_deg: float = spec(within(-90, 90))
    azimuth_steps: int = spec(positive, doc="rays per beam per scan")
    max_range_m: float = spec(positive)
    min_range_m: float = spec(nonneg)
    noise_m: float = spec(nonneg)
    mount_height_m: float = spec(doc="above the centre of mass, body z")


@dataclass(frozen=True)
class Sensors:
    """All sensors of the vehicle."""

    imu: Imu
    estimator: Estimator
    height_down: HeightSensor
    height_up: HeightSensor
    wheel_encoder_rate_hz: float = spec(positive)
    wheel_encoder_ticks_per_rev: int = spec(positive)
    lidar: Lidar = spec()


@dataclass(frozen=True)
class Pid:
    """One PID loop. ``i_limit`` clamps the integrator's contribution."""

    kp: float = spec(positive)
    ki: float = spec(nonneg, default=0.0)
    kd: float = spec(nonneg, default=0.0)
    i_limit: float = spec(nonneg, default=0.0)


@dataclass(frozen=True)
class FlyingGains:
    """PX4-style cascade. Gains per axis group: horizontal (xy) and vertical (z)."""

    position_xy: Pid
    position_z: Pid
    velocity_xy: Pid
    velocity_z: Pid
    max_velocity_xy_m_s: float = spec(positive)
    max_velocity_z_m_s: float = spec(positive)
    tilt_limit_deg: float = spec(within(1, 80))
    attitude: Pid = spec(doc="attitude P (rad/s per rad); roll and pitch")
    attitude_yaw: Pid = spec()
    rate: Pid = spec(doc="body rate PID on roll and pitch (N·m per rad/s)")
    rate_yaw: Pid = spec()


@dataclass(frozen=True)
class RollingThrust:
    """How much collective thrust to hold while rolling."""

    mode: Literal["fixed", "adaptive"] = spec()
    fixed_n: float = spec(positive, doc="the paper's way: a constant collective thrust")
    floor_n: float = spec(nonneg, doc="never below this (autopilot land detectors may need one)")
    margin: float = spec(within(1.0, 5.0), doc="adaptive: thrust × margin over the least needed")


@dataclass(frozen=True)
class RollingGains:
    """The paper's rolling controller (section "Rolling Controller")."""

    position: Pid = spec(doc="pos_k_p: m/s per m of rolling-frame x error")
    yaw: Pid = spec(doc="psi_k_p, psi_k_d: N·m per rad, N·m per rad/s (below the boundary)")
    velocity: Pid = spec(doc="vel_k_d, vel_k_I: m/s² per m/s (the paper names P 'k_d')")
    pitch: Pid = spec(doc="pitch PID, N·m per rad (below the boundary)")
    max_velocity_m_s: float = spec(positive)
    pitch_limit_deg: float = spec(within(1, 80), doc="clipped to the propeller clearance")
    position_dead_band_m: float = spec(nonneg)
    roll: Pid = spec(doc="roll held level so both wheels stay loaded (below the boundary)")
    thrust: RollingThrust = spec()


@dataclass(frozen=True)
class ModeManager:
    """Take-off and landing of the hybrid mode manager."""

    takeoff_clearance_m: float = spec(positive, doc="down clearance that ends a take-off")
    takeoff_climb_rate_m_s: float = spec(positive)
    landing_descent_rate_m_s: float = spec(positive)
    landed_clearance_tolerance_m: float = spec(positive, doc="|clearance - wheel radius| below")
    landed_hold_s: float = spec(positive, doc="held this long to declare landed (paper: 1 s)")


@dataclass(frozen=True)
class Controller:
    """Controller gains and the rates of the loops."""

    flying: FlyingGains
    rolling: RollingGains
    mode: ModeManager


@dataclass(frozen=True)
class Rates:
    """Rates of the scheduler's tasks, Hz. The outer loop is the autopilot boundary's rate."""

    physics_hz: float = spec(within(240, 10000))
    autopilot_hz: float = spec(positive, doc="emulated attitude/rate loops")
    controller_hz: float = spec(positive, doc="outer loop: the rate set-points cross MAVLink at")


@dataclass(frozen=True)
class EmulatedAutopilot:
    """What the sim's emulated autopilot (``rollocli/plant/autopilot.py``) models of the firmware.

    ``rollo`` (the default) keeps the collective thrust the boundary asks for and gives up yaw
    first on saturation, as PX4 does. ``ardupilot`` uses ArduCopter's mixer instead, which raises
    the collective for roll, pitch and yaw headroom (up to ``ATC_THR_MIX_MAX`` of the way to
    hover): ``rollo sim`` then predicts what an ArduCopter drawing the same moments uses.
    """

    emulate: Literal["rollo", "ardupilot"] = spec(default="rollo")


@dataclass(frozen=True)
class Profile:
    """A validated vehicle profile."""

    name: str
    description: str
    mass: Mass
    frame: Frame
    rotors: Rotors
    wheels: Wheels
    power: Power
    battery: Battery
    sensors: Sensors
    controller: Controller
    rates: Rates
    autopilot: EmulatedAutopilot = spec(default=EmulatedAutopilot())
    has_wheels: bool = spec(default=True)
    schema: str = spec(default="rollo.profile/1")

    def _validate(self, path: str, prefix: str) -> None:
        bounds.check_profile(self, path)
        if self.rotors.max_thrust_total_n <= self.weight_n:
            raise ConfigError(
                path,
                "rotors.max_thrust_total_n",
                f"expected more than the weight ({self.weight_n:.1f} N), "
                f"got {self.rotors.max_thrust_total_n:g}",
            )
        thrust = self.controller.rolling.thrust
        if thrust.fixed_n > self.rotors.max_thrust_total_n:
            raise ConfigError(
                path,
                "controller.rolling.thrust.fixed_n",
                f"expected at most max_thrust_total_n ({self.rotors.max_thrust_total_n:g}), "
                f"got {thrust.fixed_n:g}",
            )
        if self.has_wheels and self.rolling_pitch_limit_rad <= math.radians(1.0):
            raise ConfigError(
                path,
                "wheels.radius_m",
                "expected wheels large enough for the propellers to clear the ground "
                f"when pitched, got {self.wheels.radius_m:g}",
            )
        if self.schema != "rollo.profile/1":
            raise ConfigError(path, "schema", f"expected rollo.profile/1, got {self.schema!r}")

    @property
    def weight_n(self) -> float:
        """Weight m·g of the whole vehicle."""
        return self.mass.total_kg * GRAVITY_M_S2

    @property
    def hover_throttle(self) -> float:
        """Normalised collective thrust at hover (PX4 MPC_THR_HOVER, ArduPilot MOT_THST_HOVER).

        With rollo's linear thrust curve this is weight / max thrust.
        """
        return self.weight_n / self.rotors.max_thrust_total_n

    @property
    def rotor_positions_m(self) -> tuple[tuple[float, float, float], ...]:
        """Rotor hub positions in body FLU: front-left, front-right, rear-right, rear-left."""
        a = self.frame.arm_length_m / math.sqrt(2.0)
        h = self.frame.rotor_height_m
        return ((a, a, h), (a, -a, h), (-a, -a, h), (-a, a, h))

    @property
    def rotor_spin(self) -> tuple[int, ...]:
        """Spin sign about body z (+1 counter-clockwise seen from above) per rotor."""
        return (1, -1, 1, -1)

    @property
    def prop_disk_area_m2(self) -> float:
        """Disk area of one propeller."""
        return math.pi * (self.rotors.prop_diameter_m / 2.0) ** 2

    @property
    def prop_clearance_pitch_limit_rad(self) -> float:
        """Largest pitch at which a propeller tip keeps ``prop_ground_clearance_m`` off flat ground.

        The axle is at the centre of mass, ``radius_m`` above the ground. A rotor at body
        (x, z) with tip reach ``x + r_prop`` pitched by θ has its tip at height
        ``R + z cosθ - (x + r_prop) sinθ`` (ignoring the small z·sinθ term of the tip).
        """
        if not self.has_wheels:
            return 0.0
        x = self.frame.arm_length_m / math.sqrt(2.0) + self.rotors.prop_diameter_m / 2.0
        z = self.frame.rotor_height_m
        room = self.wheels.radius_m - self.wheels.prop_ground_clearance_m
        # x sinθ - z cosθ = r sin(θ - φ) with r = |(x, z)|, φ = atan2(z, x): solve for = room.
        r = math.hypot(x, z)
        if room <= -z:
            return 0.0
        if room >= r:
            return math.pi / 2
        theta = math.atan2(z, x) + math.asin(room / r)
        return max(0.0, min(math.pi / 2, theta))

    @property
    def rolling_pitch_limit_rad(self) -> float:
        """The rolling pitch limit: the configured one, clipped to the propeller clearance."""
        configured = math.radians(self.controller.rolling.pitch_limit_deg)
        return min(configured, self.prop_clearance_pitch_limit_rad)
