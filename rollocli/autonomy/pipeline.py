"""The paper's autonomy stack on any vehicle: mapping → hybrid global planner → local planner.

Each stage is a scheduler task at its own rate (lidar-rate mapping, 2 Hz global planning on the
accumulated map, local planning at the lidar rate, the controller at the boundary's 50 Hz). The
pipeline sees only the :class:`~rollocli.vehicle.Vehicle` interface and is its controller's
set-point source; the hybrid controller's mode manager stays the one owner of the mode: the
pipeline only *requests* a take-off or landing through the set-point's mode.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from rollocli.autonomy.flight_track import takeoff_column_clear
from rollocli.autonomy.recovery import Recovery
from rollocli.autonomy.sink import Sink
from rollocli.config import Mission, Mobility, Profile
from rollocli.control import HybridController, MotionSetpoint
from rollocli.control.setpoint import ArcFollowing, rolling_follow
from rollocli.control.takeoff import stopping_speed_m_s
from rollocli.geometry import yaw_from_quat_xyzw
from rollocli.mapping import Mapper, MapView, OccupancyMap
from rollocli.planning import (
    C_COLLISION,
    GlobalPlannerOptions,
    HybridPath,
    LocalGoal,
    LocalPlan,
    LocalPlanner,
    LocalPlannerOptions,
    NoPathError,
    VehicleEnvelope,
    cloud_to_level,
    cloud_to_world,
    local_goal,
    nearest_node_index,
    plan,
)
from rollocli.planning.speed import (
    HOP_ACCEL_M_S2,
    SpeedLimits,
    cruise_speed_m_s,
    hop_speed_m_s,
    path_node_speeds,
)
from rollocli.recording import (
    TOPIC_LOCAL_PLAN,
    TOPIC_PATH,
    HybridPathRecord,
    LocalPlanRecord,
)
from rollocli.timing import Scheduler
from rollocli.vehicle import Mode, StateEstimate, Vehicle

__all__ = [
    "Autonomy",
    "AutonomyOptions",
    "Outcome",
    "plan_mission",
]


#: An arc is rolled only where the chosen primitive clears the rolling radius by this much.
ARC_CLEARANCE_M = 0.05

#: Step height the wheels roll over: one 0.1 m voxel of lidar noise on a platform top must not
#: read as a wall.
SUPPORT_STEP_M = 0.15

#: The paper's speed for both modes (its power Table and its energy experiments).
NOMINAL_SPEED_M_S = 0.3
#: On an arc the follower slows no faster than this (m/s²): the rolling law's thrust follows the
#: braking its velocity loop asks (a sudden slow-down asks the full rolling thrust for a moment).
ARC_SLOWING_M_S2 = 0.5

#: The rolling follower pursues the global path this far ahead where the arc is clear (m).
PATH_CARROT_M = 0.8
#: ... within this distance of a waypoint (m), the carrot is WAYPOINT_CARROT_M.
WAYPOINT_CARROT_ZONE_M = 1.0
WAYPOINT_CARROT_M = 0.45

#: A rounded corner passes its waypoint at most this share of the mission's tolerance away.
WAYPOINT_MISS = 0.6
#: The radius a corner at a waypoint is rounded with at most (m): both wheels roll forwards.
FILLET_RADIUS_M = 0.5

#: A stalled flight lands short of its landing spot within this distance (m).
LANDING_SNAP_M = 0.3

#: A rolling leg this short (m) is planned on through its goal to the next one.
THROUGH_WAYPOINT_M = 3.0

#: Horizontal speed the planners price and shape a hybrid run's hops with (the search's hop
#: decisions and the flying primitives were set with it; the vehicle cruises faster:
#: :func:`flight_cruise_m_s`).
HOP_SPEED_M_S = 0.6

#: A flight speeds up and brakes at this rate (m/s², see ``Autonomy._flying_speed``): 0.15 g,
#: a 9° tilt, what the flying cascade's velocity loop tracks with its feed-forward.
FLIGHT_ACCEL_M_S2 = HOP_ACCEL_M_S2
#: ... and brakes to a stop this short of where it must stop (the landing is asked for within
#: ``AutonomyOptions.landing_distance_m``, 8 cm, of its spot).
FLIGHT_STOP_MARGIN_M = 0.03
#: ... beginning to brake this long early (s): the local plan's 0.1 s period and the velocity
#: loop's lag behind its feed-forward.
FLIGHT_LAG_S = 0.2


class Outcome(enum.Enum):
    """How a mission ended."""

    RUNNING = "running"
    GOAL_REACHED = "goal_reached"
    COLLISION = "collision"
    TIMEOUT = "timeout"
    NO_PATH = "no_path"
    INTERRUPTED = "interrupted"  # SIGINT/SIGTERM: stopped at a tick boundary, log closed


@dataclass(frozen=True)
class AutonomyOptions:
    """Rates and tolerances of the pipeline.

    Attributes:
        map_rate_hz: lidar integration (the scan rate).
        global_rate_hz: A* replanning on the accumulated map (paper: 1–2 Hz).
        local_rate_hz: motion-primitive planning (paper: the point-cloud rate).
        nodes_ahead: the local goal is this many path nodes ahead (0.2 m apart: 1 m).
        transition_distance_m: request a take-off this close to where the plan changes mode.
        landing_distance_m: request a landing this close to the planned landing spot (tighter:
            the mode manager lands where the vehicle is, and the spot was chosen clear of
            obstacles).
        localization_timeout_s: flying without an estimate this long → land (paper: hold, then
            land; rolling simply stops).
        no_path_timeout_s: end the mission when A* finds no path for this long.
        map_record_rate_hz: how often the accumulated map goes to the recording.
        takeoff_confirmations: a take-off is requested only once this many consecutive global
            plans (at 2 Hz: 1.5 s) have all asked for one. A plan that flips to a hop for one
            replan, because a noisy scan closed the ground for half a second, is not obeyed; a
            real obstacle keeps the plan asking long before the vehicle reaches it, so this
            costs a real hop nothing.
    """

    map_rate_hz: float = 10.0
    global_rate_hz: float = 2.0
    local_rate_hz: float = 10.0
    nodes_ahead: int = 3
    transition_distance_m: float = 0.25
    landing_distance_m: float = 0.08
    no_path_timeout_s: float = 10.0
    map_record_rate_hz: float = 1.0
    localization_timeout_s: float = 3.0
    takeoff_confirmations: int = 3


def _goal_points(mission: Mission, profile: Profile) -> list[NDArray[np.float64]]:
    """The mission's goals as axle-height points (a rolling goal sits a wheel radius up)."""
    out = []
    for x, y, z in mission.waypoints():
        out.append(np.array([x, y, (0.0 if z is None else z) + profile.wheels.radius_m]))
    return out


def _prior(mission: Mission) -> OccupancyMap | None:
    if not mission.known_map:
        return None
    return OccupancyMap.from_boxes(mission.prior_boxes(), mission.bounds_m, 0.1, walled=True)


def flying_speed_m_s(mission: Mission) -> float:
    """The flying speed the planners price and shape flights with (m/s).

    The paper's 0.3 m/s when flying only; a hybrid run's hops at :data:`HOP_SPEED_M_S`. The
    search's hop decisions (issue 10) and the local planner's flying primitives were set with
    these; what the vehicle flies is :func:`flight_cruise_m_s`, and the mission's estimate
    prices that (:func:`rollocli.autonomy.estimate.estimate_mission`).
    """
    return HOP_SPEED_M_S if mission.mobility is Mobility.HYBRID else NOMINAL_SPEED_M_S


