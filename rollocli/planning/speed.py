"""The energy-optimal rolling speed per stretch of a planned path, within the vehicle's limits.

Energy per metre rolled is ``P(v)/v``. ``P`` has a large constant part (the avionics, and with
adaptive thrust the thrust floor: rolling resistance and drag are small), so J/m falls with speed
(``bench/speed_energy.py`` measures it: 225 J/m at the paper's 0.3 m/s, 113 J/m at 0.6 m/s with
adaptive thrust). What stops the fall is not physics but the limits, each a speed cap:

* the profile's ``controller.rolling.max_velocity_m_s`` and the mission's cap;
* stopping within what the vehicle sees: reaction distance plus braking distance inside the
  sensing range (the lidar's range, cut at the local map's 2.5 m half-window, which is what the
  local planner checks against): ``v t_r + v²/(2 a_b) ≤ range``;
* the corridor: the spare width each side (clearance minus the rolling radius) must hold the
  cross-track error, which grows with speed: ``bench/tracking.py`` measures 2.5 cm RMS at
  0.3 m/s, so two RMS is ``v · 0.17 s`` and ``v ≤ spare / 0.17 s`` (clearance read from the
  map's distance transform, which measures to a voxel's face: half a voxel is added back);
* corners: an arc of radius R holds ``v ≤ min(√(a_lat R), ω R)``; a corner without room for an
  arc of ``min_radius_m`` is a stop and a turn on the spot (:mod:`rollocli.power.turns`).

Within those caps the speed of each stretch is the grid speed of least ``P(v)/v`` (the largest,
with the bundled profile, but a profile whose power rose fast with speed would get less), and
the speeds between stretches ramp at the braking deceleration. The energy adds every stretch's
power (the straight-line model, speeding up and braking at the thrust that asks, plus a small
calibrated steering allowance between walls) times its time and every
turn on the spot's energy; arcs are rolled length.

Pure numpy; the planners call :func:`rolling_speed_plan` on a path's rolling nodes.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from rollocli.config.profile import GRAVITY_M_S2, Profile
from rollocli.power.rotor import electrical_power_w
from rollocli.power.turns import best_spot_turn
from rollocli.vehicle.types import Mode

__all__ = [
    "HOP_ACCEL_M_S2",
    "LOCAL_MAP_HALF_WINDOW_M",
    "PAPER_SPEED_M_S",
    "RollingSpeedPlan",
    "SpeedLimits",
    "cruise_speed_m_s",
    "hop_speed_m_s",
    "path_node_speeds",
    "rolling_power_w",
    "rolling_speed_plan",
    "rolling_stretches",
]

#: The paper's rolling (and flying) speed in its energy experiments.
PAPER_SPEED_M_S = 0.3
#: Half the paper's 5 m × 5 m local map: what the local planner checks a stop against.
LOCAL_MAP_HALF_WINDOW_M = 2.5

Floats = NDArray[np.float64]


@dataclass(frozen=True)
class SpeedLimits:
    """What caps the rolling speed.

    Attributes:
        cap_m_s: the profile's rolling speed cap, lowered by the mission's.
        fixed_m_s: a fixed speed (the mission fixes the paper's 0.3 m/s), or None: the
            energy-optimal speed per stretch.
        sensing_range_m: distance seen ahead.
        reaction_s: time from seeing to braking (a lidar scan, a local plan, a control step).
        braking_m_s2: deceleration (also the ramp between stretches).
        tracking_s: two RMS of the cross-track error per m/s of speed (corridor rule).
        clearance_bias_m: added to a map clearance (the distance transform's half voxel).
        lateral_accel_m_s2: on arcs (no slip, no tip-over).
        yaw_rate_rad_s: on arcs, the yaw rate the adaptive thrust's authority reaches in a
            corner: the yaw moment is the rotors' drag torque only (``k_m`` ≈ 1.6 cm per newton),
            so at the arc rule's I_zz·0.4 rad/s² a 90° corner peaks at √(0.4·π/2) ≈ 0.8 rad/s.
        arc_radius_m: the arc radius a corner is planned with (the most a 1.2 m corridor takes).
        min_radius_m: a corner without room for this radius is a turn on the spot.
        corner_lead_m: the corner's speed holds from this far before the arc's start (the
            follower's carrot runs ahead of it, and its heading lags the arc: the yaw has only
            the rotors' drag torque to turn with).
        rolling_radius_m: the vehicle's half-width on the ground (for the spare width).
        steering_w: power above the straight-line model (ramps included) while the follower
            steers between walls ([calibrated] on the test course, obstacles out, seed 0: 10 W
            makes the plan's lap energy the run's for adaptive thrust; fixed thrust drew 203 W
            there against 193 W straight: heading corrections load the rotors unevenly). Only
            where a wall is within ``steering_clearance_m``: on open floor the best primitive
            points at the goal and there is little to correct.
        steering_clearance_m: see ``steering_w``.
        steering_thrust_n: the least collective the rolling law holds while it steers, or None
            (``steering_w`` instead). The adaptive law's yaw term holds, for a steering
            correction, the thrust whose rotor drag torque gives ``I_zz`` times its arc yaw
            acceleration (control/rolling.py, 5.0 N with the bundled profile, above the 4 N
            floor); on a real floor the follower always corrects a little, and runs hold it on
            every straight (``bench/energy_phases.py``). The mission estimate gives it and sets
            ``steering_w`` to 0: it is the controller's own rule, where ``steering_w`` was
            fitted to a course; the speeds do not depend on either.
        steering_moment_n_m: the yaw moment held with it (``I_zz`` times the arc yaw
            acceleration): the mixer loads two rotors more and two less, which costs more than
            the even load (:func:`rolling_power_w`; 87 W measured on straights at 5.0 N against
            78 W evenly loaded).
        ramp_accel_m_s2: the acceleration the adaptive law's force rule reads while the speed
            ramps, or None (``braking_m_s2``, the ramp's own). The follower asks a new speed as
            a step, so the velocity loop's output saturates at the law's cap
            (``FORCE_ACCEL_CAP_M_S2``, 0.5 m/s²) while the vehicle speeds up or brakes at
            ``braking_m_s2``; the mission estimate gives the cap.
        pursuit_m: how far ahead on the path the follower pursues it where its arc is clear,
            or None (every corner is rounded at ``arc_radius_m``, the search's price). Pure
            pursuit of a point ``L`` ahead rounds a corner of θ with the chord ``L`` across it,
            at a radius of about ``L / (2 sin(θ/2))``: 45° at 1.05 m, no slow-down, where the
            search's 0.45 m arc slows to 0.27 m/s (runs of generated one-goal corridors roll
            30–60° corners at 0.3–0.6 m/s and 86–98 W, about what they draw on straights:
            ``bench/energy_phases.py``). Such a corner costs no ``corner_j_per_rad``. It holds
            where :func:`rolling_speed_plan`'s ``arc_clear`` says the arc is clear and the corner
            is not within ``waypoint_zone_m`` of a waypoint rolled through (below). The mission
            estimate sets it (``autonomy.pipeline.PATH_CARROT_M``, 0.8 m).
        goal_pursuit_m: the same within ``waypoint_zone_m`` of the goal the stretch rolls to
            (the follower's shorter carrot there, ``autonomy.pipeline.WAYPOINT_CARROT_M``), or
            None (``pursuit_m``).
        waypoint_zone_m: a corner this near a waypoint the stretch rolls through keeps the
            search's arc and the sharp-corner allowance: the follower counts the waypoint
            reached at the mission's tolerance, short of the corner, and turns from there onto
            its new leg, planned straight from where it is, with the corner's whole heading
            change ahead of it (the test course's corners, all waypoints, are rolled at
            0.07–0.15 m/s and 105–160 W). ``autonomy.pipeline.WAYPOINT_CARROT_ZONE_M``.
        spot_arc_rad: the heading change the follower rolls as an arc around a turn on the
            spot, or None (the whole turn is on the spot: the search's price). The follower
            turns on the spot only while its heading is more than its arc limit off the carrot
            (``control.setpoint.ArcFollowing.max_error_rad``, 70°); from rest, or rounding a
            corner with no room for an arc, it rolls the last part of the turn as a slow arc
            that speeds up into the next segment, and that part costs about what the ramp out
            of the corner costs anyway. So a turn of θ (a corner marked a turn on the spot, or
            the start's turn) is priced as a turn on the spot through ``max(θ − spot_arc_rad,
            0)`` (``bench/energy_phases.py`` on generated missions, seed 0: runs spend 0.3–2.8 s
            on the spot where the whole turn priced 6.8–9.7 s). The mission estimate sets it.
        corner_j_per_rad, corner_s_per_rad: what a sharp arc corner (at least
            ``corner_sharp_rad``) between walls costs above the straight-line model, per radian
            of heading change ([calibrated] on the test course, obstacles out, with the mission
            estimate's model around it; its corners are all waypoints, see ``waypoint_zone_m``:
            seeds 0–5 on main fbf4b96 with hC-roll's tight arcs (618c853), mean lap 5.13 kJ in
            46.1 s over 8.21 rad of sharp corners, where the model without the allowance gives
            3.85 kJ in 36.7 s; judged on seeds 40–45 it was not fitted to, −12…+2 % (−19…−6 %
            with the 210 J/rad and 0.7 s/rad fitted before the tight arcs), the hybrid course,
            seeds 40 and 42, +7/+9 %; on runs without the tight arcs, 94b6478, −5…−8 % →
            0…+4 %). It was 351 J/rad (``bench/speed_energy.py --course`` seeds 0–11 then)
            until the rolling law held the floor thrust's own yaw acceleration on arcs
            (0.15 rad/s², was 0.4), then 210 J/rad and 0.7 s/rad. Where it goes
            (``bench/energy_phases.py``): the yaw acceleration into and out of each arc and the
            heading corrections after it hold 8–12 N instead of the 4 N floor (arcs 152 W at
            9.1 N against 106 W at 6.5 N on straights, seed 40), and a corner the follower
            cannot round ends in a short turn on the spot. An open-floor corner (no wall
            within ``steering_clearance_m``) rounds cleanly and costs nothing extra.
    """

    cap_m_s: float
    fixed_m_s: float | None = None
    sensing_range_m: float = LOCAL_MAP_HALF_WINDOW_M
    reaction_s: float = 0.5
    braking_m_s2: float = 0.4
    tracking_s: float = 0.17
    clearance_bias_m: float = 0.05
    lateral_accel_m_s2: float = 0.6
    yaw_rate_rad_s: float = 0.6
    arc_radius_m: float = 0.45
    min_radius_m: float = 0.36
    rolling_radius_m: float = 0.39
    corner_lead_m: float = 0.3
    steering_w: float = 10.0
    steering_clearance_m: float = 1.0
    steering_thrust_n: float | None = None
    steering_moment_n_m: float = 0.0
    ramp_accel_m_s2: float | None = None
    spot_arc_rad: float | None = None
    pursuit_m: float | None = None
    goal_pursuit_m: float | None = None
    waypoint_zone_m: float = 1.0
    corner_j_per_rad: float = 156.0
    corner_s_per_rad: float = 1.14
    corner_sharp_rad: float = math.radians(45.0)

    @classmethod
    def from_profile(
        cls,
        profile: Profile,
        *,
        cap_m_s: float | None = None,
        fixed_m_s: float | None = None,
        rolling_radius_m: float = 0.39,
    ) -> SpeedLimits:
        """Limits of a profile, a mission's cap and fixed speed (None: no cap, not fixed)."""
        cap = profile.controller.rolling.max_velocity_m_s
        if cap_m_s is not None:
            cap = min(cap, cap_m_s)
        rng = min(profile.sensors.lidar.max_range_m, LOCAL_MAP_HALF_WINDOW_M)
        return cls(
            cap_m_s=cap,
            fixed_m_s=fixed_m_s,
            sensing_range_m=rng,
            rolling_radius_m=rolling_radius_m,
        )

    def stopping_cap_m_s(self) -> float:
        """The speed whose reaction and braking distance fill the sensing range."""
        a, t = self.braking_m_s2, self.reaction_s
        return a * (-t + math.sqrt(t * t + 2.0 * self.sensing_range_m / a))

    def corner_cap_m_s(self, radius_m: float) -> float:
        """The speed an arc of ``radius_m`` holds."""
        return min(math.sqrt(self.lateral_accel_m_s2 * radius_m), self.yaw_rate_rad_s * radius_m)


def cruise_speed_m_s(
    profile: Profile, limits: SpeedLimits, thrust_mode: str | None = None
) -> float:
    """The speed of least J/m on open floor: the fixed speed, or the best one under the caps."""
    cap = min(limits.cap_m_s, limits.stopping_cap_m_s())
    if limits.fixed_m_s is not None:
        return min(limits.fixed_m_s, cap)
    grid, per_m = _per_metre_grid(profile, thrust_mode, cap)
    return float(grid[int(np.argmin(per_m))])


@functools.lru_cache(maxsize=64)
def _per_metre_grid(
    profile: Profile, thrust_mode: str | None, cap_m_s: float
) -> tuple[Floats, Floats]:
    """The speeds the least-J/m search tries up to a cap, and each one's J/m (read-only).

    Cached: every replan (2 Hz) plans each rolling stretch's speeds over the same 40 speeds,
    and the power model is pure (``python -m cProfile -m rollocli sim test_course``: 5 188 calls
    of :func:`rolling_power_w` in a hybrid lap, 4 520 of them for this grid).
    """
    grid = np.linspace(0.05, max(cap_m_s, 0.05), 40)
    per_m = np.array([rolling_power_w(profile, float(v), thrust_mode) / v for v in grid])
    grid.flags.writeable = False
    per_m.flags.writeable = False
    return grid, per_m


#: A hop's speed must fit accelerating and braking at this rate into the hop (m/s²): 0.15 g, a
#: 9° tilt; the follower ramps the flight's speed at this rate with it as the flying cascade's
#: feed-forward (``autonomy.pipeline.Autonomy._flying_speed``), so the velocity loop (kp 1.8,
#: about a second to a 1 m/s step without it) does not lag.
HOP_ACCEL_M_S2 = 1.5
#: The hop length the speed is chosen for: an obstacle's depth plus the take-off and landing
#: spots' clearance each side (the test course's hops fly ≈ 1.3 m).
HOP_LENGTH_M = 1.3


def hop_speed_m_s(profile: Profile, hop_length_m: float = HOP_LENGTH_M) -> float:
    """The horizontal speed of a hybrid run's hop: the fastest its limits allow.

    Flying power is hover power whatever the speed (the plant's momentum theory has no
    translational lift, and drag is small below 2 m/s: ``bench/speed_energy.py`` measures
    969 W from 0.1 to 2 m/s), so a hop's energy is hover power × its time and the fastest hop is
    the cheapest. Its limits: the profile's ``max_velocity_xy_m_s``, stopping within the 2.5 m
    local map, and accelerating and braking within the hop, ``v ≤ √(a L)``.
    """
    cap = profile.controller.flying.max_velocity_xy_m_s
    stop = SpeedLimits(cap_m_s=cap, braking_m_s2=HOP_ACCEL_M_S2).stopping_cap_m_s()
    return float(min(cap, stop, math.sqrt(HOP_ACCEL_M_S2 * hop_length_m)))


def rolling_power_w(
    profile: Profile,
    speed_m_s: float,
    thrust_mode: str | None = None,
    accel_m_s2: float = 0.0,
    least_thrust_n: float | None = None,
    yaw_moment_n_m: float = 0.0,
) -> float:
    """Electrical power of rolling straight at a speed, W (the plant's model).

    Fixed thrust holds ``thrust.fixed_n``. Adaptive thrust holds what the rolling law's force rule
    asks (in steady rolling the integrator carries resistance and drag, and the rule adds the
    resistance again), ``margin (m |a| + 2 C_rr m g + c_d v²) / (sin θ_max + C_rr cos θ_max)``,
    never below the floor (nor ``least_thrust_n``, when given: the thrust a steering correction
    holds, :attr:`SpeedLimits.steering_thrust_n`); ``accel_m_s2`` is the speeding up or
    braking. Both in ground effect at the hub height, rotors evenly loaded, or with
    ``yaw_moment_n_m`` held as the mixer holds a yaw moment: two rotors up and two down by
    ``M / (4 k_m)`` (rotor power goes as thrust^1.5, so an uneven load costs more).
    """
    thrust = profile.controller.rolling.thrust
    mode = thrust_mode or thrust.mode
    if mode == "fixed":
        collective = thrust.fixed_n
    else:
        m, c_rr = profile.mass.total_kg, profile.wheels.rolling_resistance
        limit = profile.rolling_pitch_limit_rad
        drag = profile.frame.drag_coefficient_n_s2_m2[0] * speed_m_s * speed_m_s
        force = (m * abs(accel_m_s2) + 2.0 * c_rr * m * GRAVITY_M_S2 + drag) / (
            math.sin(limit) + c_rr * math.cos(limit)
        )
        least = thrust.floor_n if least_thrust_n is None else max(thrust.floor_n, least_thrust_n)
        collective = min(max(thrust.margin * force, least), thrust.fixed_n)
    hub = profile.wheels.radius_m + profile.frame.rotor_height_m
    quarter = collective / 4.0
    delta = min(abs(yaw_moment_n_m) / (4.0 * profile.rotors.drag_torque_per_thrust_m), quarter)
    thrusts = np.array([quarter + delta, quarter + delta, quarter - delta, quarter - delta])
    return electrical_power_w(thrusts, np.full(4, hub), profile)


@dataclass(frozen=True)
class RollingSpeedPlan:
    """Speeds, time and energy of one rolling stretch.

    Attributes:
        points_m: (K, 2) the stretch's simplified vertices (corners).
        segment_speed_m_s: (K−1,) the speed chosen on each segment between corners.
        node_speed_m_s: (N,) the speed at each input node (for the follower).
        corner_rad: (K−2,) heading change at each inner vertex.
        spot_turn: (K−2,) True where a corner is a turn on the spot.
        length_m: the stretch's length.
        time_s, energy_j: at the chosen speeds, turns on the spot included.
        spot_energy_j: the turns on the spot's share of ``energy_j``.
        limits: the limits used.
        start_turn_rad: the turn on the spot from the heading the stretch starts with onto its
            first segment (0 without a start heading, or when it is below a corner's
            ``least_turn_deg``); in ``time_s``, ``energy_j`` and ``spot_energy_j`` (with
            ``limits.spot_arc_rad``, only the part past it is priced on the spot).
        spot_time_s: the turns on the spot's share of ``time_s`` (what
            ``bench/energy_phases.py`` compares with a run's spot turns).
    """

    points_m: Floats
    segment_speed_m_s: Floats
    node_speed_m_s: Floats
    corner_rad: Floats
    spot_turn: NDArray[np.bool_]
    length_m: float
    time_s: float
    energy_j: float
    spot_energy_j: float
    limits: SpeedLimits
    start_turn_rad: float = 0.0
    spot_time_s: float = 0.0

    @property
    def mean_speed_m_s(self) -> float:
        """Length over time (0 when the stretch is empty)."""
        return self.length_m / self.time_s if self.time_s > 0 else 0.0

    def to_json(self) -> dict[str, object]:
        """The record ``rollo plan --json`` prints for a stretch."""
        return {
            "length_m": self.length_m,
            "time_s": self.time_s,
            "energy_j": self.energy_j,
            "spot_turn_energy_j": self.spot_energy_j,
            "segment_speed_m_s": [round(float(v), 3) for v in self.segment_speed_m_s],
            "turns_on_the_spot": int(self.spot_turn.sum()) + int(self.start_turn_rad > 0.0),
            "arcs": int((~self.spot_turn).sum()),
        }


def rolling_stretches(nodes: Sequence[tuple[float, float, float, Mode]]) -> list[Floats]:
    """The path's rolling stretches: (K, 2) runs of rolling nodes, repeated points dropped.

    Legs joined at their goals repeat the goal node; a take-off ends a stretch.
    """
    out: list[Floats] = []
    run: list[tuple[float, float]] = []
    for x, y, _, mode in nodes:
        if mode is Mode.ROLLING:
            if not run or math.dist(run[-1], (x, y)) > 1e-9:
                run.append((x, y))
            continue
        if len(run) > 1:
            out.append(np.array(run))
        run = []
    if len(run) > 1:
        out.append(np.array(run))
    return out


def path_node_speeds(
    nodes: Sequence[tuple[float, float, float, Mode]],
    profile: Profile,
    limits: SpeedLimits,
    clearance_m: ArrayLike | None = None,
) -> Floats:
    """The planned speed at every node of one path: its rolling runs' speeds, NaN where it flies.

    Args:
        nodes: the path's nodes (x, y, z, mode), no repeats within a rolling run.
        profile: the vehicle.
        limits: the speed caps.
        clearance_m: (N,) obstacle distance at each node, or None.
    """
    out = np.full(len(nodes), np.nan)
    clear = None if clearance_m is None else np.asarray(clearance_m, dtype=float).reshape(-1)
    start: int | None = None
    for i in range(len(nodes) + 1):
        rolling = i < len(nodes) and nodes[i][3] is Mode.ROLLING
        if rolling and start is None:
            start = i
        if not rolling and start is not None:
            run = np.array([n[:2] for n in nodes[start:i]], dtype=float)
            c = None if clear is None else clear[start:i].tolist()
            out[start:i] = rolling_speed_plan(run, profile, limits, clearance_m=c).node_speed_m_s
            start = None
    return out


def _simplify(points: Floats, chord: int, least_rad: float) -> tuple[Floats, list[int]]:
    """Vertices every ``chord`` nodes, merged where the heading changes less than ``least_rad``.

    Returns the vertices and, for each, the index of the input node it came from.
    """
    n = len(points)
    idx = list(range(0, n, chord))
    if idx[-1] != n - 1:
        idx.append(n - 1)
    keep = [idx[0]]
    for a, b in itertools.pairwise(idx[1:]):
        p0, p1, p2 = points[keep[-1]], points[a], points[b]
        h0 = math.atan2(p1[1] - p0[1], p1[0] - p0[0])
        h1 = math.atan2(p2[1] - p1[1], p2[0] - p1[0])
        if abs((h1 - h0 + math.pi) % (2.0 * math.pi) - math.pi) >= least_rad:
            keep.append(a)
    keep.append(idx[-1])
    return points[keep], keep


def rolling_speed_plan(
    nodes_m: ArrayLike,
    profile: Profile,
    limits: SpeedLimits,
    *,
    clearance_m: Sequence[float] | None = None,
    thrust_mode: str | None = None,
    chord: int = 3,
    least_turn_deg: float = 20.0,
    end_speed_m_s: float = 0.0,
    start_heading_rad: float | None = None,
    waypoints_m: ArrayLike | None = None,
    goal_m: ArrayLike | None = None,
    arc_clear: Callable[[Floats], bool] | None = None,
) -> RollingSpeedPlan:
    """Choose the rolling speed of each stretch between corners and add up time and energy.

    Args:
        nodes_m: (N, 2+) the rolling nodes in order (x, y; further columns ignored).
        profile: the vehicle (power model, turn model).
        limits: the speed caps (see the module docstring); ``limits.fixed_m_s`` fixes the speed
            everywhere (corners still slow down to what their arc holds).
        clearance_m: (N,) distance from each node to the nearest obstacle, or None (no corridor
            rule).
        thrust_mode: ``fixed`` or ``adaptive``; None takes the profile's.
        chord: vertices every this many nodes (0.6 m on the 0.2 m lattice: its zig-zags are not
            corners).
        least_turn_deg: heading changes below this are not corners.
        end_speed_m_s: the speed the stretch ends at (0: it stops at its end). A stretch that
            ends in a take-off does not stop: the take-off is asked for while rolling up to
            its spot, and the take-off itself brakes the roll; nor does it turn on the spot at
            its last corner (the heading at a take-off is free).
        start_heading_rad: the heading the vehicle has at the stretch's start (a mission's
            start), or None: a first segment more than ``least_turn_deg`` off it begins with a
            turn on the spot (the follower turns on the spot past that from rest), priced by
            :func:`rollocli.power.turns.best_spot_turn`.
        waypoints_m: (G, 2+) the goals the stretch rolls through (not the one it ends at), or
            None: corners near them keep the search's arc (``limits.waypoint_zone_m``).
        goal_m: (2+,) the goal the stretch rolls to, or None: corners near it are pursued at
            ``limits.goal_pursuit_m``.
        arc_clear: whether the follower's pursuit arc through (M, 2) points is clear of
            obstacles, or None (always): a corner is pursued (``limits.pursuit_m``) only where
            it is; else it keeps the search's arc.
    """
    raw = np.asarray(nodes_m, dtype=float)
    pts = raw[:, :2].reshape(-1, 2) if raw.size else np.zeros((0, 2))
    empty = np.zeros(0)
    if len(pts) < 2:
        return RollingSpeedPlan(
            pts, empty, np.zeros(len(pts)), empty, np.zeros(0, bool), 0.0, 0.0, 0.0, 0.0, limits
        )
    waypoints = np.zeros((0, 2)) if waypoints_m is None else np.asarray(waypoints_m, float)
    waypoints = waypoints.reshape(-1, waypoints.shape[-1] if waypoints.size else 2)[:, :2]
    goal = None if goal_m is None else np.asarray(goal_m, dtype=float).reshape(-1)[:2]
    vertices, index = _simplify(pts, max(chord, 1), math.radians(least_turn_deg))
    seg = np.diff(vertices, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    corner = np.abs((np.diff(heading) + math.pi) % (2.0 * math.pi) - math.pi)

    # Caps per segment: the speed caps, the corridor, the stopping distance.
    cap = min(limits.cap_m_s, limits.stopping_cap_m_s())
    seg_cap = np.full(len(lengths), cap)
    walled = np.ones(len(lengths), dtype=bool)
    if clearance_m is not None:
        clear = np.asarray(clearance_m, dtype=float)
        for k in range(len(lengths)):
            least = float(np.min(clear[index[k] : index[k + 1] + 1])) + limits.clearance_bias_m
            spare = least - limits.rolling_radius_m
            seg_cap[k] = min(seg_cap[k], max(spare, 0.02) / limits.tracking_s)
            walled[k] = least < limits.steering_clearance_m

    # Corners: an arc where the legs leave room for it, else a turn on the spot (speed 0).
    spot = np.zeros(len(corner), dtype=bool)
    corner_cap = np.full(len(corner), cap)
    # The corner's speed holds from zone[0] before the vertex to zone[1] after it.
    zone = np.zeros((len(corner), 2))
    pursued = np.zeros(len(corner), dtype=bool)
    for k, theta in enumerate(corner):
        tangent = 0.5 * min(lengths[k], lengths[k + 1])
        if k == len(corner) - 1 and end_speed_m_s > 0.0:
            # Into a take-off the heading after the last corner is free (the vehicle turns in
            # the air, if at all): the corner needs room on its incoming leg only.
            tangent = 0.5 * lengths[k]
        radius = min(limits.arc_radius_m, tangent / max(math.tan(theta / 2.0), 1e-9))
        if radius < limits.min_radius_m or theta > math.radians(135.0):
            spot[k] = True
            corner_cap[k] = 0.0
        else:
            pursuit = _pursuit_radius_m(
                limits, vertices, k + 1, float(theta), waypoints, goal, arc_clear, pts
            )
            if pursuit is not None and pursuit > radius:
                radius, pursued[k] = pursuit, True
            corner_cap[k] = limits.corner_cap_m_s(radius)
            arc_in = radius * math.tan(theta / 2.0)
            zone[k] = (arc_in + limits.corner_lead_m, arc_in)

    # The least-J/m speed within each segment's cap.
    grid, per_m = _per_metre_grid(profile, thrust_mode, cap)
    speeds = np.empty(len(lengths))
    for k in range(len(lengths)):
        if limits.fixed_m_s is not None:
            speeds[k] = min(limits.fixed_m_s, seg_cap[k])
            continue
        ok = grid <= seg_cap[k] + 1e-9
        speeds[k] = float(grid[ok][np.argmin(per_m[ok])]) if ok.any() else float(grid[0])

    # Time and energy: each segment at its speed, ramping to the corners' caps at a_b.
    a = limits.braking_m_s2
    steer = limits.steering_w
    steer_n = limits.steering_thrust_n
    steer_m = limits.steering_moment_n_m if steer_n is not None else 0.0
    ramp_a = a if limits.ramp_accel_m_s2 is None else limits.ramp_accel_m_s2
    time_s = energy_j = spot_j = spot_s = 0.0
    for k, (length, v) in enumerate(zip(lengths, speeds, strict=True)):
        v_in = 0.0 if k == 0 else min(v, corner_cap[k - 1])
        v_out = min(v, end_speed_m_s) if k == len(lengths) - 1 else min(v, corner_cap[k])
        # The corners' zones (the arc and its lead) are rolled at the corner's speed.
        z_in = 0.0 if k == 0 else float(zone[k - 1, 1])
        z_out = 0.0 if k == len(lengths) - 1 else float(zone[k, 0])
        scale = min(1.0, float(length) / (z_in + z_out)) if z_in + z_out > 0 else 1.0
        z_in, z_out = z_in * scale, z_out * scale
        t, ramps = _segment_time_s(float(length) - z_in - z_out, float(v), v_in, v_out, a)
        extra = steer if walled[k] else 0.0
        cruise = rolling_power_w(
            profile, float(v), thrust_mode, least_thrust_n=steer_n, yaw_moment_n_m=steer_m
        )
        ramp = rolling_power_w(
            profile,
            float(v),
            thrust_mode,
            accel_m_s2=ramp_a,
            least_thrust_n=steer_n,
            yaw_moment_n_m=steer_m,
        )
        energy_j += cruise * (t - ramps) + ramp * ramps + extra * t
        for z, v_c in ((z_in, v_in), (z_out, v_out)):
            if z > 0.0 and v_c > 0.0:
                # The follower slows into the zone gradually (control/setpoint.py): on average
                # it rolls the zone at the mean of the corner's speed and the cruise speed.
                t_z = z / (0.5 * (v_c + float(v)))
                t += t_z
                p_c = rolling_power_w(
                    profile, v_c, thrust_mode, least_thrust_n=steer_n, yaw_moment_n_m=steer_m
                )
                energy_j += (p_c + steer) * t_z
        time_s += t
    for k, theta in enumerate(corner):
        sharp = theta >= limits.corner_sharp_rad
        if not spot[k] and not pursued[k] and sharp and (walled[k] or walled[k + 1]):
            time_s += limits.corner_s_per_rad * float(theta)
            energy_j += limits.corner_j_per_rad * float(theta)
        if spot[k] and _on_the_spot_rad(limits, float(theta)) > 0.0:
            turn = best_spot_turn(profile, _on_the_spot_rad(limits, float(theta)))
            time_s += turn.time_s
            energy_j += turn.energy_j
            spot_j += turn.energy_j
            spot_s += turn.time_s
    start_turn = 0.0
    if start_heading_rad is not None and len(heading):
        off = abs((float(heading[0]) - start_heading_rad + math.pi) % (2.0 * math.pi) - math.pi)
        if off >= math.radians(least_turn_deg):
            start_turn = off
        if start_turn > 0.0 and _on_the_spot_rad(limits, off) > 0.0:
            turn = best_spot_turn(profile, _on_the_spot_rad(limits, off))
            time_s += turn.time_s
            energy_j += turn.energy_j
            spot_j += turn.energy_j
            spot_s += turn.time_s
    node_speed = np.zeros(len(pts))
    for k in range(len(lengths)):
        node_speed[index[k] : index[k + 1] + 1] = speeds[k]
    # Brake into each corner and speed up out of it at a_b: the follower reads the node speeds,
    # and a corner taken by surprise is a hard stop at the full rolling thrust (the velocity
    # loop asks for the braking at once) or a lost arc.
    along = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    for k in range(len(corner)):
        s_k = along[index[k + 1]]
        gap = np.where(along < s_k, np.maximum(s_k - zone[k, 0] - along, 0.0), 0.0)
        gap += np.where(along >= s_k, np.maximum(along - s_k - zone[k, 1], 0.0), 0.0)
        node_speed = np.minimum(node_speed, np.sqrt(corner_cap[k] ** 2 + 2.0 * a * gap))
    return RollingSpeedPlan(
        points_m=vertices,
        segment_speed_m_s=speeds,
        node_speed_m_s=node_speed,
        corner_rad=corner,
        spot_turn=spot,
        length_m=float(lengths.sum()),
        time_s=time_s,
        energy_j=energy_j,
        spot_energy_j=spot_j,
        limits=limits,
        start_turn_rad=start_turn,
        spot_time_s=spot_s,
    )


def _pursuit_radius_m(
    limits: SpeedLimits,
    vertices: Floats,
    k: int,
    theta: float,
    waypoints: Floats,
    goal: Floats | None,
    arc_clear: Callable[[Floats], bool] | None,
    nodes: Floats,
) -> float | None:
    """The radius the follower's pursuit rounds the corner at ``vertices[k]`` with, or None.

    None where the follower does not pursue the path there (``limits.pursuit_m`` unset, the
    corner near a waypoint rolled through, or its arc not clear): see
    :attr:`SpeedLimits.pursuit_m`. The arc checked is the circle of that radius tangent to
    both legs.
    """
    if limits.pursuit_m is None or theta < 1e-6:
        return None
    c = vertices[k]
    zone = limits.waypoint_zone_m
    if len(waypoints) and float(np.min(np.hypot(*(waypoints - c).T))) < zone:
        return None
    carrot = limits.pursuit_m
    near_goal = goal is not None and float(np.hypot(*(goal - c))) < zone
    if near_goal and limits.goal_pursuit_m is not None:
        carrot = limits.goal_pursuit_m
    radius = carrot / (2.0 * math.sin(theta / 2.0))
    if arc_clear is not None:
        a_dir = c - vertices[k - 1]
        b_dir = vertices[k + 1] - c
        ua = a_dir / max(float(np.hypot(*a_dir)), 1e-9)
        ub = b_dir / max(float(np.hypot(*b_dir)), 1e-9)
        # The circle tangent to both legs, R tan(θ/2) from the vertex: its centre lies on the
        # bisector into the turn, R / cos(θ/2) from the vertex.
        tangent = radius * math.tan(theta / 2.0)
        bisector = ub - ua
        bisector /= max(float(np.hypot(*bisector)), 1e-9)
        centre = c + radius / math.cos(theta / 2.0) * bisector
        ends = np.array([c - tangent * ua, c + tangent * ub]) - centre
        s_m = np.linspace(0.0, 1.0, 7)[:, None]
        way = (1.0 - s_m) * ends[0] + s_m * ends[1]
        arc = centre + radius * way / np.linalg.norm(way, axis=1, keepdims=True)
        # ... and the path's own nodes there (``Autonomy._path_ahead`` checks both).
        arc = np.vstack([arc, nodes[np.hypot(*(nodes - c).T) <= max(tangent, carrot)]])
        if not arc_clear(arc):
            return None
    return radius


def _on_the_spot_rad(limits: SpeedLimits, turn_rad: float) -> float:
    """The part of a turn of ``turn_rad`` the follower makes on the spot (see ``spot_arc_rad``)."""
    if limits.spot_arc_rad is None:
        return abs(turn_rad)
    return max(abs(turn_rad) - limits.spot_arc_rad, 0.0)


def _segment_time_s(
    length_m: float, v_m_s: float, v_in: float, v_out: float, a: float
) -> tuple[float, float]:
    """Time to roll ``length_m`` cruising at ``v``, entering at ``v_in`` and leaving at ``v_out``.

    Trapezoid at acceleration ``a``; a segment too short to reach ``v`` peaks lower.

    Returns:
        (the whole time, the part of it spent speeding up or braking).
    """
    if v_m_s <= 0.0 or length_m <= 0.0:
        return 0.0, 0.0
    d_up = (v_m_s**2 - v_in**2) / (2.0 * a)
    d_down = (v_m_s**2 - v_out**2) / (2.0 * a)
    if d_up + d_down <= length_m:
        ramps = (v_m_s - v_in) / a + (v_m_s - v_out) / a
        return ramps + (length_m - d_up - d_down) / v_m_s, ramps
    peak = math.sqrt(max(a * length_m + 0.5 * (v_in**2 + v_out**2), 0.0))
    ramps = (peak - v_in) / a + (peak - v_out) / a
    return ramps, ramps
