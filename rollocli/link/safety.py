"""PX4's auto-disarm and offboard-loss parameters, set per phase and restored (issue 15, item 6).

What rollo must survive is its own death: the autopilot then acts on its parameters alone. On PX4
(sources: ``commander/Commander.cpp`` ``handleAutoDisarm``, ``commander/failsafe/failsafe.cpp``
``fromOffboardLossActParam``, ``lib/hysteresis``) one value cannot serve every phase:

* rolling reads as "landed" to the land detector at low thrust, so COM_DISARM_LAND > 0 would
  disarm a rolling vehicle, and COM_DISARM_PRFLT > 0 disarms one that "never took off"; but with
  both ≤ 0 a rollo that dies while rolling leaves the vehicle landed by the offboard-loss action
  (COM_OBL_RC_ACT 4, Land) and *armed for ever* (seen for 54 s on PX4 SITL);
* COM_OBL_RC_ACT 7 (Disarm: a forced disarm COM_OF_LOSS_T after the last set-point, never
  deferred) is the safest action on the ground and a fall in the air.

So rollo sets, for a mission that rolls:

========== =================================================== ==================================
stance     values                                              when
========== =================================================== ==================================
GROUND     COM_OBL_RC_ACT 7, COM_DISARM_LAND −1, PRFLT −1       before arming, and whenever the
                                                               controller rolls again
TAKEOFF    COM_OBL_RC_ACT the user's (Land/Hold)               must be *confirmed* (PARAM_VALUE
                                                               echo) before a flying set-point
                                                               is let through; until then the
                                                               vehicle is held on the ground
AIR        + COM_DISARM_LAND the user's                        once the autopilot reports in air
USER       every value the user had                            when the supervisor lands (any
                                                               reason), and at every exit
========== =================================================== ==================================

COM_DISARM_LAND is restored only once PX4 reports IN_AIR: while it is ≤ 0 ``handleAutoDisarm``
does not update its landed hysteresis, so a "landed" request left over from the previous touchdown
would fire at once if the value came back while still on the ground (a disarm at take-off).

After ``kill -9`` nothing restores them: PX4 keeps (and saves) what was set last. Killed while
rolling, that is COM_OBL_RC_ACT 7 — the vehicle disarms COM_OF_LOSS_T later, which is the point —
and the pre-flight of the next ``rollo fly`` refuses until COM_OBL_RC_ACT is 4 or 5 again.
"""

from __future__ import annotations

import enum
import math
import time
from collections.abc import Callable, Mapping

from rollocli.link.params import Params

__all__ = ["PX4_MANAGED", "ParamGuard", "Stance", "px4_stance_values"]

#: The PX4 parameters rollo manages for a rolling mission.
PX4_MANAGED = ("COM_OBL_RC_ACT", "COM_DISARM_LAND", "COM_DISARM_PRFLT")
_OBL_DISARM = 7
_RESEND_S = 0.3


class Stance(enum.Enum):
    """Which values rollo wants (see the module's table)."""

    GROUND = "ground"
    TAKEOFF = "takeoff"
    AIR = "air"
    USER = "user"


def px4_stance_values(stance: Stance, user: Mapping[str, float]) -> dict[str, float]:
    """The values of ``stance`` (only those it prescribes), given the user's."""
    if stance is Stance.GROUND:
        return {"COM_OBL_RC_ACT": _OBL_DISARM, "COM_DISARM_LAND": -1.0, "COM_DISARM_PRFLT": -1.0}
    if stance is Stance.TAKEOFF:
        return {"COM_OBL_RC_ACT": user["COM_OBL_RC_ACT"]}
    if stance is Stance.AIR:
        return {n: user[n] for n in ("COM_OBL_RC_ACT", "COM_DISARM_LAND")}
    return {n: user[n] for n in PX4_MANAGED}


class ParamGuard:
    """Bring the autopilot's parameters to a stance without blocking, and restore the user's.

    Args:
        params: the link's parameters (each managed one read once already: its type is known).
        user: the user's values, as read before the flight.
        clock: monotonic seconds (tests pass a fake).
    """

    def __init__(
        self,
        params: Params,
        user: Mapping[str, float],
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        missing = [n for n in PX4_MANAGED if n not in user]
        if missing:
            msg = f"ParamGuard needs the user's {', '.join(missing)}"
            raise ValueError(msg)
        self.params = params
        self.user = {n: float(user[n]) for n in PX4_MANAGED}
        self._clock = clock
        self._sent: dict[str, tuple[float, float]] = {}  # name -> (value, when)
        self.stance: Stance | None = None
        self.changed: set[str] = set()

    def _has(self, name: str, value: float) -> bool:
        got = self.params.cached(name)
        return got is not None and math.isclose(float(got), value, abs_tol=1e-6)

    def want(self, stance: Stance) -> bool:
        """Ask for ``stance``'s values (PARAM_SET, resent every 0.3 s until echoed).

        Returns whether the autopilot has confirmed all of them.
        """
        self.stance = stance
        now = self._clock()
        done = True
        for name, value in px4_stance_values(stance, self.user).items():
            if self._has(name, value):
                continue
            done = False
            last = self._sent.get(name)
            due = last is None or last[0] != value or now - last[1] >= _RESEND_S
            if due and self.params.send_set(name, value):
                self._sent[name] = (value, now)
                if value != self.user[name]:
                    self.changed.add(name)
        return done

    def apply(self, stance: Stance, timeout_s: float = 3.0, sleep: float = 0.02) -> bool:
        """:meth:`want` until confirmed or ``timeout_s`` (blocking: before arming, at exit)."""
        end = self._clock() + timeout_s
        while not self.want(stance):
            if self._clock() >= end:
                return False
            time.sleep(sleep)
        return True

    def restore(self, timeout_s: float = 3.0) -> list[str]:
        """Set the user's values back; return the names the autopilot did not confirm."""
        if not self.changed and self.stance in (None, Stance.USER):
            return []
        self.apply(Stance.USER, timeout_s)
        return [n for n, v in self.user.items() if not self._has(n, v)]