def flight_cruise_m_s(mission: Mission, profile: Profile) -> float:
    """The speed a flight cruises at (m/s): the paper's 0.3 m/s flying only, else the hop's.

    A hybrid run flies only to hop, and a hop's energy is hover power × its duration (the
    plant's flying power is flat in speed), so hops go at the fastest speed their limits allow
    (:func:`rollocli.planning.speed.hop_speed_m_s`: 1.4 m/s with the bundled profile), speeding
    up and braking at :data:`FLIGHT_ACCEL_M_S2` (``Autonomy._flying_speed``). Flying only
    reproduces the paper's comparison at its 0.3 m/s.
    """
    if mission.mobility is Mobility.HYBRID:
        return hop_speed_m_s(profile)
    return NOMINAL_SPEED_M_S


def rolling_limits(mission: Mission, profile: Profile) -> SpeedLimits:
    """The caps on the rolling speed (planning/speed.py): the profile's, the mission's."""
    return SpeedLimits.from_profile(
        profile,
        cap_m_s=mission.max_rolling_speed_m_s,
        fixed_m_s=mission.rolling_speed_m_s,
        rolling_radius_m=VehicleEnvelope.from_profile(profile).rolling_radius_m,
    )


def rolling_speed_m_s(mission: Mission, profile: Profile) -> float:
    """The open-floor rolling speed: the mission's fixed one, else the least-J/m one in the caps."""
    return cruise_speed_m_s(profile, rolling_limits(mission, profile))


def _planner_options(mission: Mission, profile: Profile) -> GlobalPlannerOptions:
    # Once per mission and profile (both frozen): the cruise speed's search costs ~1 ms, and
    # every replan asks for these options.
    cache: dict[Profile, GlobalPlannerOptions] = mission.__dict__.setdefault("_options", {})
    if profile not in cache:
        cache[profile] = GlobalPlannerOptions(
            mobility=Mobility(mission.mobility.value),
            flying_speed_m_s=flying_speed_m_s(mission),
            rolling_speed_m_s=rolling_speed_m_s(mission, profile),
        )
    return cache[profile]


def _mission_view(mission: Mission, profile: Profile, boxes_known: bool) -> MapView:
    """The mission's known map as the planners read it; built once per mission and vehicle
    (planning the legs and estimating their energy both read it)."""
    envelope = VehicleEnvelope.from_profile(profile)
    cache: dict[tuple[VehicleEnvelope, bool], MapView] = mission.__dict__.setdefault("_views", {})
    key = (envelope, boxes_known)
    if key not in cache:
        boxes = mission.boxes() if boxes_known else mission.prior_boxes()
        grid = OccupancyMap.from_boxes(boxes, mission.bounds_m, 0.1, walled=True)
        cache[key] = MapView.build(
            grid,
            envelope.rolling_radius_m,
            envelope.rolling_height_m,
            SUPPORT_STEP_M,
            envelope.half_height_m,
        )
    return cache[key]


def plan_mission(mission: Mission, profile: Profile, boxes_known: bool = True) -> list[HybridPath]:
    """Plan every leg of a mission on its known map (``rollo plan``, and the energy prediction).

    Args:
        mission: the mission (its prior map, or all its boxes when ``boxes_known``).
        profile: the vehicle.
        boxes_known: plan on every box of the world (what the vehicle would find), else on the
            prior map only (what it knows before it starts).

    Raises:
        NoPathError: a leg has no path.
    """
    view = _mission_view(mission, profile, boxes_known)
    x, y, z = mission.start_p_world_m
    start = np.array([x, y, z + profile.wheels.radius_m])
    mode = Mode.FLYING if mission.mobility is Mobility.FLY_ONLY else Mode.ROLLING
    legs = []
    for goal in _goal_points(mission, profile):
        path = plan(view, start, mode, goal, profile, options=_planner_options(mission, profile))
        legs.append(path)
        start = np.array(path.nodes[-1][:3])
        mode = path.nodes[-1][3]
    return legs


def lateral_clearance_m(
    view: MapView, p_world_m: NDArray[np.float64], *, rolling: bool = False
) -> NDArray[np.float64]:
    """The room beside the vehicle at axle points (N, 3): what the rolling speed's corridor rule
    reads (planning/speed.py).

    The rule keeps the cross-track error, which is sideways, inside the spare width each side, so
    it reads the horizontal distance to anything within the vehicle's height band (the view's
    flight-envelope band distance), not the 3-D distance: under a roof 0.4 m above the axle
    (the low tunnel) the 3-D distance is the roof's, the spare width read ~0 and the whole
    stretch was rolled at 0.1 m/s, though the walls stood 0.6 m away. Outside the grid: inf.

    ``rolling``: the points are axle points on a surface. The band is then read at the axle's
    voxel and at the voxel above, the larger taken: the band's lowest layer lies just above the
    surface rolled on and holds that surface's noisy returns (a surface on a voxel boundary, as
    the 0.5 m platform's top, puts half of them there; the floor's go to the floor layer), and
    a few stray ones read the spare width ~0: the platform's seed 1 rolled 2 m under its roof
    at 0.1 m/s. An obstacle in the layers both bands share is read as before, so this never
    reads more room than those layers leave. Not for flight points (their cylinder needs the
    whole band).
    """
    m = view.occupancy
    idx = m.index_of(p_world_m)
    inside = m.contains_index(idx)
    hi = np.array(m.shape) - 1
    c = np.clip(idx, 0, hi)
    band = view.flight_distance_m
    d = band[c[..., 0], c[..., 1], c[..., 2]]
    if rolling:
        d = np.maximum(d, band[c[..., 0], c[..., 1], np.minimum(c[..., 2] + 1, hi[2])])
    return np.asarray(np.where(inside, d.astype(float), np.inf), dtype=float)


