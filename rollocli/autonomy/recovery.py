"""Stuck-vehicle recovery: when commanded motion makes no progress, back out and replan.

Why: on the real PX4 firmware the vehicle braked later than the simulation's rolling controller
before a corner, overshot by about 0.2 m, and its 0.78 m wide frame touched the wall in the turn
on the spot that followed. Pressed against the wall, full yaw torque could not turn it, and the
local planner, seeing the same wall every cycle, asked for the same turn until the mission timed
out (3 of 5 runs). Nothing in the pipeline noticed that the vehicle was not doing what it was told.

The rule, in time and distance only (no firmware, no plant in it; :class:`Recovery` sees only the
:class:`~rollocli.vehicle.Vehicle` estimate, the controller's mode and the set-point the local
planner chose, so it behaves the same under ``rollo sim`` and ``rollo fly``):

* **motion is commanded** in a local-planning cycle when the mode is rolling or flying (not a
  take-off or landing, the mode manager flies those), the estimate is valid, and the set-point asks
  the vehicle to go somewhere: its position at least :data:`COMMANDED_DISTANCE_M` away, or a
  feed-forward speed of at least :data:`COMMANDED_SPEED_M_S`, or an explicit heading at least
  :data:`PROGRESS_TURN_RAD` off the vehicle's (a turn on the spot). A hold where the vehicle is
  (waiting for a take-off to be confirmed, a goal reached) commands nothing.
* **progress** is moving :data:`PROGRESS_DISTANCE_M` or turning :data:`PROGRESS_TURN_RAD` from
  where the vehicle was when the current stretch of commanded motion began (or last progressed).
* **stuck**: :data:`STUCK_AFTER_S` of commanded motion with no progress. The slowest normal
  motions pass easily: the speed planner's 0.05 m/s floor covers 0.25 m in that time, the
  firmware's slowest turns on the spot seen (7°/s, before ``MC_RR_INT_LIM``) 35°. A stretch
  without commanded motion restarts the clock.

Then the vehicle **backs out**, reversing what it was doing:

1. rolling, when the stuck set-point asked for a heading :data:`PROGRESS_TURN_RAD` or more off
   (a turn on the spot, or a carrot far off the nose), it first turns back the other way by
   :data:`UNTURN_RAD` (at most :data:`UNTURN_TIMEOUT_S`): a frame pressed against a wall by a turn
   comes free by turning back, which the turn it was asked for can never do (in the simulation a
   vehicle turned into a corner stays there with either straight move blocked);
2. it then moves :data:`BACK_OUT_M` in the direction it can take without turning (rolling:
   straight backwards or forwards along its heading, the heading held; flying: any of eight
   horizontal directions, height and heading held) whose end point is farthest from the nearest
   obstacle on the accumulated map (ties go backwards, the way it came). A vehicle stuck again
   where its last back-out got nowhere takes the next direction in that order.

The straight part ends when the vehicle has covered most of it or after
:data:`BACK_OUT_TIMEOUT_S`; then the global path is replanned from where the vehicle is and the
normal pipeline resumes. Each step is an event in the run's log (``/rollo/events``, kind
``autonomy``) and in ``Progress.events``. The pipeline's one hook is :meth:`Recovery.wrap` around
its local-planning task, so ``rollo sim``, ``rollo fly`` and every sweep run it alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from rollocli.control import MotionSetpoint
from rollocli.geometry import d_s1, yaw_from_quat_xyzw
from rollocli.vehicle import Mode

if TYPE_CHECKING:
    from rollocli.autonomy.pipeline import Autonomy

__all__ = [
    "BACK_OUT_M",
    "BACK_OUT_TIMEOUT_S",
    "COMMANDED_DISTANCE_M",
    "COMMANDED_SPEED_M_S",
    "PROGRESS_DISTANCE_M",
    "PROGRESS_TURN_RAD",
    "STUCK_AFTER_S",
    "UNTURN_RAD",
    "UNTURN_TIMEOUT_S",
    "Recovery",
    "RecoveryOptions",
]

#: A set-point this far from the vehicle asks it to move (the rolling carrot is ≥ 0.1 m ahead at
#: the slowest planned speed; a hold is where the vehicle is).
COMMANDED_DISTANCE_M = 0.1
#: ... or a feed-forward velocity this fast (the flying follower's set-point is the vehicle's own
#: position plus its velocity).
COMMANDED_SPEED_M_S = 0.05
#: Moving this far counts as progress.
PROGRESS_DISTANCE_M = 0.1
#: Turning this much counts as progress (and an explicit heading this far off asks for a turn).
PROGRESS_TURN_RAD = math.radians(15.0)
#: Commanded motion with no progress for this long is a stuck vehicle.
STUCK_AFTER_S = 5.0
#: How far a back-out goes.
BACK_OUT_M = 0.35
#: A back-out that has not covered most of its way by then ends anyway (the path is replanned).
BACK_OUT_TIMEOUT_S = 6.0
#: A rolling vehicle stuck in a turn first turns back the other way by this much ...
UNTURN_RAD = math.radians(40.0)
#: ... for at most this long.
UNTURN_TIMEOUT_S = 3.0


@dataclass(frozen=True)
class RecoveryOptions:
    """The recovery's thresholds (the module's constants by default; tests shorten them)."""

    stuck_after_s: float = STUCK_AFTER_S
    progress_distance_m: float = PROGRESS_DISTANCE_M
    progress_turn_rad: float = PROGRESS_TURN_RAD
    back_out_m: float = BACK_OUT_M
    back_out_timeout_s: float = BACK_OUT_TIMEOUT_S
    unturn_rad: float = UNTURN_RAD
    unturn_timeout_s: float = UNTURN_TIMEOUT_S


@dataclass
class _BackOut:
    """A back-out under way: an optional turn back (``unturn_yaw_rad``), then the straight part.

    ``target_m`` is None until the straight part starts (its direction is chosen from the pose
    the turn back left the vehicle in).
    """

    started_s: float
    at_m: NDArray[np.float64]
    yaw_rad: float
    mode: Mode
    unturn_yaw_rad: float | None = None
    target_m: NDArray[np.float64] | None = None
    from_m: NDArray[np.float64] | None = None
    straight_since_s: float = 0.0


class Recovery:
    """Watches the local planner's set-points and backs a stuck vehicle out (module docstring).

    Args:
        autonomy: the pipeline whose local step this wraps (its vehicle, controller mode, map
            view, set-point and global replanning are used).
        options: thresholds.
    """

    def __init__(self, autonomy: Autonomy, options: RecoveryOptions | None = None) -> None:
        self.autonomy = autonomy
        self.options = options or RecoveryOptions()
        self.recoveries = 0
        self._anchor: tuple[float, NDArray[np.float64], float] | None = None
        self._back_out: _BackOut | None = None
        # The last back-out: where its straight part started, which of its directions (in
        # order) it took, how far it got.
        self._last: tuple[NDArray[np.float64], int, float] | None = None
        self._tried = 0

    @property
    def backing_out(self) -> bool:
        """True while a back-out is under way."""
        return self._back_out is not None

    def wrap(self, local_step: Callable[[float], None]) -> Callable[[float], None]:
        """The local-planning task with the recovery around it (the pipeline's one hook)."""

        def step(t_s: float) -> None:
            if self._back_out is not None:
                self._continue(t_s)
                return
            local_step(t_s)
            self._watch(t_s)

        return step

    # --- detection ----------------------------------------------------------------------------

    def _watch(self, t_s: float) -> None:
        a = self.autonomy
        est = a.vehicle.estimate()
        sp = a._setpoint
        mode = a.controller.mode
        if a.done or est is None or not est.valid or sp is None:
            self._anchor = None
            return
        p = np.asarray(est.p_world_m, dtype=float)
        yaw = yaw_from_quat_xyzw(est.q_wb_xyzw)
        if not self._commanded(sp, p, yaw, mode):
            self._anchor = None
            return
        o = self.options
        if self._anchor is None:
            self._anchor = (t_s, p, yaw)
            return
        t0, p0, yaw0 = self._anchor
        moved = float(np.linalg.norm(p[:2] - p0[:2]))
        if mode is Mode.FLYING:
            moved = float(np.linalg.norm(p - p0))
        if moved >= o.progress_distance_m or abs(d_s1(yaw, yaw0)) >= o.progress_turn_rad:
            self._anchor = (t_s, p, yaw)
            return
        if t_s - t0 >= o.stuck_after_s - 1e-9:
            self._start(t_s, p, yaw, mode, sp, t_s - t0)

    def _commanded(
        self, sp: MotionSetpoint, p: NDArray[np.float64], yaw: float, mode: Mode
    ) -> bool:
        """Whether the set-point asks the vehicle to move or turn (module docstring)."""
        if mode not in (Mode.ROLLING, Mode.FLYING) or sp.mode is not mode or sp.velocity_only:
            return False
        offset = np.asarray(sp.p_world_m, dtype=float) - p
        if mode is Mode.ROLLING:
            offset[2] = 0.0
        if float(np.linalg.norm(offset)) >= COMMANDED_DISTANCE_M:
            return True
        if float(np.linalg.norm(sp.v_world_m_s)) >= COMMANDED_SPEED_M_S:
            return True
        turn = self._turn_asked(sp, p, yaw)
        return abs(turn) >= self.options.progress_turn_rad

    @staticmethod
    def _turn_asked(sp: MotionSetpoint, p: NDArray[np.float64], yaw: float) -> float:
        """The heading change the set-point asks of a rolling vehicle (its explicit heading, else
        the rolling law's ψ^d towards the set-point's position)."""
        if sp.yaw_rad is not None:
            return d_s1(sp.yaw_rad, yaw)
        e = np.asarray(sp.p_world_m, dtype=float)[:2] - p[:2]
        if float(np.hypot(e[0], e[1])) < COMMANDED_DISTANCE_M:
            return 0.0
        return d_s1(math.atan2(e[1], e[0]), yaw)

    # --- backing out --------------------------------------------------------------------------

    def _directions(self, yaw: float, mode: Mode) -> list[NDArray[np.float64]]:
        """Unit directions the vehicle can move in without turning, backwards first."""
        back = np.array([-math.cos(yaw), -math.sin(yaw), 0.0])
        if mode is Mode.ROLLING:
            return [back, -back]
        out = [back]
        for k in range(1, 8):
            a = math.atan2(back[1], back[0]) + k * math.pi / 4.0
            out.append(np.array([math.cos(a), math.sin(a), 0.0]))
        return out

    def _target(self, p: NDArray[np.float64], yaw: float, mode: Mode) -> NDArray[np.float64]:
        """The straight part's end: of the directions it can take, the one farthest from
        obstacles; the next one in that order when stuck again where the last one got nowhere
        (within :data:`PROGRESS_DISTANCE_M` of where it started, less than half of it covered).
        """
        dirs = self._directions(yaw, mode)
        ends = np.array([p + self.options.back_out_m * u for u in dirs])
        view = self.autonomy._view
        order = list(range(len(ends)))
        if view is not None:
            clearance = np.asarray(view.distance_at(ends), dtype=float)
            clearance = np.where(np.isfinite(clearance), clearance, -1.0)  # outside the map
            order = sorted(order, key=lambda i: (-round(float(clearance[i]), 6), i))
        k = 0
        last = self._last
        if last is not None:
            at_m, tried, covered_m = last
            near = float(np.linalg.norm(p[:2] - at_m[:2])) < self.options.progress_distance_m
            if near and covered_m < 0.5 * self.options.back_out_m:
                k = (tried + 1) % len(order)
        self._tried = k
        return np.asarray(ends[order[k]], dtype=float)

    def _start(
        self,
        t_s: float,
        p: NDArray[np.float64],
        yaw: float,
        mode: Mode,
        sp: MotionSetpoint,
        stuck_s: float,
    ) -> None:
        self._anchor = None
        self.recoveries += 1
        b = _BackOut(t_s, p, yaw, mode)
        turn = self._turn_asked(sp, p, yaw) if mode is Mode.ROLLING else 0.0
        what = "motion"
        if abs(turn) >= self.options.progress_turn_rad:
            b.unturn_yaw_rad = yaw - math.copysign(self.options.unturn_rad, turn)
            what = f"a {math.degrees(abs(turn)):.0f}° turn"
        self._back_out = b
        self.autonomy._event(
            t_s,
            f"stuck: no progress for {stuck_s:.1f} s of commanded {what} at "
            f"({p[0]:.2f}, {p[1]:.2f}, heading {math.degrees(yaw):.0f}°): backing out",
        )
        self._continue(t_s)

    def _begin_straight(self, t_s: float, p: NDArray[np.float64], yaw: float) -> None:
        b = self._back_out
        assert b is not None
        b.unturn_yaw_rad = None
        b.yaw_rad = yaw
        b.from_m = p
        b.target_m = self._target(p, yaw, b.mode)
        b.straight_since_s = t_s
        ahead = float((b.target_m - p)[:2] @ [math.cos(yaw), math.sin(yaw)]) > 0
        self.autonomy._event(
            t_s,
            f"backing out {self.options.back_out_m:.2f} m {'forwards' if ahead else 'backwards'}"
            f" to ({b.target_m[0]:.2f}, {b.target_m[1]:.2f})",
        )

    def _end(self, t_s: float, covered_m: float, done: bool) -> None:
        b = self._back_out
        assert b is not None
        a = self.autonomy
        self._back_out = None
        if b.from_m is not None:
            self._last = (b.from_m, self._tried, covered_m)
        if a.done:
            return
        how = "done" if done else "ended"
        elapsed = t_s - b.started_s
        a._event(t_s, f"back-out {how} after {elapsed:.1f} s ({covered_m:.2f} m): replanning")
        a.global_step(t_s)

    def _continue(self, t_s: float) -> None:
        b = self._back_out
        assert b is not None
        a = self.autonomy
        o = self.options
        est = a.vehicle.estimate()
        if a.done or est is None or not est.valid or a.controller.mode is not b.mode:
            self._end(t_s, 0.0, done=False)
            return
        p = np.asarray(est.p_world_m, dtype=float)
        yaw = yaw_from_quat_xyzw(est.q_wb_xyzw)
        z3 = np.zeros(3)
        if b.unturn_yaw_rad is not None:
            turned = abs(d_s1(b.unturn_yaw_rad, yaw)) < math.radians(10.0)
            if turned or t_s - b.started_s >= o.unturn_timeout_s:
                self._begin_straight(t_s, p, yaw)
            else:
                a._setpoint = MotionSetpoint.hold(t_s, b.at_m, b.mode, yaw_rad=b.unturn_yaw_rad)
                return
        elif b.target_m is None:
            self._begin_straight(t_s, p, yaw)
        assert b.target_m is not None
        assert b.from_m is not None
        covered = float(np.linalg.norm(p[:2] - b.from_m[:2]))
        done = covered >= 0.8 * o.back_out_m
        if done or t_s - b.straight_since_s >= o.back_out_timeout_s:
            self._end(t_s, covered, done)
            return
        # Rolling: an explicit heading (the one it had) with the position behind or ahead rolls
        # straight there without turning; flying: the same, the height held.
        a._setpoint = MotionSetpoint(t_s, b.target_m, z3, z3, b.yaw_rad, None, False, b.mode)
