"""What the supervisor tests feed it: level attitude targets and a healthy link's status.

Shared by ``test_link_supervisor.py`` (PX4 offboard) and ``test_link_disarm.py`` (ArduCopter
guided), which differ only in the autopilot and its mode.
"""

from __future__ import annotations

import dataclasses

from rollocli.link.protocol import Autopilot, LandedState
from rollocli.link.status import LinkStatus
from rollocli.vehicle import AttitudeTarget, ControlProfile

FLYING = AttitudeTarget(0.0, (0.0, 0.0, 0.0, 1.0), 0.66, profile=ControlProfile.FLYING)
ROLLING = AttitudeTarget(0.0, (0.0, 0.0, 0.0, 1.0), 0.2, profile=ControlProfile.ROLLING)


def link_status(
    autopilot: Autopilot, custom_mode: int, mode_name: str, /, **kw: object
) -> LinkStatus:
    """A fresh, armed, in-air status in rollo's mode, with ``kw`` replacing any field (the
    mode too: the first three are positional-only)."""
    base = LinkStatus(
        t_s=0.0,
        autopilot=autopilot,
        telemetry_age_s=0.01,
        heartbeat_age_s=0.1,
        armed=True,
        custom_mode=custom_mode,
        mode_name=mode_name,
        in_rollo_mode=True,
        in_land_mode=False,
        landed_state=LandedState.IN_AIR,
    )
    return dataclasses.replace(base, **kw)  # type: ignore[arg-type]
