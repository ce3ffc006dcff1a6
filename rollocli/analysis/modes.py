"""The mobility mode of each moment: logged where the log has it, inferred otherwise."""

from __future__ import annotations

import numpy as np

from rollocli.logs.series import LogData, Mode, Modes

__all__ = ["GROUND_HEIGHT_M", "mode_series"]

#: Height above the starting point below which the vehicle is taken to be on the ground.
GROUND_HEIGHT_M = 0.3

_FROM_CONTACT = {
    "ground": Mode.ROLLING.value,
    "air": Mode.FLYING.value,
    "transition": Mode.TRANSITION.value,
}


def mode_series(data: LogData) -> Modes | None:
    """Return the mode as a step function, or None when nothing tells it.

    Order of trust: the mode the log records (rollo's ``/rollo/mode``); the autopilot's ground
    contact (PX4 land detector, MAVLink landed state, ArduPilot land events); height above the
    start of the track (below :data:`GROUND_HEIGHT_M` = on the ground, the start taken as ground).
    On the ground counts as rolling.
    """
    if data.modes is not None:
        return data.modes
    if data.contact is not None and len(data.contact.t_s):
        return Modes(
            t_s=data.contact.t_s,
            mode=np.array([_FROM_CONTACT[s] for s in data.contact.state], dtype="<U10"),
            source=f"inferred from ground contact ({data.contact.source})",
            inferred=True,
        )
    track = data.track
    if track is not None:
        up = track.p_enu_m[:, 2]
        ok = np.isfinite(up)
        if ok.sum() >= 2:
            height = up[ok] - up[ok][0]
            mode = np.where(height < GROUND_HEIGHT_M, Mode.ROLLING.value, Mode.FLYING.value)
            return Modes(
                t_s=track.t_s[ok],
                mode=mode.astype("<U10"),
                source=(
                    f"inferred from height above the start (< {GROUND_HEIGHT_M} m = on the "
                    f"ground; {track.source})"
                ),
                inferred=True,
            )
    return None
