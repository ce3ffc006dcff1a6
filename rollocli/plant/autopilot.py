"""The emulated autopilot below the boundary: attitude laws and the mixer (no pybullet).

Input is the boundary's :class:`~rollocli.vehicle.AttitudeTarget` (desired attitude, normalised
throttle: collective thrust = throttle × ``rotors.max_thrust_total_n``) and the autopilot's own
attitude estimate and body rates. Output is four rotor thrust commands. Two laws, chosen by
``target.profile``:

``FLYING`` (PX4 ``mc_att_control`` + ``mc_rate_control``)
    The quaternion attitude error, tilt prioritised over yaw as PX4 does (reduced attitude, then
    the yaw part blended in by ``attitude_yaw.kp / attitude.kp``), times the attitude P gains gives
    desired body rates; a body-rate PID (derivative on the filtered measurement, as PX4) gives
    the moments M = (M_x, M_y, M_z) in N·m.

``ROLLING`` (the paper's rolling controller, section "Rolling Controller")
    With θ, ψ, φ the pitch, yaw and roll of the body (Z-Y-X Euler; positive pitch = nose down =
    thrust tilted forward, about body +y through the axle):

    * pitch PID about the axle: ``bM_y = kp·d_S1(θd, θ) + kd·(-θ̇) + ki·χ₂``
    * yaw PD on S¹ in the rolling frame: ``rM_z = kp·d_S1(ψd, ψ) + kd·(ψ̇d - ψ̇)``, with ψ̇d from
      ``target.yaw_rate_rad_s`` (0 if absent), rotated into the pitched body:
      ``bM_x = -sinθ·rM_z``, ``bM_z = cosθ·rM_z`` (the body moment whose world image is pure
      ``rM_z`` about the vertical: ``R_y(θ) (-sinθ, 0, cosθ) M = (0, 0, M)``)
    * roll held level by a PD: ``bM_x += kp·(0 - φ) + kd·(-φ̇)`` so both wheels stay loaded.

    On hardware there is no such law: the autopilot's own attitude loop (PX4/ArduPilot) tracks the
    same attitude target in both modes and the link ignores ``target.profile``. The plant emulates
    the paper's own below-boundary loops so the paper's rolling gains can be exercised.

The mixer maps (collective thrust, M_x, M_y, M_z) to four rotor thrusts for the X layout
(``profile.rotor_positions_m``, ``profile.rotor_spin``, ``k_m``); on saturation it keeps the
collective thrust, then roll/pitch, and gives up yaw first (PX4 without airmode, simplified).
With ``autopilot.emulate: ardupilot`` in the profile it is ArduCopter's mixer instead
(:class:`ArduCopterMixer`), which raises the collective for attitude and yaw headroom.
:func:`ardupilot_params` gives the ArduCopter parameters that make the real firmware's loops
this module's rolling law.

Integrators reset whenever ``target.profile`` changes, and freeze while the collective thrust is
below a quarter of the weight (PX4 freezes them while its land detector says landed).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.config.profile import Profile
from rollocli.geometry.angles import d_s1
from rollocli.vehicle.types import AttitudeTarget, ControlProfile

__all__ = [
    "MAX_RATE_RP_RAD_S",
    "MAX_RATE_YAW_RAD_S",
    "ArduCopterMixer",
    "Autopilot",
    "Mixer",
    "Quat",
    "ardupilot_params",
]

#: PX4 MC_ROLLRATE_MAX / MC_PITCHRATE_MAX (220 °/s).
MAX_RATE_RP_RAD_S = math.radians(220.0)
#: PX4 MC_YAWRATE_MAX (200 °/s).
MAX_RATE_YAW_RAD_S = math.radians(200.0)
#: PX4 IMU_DGYRO_CUTOFF: low-pass of the rate derivative, Hz.
D_TERM_CUTOFF_HZ = 30.0

Quat = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]


# Plain-float quaternion helpers: the autopilot runs every physics step, and tuple arithmetic on
# four numbers is several times faster than numpy on arrays this small.
def _qmul(a: Quat, b: Quat) -> Quat:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    )


def _qconj(q: Quat) -> Quat:
    return (-q[0], -q[1], -q[2], q[3])


def _dcm_z(q: Quat) -> Vec3:
    """Third column of R(q): the body z axis in the world frame."""
    x, y, z, w = q
    return (2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y))


def _quat_between(u: Vec3, v: Vec3) -> Quat:
    """Shortest rotation taking unit vector u to unit vector v (PX4 ``Quatf(u, v)``)."""
    cx = u[1] * v[2] - u[2] * v[1]
    cy = u[2] * v[0] - u[0] * v[2]
    cz = u[0] * v[1] - u[1] * v[0]
    w = 1.0 + u[0] * v[0] + u[1] * v[1] + u[2] * v[2]
    n = math.sqrt(cx * cx + cy * cy + cz * cz + w * w)
    return (cx / n, cy / n, cz / n, w / n)


def _euler(q: Quat) -> Vec3:
    """Z-Y-X Euler angles (roll, pitch, yaw) of a scalar-last quaternion."""
    x, y, z, w = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _clamp(value: float, limit: float) -> float:
    return max(-limit, min(limit, value))


class Mixer:
    """Allocate collective thrust and body moments to the four rotors of an X quadrotor.

    Rotor i at body (x_i, y_i) with spin s_i (+1 counter-clockwise from above) and thrust T_i
    along body +z contributes ``M_x = y_i T_i``, ``M_y = -x_i T_i`` (r × F) and
    ``M_z = -s_i k_m T_i`` (a counter-clockwise rotor's drag torque turns the body clockwise).

    Args:
        profile: rotor positions, spins, ``drag_torque_per_thrust_m`` and thrust limits.
    """

    def __init__(self, profile: Profile) -> None:
        pos = np.asarray(profile.rotor_positions_m, dtype=float)
        spin = np.asarray(profile.rotor_spin, dtype=float)
        k_m = profile.rotors.drag_torque_per_thrust_m
        #: (4, 4) effectiveness: [T, M_x, M_y, M_z] = B @ rotor thrusts.
        self.effectiveness = np.vstack([np.ones(4), pos[:, 1], -pos[:, 0], -spin * k_m])
        self._alloc_rows: list[list[float]] = np.linalg.inv(self.effectiveness).tolist()
        self.max_rotor_n = profile.rotors.max_thrust_total_n / 4.0
        self.min_rotor_n = profile.rotors.min_thrust_fraction * self.max_rotor_n

    def wrench(self, rotor_thrust_n: ArrayLike) -> NDArray[np.float64]:
        """Return [collective thrust N, M_x, M_y, M_z N·m] of four rotor thrusts (shape (4,))."""
        return np.asarray(self.effectiveness @ np.asarray(rotor_thrust_n, dtype=float))

    def _fit(self, base: list[float], extra: list[float]) -> float:
        """Largest k in [0, 1] with base + k·extra inside the rotor limits."""
        k = 1.0
        lo, hi = self.min_rotor_n, self.max_rotor_n
        for b, e in zip(base, extra, strict=True):
            if e > 1e-12 and b + k * e > hi:
                k = max(0.0, (hi - b) / e)
            elif e < -1e-12 and b + k * e < lo:
                k = max(0.0, (lo - b) / e)
        return k

    def allocate(self, thrust_n: float, moment_body_n_m: Sequence[float]) -> list[float]:
        """Return four rotor thrusts (N) for a collective thrust and body moments (M_x, M_y, M_z).

        Unsaturated, ``wrench(allocate(T, M)) == [T, *M]``. Saturated, the collective (clamped
        to what four rotors can give) is kept, roll/pitch are scaled down together to fit, and
        yaw gets what room is left.
        """
        # Plain floats: this runs every physics step on four numbers.
        mx, my, mz = (float(v) for v in moment_body_n_m)
        lo, hi = self.min_rotor_n, self.max_rotor_n
        collective = min(max(float(thrust_n), 4.0 * lo), 4.0 * hi)
        base = [collective / 4.0] * 4
        a = self._alloc_rows
        roll_pitch = [a[i][1] * mx + a[i][2] * my for i in range(4)]
        k = self._fit(base, roll_pitch)
        base = [base[i] + k * roll_pitch[i] for i in range(4)]
        yaw = [a[i][3] * mz for i in range(4)]
        k = self._fit(base, yaw)
        return [min(max(base[i] + k * yaw[i], lo), hi) for i in range(4)]


#: ArduCopter's defaults for its mixer (``AC_AttitudeControl_Multi`` ``ATC_THR_MIX_MAX``, the
#: throttle/attitude priority it uses in flight and in GUIDED, and ``AP_MotorsMulticopter``
#: ``MOT_YAW_HEADROOM`` / 1000).
ARDUPILOT_THR_MIX_MAX = 0.5
ARDUPILOT_YAW_HEADROOM = 0.2


class ArduCopterMixer:
    """ArduCopter's quad mixer (``AP_MotorsMatrix::output_armed_stabilizing``), in newtons.

    Why it exists: rollo's own :class:`Mixer` keeps the collective thrust the boundary asks for
    and gives up yaw first, as PX4 does without airmode. ArduCopter does not: it *raises* the
    collective to ``-rpy_low`` (so that the lowest motor stays at or above zero for the roll,
    pitch and yaw it was asked for), up to ``throttle_avg_max = max(thr, thr·(1 − mix) +
    hover·mix)`` (``AC_AttitudeControl_Multi::get_throttle_avg_max``; in GUIDED, armed and not
    landed, ``mix`` is ``ATC_THR_MIX_MAX``, at least 0.5). A Rollocopter rolling at throttle 0.2
    with ArduCopter's hover 0.66 may so draw up to 0.43 for a spot turn. With
    ``autopilot.emulate: ardupilot`` in the profile the sim uses this mixer, so ``rollo sim``
    predicts what ArduCopter draws.

    The port, per motor i with ArduPilot's factors normalised to ±0.5 per axis
    (``normalise_rpy_factors``): ``rp_i = r·f_r,i + p·f_p,i``; yaw is limited to the room left at
    ``best = min(0.5, throttle_avg_max)`` (``yaw_allowed``, never below ``MOT_YAW_HEADROOM``);
    ``rpy_i = rp_i + y·f_y,i``; a scale ``s ≤ 1`` fits ``rpy_high − rpy_low`` into 1 and keeps
    ``throttle_avg_max + s·rpy_low ≥ 0``; the collective is ``−s·rpy_low`` plus what is left of
    the asked throttle above it (none when scaled), and motor i gets ``collective + s·rpy_i``.
    Not modelled: thrust boost (a lost motor), battery compensation (``MOT_BAT_VOLT_MAX 0``),
    and the slew of the mix between its minimum and maximum.

    Inputs here are rollo's moments (N·m, body FLU). ArduPilot's normalised roll, pitch and yaw
    are the moments over what one unit of each makes with this profile's rotors at full thrust
    (``unit_moment_n_m``), so the same moment asks the same of either mixer. ArduPilot's yaw
    factor is +1 for counter-clockwise motors in FRD; in FLU a counter-clockwise rotor's drag
    turns the body clockwise, so the FLU factor is ``−0.5·spin``.

    Args:
        profile: rotor positions, spins, ``drag_torque_per_thrust_m``, thrust limits and the
            hover throttle (ArduCopter's ``MOT_THST_HOVER``, which rollo advises to match).
        thr_mix_max: ``ATC_THR_MIX_MAX``.
        yaw_headroom: ``MOT_YAW_HEADROOM`` / 1000.
        yaw_pd_max: ``ATC_RAT_YAW_PDMX``, the most yaw input the rate loop gives (0 there, and
            ``inf`` here, is no limit); the sim's yaw moment is clipped to it before mixing.
    """

    def __init__(
        self,
        profile: Profile,
        thr_mix_max: float = ARDUPILOT_THR_MIX_MAX,
        yaw_headroom: float = ARDUPILOT_YAW_HEADROOM,
        yaw_pd_max: float = math.inf,
    ) -> None:
        pos = np.asarray(profile.rotor_positions_m, dtype=float)
        spin = np.asarray(profile.rotor_spin, dtype=float)
        k_m = profile.rotors.drag_torque_per_thrust_m
        raw = np.stack([pos[:, 1], -pos[:, 0], -spin], axis=1)
        #: (4, 3) ArduPilot's roll, pitch, yaw factors per rotor, each axis normalised to ±0.5.
        self.factors: list[list[float]] = (0.5 * raw / np.abs(raw).max(axis=0)).tolist()
        self.max_rotor_n = profile.rotors.max_thrust_total_n / 4.0
        self.min_rotor_n = profile.rotors.min_thrust_fraction * self.max_rotor_n
        f = np.asarray(self.factors)
        arm = np.stack([pos[:, 1], -pos[:, 0], -spin * k_m], axis=1)
        #: Moment (N·m) one unit of ArduPilot's roll, pitch, yaw input makes, all rotors at most.
        self.unit_moment_n_m: tuple[float, float, float] = tuple(  # type: ignore[assignment]
            float(v) for v in (f * arm).sum(axis=0) * self.max_rotor_n
        )
        self.hover_throttle = profile.hover_throttle
        self.thr_mix_max = float(thr_mix_max)
        self.yaw_headroom = float(yaw_headroom)
        self.yaw_pd_max = float(yaw_pd_max)
        #: The last collective ArduPilot chose (``_throttle_out``, 0..1; MOTB.ThrOut in its log).
        self.throttle_out = 0.0
        self._effectiveness = np.vstack([np.ones(4), arm.T])

    def wrench(self, rotor_thrust_n: ArrayLike) -> NDArray[np.float64]:
        """Return [collective thrust N, M_x, M_y, M_z N·m] of four rotor thrusts (shape (4,))."""
        return np.asarray(self._effectiveness @ np.asarray(rotor_thrust_n, dtype=float))

    def throttle_avg_max(self, throttle: float) -> float:
        """``get_throttle_avg_max``: the most the mixer may raise the collective to."""
        thr = min(max(throttle, 0.0), 1.0)
        mix = self.thr_mix_max
        return max(thr, thr * max(0.0, 1.0 - mix) + self.hover_throttle * mix)

    def mix(self, throttle: float, roll: float, pitch: float, yaw: float) -> list[float]:
        """Four motor thrusts as fractions of full thrust, for ArduPilot's normalised inputs.

        A line-by-line port of ``output_armed_stabilizing`` (no thrust boost, compensation 1).
        Sets :attr:`throttle_out`.
        """
        throttle_max = 1.0
        thr = min(max(throttle, 0.0), throttle_max)
        avg_max = min(max(self.throttle_avg_max(thr), thr), throttle_max)
        best_rpy = min(0.5, avg_max)
        rp = [roll * f[0] + pitch * f[1] for f in self.factors]
        yaw_allowed = 1.0
        for i, f in enumerate(self.factors):
            if f[2] != 0.0:
                with_rp = best_rpy + rp[i]
                room = 1.0 - with_rp if yaw * f[2] > 0.0 else with_rp
                yaw_allowed = min(yaw_allowed, max(room, 0.0) / abs(f[2]))
        yaw_allowed = max(yaw_allowed, self.yaw_headroom)
        yaw = min(max(yaw, -yaw_allowed), yaw_allowed)
        rpy = [rp[i] + yaw * f[2] for i, f in enumerate(self.factors)]
        rpy_low, rpy_high = min(rpy), max(rpy)
        scale = 1.0
        if rpy_high - rpy_low > 1.0:
            scale = 1.0 / (rpy_high - rpy_low)
        if avg_max + rpy_low < 0.0:
            scale = min(scale, -avg_max / rpy_low)
        rpy_high *= scale
        rpy_low *= scale
        best_rpy = -rpy_low
        adj = thr - best_rpy
        if scale < 1.0 or adj < 0.0:
            adj = 0.0
        elif adj > 1.0 - (best_rpy + rpy_high):
            adj = 1.0 - (best_rpy + rpy_high)
        collective = best_rpy + adj
        self.throttle_out = collective
        return [collective + scale * v for v in rpy]

    def allocate(self, thrust_n: float, moment_body_n_m: Sequence[float]) -> list[float]:
        """Return four rotor thrusts (N) for a collective thrust and body moments, as ArduCopter.

        The collective may come out higher than asked (see the class); the rotors are then held
        within their limits, as the motor outputs are.
        """
        mx, my, mz = (float(v) for v in moment_body_n_m)
        ux, uy, uz = self.unit_moment_n_m
        throttle = float(thrust_n) / (4.0 * self.max_rotor_n)
        yaw = min(max(mz / uz, -self.yaw_pd_max), self.yaw_pd_max)
        out = self.mix(throttle, mx / ux, my / uy, yaw)
        lo, hi = self.min_rotor_n, self.max_rotor_n
        return [min(max(v * hi, lo), hi) for v in out]


#: ArduCopter's roll-rate integrator limit rollo advises (``ATC_RAT_RLL_IMAX``, of ±1 roll).
ARDUPILOT_ROLL_IMAX = 0.05


def ardupilot_params(profile: Profile) -> dict[str, float]:
    """ArduCopter parameters that make its attitude loops do what the sim's rolling law does.

    Measured on ArduCopter 4.7-dev SITL with rollo's plant (``bench/firmware_in_loop.py``): with
    ArduCopter's defaults the course's rolling took twice the sim's time and three times its
    energy. Its yaw, a rate loop (``ATC_RAT_YAW_P`` 0.18) behind an input-shaped angle loop
    (``ATC_ANG_YAW_P`` 4.5), is far less damped than the sim's rolling yaw PD and overshot each
    turn on the spot by 30–40°; its mixer then raised the collective from rollo's ~0.15 to up to
    0.43 for that yaw (:class:`ArduCopterMixer`), and its roll-rate integrator wound up to 0.27
    against the wheels, which hold the roll (as PX4's did). So:

    * ``ATC_RAT_YAW_P = kd / u_z`` and ``ATC_ANG_YAW_P = kp / kd`` from the profile's rolling
      yaw PD (``controller.rolling.yaw``, N·m per rad and per rad/s), with ``u_z`` the yaw moment
      of one unit of ArduCopter's yaw input (:attr:`ArduCopterMixer.unit_moment_n_m`): then
      ``u_z · RAT_P · (ANG_P · e − ψ̇) = kp·e − kd·ψ̇``, the sim's law.
    * ``ATC_RAT_YAW_PDMX = 2 · fixed_n / max_thrust``: the most yaw the sim's mixer can give at
      the rolling thrust of a turn on the spot (``controller.rolling.thrust.fixed_n``) without
      raising the collective, which the sim never does.
    * ``ATC_RAT_RLL_IMAX =`` :data:`ARDUPILOT_ROLL_IMAX`: the sim's rolling roll law has no
      integrator; 0.05 leaves flight trim (PX4's ``MC_RR_INT_LIM=0.05`` for the same wind-up).
    * ``ATC_RATE_FF_ENAB = 0``: the sim follows rollo's attitude set-points directly; ArduCopter's
      input shaping (acceleration limits, ``ATC_INPUT_TC``) otherwise lags each heading change.

    Flight keeps ArduCopter's roll and pitch gains (its pitch rate loop is already the sim's
    rolling pitch PID in these units: 0.135·4.5 ≈ 3.0 / 5.5 N·m per unit).
    """
    yaw = profile.controller.rolling.yaw
    u_z = ArduCopterMixer(profile).unit_moment_n_m[2]
    fixed_n = profile.controller.rolling.thrust.fixed_n
    return {
        "ATC_RAT_YAW_P": round(yaw.kd / u_z, 3),
        # No derivative in the yaw PD: keep ArduCopter's angle gain rather than divide by zero.
        "ATC_ANG_YAW_P": round(yaw.kp / yaw.kd, 3) if yaw.kd > 0.0 else 4.5,
        "ATC_RAT_YAW_PDMX": round(2.0 * fixed_n / profile.rotors.max_thrust_total_n, 3),
        "ATC_RAT_RLL_IMAX": ARDUPILOT_ROLL_IMAX,
        "ATC_RATE_FF_ENAB": 0.0,
    }


class Autopilot:
    """The emulated attitude/rate loops and mixer (one update per physics step).

    Args:
        profile: gains (``controller.flying``, ``controller.rolling``), rotors and mass.
        dt_s: update period (the physics step).
    """

    def __init__(self, profile: Profile, dt_s: float) -> None:
        self.profile = profile
        self.dt_s = float(dt_s)
        #: rollo's mixer, or ArduCopter's with ``autopilot.emulate: ardupilot`` in the profile.
        self.mixer: Mixer | ArduCopterMixer = Mixer(profile)
        if profile.autopilot.emulate == "ardupilot":
            pd_max = ardupilot_params(profile)["ATC_RAT_YAW_PDMX"]
            self.mixer = ArduCopterMixer(profile, yaw_pd_max=pd_max)
        self._max_thrust_n = profile.rotors.max_thrust_total_n
        self._integrate_above_n = 0.25 * profile.weight_n
        self._d_alpha = self.dt_s / (self.dt_s + 1.0 / (2.0 * math.pi * D_TERM_CUTOFF_HZ))
        #: Last commanded moments (N·m, body FLU) and desired body rates (rad/s, FLYING only).
        self.moment_body_n_m: Vec3 = (0.0, 0.0, 0.0)
        self.rate_setpoint_rad_s: Vec3 = (0.0, 0.0, 0.0)
        self._profile: ControlProfile | None = None
        self.reset()

    def reset(self) -> None:
        """Clear integrators and derivative filters."""
        self._rate_i = [0.0, 0.0, 0.0]
        self._rate_prev: Vec3 | None = None
        self._rate_dot = [0.0, 0.0, 0.0]
        self._pitch_i = 0.0

    def update(
        self, target: AttitudeTarget | None, q_wb_xyzw: Quat, w_body_rad_s: Vec3
    ) -> list[float]:
        """Return the four rotor thrust commands (N) for the latest target and attitude estimate.

        Args:
            target: the latest set-point, or None (disarmed: all rotors at their minimum).
            q_wb_xyzw: the autopilot's attitude estimate, FLU body in ENU world, scalar last.
            w_body_rad_s: body rates (gyro), FLU, rad/s.
        """
        if target is None:
            self._profile = None
            self.moment_body_n_m = (0.0, 0.0, 0.0)
            return self.mixer.allocate(0.0, (0.0, 0.0, 0.0))
        if target.profile is not self._profile:
            self.reset()
            self._profile = target.profile
        thrust_n = min(max(target.throttle, 0.0), 1.0) * self._max_thrust_n
        integrate = thrust_n >= self._integrate_above_n
        if target.profile is ControlProfile.ROLLING:
            moment = self.rolling_moments(target, q_wb_xyzw, w_body_rad_s, integrate)
        else:
            moment = self.flying_moments(target, q_wb_xyzw, w_body_rad_s, integrate)
        self.moment_body_n_m = moment
        return self.mixer.allocate(thrust_n, moment)

    def flying_moments(
        self, target: AttitudeTarget, q: Quat, w: Vec3, integrate: bool = True
    ) -> Vec3:
        """PX4 attitude P (tilt first) then body-rate PID: body moments, N·m."""
        gains = self.profile.controller.flying
        kp_rp, kp_yaw = gains.attitude.kp, gains.attitude_yaw.kp
        qd = _normalised(target.q_wb_xyzw)
        e_z, e_z_d = _dcm_z(q), _dcm_z(qd)
        if e_z[0] * e_z_d[0] + e_z[1] * e_z_d[1] + e_z[2] * e_z_d[2] < -0.9999:
            qd_red = qd  # PX4: fully inverted, take the full attitude
        else:
            qd_red = _qmul(_quat_between(e_z, e_z_d), q)
        q_mix = _qmul(_qconj(qd_red), qd)
        if q_mix[3] < 0.0:
            q_mix = (-q_mix[0], -q_mix[1], -q_mix[2], -q_mix[3])
        yaw_w = min(max(kp_yaw / kp_rp, 0.0), 1.0) if kp_rp > 0 else 1.0
        half_w = yaw_w * math.acos(min(1.0, max(-1.0, q_mix[3])))
        half_z = yaw_w * math.asin(min(1.0, max(-1.0, q_mix[2])))
        qd = _qmul(qd_red, (0.0, 0.0, math.sin(half_z), math.cos(half_w)))
        qe = _qmul(_qconj(q), qd)
        sign = 2.0 if qe[3] >= 0.0 else -2.0
        rate_sp = [sign * qe[0] * kp_rp, sign * qe[1] * kp_rp, sign * qe[2] * kp_yaw]
        if target.yaw_rate_rad_s is not None:
            # World z seen in the body: third row of R(q).
            x, y, z, ww = q
            up = (2 * (x * z - y * ww), 2 * (y * z + x * ww), 1 - 2 * (x * x + y * y))
            for i in range(3):
                rate_sp[i] += up[i] * target.yaw_rate_rad_s
        rate_sp[0] = _clamp(rate_sp[0], MAX_RATE_RP_RAD_S)
        rate_sp[1] = _clamp(rate_sp[1], MAX_RATE_RP_RAD_S)
        rate_sp[2] = _clamp(rate_sp[2], MAX_RATE_YAW_RAD_S)
        self.rate_setpoint_rad_s = (rate_sp[0], rate_sp[1], rate_sp[2])
        return self._rate_pid(self.rate_setpoint_rad_s, w, integrate)

    def _rate_pid(self, rate_sp: Vec3, w: Vec3, integrate: bool) -> Vec3:
        gains = self.profile.controller.flying
        prev = self._rate_prev if self._rate_prev is not None else w
        self._rate_prev = w
        out = [0.0, 0.0, 0.0]
        for i in range(3):
            pid = gains.rate if i < 2 else gains.rate_yaw
            err = rate_sp[i] - w[i]
            raw_dot = (w[i] - prev[i]) / self.dt_s
            self._rate_dot[i] += self._d_alpha * (raw_dot - self._rate_dot[i])
            if integrate and pid.ki > 0.0:
                self._rate_i[i] = _clamp(self._rate_i[i] + pid.ki * err * self.dt_s, pid.i_limit)
            out[i] = pid.kp * err + self._rate_i[i] - pid.kd * self._rate_dot[i]
        return (out[0], out[1], out[2])

    def rolling_moments(
        self, target: AttitudeTarget, q: Quat, w: Vec3, integrate: bool = True
    ) -> Vec3:
        """The paper's pitch PID, yaw PD rotated by the pitch, and level roll: body moments."""
        gains = self.profile.controller.rolling
        roll, pitch, yaw = _euler(q)
        _, pitch_d, yaw_d = _euler(_normalised(target.q_wb_xyzw))
        p, qr, r = w
        sr, cr = math.sin(roll), math.cos(roll)
        cp = max(math.cos(pitch), 1e-3)
        roll_dot = p + (qr * sr + r * cr) * math.tan(pitch)
        pitch_dot = qr * cr - r * sr
        yaw_dot = (qr * sr + r * cr) / cp

        e_pitch = d_s1(pitch_d, pitch)
        if integrate and gains.pitch.ki > 0.0:
            limit = gains.pitch.i_limit / gains.pitch.ki
            self._pitch_i = _clamp(self._pitch_i + e_pitch * self.dt_s, limit)
        m_y = gains.pitch.kp * e_pitch - gains.pitch.kd * pitch_dot + gains.pitch.ki * self._pitch_i

        yaw_rate_d = target.yaw_rate_rad_s if target.yaw_rate_rad_s is not None else 0.0
        m_z_rolling = gains.yaw.kp * d_s1(yaw_d, yaw) + gains.yaw.kd * (yaw_rate_d - yaw_dot)
        m_roll = -gains.roll.kp * roll - gains.roll.kd * roll_dot
        s, c = math.sin(pitch), math.cos(pitch)
        return (-s * m_z_rolling + m_roll, m_y, c * m_z_rolling)


def _normalised(q: tuple[float, float, float, float]) -> Quat:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    if n < 1e-9:
        return (0.0, 0.0, 0.0, 1.0)
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)
