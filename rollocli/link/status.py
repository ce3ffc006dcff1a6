"""The autopilot's state as the supervisor sees it (no pymavlink needed)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from rollocli.mavlink.vocabulary import Autopilot, LandedState

__all__ = ["LinkStatus"]


@dataclass(frozen=True)
class LinkStatus:
    """What the supervisor needs to know about the autopilot each cycle.

    Ages are on rollo's clock in seconds; ``inf`` before the first message.

    Attributes:
        t_s: the vehicle's time.
        autopilot: PX4 or ArduPilot.
        telemetry_age_s: since the last message from the autopilot.
        heartbeat_age_s: since its last HEARTBEAT.
        armed: HEARTBEAT base_mode has MAV_MODE_FLAG_SAFETY_ARMED.
        custom_mode: HEARTBEAT custom_mode.
        mode_name: e.g. ``OFFBOARD``, ``GUIDED``, ``AUTO.LAND``.
        in_rollo_mode: in PX4 OFFBOARD / ArduPilot GUIDED.
        in_land_mode: in PX4 AUTO.LAND / ArduPilot LAND.
        landed_state: EXTENDED_SYS_STATE landed_state (UNDEFINED if not streamed).
        disarmed_heartbeats: how many of the autopilot's HEARTBEATs in a row, up to the latest,
            had no armed flag (0 when the latest was armed): one is not proof of a disarm (a
            stale or reordered packet), two in a row are (the supervisor's rule).
        last_text: the autopilot's latest STATUSTEXT ("" before the first), e.g. ArduCopter's
            ``Crash: Disarming: AngErr=52>30``, and ``last_text_age_s`` since it arrived.
    """

    t_s: float
    autopilot: Autopilot
    telemetry_age_s: float
    heartbeat_age_s: float
    armed: bool
    custom_mode: int
    mode_name: str
    in_rollo_mode: bool
    in_land_mode: bool
    landed_state: LandedState
    disarmed_heartbeats: int = 0
    last_text: str = ""
    last_text_age_s: float = math.inf