def _fillet(
    pts: NDArray[np.float64], w: int, goal_m: NDArray[np.float64], tolerance_m: float
) -> NDArray[np.float64]:
    """The course ``pts`` with its corner at the waypoint ``pts[w]`` rounded by a circular arc.

    The corner is the mission's goal itself (the lattice node is a few cm off it; a node
    farther than a quarter of the tolerance is left alone). The arc is tangent to the legs
    from 0.6 m before and after the goal, of the largest radius up to :data:`FILLET_RADIUS_M`
    that passes the goal within :data:`WAYPOINT_MISS` of the mission's tolerance (a right
    angle: 0.41 R from the corner), so pursuing the rounded course still reaches the goal.
    Corners sharper than 120°, legs too short for the arc's tangents, or room for no arc of the
    follower's least radius are left as they are (returned unchanged, the same object: the
    follower then turns those on the spot).
    """
    if w < 1 or w + 1 >= len(pts):
        return pts
    corner = np.asarray(goal_m, dtype=float)[:2]
    if float(np.hypot(*(corner - pts[w, :2]))) > 0.25 * tolerance_m:
        return pts
    before, after = pts[max(w - 3, 0)], pts[min(w + 3, len(pts) - 1)]
    a_vec, b_vec = corner - before[:2], after[:2] - corner
    la, lb = float(np.hypot(*a_vec)), float(np.hypot(*b_vec))
    if la < 1e-6 or lb < 1e-6:
        return pts
    ua, ub = a_vec / la, b_vec / lb
    theta = math.acos(max(-1.0, min(1.0, float(ua @ ub))))
    if theta < math.radians(20.0) or theta > math.radians(120.0):
        return pts
    cut = 1.0 / math.cos(theta / 2.0) - 1.0  # the arc's distance to the corner per metre of R
    radius = min(FILLET_RADIUS_M, WAYPOINT_MISS * tolerance_m / cut)
    tangent = radius * math.tan(theta / 2.0)
    if radius < ArcFollowing().min_radius_m or tangent > min(la, lb):
        return pts
    start = corner - tangent * ua
    normal = np.array([-ua[1], ua[0]]) * (1.0 if ua[0] * ub[1] - ua[1] * ub[0] > 0 else -1.0)
    centre = start + radius * normal
    a0 = math.atan2(*(start - centre)[::-1])
    sweep = theta if normal @ np.array([-ua[1], ua[0]]) > 0 else -theta
    n = max(int(radius * theta / 0.1), 2)
    ang = a0 + np.linspace(0.0, sweep, n + 1)
    arc = np.column_stack(
        [
            centre[0] + radius * np.cos(ang),
            centre[1] + radius * np.sin(ang),
            np.full(n + 1, pts[w, 2]),
        ]
    )
    # Keep the nodes before the arc's start and after its end (along each leg).
    keep_in = [q for q in pts[:w] if float((corner - q[:2]) @ ua) > tangent]
    keep_out = [q for q in pts[w + 1 :] if float((q[:2] - corner) @ ub) > tangent]
    return np.vstack([*keep_in, arc, *keep_out]) if keep_in or keep_out else arc


@dataclass
class Progress:
    """What the pipeline has done so far (for summaries and the recorder)."""

    goal_index: int = 0
    path: HybridPath | None = None
    path_index: int = 0
    replans: int = 0
    local_plan: LocalPlan | None = None
    local_goal_m: NDArray[np.float64] | None = None
    wanted_mode: Mode = Mode.ROLLING
    events: list[tuple[float, str]] = field(default_factory=list)


