"""What a mission's plan predicts: its energy and time, leg by leg, as the vehicle will fly it.

``rollo plan`` prints this and ``rollo sim`` compares its run with it (issue 10, item 3). It
lives apart from the pipeline because it runs no autonomy: it plans the whole mission once on the
mission's own map and prices what the vehicle does on that plan, by the pipeline's and the
controller's own rules, not by the search's costs (those price decisions, at nominal speeds):

* rolling stretches at the speeds planning/speed.py chose, turns on the spot included; a stretch
  ends where the vehicle stops rolling: ``AutonomyOptions.transition_distance_m`` short of a
  take-off spot, still rolling; at the mission's ``tolerance_m`` from the last goal, where the
  run ends (braking as the follower does towards it); at the tolerance from an intermediate goal
  that the next leg leaves by air (the vehicle holds there), else on through the goal;
* a stretch after a landing or a stop starts from rest, turning from the heading it arrived
  with when the way on is more than a corner's least turn off it; like a corner with no room
  for an arc, that turn is on the spot only past the follower's arc limit (70°), the rest rolled
  as an arc out of it (``SpeedLimits.spot_arc_rad``);
* a flight: the take-off's throttle and climb ramp (control/takeoff.py) up to the take-off
  clearance, then the flight flown by the pipeline's rules (:func:`_fly`: the local goal a few
  nodes ahead, primitives at most 30° steep or straight up and down, the speed trapezoid braking
  into the landing spot, the climb rate capped by the cascade), then the landing's descent from
  the height reached (power/landing.py) and its landed hold with the thrust let down; the last
  flight, when it lands within the tolerance of the last goal, ends above it instead (the goal
  counts as reached in the air too).

Every second in the air is priced at hover power (the plant's flying power does not depend on
speed, and the climbs' and brakings' momentum evens out over a hop), except the landing's descent,
whose mean thrust is the weight less the touch-down's momentum over its duration: the wheels take
that impulse.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rollocli.autonomy.pipeline import (
    ARC_CLEARANCE_M,
    FLIGHT_ACCEL_M_S2,
    FLIGHT_LAG_S,
    FLIGHT_STOP_MARGIN_M,
    LANDING_SNAP_M,
    PATH_CARROT_M,
    WAYPOINT_CARROT_M,
    WAYPOINT_CARROT_ZONE_M,
    AutonomyOptions,
    _mission_view,
    flight_cruise_m_s,
    flying_speed_m_s,
    lateral_clearance_m,
    plan_mission,
    rolling_limits,
    rolling_speed_m_s,
)
from rollocli.config import Mission, Profile
from rollocli.config.envelope import VehicleEnvelope
from rollocli.control.rolling import ARC_YAW_ACCEL_RAD_S2, FORCE_ACCEL_CAP_M_S2
from rollocli.control.setpoint import ArcFollowing
from rollocli.control.takeoff import TakeoffShape
from rollocli.mapping import MapView
from rollocli.planning import EnergyModel, HybridPath
from rollocli.planning.speed import RollingSpeedPlan, rolling_speed_plan
from rollocli.power.landing import landed_hold_j, landing_descent_s
from rollocli.power.rotor import electrical_power_w
from rollocli.power.turns import YAW_SHARE
from rollocli.vehicle import Mode

__all__ = ["MissionEstimate", "estimate_mission"]

Node = tuple[float, float, float, Mode]


@dataclass(frozen=True)
class MissionEstimate:
    """The plan's prediction for a whole mission.

    Attributes:
        legs: the planned legs, goal to goal.
        energy_j, time_s: the whole mission as the vehicle will do it (see the module).
        turn_rad: the heading change of the turns from rest and of the corners with no room
            for an arc (the follower rolls up to its 70° arc limit of each as an arc).
        rolling: the rolling stretches' speed plans.
        flight_energy_j, flight_time_s: the flights' share, take-offs and landings included.
        phases: (time s, energy J) per phase: ``rolling`` (turns on the spot excluded),
            ``spot turn``, ``take-off``, ``flying`` and ``landing`` (its landed hold included),
            as ``bench/energy_phases.py`` splits a run by what the vehicle did.
    """

    legs: list[HybridPath]
    energy_j: float
    time_s: float
    turn_rad: float
    rolling: tuple[RollingSpeedPlan, ...] = ()
    flight_energy_j: float = 0.0
    flight_time_s: float = 0.0
    phases: Mapping[str, tuple[float, float]] = dataclasses.field(default_factory=dict)

    @property
    def takeoffs(self) -> int:
        """Take-offs the plan flies: the legs' mode changes, plus one when the first leg starts
        in the air (fly-only: the vehicle starts on the ground and takes off there), as the
        sim counts them (simulation/mission.py)."""
        first = self.legs[0].nodes[0][3] if self.legs and self.legs[0].nodes else Mode.ROLLING
        return sum(leg.takeoffs for leg in self.legs) + int(first is Mode.FLYING)

    def to_json(self) -> dict[str, object]:
        """The ``rollo plan --json`` document."""
        nodes = [n for leg in self.legs for n in leg.nodes]
        return {
            "length_m": sum(leg.length_m for leg in self.legs),
            "rolling_distance_m": sum(leg.rolling_distance_m for leg in self.legs),
            "flying_distance_m": sum(leg.flying_distance_m for leg in self.legs),
            "takeoffs": self.takeoffs,
            "estimated_energy_j": self.energy_j,
            "estimated_time_s": self.time_s,
            "estimated_flight_energy_j": self.flight_energy_j,
            "estimated_flight_time_s": self.flight_time_s,
            "turn_on_spot_rad": self.turn_rad,
            "rolling_stretches": [r.to_json() for r in self.rolling],
            "planning_time_s": sum(leg.planning_time_s for leg in self.legs),
            "path": [[x, y, z, mode.value] for x, y, z, mode in nodes],
        }


@dataclass(frozen=True)
class _Piece:
    """One run of the joined path in one mode, between where the vehicle's behaviour changes.

    Attributes:
        nodes: the run's nodes (repeats at the legs' joins dropped).
        before: the node before the run (a take-off's spot, a landing's last flying node), or
            None at the mission's start.
        after: the node after the run (a landing spot, a take-off's first flying node), or None.
        ends_at_goal: the run ends at a goal where the vehicle stops (the last one, or one the
            next leg leaves by air); a rolling run ending at another goal goes on through it.
        final: that goal is the mission's last.
        legs: the index of the leg (and so of the goal, ``Mission.waypoints``) each node is on.
    """

    nodes: list[Node]
    before: Node | None
    after: Node | None
    ends_at_goal: bool
    final: bool
    legs: tuple[int, ...] = ()


def _pieces(legs: list[HybridPath]) -> list[_Piece]:
    """Split the legs, joined at their goals, into runs of one mode and stops at goals.

    The pipeline passes a rolling goal without stopping when the next leg rolls all the way
    (``Autonomy._through_waypoint``); a flown goal, or a goal whose next leg takes off, is a
    stop (a hold set-point, then the next leg from rest).
    """
    nodes: list[Node] = []
    leg_of: list[int] = []
    stops: set[int] = set()
    for k, leg in enumerate(legs):
        if not leg.nodes:
            continue
        body = leg.nodes
        if nodes and math.dist(nodes[-1][:3], body[0][:3]) < 1e-9:
            body = body[1:]
        nodes.extend(body)
        leg_of.extend([k] * len(body))
        nxt = legs[k + 1].nodes if k + 1 < len(legs) else []
        rolls_on = bool(nxt) and all(n[3] is Mode.ROLLING for n in nxt)
        if not (nodes[-1][3] is Mode.ROLLING and rolls_on):
            stops.add(len(nodes) - 1)
    out: list[_Piece] = []
    start = 0
    for i in range(len(nodes)):
        last = i == len(nodes) - 1
        if last or nodes[i + 1][3] is not nodes[i][3] or i in stops:
            before = (
                nodes[start - 1] if start > 0 and nodes[start - 1][3] is not nodes[i][3] else None
            )
            after = None if last or nodes[i + 1][3] is nodes[i][3] else nodes[i + 1]
            piece = _Piece(
                nodes[start : i + 1], before, after, i in stops, last, tuple(leg_of[start : i + 1])
            )
            out.append(piece)
            start = i + 1
    return out


def estimate_mission(
    mission: Mission, profile: Profile, boxes_known: bool = True
) -> MissionEstimate:
    """Plan a mission (:func:`plan_mission`) and add up its predicted energy and time."""
    legs = plan_mission(mission, profile, boxes_known)
    energy = EnergyModel.from_profile(
        profile,
        rolling_speed_m_s=rolling_speed_m_s(mission, profile),
        flying_speed_m_s=flying_speed_m_s(mission),
    )
    limits = dataclasses.replace(
        rolling_limits(mission, profile),
        steering_thrust_n=steering_thrust_n(profile),
        steering_moment_n_m=profile.mass.izz_kg_m2 * ARC_YAW_ACCEL_RAD_S2,
        steering_w=0.0,
        ramp_accel_m_s2=FORCE_ACCEL_CAP_M_S2,
        spot_arc_rad=ArcFollowing().max_error_rad,
        pursuit_m=PATH_CARROT_M,
        goal_pursuit_m=WAYPOINT_CARROT_M,
        waypoint_zone_m=WAYPOINT_CARROT_ZONE_M,
    )
    view = _mission_view(mission, profile, boxes_known)
    options = AutonomyOptions()
    need_m = VehicleEnvelope.from_profile(profile).rolling_radius_m
    goals_m = np.array([[x, y] for x, y, _ in mission.waypoints()], dtype=float).reshape(-1, 2)

    def clear(points_m: NDArray[np.float64]) -> bool:
        # What the local planner's collision check asks of a flying primitive, on the map.
        return bool(np.min(lateral_clearance_m(view, points_m)) >= need_m)

    cruise = flight_cruise_m_s(mission, profile)
    tolerance = mission.tolerance_m
    braking = ArcFollowing().braking_m_s2
    rolling: list[RollingSpeedPlan] = []
    flight_j = flight_s = 0.0
    air = {"take-off": [0.0, 0.0], "flying": [0.0, 0.0], "landing": [0.0, 0.0]}
    heading: float | None = mission.start_yaw_rad
    ground_z = mission.start_p_world_m[2] + profile.wheels.radius_m
    # Where the vehicle stopped at a goal (within the tolerance, short of it), and its velocity
    # there: the next leg is planned from there (``Autonomy.local_step`` replans on reaching).
    resume: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
    pieces = _pieces(legs)
    goal_xy = np.array(pieces[-1].nodes[-1][:2], dtype=float) if pieces else np.zeros(2)
    for index, piece in enumerate(pieces):
        pts = np.array([n[:3] for n in piece.nodes], dtype=float)
        resumed = resume if piece.before is None else None
        if resumed is not None:
            pts = np.vstack([resumed[0], pts])
        resume = None
        if piece.nodes[0][3] is Mode.ROLLING:
            end_speed = 0.0
            if piece.after is not None:
                # A take-off is asked for this short of its spot, rolling (it does not stop).
                pts = _cut_short(pts, options.transition_distance_m)
                end_speed = math.inf
            elif piece.ends_at_goal:
                # The goal counts as reached within the tolerance (x-y); the follower brakes
                # towards the path's end as √(2 a d), so it is still rolling there.
                pts = _cut_short(pts, tolerance)
                end_speed = math.sqrt(2.0 * braking * tolerance) if piece.final else 0.0
                resume = (pts[-1].copy(), np.zeros(3))
            if len(pts) >= 2:
                # The goals this stretch rolls through, and the one it rolls towards at its end.
                on = sorted(set(piece.legs))
                z_m = float(pts[0, 2])
                plan = rolling_speed_plan(
                    pts,
                    profile,
                    limits,
                    clearance_m=lateral_clearance_m(view, pts).tolist(),
                    end_speed_m_s=end_speed,
                    start_heading_rad=heading,
                    waypoints_m=goals_m[on[:-1]],
                    goal_m=goals_m[on[-1]],
                    arc_clear=functools.partial(_pursuit_clear, view, z_m=z_m, need_m=need_m),
                )
                rolling.append(plan)
                seg = pts[-1, :2] - pts[-2, :2]
                heading = math.atan2(seg[1], seg[0])
            # Rolling on from a stop at a goal, the vehicle starts with the heading it came with.
            continue
        takeoff_from = None
        if piece.before is not None and piece.before[3] is Mode.ROLLING:
            takeoff_from = piece.before[2]
        elif index == 0:
            takeoff_from = ground_z  # flying only: the mission starts on the ground
        landing_on = piece.after[2] if piece.after is not None else None
        at_goal = piece.ends_at_goal and landing_on is None
        # The last goal counts as reached in the air too (``Autonomy.local_step``): a last
        # flight that lands within the tolerance of it ends there, above it, and what the path
        # rolls after the landing is never rolled.
        last_flight = all(p.nodes[0][3] is Mode.ROLLING for p in pieces[index + 1 :])
        ends_above = (
            landing_on is not None
            and last_flight
            and bool(np.hypot(*(pts[-1, :2] - goal_xy)) < tolerance)
        )
        if ends_above:
            landing_on = None
        j, s, xy_heading, end, parts = _flight(
            pts,
            profile,
            energy.flying_power_w,
            cruise,
            takeoff_from,
            landing_on,
            tolerance if at_goal or ends_above else None,
            options,
            None if resumed is None else resumed[1],
            clear,
            goal_xy if ends_above else None,
        )
        flight_j += j
        flight_s += s
        for name, (t_part, j_part) in parts.items():
            air[name][0] += t_part
            air[name][1] += j_part
        if xy_heading is not None:
            heading = xy_heading
        if at_goal:
            resume = end
        if ends_above:
            break
    turn = sum(float(r.corner_rad[r.spot_turn].sum()) + r.start_turn_rad for r in rolling)
    spot = (
        float(sum(r.spot_time_s for r in rolling)),
        float(sum(r.spot_energy_j for r in rolling)),
    )
    phases = {
        "rolling": (
            float(sum(r.time_s for r in rolling)) - spot[0],
            float(sum(r.energy_j for r in rolling)) - spot[1],
        ),
        "spot turn": spot,
        **{name: (t_part, j_part) for name, (t_part, j_part) in air.items()},
    }
    return MissionEstimate(
        legs,
        flight_j + sum(r.energy_j for r in rolling),
        flight_s + sum(r.time_s for r in rolling),
        turn,
        tuple(rolling),
        flight_j,
        flight_s,
        phases,
    )


def _pursuit_clear(view: MapView, xy_m: NDArray[np.float64], z_m: float, need_m: float) -> bool:
    """Whether the rolling follower pursues the path along these (M, 2) points at axle height.

    ``Autonomy._path_ahead``'s rule: its pursuit arc must clear the rolling radius by
    ``ARC_CLEARANCE_M`` on the map (else it follows the local primitives, whose ends see the
    corner too late for a wide arc).
    """
    pts = np.column_stack([xy_m, np.full(len(xy_m), z_m)])
    return bool(np.min(view.distance_at(pts)) >= need_m + ARC_CLEARANCE_M)


def steering_thrust_n(profile: Profile) -> float:
    """The collective the adaptive rolling law holds while it steers, N (control/rolling.py).

    A steering correction's yaw moment is capped at ``I_zz · ARC_YAW_ACCEL_RAD_S2``, which the
    rotors' drag torque gives at ``M / (YAW_SHARE k_m)`` of thrust, plus the idle thrust.
    """
    idle = profile.rotors.min_thrust_fraction * profile.rotors.max_thrust_total_n
    authority = YAW_SHARE * profile.rotors.drag_torque_per_thrust_m
    return profile.mass.izz_kg_m2 * ARC_YAW_ACCEL_RAD_S2 / authority + idle


def _cut_short(pts: NDArray[np.float64], radius_m: float) -> NDArray[np.float64]:
    """The polyline up to where it first comes within ``radius_m`` (x-y) of its last point."""
    end = pts[-1, :2]
    far = np.flatnonzero(np.hypot(*(pts[:, :2] - end).T) >= radius_m)
    if len(far) == 0:
        return pts[:1]
    # The last vertex outside the circle: the path enters it for good after that one (a loop's
    # start may lie inside it too; the goal is only looked for once the others are reached).
    k = int(far[-1])
    if k >= len(pts) - 1:
        return pts
    a, b = pts[k], pts[k + 1]
    # Solve |a + s (b − a) − end| = r on the segment (x-y).
    d, f = b[:2] - a[:2], a[:2] - end
    qa, qb, qc = float(d @ d), 2.0 * float(f @ d), float(f @ f) - radius_m * radius_m
    disc = max(qb * qb - 4.0 * qa * qc, 0.0)
    s = (-qb - math.sqrt(disc)) / (2.0 * qa) if qa > 0 else 0.0
    cut = a + min(max(s, 0.0), 1.0) * (b - a)
    return np.vstack([pts[: k + 1], cut])


#: The take-off's z velocity loop lags its ramp by about 1 / k_p (velocity_z kp 4: 0.25 s).
TAKEOFF_LAG_S = 0.25
#: The local planner's steepest flying primitive (``LocalPlannerOptions.elevations_deg``), and
#: the steepness past which it climbs or descends in place instead (``climb_in_place``).
PRIMITIVE_ELEVATION_DEG = 30.0
IN_PLACE_ELEVATION_DEG = 60.0
#: No flight the estimate flies lasts longer (s): a bound on its steps whatever the profile.
FLIGHT_LIMIT_S = 600.0


def _trapezoid_s(length_m: float, cruise_m_s: float, accel_m_s2: float) -> float:
    """Time to cover ``length_m`` from rest to rest, speeding up and braking at ``accel_m_s2``.

    The closed form of a level flight's speed trapezoid (``Autonomy._flying_speed`` without its
    lag and margin), which :func:`_fly` reproduces step by step: the check on it.
    """
    if length_m <= 0.0:
        return 0.0
    if length_m >= cruise_m_s**2 / accel_m_s2:
        return length_m / cruise_m_s + cruise_m_s / accel_m_s2
    return 2.0 * math.sqrt(length_m / accel_m_s2)


def takeoff_s(profile: Profile, shape: TakeoffShape | None = None) -> tuple[float, float]:
    """Time of a take-off from the wheels to the take-off clearance, and its climb rate then.

    The climb-rate set-point rises linearly to ``takeoff_climb_rate_m_s`` over the ramp
    (control/takeoff.py) and the z loop follows :data:`TAKEOFF_LAG_S` behind it; the take-off
    ends when the down clearance passes ``takeoff_clearance_m`` (control/modes.py), from the
    wheel radius on the ground. A climb of ``c`` at rate ``r`` with a ramp of ``T``: within the
    ramp ``√(2 c T / r)``, else ``T / 2 + c / r``.
    """
    shape = shape or TakeoffShape()
    mode = profile.controller.mode
    climb = max(mode.takeoff_clearance_m - profile.wheels.radius_m, 0.0)
    rate = max(mode.takeoff_climb_rate_m_s, 1e-6)
    ramp = shape.ramp_s
    if ramp > 0.0 and climb < rate * ramp / 2.0:
        t = math.sqrt(2.0 * climb * ramp / rate)
        return t + TAKEOFF_LAG_S, rate * t / ramp
    return ramp / 2.0 + climb / rate + TAKEOFF_LAG_S, rate


def descent_power_w(profile: Profile, descent_s: float) -> float:
    """Mean power of a landing's descent of ``descent_s`` that starts at rest in the air.

    The descent ends on the wheels at the touch-down rate, and the wheels take that momentum:
    over the descent the rotors hold the weight less ``m v_td / t`` on average.
    """
    m = profile.mass.total_kg
    v_td = profile.controller.mode.landing_descent_rate_m_s
    thrust = max(profile.weight_n - m * v_td / max(descent_s, 1e-3), 0.0)
    return electrical_power_w(np.full(4, thrust / 4.0), None, profile)


def _flight(
    pts: NDArray[np.float64],
    profile: Profile,
    hover_w: float,
    cruise_m_s: float,
    takeoff_from_z_m: float | None,
    landing_on_z_m: float | None,
    goal_tolerance_m: float | None,
    options: AutonomyOptions,
    resume_v: NDArray[np.float64] | None = None,
    clear: Callable[[NDArray[np.float64]], bool] | None = None,
    goal_xy_m: NDArray[np.float64] | None = None,
) -> tuple[
    float,
    float,
    float | None,
    tuple[NDArray[np.float64], NDArray[np.float64]],
    dict[str, tuple[float, float]],
]:
    """Energy, time, final x-y heading and end (position, velocity) of a run of flying nodes.

    Also (time s, energy J) of its ``take-off``, ``flying`` and ``landing`` (hold included).

    Args:
        pts: (M, 3) the run's flying nodes (after a stop at a goal, from where it stopped).
        profile: the vehicle.
        hover_w: hover power.
        cruise_m_s: the flight's cruise speed.
        takeoff_from_z_m: the axle height of the rolling node it takes off from, or None (it
            starts in the air, at rest at the first node).
        landing_on_z_m: the axle height of the spot it lands on, or None (it ends in the air).
        goal_tolerance_m: it ends in the air at a goal reached within this, or None.
        options: the pipeline's options.
        resume_v: (3,) the velocity it starts with in the air (it goes on from a goal), or None.
        clear: whether (K, 3) points are clear for the flight envelope, or None (all are).
        goal_xy_m: (2,) the goal the tolerance is measured from, or None (the last node).
    """
    time_s = 0.0
    energy_j = 0.0
    parts = {"take-off": (0.0, 0.0), "flying": (0.0, 0.0), "landing": (0.0, 0.0)}
    start = pts[0].copy()
    v0 = np.zeros(3)
    if takeoff_from_z_m is not None:
        t, rate = takeoff_s(profile)
        time_s += t
        energy_j += hover_w * t
        parts["take-off"] = (t, hover_w * t)
        start[2] = takeoff_from_z_m + profile.controller.mode.takeoff_clearance_m
        start[2] -= profile.wheels.radius_m
        v0[2] = rate
    if takeoff_from_z_m is None and resume_v is not None:
        v0 = resume_v
    lands = landing_on_z_m is not None
    t, end, v_end, heading = _fly(
        pts, start, v0, cruise_m_s, profile, lands, goal_tolerance_m, options, clear, goal_xy_m
    )
    time_s += t
    energy_j += hover_w * t
    parts["flying"] = (t, hover_w * t)
    if landing_on_z_m is not None:
        descent = landing_descent_s(profile, float(end[2]) - landing_on_z_m)
        hold = profile.controller.mode.landed_hold_s
        landing_j = descent_power_w(profile, descent) * descent
        landing_j += landed_hold_j(profile, hover_w, hold) if profile.has_wheels else hover_w * hold
        time_s += descent + hold
        energy_j += landing_j
        parts["landing"] = (descent + hold, landing_j)
    return energy_j, time_s, heading, (end, v_end), parts


def _fly(
    pts: NDArray[np.float64],
    p0: NDArray[np.float64],
    v0: NDArray[np.float64],
    cruise_m_s: float,
    profile: Profile,
    lands: bool,
    goal_tolerance_m: float | None,
    options: AutonomyOptions,
    clear: Callable[[NDArray[np.float64]], bool] | None = None,
    goal_xy_m: NDArray[np.float64] | None = None,
) -> tuple[float, NDArray[np.float64], NDArray[np.float64], float | None]:
    """Fly a run of nodes by the pipeline's rules at its local-planning rate, as a point.

    What ``Autonomy.local_step`` does in flight: the local goal is the node
    ``options.nodes_ahead`` past the nearest (3-D) one, or the run's last node when the landing
    spot comes first, raised to the highest node ahead (``_landing_from_here``); the vehicle
    heads for it along the steepest primitive that fits (at most
    :data:`PRIMITIVE_ELEVATION_DEG`, or straight up or down past :data:`IN_PLACE_ELEVATION_DEG`),
    at the speed trapezoid of ``_flying_speed`` (ramping at :data:`FLIGHT_ACCEL_M_S2` from the
    velocity's component along the direction it heads in, braking
    into the flight's stop, measured as ``_flight_stop_m`` does), the vertical speed capped by
    the cascade's ``max_velocity_z_m_s``. A climbing slant whose first metre (or the way to
    the local goal) is not ``clear`` is not taken: the vehicle climbs in place first (a path
    climbs to clear what is ahead: through a window, the wall below it blocks the slant until
    the vehicle is up). It ends when the landing is asked for (within
    ``landing_distance_m`` of the spot, or hovering within :data:`LANDING_SNAP_M` of it) or at
    the goal's tolerance. The vehicle is taken to follow the set-point (the rules' own lags are
    in them), except that it cannot turn its velocity at once: the speed along a new direction
    starts from the velocity's component along it. Obstacles are the path's business: it clears
    them.

    Returns:
        (time s, where the flight ends (3,), its velocity there (3,), the last x-y heading of
        travel or None).
    """
    dt = 1.0 / options.local_rate_hz
    a = FLIGHT_ACCEL_M_S2
    vz_max = profile.controller.flying.max_velocity_z_m_s
    vxy_max = profile.controller.flying.max_velocity_xy_m_s
    steep = math.radians(PRIMITIVE_ELEVATION_DEG)
    in_place = math.radians(IN_PLACE_ELEVATION_DEG)
    p = p0.astype(float).copy()
    v = v0.astype(float).copy()
    last = len(pts) - 1
    goal_xy = pts[-1, :2] if goal_xy_m is None else np.asarray(goal_xy_m, dtype=float)[:2]
    flat_legs = np.hypot(*np.diff(pts[:, :2], axis=0).T) if last > 0 else np.zeros(0)
    tail = np.concatenate([np.cumsum(flat_legs[::-1])[::-1], [0.0]])  # flat length to the end
    i = 0
    speed: float | None = None
    heading: float | None = None
    t = 0.0
    # Far more than any flight takes: a run that never ends (it cannot, on a clear path) stops.
    way_m = float(tail[0] + np.abs(np.diff(pts[:, 2])).sum())
    limit_s = min(10.0 + 4.0 * way_m / max(min(cruise_m_s, vz_max), 1e-2), FLIGHT_LIMIT_S)
    while t < limit_s:
        window = pts[i : i + 4 * options.nodes_ahead + 2]
        i += int(np.argmin(np.linalg.norm(window - p, axis=1)))
        j = i + options.nodes_ahead
        goal = pts[min(j, last)].copy()
        landing_ahead = lands and j > last
        if landing_ahead:
            goal[2] = max(float(np.max(pts[i:, 2])), float(goal[2]))
        flat_goal = math.hypot(*(goal[:2] - p[:2]))
        if landing_ahead and flat_goal < options.landing_distance_m:
            break
        v_xy = math.hypot(v[0], v[1])
        if landing_ahead and flat_goal < LANDING_SNAP_M and v_xy < 0.1 and t > 1.0:
            break
        if goal_tolerance_m is not None and math.hypot(*(goal_xy - p[:2])) < goal_tolerance_m:
            break
        d = goal - p
        dxy = math.hypot(d[0], d[1])
        norm = float(np.linalg.norm(d))
        if norm < 1e-6:
            u = np.zeros(3)
        else:
            elevation = math.atan2(d[2], dxy)
            if abs(elevation) > in_place or dxy < 1e-9:
                u = np.array([0.0, 0.0, math.copysign(1.0, d[2])])
            else:
                e = min(max(elevation, -steep), steep)
                u = np.array([math.cos(e) * d[0] / dxy, math.cos(e) * d[1] / dxy, math.sin(e)])
                reach = min(max(norm, 0.3), 1.0)
                ahead = p + np.outer(np.linspace(0.2, 1.0, 5) * reach, u)
                if clear is not None and d[2] > 0.05 and not clear(ahead):
                    u = np.array([0.0, 0.0, 1.0])
        v_now = float(np.linalg.norm(v))
        if speed is None:
            speed = max(float(v @ d) / norm, 0.0) if norm > 1e-6 else 0.0
        # The vehicle cannot turn its velocity at once: along a new direction the speed starts
        # from its velocity's component along it (a climb in place that turns level starts the
        # level flight from rest, as runs do: window, seed 0, 0.8 s under 0.4 m/s after it).
        previous = min(speed, max(float(v @ u), 0.0))
        speed = min(cruise_m_s, previous + a * dt)
        # The way left to the flight's stop, flat, from the first node ahead of the vehicle.
        k = i
        if k < last and float(np.dot(pts[k + 1, :2] - pts[k, :2], pts[k, :2] - p[:2])) < 0.0:
            k += 1
        stop = math.hypot(*(pts[k, :2] - p[:2])) + float(tail[k])
        if stop <= options.landing_distance_m:
            stop = max(stop, abs(float(p[2]) - float(pts[last, 2])))
        room = max(stop - FLIGHT_STOP_MARGIN_M - max(previous, v_now) * FLIGHT_LAG_S, 0.0)
        speed = min(speed, math.sqrt(2.0 * a * room))
        v = speed * u
        v[2] = min(max(v[2], -vz_max), vz_max)
        horizontal = math.hypot(v[0], v[1])
        if horizontal > vxy_max:
            v[:2] *= vxy_max / horizontal
        if horizontal > 0.3 * max(speed, 1e-9):
            heading = math.atan2(v[1], v[0])
        p = p + v * dt
        t += dt
    return t, p, v, heading
