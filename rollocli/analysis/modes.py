"""The mobility mode of each moment: logged where the log has it, inferred otherwise.

Inferring it from an autopilot's log of a Rollocopter is not the autopilot's own idea of being
landed. ArduCopter keeps any vehicle with thrust above zero "in the air", so a rolling vehicle is
flying to it; PX4's land detector reads the low rolling thrust as ground contact, but also
counts the disarmed wait before arming as landed. So:

- disarmed is :attr:`Mode.IDLE` (neither rolling nor flying), where the log records arming;
- on the ground is measured, by height above the surface (a downward range sensor, else the
  height above the start), not taken from the land detector, which is used only where no
  height is known;
- on the ground with thrust at or above :data:`LIFT_SHARE` of the hover thrust is lifting off or
  setting down (:attr:`Mode.TRANSITION`); below it the wheels carry the weight (rolling);
- thrust below :data:`SUPPORT_SHARE` of the hover thrust cannot hold the vehicle up, so it is on
  the ground whatever the height says (a GPS/baro EKF height drifts by metres on the ground);
- armed at rest is :attr:`Mode.IDLE` too, not rolling (see :func:`_armed_idle`).

**Armed at rest.** Between arming and the first set-point, and between the mission's end and the
disarm, a vehicle stands armed on its wheels at idle thrust (ArduCopter logs about 4 s of it per
flight). ``rollo sim`` has no such wait, and a Rollocopter rolls only on its rotors' thrust, so
counting it as rolling puts seconds of standing into the rolling time and energy. The rule is the
same for every log: on the ground (a rolling label) with thrust below :data:`IDLE_SHARE` of the
hover thrust and the vehicle not moving (horizontal speed below :data:`STILL_M_S` over
:data:`STILL_WINDOW_S`, where a position is known) is idle. rollo's own recording logs no thrust,
but logs its mode on every controller cycle, so there the stretch before its first mode record and
after its last (rollo commanding nothing) is idle where the vehicle was rolling and stands still.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from rollocli.logs.series import FloatArray, LogData, Mode, Modes, Signal

__all__ = [
    "GROUND_HEIGHT_M",
    "IDLE_SHARE",
    "LIFT_SHARE",
    "STILL_M_S",
    "STILL_WINDOW_S",
    "SUPPORT_SHARE",
    "mode_series",
]

#: Height above the ground below which the vehicle is taken to be on the ground.
GROUND_HEIGHT_M = 0.3
#: Thrust, as a share of the hover thrust, from which a vehicle on the ground is lifting off or
#: setting down. Rolling thrust is about 0.3 of hover (12.6 N of 41.5 N weight, the paper's).
LIFT_SHARE = 0.7
#: Thrust, as a share of the hover thrust, below which the vehicle's weight is on its wheels.
#: Steady flight, climbing or descending, needs about 1; rolling uses about 0.3.
SUPPORT_SHARE = 0.4
#: Thrust, as a share of the hover thrust, below which an armed vehicle on the ground is at idle:
#: the motors spin (or not) but push nothing. rollo never rolls below about 0.1 of hover (its
#: adaptive thrust's 4 N floor of 41.5 N); ArduCopter's CTUN.ThO and PX4's thrust set-point read
#: 0 at idle.
IDLE_SHARE = 0.05
#: The idle thrust as a fraction of the maximum, where the log has no hover thrust (about 0.4).
IDLE_THRUST = 0.02
#: Horizontal speed below which the vehicle stands: above an EKF's drift at rest (log171 drifts
#: up to 0.1 m/s), below any rolling speed rollo commands (0.3 m/s).
STILL_M_S = 0.15
#: The window over which that speed is taken (displacement / window, centred).
STILL_WINDOW_S = 1.0

_FROM_CONTACT = {
    "ground": Mode.ROLLING.value,
    "air": Mode.FLYING.value,
    "transition": Mode.TRANSITION.value,
}


def _step(signal: Signal, t_s: FloatArray) -> FloatArray:
    """The value holding at each time (the first value before the first sample)."""
    index = np.searchsorted(signal.t_s, t_s, side="right") - 1
    return signal.value[np.clip(index, 0, len(signal.value) - 1)]


def _interp(t_s: FloatArray, values: FloatArray, at_s: FloatArray) -> FloatArray:
    """Linear interpolation over the finite samples, NaN outside their span."""
    ok = np.isfinite(values) & np.isfinite(t_s)
    out = np.full(len(at_s), np.nan)
    if ok.sum() < 1:
        return out
    inside = (at_s >= t_s[ok][0]) & (at_s <= t_s[ok][-1])
    out[inside] = np.interp(at_s[inside], t_s[ok], values[ok])
    return out


def _height(data: LogData, grid: FloatArray) -> tuple[FloatArray, str]:
    """Height above the ground at each grid time (NaN unknown), and where it came from.

    The ground level is the sensor's median reading while disarmed (the vehicle stands on the
    ground then), else its first reading: a range sensor reads its mounting height on the
    ground, and a local position starts wherever the EKF did.
    """
    candidates = [(data.height_agl, "downward range")]
    if data.track is not None:
        track = data.track
        candidates.append((Signal(track.t_s, track.p_enu_m[:, 2], track.source), "height"))
    for signal, what in candidates:
        if signal is None or np.isfinite(signal.value).sum() < 2:
            continue
        ok = np.isfinite(signal.value)
        rest = ok & (_step(data.armed, signal.t_s) == 0.0) if data.armed is not None else ok
        level = float(np.median(signal.value[rest])) if rest.any() else float(signal.value[ok][0])
        where = "while disarmed" if data.armed is not None and rest.any() else "at the start"
        return (
            _interp(signal.t_s, signal.value - level, grid),
            f"{what} above its level {where} ({signal.source})",
        )
    return np.full(len(grid), np.nan), ""


def _moving(data: LogData, grid: FloatArray) -> FloatArray:
    """1 where the vehicle moves, 0 where it stands, NaN where no horizontal position is known.

    The speed is the horizontal displacement over :data:`STILL_WINDOW_S` centred on each time
    (shortened at the track's ends), so that one noisy sample does not make it move.
    """
    out = np.full(len(grid), np.nan)
    track = data.track
    if track is None or len(track.t_s) < 2:
        return out
    half = 0.5 * STILL_WINDOW_S
    t0, t1 = float(track.t_s[0]), float(track.t_s[-1])
    a = np.clip(grid - half, t0, t1)
    b = np.clip(grid + half, t0, t1)
    shift = np.zeros(len(grid))
    for axis in (0, 1):
        values = track.p_enu_m[:, axis]
        shift = shift + (_interp(track.t_s, values, b) - _interp(track.t_s, values, a)) ** 2
    span = b - a
    speed = np.where(span > 0.0, np.sqrt(shift) / np.where(span > 0.0, span, 1.0), np.nan)
    known = np.isfinite(speed)
    out[known] = (speed[known] >= STILL_M_S).astype(float)
    return out


def _idle_thrust(data: LogData, grid: FloatArray) -> NDArray[np.bool_] | None:
    """Where the thrust is known and at idle (False where unknown), or None without thrust."""
    if data.thrust is None or not np.isfinite(data.thrust.value).any():
        return None
    thrust = _interp(data.thrust.t_s, data.thrust.value, grid)
    hover = data.hover_thrust
    limit = IDLE_SHARE * hover if hover and hover > 0.0 else IDLE_THRUST
    with np.errstate(invalid="ignore"):
        return np.isfinite(thrust) & (thrust < limit)


def _armed_idle(data: LogData, grid: FloatArray, mode: NDArray[np.str_]) -> NDArray[np.bool_]:
    """Where a rolling label is the vehicle standing armed at idle (module docstring).

    With thrust in the log: rolling, thrust at idle, and not moving (or no position known).
    Without (rollo's own recording): rolling before the first and after the last mode record,
    not moving (a position must be known: nothing else tells standing from coasting).
    """
    rolling: NDArray[np.bool_] = mode == Mode.ROLLING.value
    moving = _moving(data, grid)
    idle = _idle_thrust(data, grid)
    if idle is not None:
        return np.asarray(rolling & idle & (moving != 1.0), dtype=bool)
    if data.modes is None or not len(data.modes.t_s):
        return np.zeros(len(grid), dtype=bool)
    outside = (grid < data.modes.t_s[0]) | (grid > data.modes.t_s[-1])
    return np.asarray(rolling & outside & (moving == 0.0), dtype=bool)


def _with_idle(data: LogData, modes: Modes) -> Modes:
    """The logged modes with armed-at-rest stretches as idle (module docstring)."""
    series = [modes.t_s]
    if data.track is not None:
        series.append(data.track.t_s)
    if data.thrust is not None:
        series.append(data.thrust.t_s)
    series.extend(b.t_s for b in data.batteries)
    grid = np.unique(np.concatenate(series))
    mode = modes.at(grid).astype("<U10")
    idle = _armed_idle(data, grid, mode)
    if not idle.any():
        return modes
    mode[idle] = Mode.IDLE.value
    change = np.ones(len(grid), dtype=bool)
    change[1:] = mode[1:] != mode[:-1]
    how = "thrust at idle" if data.thrust is not None else "no mode record"
    return Modes(
        t_s=grid[change],
        mode=mode[change],
        source=f"{modes.source}; rolling, {how} and standing = idle",
        inferred=modes.inferred,
    )


def mode_series(data: LogData) -> Modes | None:
    """Return the mode as a step function, or None when nothing tells it.

    Order of trust: the mode the log records (rollo's ``/rollo/mode``); otherwise inferred as
    the module docstring says, from arming, height above the ground, thrust and — where no
    height is known — the autopilot's ground contact. Both with armed-at-rest as idle.
    """
    if data.modes is not None:
        return _with_idle(data, data.modes)
    series = [
        s.t_s for s in (data.armed, data.thrust, data.height_agl) if s is not None and len(s.t_s)
    ]
    if data.track is not None:
        series.append(data.track.t_s)
    if data.contact is not None:
        series.append(data.contact.t_s)
    if not series:
        return None
    grid = np.unique(np.concatenate(series))
    disarmed = (
        _step(data.armed, grid) == 0.0 if data.armed is not None else np.zeros(len(grid), bool)
    )
    height, height_source = _height(data, grid)
    known = np.isfinite(height)
    mode = np.full(len(grid), "", dtype="<U10")
    mode[known] = np.where(height[known] < GROUND_HEIGHT_M, Mode.ROLLING.value, Mode.FLYING.value)
    used: list[str] = []
    if known.any():
        used.append(f"{height_source} < {GROUND_HEIGHT_M} m = on the ground")
    if data.contact is not None and len(data.contact.t_s) and not known.all():
        index = np.searchsorted(data.contact.t_s, grid, side="right") - 1
        state = data.contact.state[np.clip(index, 0, len(data.contact.state) - 1)]
        fill = ~known
        mode[fill] = [_FROM_CONTACT[str(s)] for s in state[fill]]
        used.append(f"ground contact ({data.contact.source}) where no height is known")
    if data.thrust is not None and data.hover_thrust and data.hover_thrust > 0.0:
        share = _interp(data.thrust.t_s, data.thrust.value, grid) / data.hover_thrust
        lifting = (mode == Mode.ROLLING.value) & (share >= LIFT_SHARE)
        mode[lifting] = Mode.TRANSITION.value
        mode[share < SUPPORT_SHARE] = Mode.ROLLING.value
        used.append(
            f"on the ground at ≥ {LIFT_SHARE:g} × hover thrust = transition, below "
            f"{SUPPORT_SHARE:g} × hover = on the ground ({data.thrust.source})"
        )
    if data.armed is not None:
        mode[disarmed] = Mode.IDLE.value
        used.append(f"disarmed = idle ({data.armed.source})")
    armed_idle = _armed_idle(data, grid, mode)
    if armed_idle.any():
        mode[armed_idle] = Mode.IDLE.value
        used.append("on the ground at idle thrust and standing = idle")
    keep = mode != ""
    if not keep.any():
        return None
    return Modes(
        t_s=grid[keep],
        mode=mode[keep],
        source="inferred from " + "; ".join(used),
        inferred=True,
    )