class Autonomy:
    """The whole autonomy stack for one mission on one vehicle.

    Args:
        vehicle: the plant or the MAVLink link (only the :class:`Vehicle` interface is used).
        profile: the vehicle profile.
        mission: the mission (goals, mobility, prior map).
        controller: the hybrid controller whose set-point source this is.
        recorder: optional MCAP recorder for the path, local goal and primitives.
        options: rates and tolerances.
    """

    def __init__(
        self,
        vehicle: Vehicle,
        profile: Profile,
        mission: Mission,
        controller: HybridController,
        recorder: Sink | None = None,
        options: AutonomyOptions | None = None,
    ) -> None:
        self.vehicle = vehicle
        self.profile = profile
        self.mission = mission
        self.controller = controller
        self.recorder = recorder
        self.options = options or AutonomyOptions()
        self.envelope = VehicleEnvelope.from_profile(profile)
        self.mapper = Mapper(mission.bounds_m, profile, 0.1, prior=_prior(mission))
        self.local_planner = LocalPlanner(
            profile,
            LocalPlannerOptions(
                flying_speed_m_s=flying_speed_m_s(mission),
                rolling_speed_m_s=rolling_speed_m_s(mission, profile),
            ),
        )
        self._rolling_limits = rolling_limits(mission, profile)
        self._node_speeds: NDArray[np.float64] = np.zeros(0)
        self.goals = _goal_points(mission, profile)
        self.progress = Progress()
        self.outcome = Outcome.RUNNING
        self._last_cloud_t = -math.inf
        self._cloud_world: NDArray[np.float64] = np.zeros((0, 3))
        self._cloud_level: NDArray[np.float64] = np.zeros((0, 3))
        self._setpoint: MotionSetpoint | None = None
        self._lost_since_s: float | None = None
        self._view: MapView | None = None
        self._no_path_since_s: float | None = None
        self._last_drawn_s = -math.inf
        self._fly_only = mission.mobility is Mobility.FLY_ONLY
        self._takeoff_votes = 0
        self._waypoint_node = 0
        self._roll_speed_m_s = 0.0
        self._fly_speed_m_s: float | None = None
        self._cruise_m_s = flight_cruise_m_s(mission, profile)
        self._transition_ahead = False
        #: The highest the vehicle's centre may go where it is (m, world z): the lowest obstacle
        #: over its disc on the map less its half height (:meth:`_top_z_m`); inf before a plan.
        self._top_z_m = math.inf
        self.recovery = Recovery(self)  # backs a stuck vehicle out (autonomy/recovery.py)

    # --- scheduling -------------------------------------------------------------------------

    def register(self, scheduler: Scheduler) -> None:
        """Add the mapping, global and local planning tasks (the controller is added apart)."""
        o = self.options
        scheduler.add("autonomy.map", o.map_rate_hz, self.map_step)
        scheduler.add("autonomy.global", o.global_rate_hz, self.global_step)
        scheduler.add("autonomy.local", o.local_rate_hz, self.recovery.wrap(self.local_step))
        if self.recorder is not None:
            scheduler.add("autonomy.record_map", o.map_record_rate_hz, self.record_map)

    @property
    def done(self) -> bool:
        """True once the mission ended (any outcome)."""
        return self.outcome is not Outcome.RUNNING

    @property
    def goal_m(self) -> NDArray[np.float64] | None:
        """The current goal, or None when every goal is reached."""
        i = self.progress.goal_index
        return self.goals[i] if i < len(self.goals) else None

    def _event(self, t_s: float, text: str) -> None:
        self.progress.events.append((t_s, text))
        if self.recorder is not None:
            self.recorder.event(t_s, "autonomy", text)

    # --- mapping ----------------------------------------------------------------------------

    def map_step(self, t_s: float) -> None:
        """Integrate the newest lidar scan and the height sensors into the maps."""
        est = self.vehicle.estimate()
        if est is None:
            return
        if not est.valid:
            if self._lost_since_s is None:
                self._lost_since_s = t_s
                self.mapper.localization_lost()
                self._event(t_s, "localization lost: local map cleared")
            cloud = self.vehicle.point_cloud()
            if cloud is not None:
                self._cloud_level = cloud_to_level(cloud.points_body_m, est.q_wb_xyzw)
            return
        if self._lost_since_s is not None:
            self._event(t_s, "localization back")
            self._lost_since_s = None
        cloud = self.vehicle.point_cloud()
        if cloud is not None and cloud.t_s > self._last_cloud_t:
            self._last_cloud_t = cloud.t_s
            self.mapper.integrate_scan(cloud, est.p_world_m, est.q_wb_xyzw)
            self._cloud_world = cloud_to_world(cloud.points_body_m, est.p_world_m, est.q_wb_xyzw)
            self._cloud_level = cloud_to_level(cloud.points_body_m, est.q_wb_xyzw)
        down, up = self.vehicle.height_down(), self.vehicle.height_up()
        self.mapper.integrate_heights(
            None if down is None else down.range_m,
            None if up is None else up.range_m,
            est.p_world_m,
            est.q_wb_xyzw,
        )

    def record_map(self, t_s: float) -> None:
        """Write the accumulated map (``foxglove.VoxelGrid``: 0 unknown, 1 free, 255 occupied)."""
        if self.recorder is None:
            return
        m = self.mapper.global_map
        cells = np.where(m.observed, np.uint8(1), np.uint8(0)).astype(np.uint8)
        cells[m.obstacle_mask()] = 255
        self.recorder.voxel_grid(t_s, m.origin_m, m.resolution_m, cells)

    # --- global planning --------------------------------------------------------------------

    def global_step(self, t_s: float) -> None:
        """Replan from the estimate to the current goal on the accumulated map (A*)."""
        est = self.vehicle.estimate()
        goal = self.goal_m
        if est is None or not est.valid or goal is None or self.done:
            return
        mode = self.controller.mode
        if mode in (Mode.TAKING_OFF, Mode.LANDING):
            return  # replan once the transition is over
        view = MapView.build(
            self.mapper.global_map,
            self.envelope.rolling_radius_m,
            self.envelope.rolling_height_m,
            SUPPORT_STEP_M,
            self.envelope.half_height_m,
        )
        self._view = view
        try:
            path = plan(
                view,
                est.p_world_m,
                mode,
                goal,
                self.profile,
                options=_planner_options(self.mission, self.profile),
            )
        except NoPathError as error:
            # A moment without a path is normal (the estimate's cell reads blocked after a
            # noisy scan); keep the old path, or hold, and give up only after a while.
            if self._no_path_since_s is None:
                self._no_path_since_s = t_s
                self._event(t_s, f"no path yet: {error}")
            if t_s - self._no_path_since_s >= self.options.no_path_timeout_s:
                self.outcome = Outcome.NO_PATH
                self._event(t_s, f"no path for {self.options.no_path_timeout_s:g} s: {error}")
            return
        self._no_path_since_s = None
        asks = mode is Mode.ROLLING and path.takeoffs > 0
        path = self._through_waypoint(view, path)
        self._takeoff_votes = self._takeoff_votes + 1 if asks else 0
        self.progress.path = path
        self.progress.path_index = 0
        self._node_speeds = path_node_speeds(
            path.nodes,
            self.profile,
            self._rolling_limits,
            lateral_clearance_m(view, path.points_m(), rolling=True) if path.nodes else None,
        )
        self.progress.replans += 1
        if self.recorder is not None:
            _record_path(self.recorder, t_s, path)

    def _land_here(
        self, p: NDArray[np.float64], lg: LocalGoal, mode: Mode, distance: float
    ) -> bool:
        """Land short of the planned spot when the flight has stalled just beside it.

        Near the landing spot the flying primitives all end close to the walls around it and the
        stop primitive can win cycle after cycle: the vehicle hovers (at ≈ 0.9 kW) a few cm
        outside the landing distance for as long as that lasts (seen for 7 s on the test
        course). Within :data:`LANDING_SNAP_M` of the spot, hovering (slower than 0.1 m/s), it
        lands where it is when the ground below has the rolling clearance on the map.
        """
        if mode is not Mode.FLYING or lg.mode is not Mode.ROLLING or not lg.mode_change_ahead:
            return False
        est = self.vehicle.estimate()
        if distance > LANDING_SNAP_M or self._view is None or est is None:
            return False
        if float(np.hypot(*np.asarray(est.v_world_m_s, dtype=float)[:2])) > 0.1:
            return False
        below = np.array([p[0], p[1], self.profile.wheels.radius_m])
        need = self.envelope.rolling_radius_m + ARC_CLEARANCE_M
        return bool(float(self._view.distance_at(below)) >= need)

    def _landing_from_here(self, p: NDArray[np.float64], lg: LocalGoal) -> LocalGoal:
        """The landing's local goal raised to the flight's level when the column below is free.

        The path reaches a landing spot level and then comes down by the lattice's flight layers,
        so the follower used to sink the last 0.2 m in flight, along primitives at most 30° steep
        at the hop speed (about 0.3 m/s down), before the landing sank the rest at its touch-down
        rate. Every second of it is hover power. The landing descends faster than any in-flight
        primitive (:func:`rollocli.power.landing.landing_descent_rate_m_s`: fast high up, the
        touch-down rate near the ground), so the flight stays at the path's level (its highest
        flying node between the vehicle and the spot) to above the spot and
        the landing takes the whole descent, when the vehicle's flight envelope fits every voxel
        of the column from the spot's flight node up to that level on the accumulated map (the
        local planner still checks the level approach against the scans). Otherwise the path's
        own local goal is kept.
        """
        view, path = self._view, self.progress.path
        if view is None or path is None:
            return lg
        ahead = [n[2] for n in path.nodes[self.progress.path_index :] if n[3] is Mode.FLYING]
        bottom = float(lg.point_m[2])
        top = max(ahead, default=bottom)
        if top <= bottom + 1e-6:
            return lg
        m = view.occupancy
        heights = [*np.arange(bottom, top, m.resolution_m), top]
        column = np.array([[lg.point_m[0], lg.point_m[1], z] for z in heights])
        idx = m.index_of(column)
        if not bool(np.all(m.contains_index(idx))):
            return lg
        free = view.flight_distance_m[idx[:, 0], idx[:, 1], idx[:, 2]]
        if float(np.min(free)) < self.envelope.rolling_radius_m:
            return lg
        return LocalGoal(np.array([lg.point_m[0], lg.point_m[1], top]), lg.mode, True)

    def _flight_stop_m(self, p: NDArray[np.float64]) -> float | None:
        """Distance along the path to where the flight stops (its last flying node: a landing
        spot or the goal), or None when that is out of the path.

        Horizontal, so the flight brakes into the spot's x-y, with one exception: over the spot
        (within ``landing_distance_m``) the way left is the descent in place down to the last
        flying node, so the vertical distance to it. Measured on the plane only, there was no
        way left there: the flight braked against the descent (the local planner's descent in
        place), and the vehicle rose over a 1.5 m wall's far side and crept down for 12 s. (The
        3-D length along the path instead carried the hop 0.7 m past its landing spot: it does
        not brake at the corner where the path turns from level to straight down.)
        """
        path = self.progress.path
        if path is None or not path.nodes:
            return None
        i = self.progress.path_index
        xy = [p[:2]]
        last_z = math.nan
        for n in path.nodes[i:]:
            if n[3] is not Mode.FLYING:
                break
            xy.append(np.array(n[:2]))
            last_z = float(n[2])
        if len(xy) < 2:
            return None
        pts = np.array(xy, dtype=float)
        # From the vehicle to the first node ahead of it, then along the nodes.
        ahead = pts[1:]
        if len(ahead) > 1 and float(np.dot(ahead[1] - ahead[0], ahead[0] - pts[0])) < 0.0:
            ahead = ahead[1:]  # the nearest node is behind the vehicle
        legs = np.diff(np.vstack([pts[:1], ahead]), axis=0)
        flat = float(np.sum(np.hypot(legs[:, 0], legs[:, 1])))
        if flat <= self.options.landing_distance_m:
            return max(flat, abs(float(p[2]) - last_z))
        return flat

    def _through_waypoint(self, view: MapView, path: HybridPath) -> HybridPath:
        """The path on through the goal to the next one, when the goal is a rolling waypoint.

        A mission's intermediate goals are corners to pass, not places to stop: planned to the
        goal only, the vehicle brakes there and starts the next leg 60-180° off its heading,
        which the follower can only turn on the spot, the most expensive thing rolling does
        (a Coulomb yaw moment of the wheels' resistance held with most of the rolling thrust,
        :mod:`rollocli.power.turns`). Joined to the next leg within
        :data:`THROUGH_WAYPOINT_M` of the goal, the local goal runs round the corner and the
        follower rolls it as an arc. The goal still counts as reached only within the mission's
        tolerance; the join is for rolling legs only (a flown corner costs hover time either
        way, and the flying follower does not arc).
        """
        self._waypoint_node = len(path.nodes) - 1
        i = self.progress.goal_index
        if (
            i + 1 >= len(self.goals)
            or not path.nodes
            or path.nodes[-1][3] is not Mode.ROLLING
            or any(n[3] is not Mode.ROLLING for n in path.nodes)
            or self._fly_only
            or path.length_m > THROUGH_WAYPOINT_M
        ):
            return path
        end = np.array(path.nodes[-1][:3])
        try:
            nxt = plan(
                view,
                end,
                Mode.ROLLING,
                self.goals[i + 1],
                self.profile,
                options=_planner_options(self.mission, self.profile),
            )
        except NoPathError:
            return path
        if not nxt.nodes or any(n[3] is not Mode.ROLLING for n in nxt.nodes):
            return path  # a hop or a transition next: stop at the goal as before
        return dataclasses.replace(
            path,
            nodes=[*path.nodes, *nxt.nodes[1:]],
            length_m=path.length_m + nxt.length_m,
            rolling_distance_m=path.rolling_distance_m + nxt.rolling_distance_m,
            estimated_energy_j=path.estimated_energy_j + nxt.estimated_energy_j,
            estimated_time_s=path.estimated_time_s + nxt.estimated_time_s,
        )

    # --- local planning ---------------------------------------------------------------------

    def local_step(self, t_s: float) -> None:
        """Pick the local goal, score the primitives, store the next set-point."""
        est = self.vehicle.estimate()
        if est is None or self.done:
            return
        mode = self.controller.mode
        yaw = yaw_from_quat_xyzw(est.q_wb_xyzw)
        if not est.valid:
            self._localization_free(t_s, est, mode)
            return
        goal = self.goal_m
        path = self.progress.path
        if goal is None or path is None:
            return
        p = np.asarray(est.p_world_m, dtype=float)
        self._top_z_m = self._top_z_at(p)
        if mode in (Mode.ROLLING, Mode.TAKING_OFF):
            self._limit_takeoff_room(p)
        # Reached?
        flat = np.linalg.norm(goal[:2] - p[:2])
        if flat < self.mission.tolerance_m and mode in (Mode.ROLLING, Mode.FLYING):
            self._event(t_s, f"goal {self.progress.goal_index} reached")
            through = mode is Mode.ROLLING and self._waypoint_node < len(path.nodes) - 1
            self.progress.goal_index += 1
            self.progress.path = None
            if self.goal_m is None:
                self.outcome = Outcome.GOAL_REACHED
                self._setpoint = MotionSetpoint.hold(t_s, p, mode, yaw_rad=yaw)
                return
            if not through:
                self._setpoint = MotionSetpoint.hold(t_s, p, mode, yaw_rad=yaw)
            self.global_step(t_s)
            # Through a rolling waypoint the motion goes on (the set-point is not a hold): the
            # new leg is followed from this very cycle.
            path = self.progress.path
            if not through or path is None:
                return
        i = nearest_node_index(path, p, self.progress.path_index)
        self.progress.path_index = i
        lg = local_goal(path, p, self.options.nodes_ahead, i)
        w = self._waypoint_node
        if w < len(path.nodes) - 1 and i + self.options.nodes_ahead > w:
            # A path joined through the goal: the local goal stops at the goal until it is
            # reached (the primitives would cut the corner past it, or leave it behind).
            lg = LocalGoal(np.array(path.nodes[w][:3]), path.nodes[w][3], False)
        if mode is Mode.FLYING and lg.mode is Mode.ROLLING and lg.mode_change_ahead:
            lg = self._landing_from_here(p, lg)
        self.progress.local_goal_m = lg.point_m
        self._transition_ahead = lg.mode_change_ahead
        plan_mode = mode if mode in (Mode.ROLLING, Mode.FLYING) else self.progress.wanted_mode
        wanted = plan_mode
        near = (
            self.options.landing_distance_m
            if lg.mode is Mode.ROLLING
            else self.options.transition_distance_m
        )
        distance = float(np.linalg.norm(lg.point_m[:2] - p[:2]))
        if not lg.mode_change_ahead or distance < near or self._land_here(p, lg, mode, distance):
            wanted = lg.mode
        if (
            wanted is Mode.FLYING
            and mode is Mode.ROLLING
            and self._takeoff_votes < self.options.takeoff_confirmations
        ):
            wanted = Mode.ROLLING  # not confirmed yet: roll on to the take-off spot and wait
        if (
            wanted is Mode.FLYING
            and mode is Mode.ROLLING
            and not takeoff_column_clear(self._view, path.nodes, i, p, self.envelope)
        ):
            wanted = Mode.ROLLING  # the planned spot's column is clear, not this one: roll on
        if self._fly_only:
            wanted = Mode.FLYING
        self.progress.wanted_mode = wanted
        if wanted is not plan_mode or mode in (Mode.TAKING_OFF, Mode.LANDING):
            # A transition: the mode manager flies it; hold here meanwhile.
            self._setpoint = MotionSetpoint.hold(t_s, p, wanted, yaw_rad=yaw)
            if mode is Mode.TAKING_OFF and wanted is Mode.FLYING:
                # What the flight starts from once the take-off ends, until the next local plan:
                # the climb going on at the take-off's rate (a hold here would brake the climb
                # to a stop and pull the vehicle back down to where this plan saw it).
                # It is capped as the take-off's own climb is, by the room left above.
                rate = min(self.profile.controller.mode.takeoff_climb_rate_m_s, self._climb_cap(p))
                climb = np.array([0.0, 0.0, rate])
                self._setpoint = MotionSetpoint(
                    t_s, p, climb, np.zeros(3), yaw, None, False, Mode.FLYING
                )
            return
        obstacles = self.local_planner.obstacles(
            self._cloud_world,
            self.mapper.local_map,
            p,
            plan_mode,
        )
        support = None if self._view is None else self._view.support
        # Primitives no longer than the way to the local goal (never shorter than 0.3 m).
        horizon = float(
            np.clip(np.linalg.norm(lg.point_m - p), 0.3, self.local_planner.options.horizon_m)
        )

        def select(horizon_m: float) -> LocalPlan:
            return self.local_planner.select(
                p,
                est.v_world_m_s,
                yaw,
                plan_mode,
                lg.point_m,
                obstacles=obstacles,
                support=support,
                horizon_m=horizon_m,
            )

        lp = select(horizon)
        # In tight places every 1 m primitive ends near a wall: try shorter ones before giving up.
        while lp.cost[lp.best] >= C_COLLISION and horizon > 0.35:
            horizon /= 2.0
            shorter = select(horizon)
            if shorter.cost[shorter.best] < lp.cost[lp.best]:
                lp = shorter
        self.progress.local_plan = lp
        self._setpoint = self._follow(t_s, p, lp, lg.point_m, plan_mode, yaw)
        if self.recorder is not None:
            # The primitives are drawn at 2 Hz: at the planning rate they would fill the log.
            draw = t_s - self._last_drawn_s >= 0.5 - 1e-9
            if draw:
                self._last_drawn_s = t_s
            _record_local(self.recorder, t_s, lp, lg.point_m, lg.mode, draw=draw)

    def _follow(
        self,
        t_s: float,
        p: NDArray[np.float64],
        lp: LocalPlan,
        goal_m: NDArray[np.float64],
        mode: Mode,
        yaw_rad: float | None = None,
    ) -> MotionSetpoint:
        """Turn the chosen primitive into the controller's set-point.

        The set-point follows the chosen primitive's direction (towards its end point, where the
        primitive means to go; its course is what the query points scored), at the nominal speed,
        slowing down within 0.5 m of the local goal:

        * rolling: a carrot ``L = v / pos_k_p`` ahead with no feed-forward and no heading, so the
          paper's law steers ψ^d = atan2(e_y, e_x) onto the primitive and ^r v_x^d = v;
        * flying: the position where the vehicle is plus the velocity feed-forward (and the
          heading of travel), so the cascade flies the primitive's direction at v.

        Taking the set-point a fixed time ahead *on* the primitive (the paper's other option)
        starts from rest too slowly here: with zero acceleration, jerk and snap at the start of
        a 3 s degree-9 primitive, the point 0.3 s ahead has barely moved.
        """
        end = lp.trajectories.p1[lp.best]
        direction = end - p
        if mode is Mode.ROLLING:
            direction[2] = 0.0
        else:
            aim = self._flight_aim(p, goal_m)
            if aim is not None:
                direction = aim - p
        norm = float(np.linalg.norm(direction))
        if norm < 1e-6:
            # The stop primitive won (everything else is near a collision): brake here, and
            # when rolling turn on the spot towards the local goal so that, from rest, the
            # next cycle's primitives fan out that way.
            towards = goal_m - p
            yaw_goal = math.atan2(towards[1], towards[0]) if mode is Mode.ROLLING else None
            return MotionSetpoint.hold(t_s, p, mode, yaw_rad=yaw_goal)
        u = direction / norm
        to_goal = float(np.linalg.norm(goal_m - p))
        options = self.local_planner.options
        if mode is Mode.ROLLING:
            self._fly_speed_m_s = None
            # control/setpoint.py: an arc along the primitive where its course clears the vehicle
            # by ARC_CLEARANCE_M, else stop and turn on the spot past 25°.
            clear = (
                float(lp.min_distance_m[lp.best])
                >= self.envelope.rolling_radius_m + ARC_CLEARANCE_M
            )
            heading = yaw_rad if yaw_rad is not None else math.atan2(u[1], u[0])
            course, arc = lp.query_m[lp.best], ArcFollowing() if clear else None
            # The global path's own course (checked on the map in _path_ahead) is pursued
            # wherever the chosen primitive is free, also where it passes a wall closer than the
            # arc margin: the primitives' ends jump from one cycle to the next, the path does not.
            free = float(lp.min_distance_m[lp.best]) >= self.envelope.rolling_radius_m
            ahead = self._path_ahead(p, heading) if free else None
            if ahead is not None:
                course, arc = ahead, ArcFollowing(carrot_m=self._carrot_m(p))
            kp = self.profile.controller.rolling.position.kp
            slowest = self._roll_speed_m_s - ARC_SLOWING_M_S2 / self.options.local_rate_hz
            sp = rolling_follow(
                t_s,
                p,
                heading,
                end,
                goal_m,
                self._rolling_speed_here(options.rolling_speed_m_s),
                kp,
                course_m=course,
                arc=arc,
                stop_m=to_goal if self._local_goal_is_end() else None,
                mode=mode,
                # Gradual slowing on arcs, not into a take-off (the follower's own slowing
                # there is what stops it at the take-off spot).
                min_speed_m_s=0.0 if self._transition_ahead else slowest,
            )
            moving = sp.yaw_rad is None
            self._roll_speed_m_s = (
                kp * float(np.linalg.norm(sp.p_world_m[:2] - p[:2])) if moving else 0.0
            )
            return sp
        speed, accel = self._flying_speed(p, goal_m)
        yaw = math.atan2(u[1], u[0]) if math.hypot(u[0], u[1]) > 0.3 else None
        return MotionSetpoint(t_s, p, speed * u, accel * u, yaw, None, False, mode)

    def _flight_aim(
        self, p: NDArray[np.float64], goal_m: NDArray[np.float64]
    ) -> NDArray[np.float64] | None:
        """Where the flight heads when the path's own course is clear, else None (a primitive).

        The local goal when the straight line to it is clear (:meth:`_flight_line_clear`), else
        the farthest flying node of the path ahead, nearer than the local goal, to which it is;
        None when none is. The flying follower then heads there, as the rolling follower pursues
        the path (:meth:`_path_ahead`), rather than for the chosen primitive's end. In a tight
        place (a 1.2 m ceiling over a 0.6 m wall, h5's seed 51) every primitive is near a
        collision and their ends are all about as far from a local goal 0.2 m away: the winner
        swung 180° from one cycle to the next at the hop's speed, the vehicle went unstable
        (50° of tilt) and hit the corridor's wall; or it flew on at the hop's speed below the
        path's level into the wall it was to pass over. The primitives still steer round what
        the map's view does not hold.
        """
        if self._flight_line_clear(p, goal_m):
            return goal_m
        path = self.progress.path
        if path is None:
            return None
        i = self.progress.path_index
        for node in reversed(path.nodes[i + 1 : i + self.options.nodes_ahead]):
            if node[3] is not Mode.FLYING:
                continue
            target = np.array(node[:3], dtype=float)
            if self._flight_line_clear(p, target):
                return target
        return None

    def _flight_line_clear(self, p: NDArray[np.float64], goal_m: NDArray[np.float64]) -> bool:
        """Whether every point of the straight line from ``p`` to ``goal_m`` (every half voxel)
        holds the flight envelope on the accumulated map (the global plan's view)."""
        view = self._view
        if view is None:
            return False
        m = view.occupancy
        d = goal_m - p
        n = max(math.ceil(float(np.linalg.norm(d)) / (0.5 * m.resolution_m)), 1)
        pts = p[None, :] + np.linspace(0.0, 1.0, n + 1)[:, None] * d[None, :]
        idx = m.index_of(pts)
        if not bool(np.all(m.contains_index(idx))):
            return False
        free = view.flight_distance_m[idx[:, 0], idx[:, 1], idx[:, 2]]
        return bool(float(np.min(free)) >= self.envelope.flying_radius_m)

    # --- the room above ---------------------------------------------------------------------

    def _top_z_at(self, p: NDArray[np.float64]) -> float:
        """The highest the vehicle's centre may go over ``p`` (m, world z; see the module).

        The lowest occupied voxel of the accumulated map above the centre's voxel, among the
        columns whose centres lie within the envelope's radius of ``p`` (the disc the props
        sweep), less the envelope's half height; the map's top, less the same, when there is
        none (the planners never put a flight node higher). Unobserved voxels do not count.
        """
        m = self.mapper.global_map
        res = m.resolution_m
        nx, ny, nz = m.shape
        r = self.envelope.radius_m
        lo = np.floor((p[:2] - r - m.origin_m[:2]) / res).astype(int)
        hi = np.floor((p[:2] + r - m.origin_m[:2]) / res).astype(int) + 1
        i0, j0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
        i1, j1 = min(int(hi[0]), nx), min(int(hi[1]), ny)
        k0 = max(int(np.floor((p[2] - m.origin_m[2]) / res)) + 1, 1)
        top = m.origin_m[2] + nz * res
        if i0 >= i1 or j0 >= j1 or k0 >= nz:
            return float(top - self.envelope.half_height_m)
        xs = m.origin_m[0] + (np.arange(i0, i1) + 0.5) * res
        ys = m.origin_m[1] + (np.arange(j0, j1) + 0.5) * res
        disc = np.hypot(xs[:, None] - p[0], ys[None, :] - p[1]) <= r
        occ = m.observed[i0:i1, j0:j1, k0:] & (m.logodds[i0:i1, j0:j1, k0:] >= 0.0)
        above = occ[disc].any(axis=0)
        if above.any():
            top = m.origin_m[2] + (k0 + int(np.argmax(above))) * res
        return float(top - self.envelope.half_height_m)

    def _climb_cap(self, p: NDArray[np.float64]) -> float:
        """The fastest climb (m/s) from which the vehicle stops under :attr:`_top_z_m`.

        The take-off ramp's rule (:func:`rollocli.control.takeoff.stopping_speed_m_s` with its
        braking and lag), so a climb that the take-off has braked is not sped up again by the
        flight that follows it: under a 1.2 m ceiling the take-off used to end at 1 m/s with
        0.45 m left, and the climb set-point that followed it held 1 m/s (issue 10, J).
        """
        shape = self.controller.takeoff.shape
        return stopping_speed_m_s(self._top_z_m - float(p[2]), shape.brake_m_s2, shape.lag_s)

    def _limit_takeoff_room(self, p: NDArray[np.float64]) -> None:
        """Hand the take-off ramp the room above this spot, as a down clearance (see takeoff.py).

        The ramp measures the room left with the down sensor's clearance, so the room is given
        in it: the clearance now plus the way up to :attr:`_top_z_m`.
        """
        ramp = self.controller.takeoff
        down = self.vehicle.height_down()
        if down is None or down.range_m is None or not math.isfinite(self._top_z_m):
            ramp.limit_room(None)
            return
        ramp.limit_room(float(down.range_m) + self._top_z_m - float(p[2]))

    def _flying_speed(
        self, p: NDArray[np.float64], goal_m: NDArray[np.float64]
    ) -> tuple[float, float]:
        """The flight's speed and its feed-forward acceleration along the primitive: a trapezoid.

        A flight spends hover power whatever its speed, so a hop's energy is its time. The
        speed rises at :data:`FLIGHT_ACCEL_M_S2` from what the vehicle has (with that
        acceleration as the cascade's feed-forward, so that the velocity loop does not lag a
        second behind a step), cruises at the flying speed, and brakes at the same rate into
        the point where the flight must stop (a landing's spot, or the goal at the path's end;
        the distance is measured along the path): ``v ≤ √(2 a (d − d_0 − v τ))``,
        :data:`FLIGHT_STOP_MARGIN_M` short of it and :data:`FLIGHT_LAG_S` early (the velocity
        loop's lag, and the local plan's period). The old rule, a linear slow-down over the last
        0.5 m to the local goal (``v ∝ d``), crept up to a landing spot at a few cm/s for a
        second or more.
        """
        est = self.vehicle.estimate()
        v_now = 0.0 if est is None else float(np.linalg.norm(est.v_world_m_s))
        if self._fly_speed_m_s is None:
            # The speed along where the flight goes (a take-off's climb is mostly not).
            d = goal_m - p
            n = float(np.linalg.norm(d))
            along = 0.0 if est is None or n < 1e-6 else float(np.dot(est.v_world_m_s, d) / n)
            self._fly_speed_m_s = max(along, 0.0)
        dt = 1.0 / self.options.local_rate_hz
        previous = self._fly_speed_m_s
        top = self._cruise_m_s
        speed = min(top, previous + FLIGHT_ACCEL_M_S2 * dt)
        stop = self._flight_stop_m(p)
        if stop is None:
            stop = float(np.linalg.norm(goal_m - p)) if self._local_goal_is_end() else math.inf
        # Braking is judged on the speed the vehicle has, which lags the command.
        room = max(stop - FLIGHT_STOP_MARGIN_M - max(previous, v_now) * FLIGHT_LAG_S, 0.0)
        braking = math.sqrt(2.0 * FLIGHT_ACCEL_M_S2 * room)
        speed = min(speed, braking)
        accel = min(max((speed - previous) / dt, -FLIGHT_ACCEL_M_S2), FLIGHT_ACCEL_M_S2)
        if v_now > braking:
            accel = -FLIGHT_ACCEL_M_S2  # behind the braking curve: the whole braking now
        self._fly_speed_m_s = speed
        return speed, accel

    def _path_ahead(self, p: NDArray[np.float64], yaw_rad: float) -> NDArray[np.float64] | None:
        """The global path's rolling nodes ahead, as a course to pursue, when its arc is clear.

        Pure pursuit of a point :data:`PATH_CARROT_M` ahead *on the global path* starts a corner's
        arc that far before the corner (radius ≈ 0.5 m on a right angle), where the primitives,
        which end at the local goal 0.6 m ahead, see the corner only once it is too late for an
        arc and the follower stops to turn on the spot. The arc from the vehicle to that point
        (the circle tangent to its heading) must clear the rolling radius by
        :data:`ARC_CLEARANCE_M` on the accumulated map, and the path must roll that far; else
        None (the primitive's course is pursued, as before).
        """
        path, view = self.progress.path, self._view
        if path is None or view is None:
            return None
        i = self.progress.path_index
        if i >= self._waypoint_node and self._waypoint_node < len(path.nodes) - 1:
            return None  # past the goal without reaching it: back to it on the primitives
        nodes = path.nodes[i : i + int(2.0 * PATH_CARROT_M / 0.2) + 2]
        if not nodes or any(n[3] is not Mode.ROLLING for n in nodes):
            return None
        pts = np.array([n[:3] for n in nodes], dtype=float)
        w = self._waypoint_node - i
        goal = self.goal_m
        rounded = pts
        if 0 <= w < len(pts) - 1 and goal is not None:
            rounded = _fillet(pts, w, goal, self.mission.tolerance_m)
        carrot = self._carrot_m(p)
        far = np.linalg.norm(rounded[:, :2] - p[:2], axis=1) >= carrot
        if not far.any():
            return None
        k = int(np.argmax(far))
        pts = rounded
        target = pts[k]
        d = target[:2] - p[:2]
        dist = float(np.hypot(d[0], d[1]))
        e = math.atan2(d[1], d[0]) - yaw_rad
        e = math.atan2(math.sin(e), math.cos(e))
        kappa = 2.0 * math.sin(e) / dist
        # Points on the pursuit arc (the circle tangent to the heading through the target).
        sweep = 2.0 * abs(e)
        length = dist if abs(kappa) < 1e-6 else sweep / abs(kappa)
        s_m = np.linspace(0.0, length, 6)[1:]
        if abs(kappa) < 1e-6:
            lx, ly = s_m, np.zeros_like(s_m)
        else:
            lx, ly = np.sin(kappa * s_m) / kappa, (1.0 - np.cos(kappa * s_m)) / kappa
        c, sn = math.cos(yaw_rad), math.sin(yaw_rad)
        arc = np.column_stack([p[0] + c * lx - sn * ly, p[1] + sn * lx + c * ly, np.full(5, p[2])])
        need = self.envelope.rolling_radius_m + ARC_CLEARANCE_M
        if float(np.min(view.distance_at(np.vstack([arc, pts[: k + 1]])))) < need:
            return None
        return pts[: k + 1]

    def _carrot_m(self, p: NDArray[np.float64]) -> float:
        """How far ahead on the path the follower pursues: :data:`PATH_CARROT_M`, shorter near
        a rounded waypoint (a long carrot cuts inside the rounding by about L²/8R)."""
        goal = self.goal_m
        if goal is not None and float(np.hypot(*(goal[:2] - p[:2]))) < WAYPOINT_CARROT_ZONE_M:
            return WAYPOINT_CARROT_M
        return PATH_CARROT_M

    def _rolling_speed_here(self, default_m_s: float) -> float:
        """The planned speed at the path node the vehicle is at (planning/speed.py)."""
        i = self.progress.path_index
        if i < len(self._node_speeds) and math.isfinite(self._node_speeds[i]):
            return float(max(self._node_speeds[i], 0.05))
        return default_m_s

    def _local_goal_is_end(self) -> bool:
        """True when the local goal is the path's last node (the vehicle stops there)."""
        path, lg = self.progress.path, self.progress.local_goal_m
        if path is None or lg is None or not path.nodes:
            return True
        return bool(np.allclose(lg, path.nodes[-1][:3]))

    def _localization_free(self, t_s: float, est: StateEstimate, mode: Mode) -> None:
        """Velocity-only motion while the estimate is lost (paper, "Localization-free")."""
        lost_for = t_s - (self._lost_since_s if self._lost_since_s is not None else t_s)
        if mode is Mode.ROLLING or mode is Mode.LANDING:
            self._setpoint = MotionSetpoint.velocity(t_s, np.zeros(3), Mode.ROLLING)
            return
        wanted = Mode.FLYING
        if lost_for > self.options.localization_timeout_s and not self._fly_only:
            wanted = Mode.ROLLING  # hold, then land
        obstacles = self.local_planner.obstacles(self._cloud_level, None, np.zeros(3), Mode.FLYING)
        lp = self.local_planner.select(
            np.zeros(3),
            est.v_world_m_s,
            yaw_from_quat_xyzw(est.q_wb_xyzw),
            Mode.FLYING,
            np.zeros(3),
            obstacles=obstacles,
            localized=False,
        )
        self._setpoint = MotionSetpoint.velocity(t_s, lp.setpoint.v_world_m_s, wanted)

    # --- the controller's set-point source --------------------------------------------------

    def __call__(self, t_s: float, estimate: StateEstimate, mode: Mode) -> MotionSetpoint:
        """Return the latest set-point (hold where the vehicle is before the first plan)."""
        if self._setpoint is None:
            start_mode = Mode.FLYING if self._fly_only else Mode.ROLLING
            return MotionSetpoint.hold(
                t_s, estimate.p_world_m, start_mode, yaw_rad=yaw_from_quat_xyzw(estimate.q_wb_xyzw)
            )
        sp = self._setpoint
        p_m, v_m_s = sp.p_world_m, sp.v_world_m_s
        if sp.mode is Mode.FLYING and not sp.velocity_only and mode is Mode.FLYING:
            # A flight's set-point is a point of a trajectory (PX4's trajectory set-point:
            # position, velocity, acceleration): between two local plans it runs on along its
            # velocity and acceleration, so that the position loop does not pull the vehicle
            # back to where it was when the plan was made (at 1 m/s, 10 cm after 0.1 s).
            dt = min(max(t_s - sp.t_s, 0.0), 1.0 / self.options.local_rate_hz)
            p_m = p_m + v_m_s * dt + 0.5 * sp.a_world_m_s2 * dt * dt
            v_m_s = v_m_s + sp.a_world_m_s2 * dt
        a_m_s2 = sp.a_world_m_s2
        if sp.mode is Mode.FLYING and not sp.velocity_only and estimate.valid:
            # Under a ceiling, no faster upwards than stops under it (at the controller's rate:
            # the room shrinks by 2 cm a cycle at 1 m/s), and never a position above it.
            # The upward feed-forward too, where it would take the speed past the cap before
            # the next plan (a flight speeding up along a steep primitive asks 1.5 m/s²).
            cap = self._climb_cap(np.asarray(estimate.p_world_m, dtype=float))
            if float(v_m_s[2]) > cap:
                v_m_s = np.array([v_m_s[0], v_m_s[1], cap])
            lag_s = self.controller.takeoff.shape.lag_s
            if float(a_m_s2[2]) > 0.0 and float(v_m_s[2]) + float(a_m_s2[2]) * lag_s > cap:
                a_m_s2 = np.array([a_m_s2[0], a_m_s2[1], 0.0])
            if float(p_m[2]) > self._top_z_m:
                p_m = np.array([p_m[0], p_m[1], self._top_z_m])
        return MotionSetpoint(
            t_s,
            p_m,
            v_m_s,
            a_m_s2,
            sp.yaw_rad,
            sp.yaw_rate_rad_s,
            sp.velocity_only,
            sp.mode,
            sp.arc_yaw_accel_rad_s2,
        )


# --- recording --------------------------------------------------------------------------------


def _record_path(recorder: Sink, t_s: float, path: HybridPath) -> None:
    recorder.write(
        TOPIC_PATH,
        HybridPathRecord(
            t_s,
            tuple((float(x), float(y), float(z)) for x, y, z, _ in path.nodes),
            tuple(m.value for *_, m in path.nodes),
            path.estimated_energy_j,
            path.length_m,
            path.planning_time_s,
        ),
    )
    recorder.plan_scene(
        t_s,
        path_m=path.points_m(),
        path_flying=[m is not Mode.ROLLING for *_, m in path.nodes],
    )


def _record_local(
    recorder: Sink,
    t_s: float,
    lp: LocalPlan,
    goal_m: NDArray[np.float64],
    goal_mode: Mode,
    *,
    draw: bool = True,
) -> None:
    cost = np.minimum(lp.cost, 1e6)
    recorder.write(
        TOPIC_LOCAL_PLAN,
        LocalPlanRecord(
            t_s,
            lp.mode.value,
            tuple(float(v) for v in goal_m),
            goal_mode.value,
            np.round(lp.trajectories.p1, 3).tolist(),
            tuple(np.round(cost, 2).tolist()),
            int(lp.best),
        ),
    )
    if not draw:
        return
    kind = np.where(
        lp.collision_cost >= C_COLLISION,
        "collision",
        np.where(lp.collision_cost > 0, "near", "free"),
    )
    recorder.plan_scene(
        t_s,
        primitives_m=lp.query_m,
        primitive_kind=[str(k) for k in kind],
        best=lp.best,
        goal_m=goal_m,
    )
