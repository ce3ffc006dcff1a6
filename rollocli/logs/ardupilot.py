"""ArduPilot DataFlash (.bin, text .log) and MAVLink telemetry (.tlog) through pymavlink.

This is the one module outside ``rollocli/link`` that imports pymavlink: reading logs is not the
vehicle link, and pymavlink's DFReader and tlog readers are the libraries for these formats.

Time bases: DataFlash ``TimeUS`` (µs) or ``TimeMS`` (ms, old firmware; old ``GPS`` keeps boot
time in ``T``) since boot, from the first sample read; tlog: the logger's receive time stamp of
each message, from the first message. Sentinels: DataFlash NaN; MAVLink ``UINT16_MAX`` (65535) and
−1 mean unknown.
Old ``CURR`` logs centivolts and centiamps: the scale is checked against ``CurrTot`` (mAh).
"""

from __future__ import annotations

from collections import Counter, defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pymavlink import DFReader

from rollocli.errors import LogError
from rollocli.logs.counters import charge_check, gap_limit_s
from rollocli.logs.geo import lla_to_local_enu
from rollocli.logs.quiet import captured_output
from rollocli.logs.sanity import charge_scale, clean_current, sentinel_to_nan
from rollocli.logs.series import Battery, Contact, FloatArray, LogData, Signal, Track

__all__ = [
    "DATAFLASH_TYPES",
    "TLOG_TYPES",
    "TlogFrames",
    "read_dataflash",
    "read_tlog",
    "scan_tlog",
]

DATAFLASH_TYPES = [
    "BAT",
    "CURR",
    "XKF1",
    "NKF1",
    "EKF1",
    "POS",
    "GPS",
    "EV",
    "MSG",
    "ARM",  # arming state (newer firmware; older logs have EV ARMED/DISARMED only)
    "CTUN",  # throttle out: the thrust that tells rolling from lifting off
    "RFND",  # downward rangefinder: height above the ground
    "PARM",  # MOT_THST_HOVER / THR_MID: the hover throttle
]
TLOG_TYPES = [
    "HEARTBEAT",
    "SYS_STATUS",
    "BATTERY_STATUS",
    "LOCAL_POSITION_NED",
    "GLOBAL_POSITION_INT",
    "EXTENDED_SYS_STATE",
    "VFR_HUD",  # throttle (%): rolling thrust against lifting off
    "DISTANCE_SENSOR",  # downward range: height above the ground
    "PARAM_VALUE",  # MPC_THR_HOVER / MOT_THST_HOVER: the hover throttle
]
#: MAV_MODE_FLAG_SAFETY_ARMED in HEARTBEAT.base_mode.
_MAV_MODE_FLAG_SAFETY_ARMED = 128
_MAV_SENSOR_ROTATION_PITCH_270 = 25  # DISTANCE_SENSOR.orientation: facing down

#: DataFlash fields read per message type (the time field is found per message).
_DF_FIELDS: dict[str, tuple[str, ...]] = {
    "BAT": ("Instance", "Volt", "Curr", "CurrTot", "EnrgTot"),
    "CURR": ("Volt", "Curr", "CurrTot"),
    "XKF1": ("C", "PN", "PE", "PD"),
    "NKF1": ("PN", "PE", "PD"),
    "EKF1": ("PN", "PE", "PD"),
    "POS": ("Lat", "Lng", "RelOriginAlt", "RelHomeAlt"),
    "GPS": ("Status", "Lat", "Lng", "RelAlt"),
    "EV": ("Id",),
    "ARM": ("ArmState",),
    "CTUN": ("ThO", "ThrOut"),  # 0..1 (newer), 0..1000 (3.3 and older)
    "RFND": ("Dist", "Orient", "Instance"),
}
# ArduPilot LogEvent ids for arming.
_EV_ARMED, _EV_DISARMED = 10, 11
#: Parameters holding the hover throttle, and their scale to 0..1.
_HOVER_PARAMS = {"MOT_THST_HOVER": 1.0, "THR_MID": 1e-3}

# ArduPilot LogEvent ids for the land detector.
_EV_STATE = {
    17: "transition",
    18: "ground",
    28: "air",
}  # LAND_COMPLETE_MAYBE, LAND_COMPLETE, NOT_LANDED
# MAV_TYPE values that are not the vehicle: GCS, onboard controller, gimbal, ADS-B, camera, …
_NOT_VEHICLE = {6, 18, 26, 27, 30, 31, 32, 33, 34, 35, 36, 37, 38, 39, 40, 41, 42, 43, 44, 45}
_MAV_AUTOPILOT_INVALID = 8
_MAV_TYPE_NAMES = {
    1: "fixed wing",
    2: "quadrotor",
    4: "helicopter",
    10: "ground rover",
    12: "submarine",
    13: "hexarotor",
    14: "octorotor",
}
_LANDED_STATE = {1: "ground", 2: "air", 3: "transition", 4: "transition"}


def _time_s(msg: Any, kind: str) -> float | None:
    if kind == "GPS" and hasattr(msg, "T") and not hasattr(msg, "TimeUS"):
        return float(msg.T) / 1e3  # old GPS: TimeMS is GPS time of week, T is boot time
    value = getattr(msg, "TimeUS", None)
    if value is not None:
        return float(value) / 1e6
    value = getattr(msg, "TimeMS", None)
    return None if value is None else float(value) / 1e3


def read_dataflash(path: Path, shown: str, text: bool = False) -> LogData:
    """Read an ArduPilot DataFlash log (binary or text) into the normalised series.

    Raises:
        LogError: pymavlink cannot open the file.
    """
    rows: dict[str, list[tuple[float, ...]]] = defaultdict(list)
    firmware: str | None = None
    stopped: str | None = None
    hover: dict[str, float] = {}
    last_t_s: float | None = None
    with captured_output() as chatter_out:
        try:
            reader: Any = (
                DFReader.DFReader_text(str(path)) if text else DFReader.DFReader_binary(str(path))
            )
        except Exception as exc:  # pymavlink fed untrusted bytes: any failure is a corrupt log
            raise LogError(shown, f"not a readable DataFlash log ({_why(exc)})") from None
        try:
            while True:
                msg = reader.recv_match(type=DATAFLASH_TYPES)
                if msg is None:
                    break
                kind = msg.get_type()
                if kind == "PARM":
                    name = str(getattr(msg, "Name", ""))
                    if name in _HOVER_PARAMS:
                        hover[name] = float(getattr(msg, "Value", np.nan)) * _HOVER_PARAMS[name]
                    continue
                if kind == "MSG":
                    message = str(getattr(msg, "Message", ""))
                    if firmware is None and message.startswith(("Ardu", "APM:")):
                        firmware = message
                    continue
                t_s = _time_s(msg, kind)
                if t_s is None and kind == "EV":
                    t_s = last_t_s  # old EV has no time field: it happened as logged, in order
                if t_s is None or not np.isfinite(t_s):
                    continue
                last_t_s = t_s
                rows[kind].append(
                    (t_s, *(float(getattr(msg, f, np.nan)) for f in _DF_FIELDS[kind]))
                )
        except Exception as exc:  # a damaged format or record: keep what came before it
            stopped = _why(exc)
    chatter = chatter_out.text
    partial = (
        stopped is not None
        or (not text and _ends_mid_message(reader, path))
        or any(
            word in chatter for word in ("bad header", "Skipped", "Failed to parse", "out of data")
        )
    )
    arrays = {k: np.array(v, dtype=float) for k, v in rows.items() if v}
    if not set(arrays) - {"ARM", "CTUN", "RFND"}:
        raise LogError(shown, "no BAT, CURR, position or GPS messages: nothing to analyse")
    t0 = min(float(a[:, 0].min()) for a in arrays.values())
    for a in arrays.values():
        a[:, 0] -= t0
    notes: list[str] = []
    if stopped is not None:
        notes.append(f"reading stopped at a corrupt record ({stopped})")
    if partial:
        notes.append("the log is truncated or corrupt: only the readable messages were used")
    batteries = _df_batteries(arrays, notes)
    track = _df_track(arrays, notes)
    contact = None
    if "EV" in arrays:
        ev = arrays["EV"]
        keep = np.isin(ev[:, 1], list(_EV_STATE))
        if keep.any():
            contact = Contact(
                t_s=ev[keep, 0],
                state=np.array([_EV_STATE[int(i)] for i in ev[keep, 1]], dtype="<U10"),
                source="EV LAND_COMPLETE/LAND_COMPLETE_MAYBE/NOT_LANDED",
            )
    last = max(float(a[:, 0].max()) for a in arrays.values())
    hover_thrust = hover.get("MOT_THST_HOVER", hover.get("THR_MID"))
    return LogData(
        format="dataflash",
        path=shown,
        vehicle=firmware,
        duration_s=last,
        batteries=batteries,
        track=track,
        contact=contact,
        notes=tuple(notes),
        partial=partial,
        armed=_df_armed(arrays),
        thrust=_df_thrust(arrays),
        hover_thrust=hover_thrust if hover_thrust and 0.0 < hover_thrust < 1.0 else None,
        height_agl=_df_height(arrays),
    )


def _why(exc: BaseException) -> str:
    text = str(exc).strip()
    return f"{type(exc).__name__}: {text.splitlines()[0]}" if text else type(exc).__name__


def _df_height(arrays: dict[str, FloatArray]) -> Signal | None:
    """The downward rangefinder's distance, m (RFND.Orient 25 = down; else instance 0).

    The Rollocopter also carries an upward one: its reading is no height above the ground.
    """
    if "RFND" not in arrays:
        return None
    rows = arrays["RFND"]
    orient, instance = rows[:, 2], rows[:, 3]
    if np.isfinite(orient).any():
        rows = rows[orient == 25]
        source = "RFND.Dist (Orient 25, down)"
    else:
        rows = rows[np.nan_to_num(instance) == 0]
        source = "RFND.Dist (instance 0)"
    if not np.isfinite(rows[:, 1]).any():
        return None
    return Signal(rows[:, 0], rows[:, 1], source)


def _df_armed(arrays: dict[str, FloatArray]) -> Signal | None:
    """Armed (1) or disarmed (0) from ARM.ArmState, else from the ARMED/DISARMED events.

    Events are transitions: before the first one the vehicle was in the other state. An ARM
    record with the state armed is the arming itself, so before it the vehicle was disarmed
    (a log opened at boot, ``LOG_DISARMED 1``, has it after 40 s on the ground disarmed); a
    disarmed one may also be the state written when the log opened, so it is held backwards.
    """
    if "ARM" in arrays and np.isfinite(arrays["ARM"][:, 1]).any():
        arm = arrays["ARM"][np.isfinite(arrays["ARM"][:, 1])]
        t_s, state = arm[:, 0], (arm[:, 1] > 0).astype(float)
        if state[0] > 0 and t_s[0] > 0.0:
            t_s, state = np.concatenate([[0.0], t_s]), np.concatenate([[0.0], state])
        return Signal(t_s, state, "ARM.ArmState")
    if "EV" not in arrays:
        return None
    ev = arrays["EV"]
    keep = np.isin(ev[:, 1], [_EV_ARMED, _EV_DISARMED])
    if not keep.any():
        return None
    t_s, state = ev[keep, 0], (ev[keep, 1] == _EV_ARMED).astype(float)
    t_s, state = np.concatenate([[0.0], t_s]), np.concatenate([[1.0 - state[0]], state])
    return Signal(t_s, state, "EV ARMED/DISARMED")


def _df_thrust(arrays: dict[str, FloatArray]) -> Signal | None:
    """Throttle out, 0..1: CTUN.ThO, or CTUN.ThrOut in thousandths on old firmware."""
    if "CTUN" not in arrays:
        return None
    ctun = arrays["CTUN"]
    if np.isfinite(ctun[:, 1]).any():
        return Signal(ctun[:, 0], ctun[:, 1], "CTUN.ThO")
    if np.isfinite(ctun[:, 2]).any():
        return Signal(ctun[:, 0], ctun[:, 2] / 1000.0, "CTUN.ThrOut (thousandths)")
    return None


def _ends_mid_message(reader: Any, path: Path) -> bool:
    """Whether the file stops inside its last message (a truncated download or a power cut).

    Either the last indexed message runs past the end, or bytes follow it that are not a whole
    message: pymavlink's indexer does not index a message whose header is cut. Trailing bytes
    that are all 0x00 or 0xFF are the padding of a block-based log's last page, not a cut.
    """
    offsets = getattr(reader, "offsets", None)
    if not offsets:
        return False
    ends = [
        max(found) + reader.formats[kind].len
        for kind, found in enumerate(offsets)
        if found and kind in reader.formats
    ]
    if not ends:
        return False
    end = max(ends)
    if end > reader.data_len:
        return True
    if end == reader.data_len:
        return False
    with path.open("rb") as handle:
        handle.seek(end)
        tail = handle.read(4096)
    return bool(tail.translate(None, b"\x00\xff"))


def struct_error() -> type[Exception]:
    """Return ``struct.error`` (pymavlink lets it escape on some corrupt records)."""
    import struct  # noqa: PLC0415

    return struct.error


def _df_batteries(arrays: dict[str, FloatArray], notes: list[str]) -> tuple[Battery, ...]:
    out: list[Battery] = []
    if "BAT" in arrays:
        bat = arrays["BAT"]
        instances = bat[:, 1]
        instances = np.where(np.isnan(instances), 0.0, instances)
        for inst in np.unique(instances):
            rows = bat[instances == inst]
            name = f"BAT[{int(inst)}]"
            current, fixes = clean_current(sentinel_to_nan(rows[:, 3], []), name)
            notes.extend(fixes)
            consumed = sentinel_to_nan(rows[:, 4], [])
            energy = sentinel_to_nan(rows[:, 5], [])
            if fixes and "flipped" in fixes[-1]:
                consumed, energy = -consumed, -energy
            has_energy = bool(np.isfinite(energy).any())
            out.append(
                Battery(
                    name=name,
                    t_s=rows[:, 0],
                    voltage_v=sentinel_to_nan(rows[:, 2], [0.0]),
                    current_a=current,
                    consumed_mah=consumed,
                    consumed_wh=energy if has_energy else None,
                    fields=(
                        ("BAT.Volt", "BAT.Curr", "BAT.CurrTot", "BAT.EnrgTot")
                        if has_energy
                        else ("BAT.Volt", "BAT.Curr", "BAT.CurrTot")
                    ),
                )
            )
    elif "CURR" in arrays:
        curr = arrays["CURR"]
        t_s, volt, amps, total = curr[:, 0], curr[:, 1], curr[:, 2], curr[:, 3]
        scale = charge_scale(t_s, amps, total)
        if scale is None:
            # No counter to tell: old firmware logged integers in centi-units.
            scale = 0.01 if np.nanmedian(volt) > 100.0 else 1.0
            why = "no usable CurrTot; judged from the voltage's size"
        else:
            # The same basis as the energy: logged intervals only, the gaps' counter apart.
            check = charge_check(t_s, amps * scale, total, gap_limit_s(t_s))
            why = f"checked against CurrTot: {check.describe()}" if check else "CurrTot"

        if scale != 1.0:
            notes.append(f"CURR: Volt and Curr in centivolts and centiamps ({why})")
        current, fixes = clean_current(sentinel_to_nan(amps * scale, []), "CURR")
        notes.extend(fixes)
        out.append(
            Battery(
                name="CURR",
                t_s=t_s,
                voltage_v=sentinel_to_nan(volt * scale, [0.0]),
                current_a=current,
                consumed_mah=total,
                fields=("CURR.Volt", "CURR.Curr", "CURR.CurrTot"),
            )
        )
    else:
        notes.append("no BAT or CURR messages: no current sensor in this log")
    return tuple(out)


def _df_track(arrays: dict[str, FloatArray], notes: list[str]) -> Track | None:
    for kind in ("XKF1", "NKF1", "EKF1"):
        if kind not in arrays:
            continue
        rows = arrays[kind]
        if kind == "XKF1":
            rows = rows[np.nan_to_num(rows[:, 1]) == 0.0][:, [0, 2, 3, 4]]  # the primary core
        north, east, down = rows[:, 1].copy(), rows[:, 2].copy(), rows[:, 3]
        if np.all(north == 0.0) and np.all(east == 0.0):
            notes.append(f"{kind}: PN and PE are 0 throughout: no horizontal position")
            north[:] = np.nan
            east[:] = np.nan
        return Track(
            t_s=rows[:, 0],
            p_enu_m=np.stack([east, north, -down], axis=1),
            source=f"{kind}.PN/PE/PD (NED → ENU)",
        )
    if "POS" in arrays:
        pos = arrays["POS"]
        up = pos[:, 3] if np.isfinite(pos[:, 3]).any() else pos[:, 4]
        lat = sentinel_to_nan(pos[:, 1], [0.0])
        return Track(
            t_s=pos[:, 0],
            p_enu_m=lla_to_local_enu(lat, pos[:, 2], up),
            source="POS.Lat/Lng/RelOriginAlt",
        )
    if "GPS" in arrays:
        gps = arrays["GPS"]
        fix = gps[:, 1] >= 3  # 3D fix
        lat = np.where(fix, gps[:, 2], np.nan)
        if not fix.all():
            notes.append(f"GPS: {int((~fix).sum())} samples without a 3D fix ignored")
        return Track(
            t_s=gps[:, 0],
            p_enu_m=lla_to_local_enu(lat, gps[:, 3], gps[:, 4]),
            source="GPS.Lat/Lng/RelAlt (3D fix only)",
        )
    notes.append("no position messages (XKF1, POS, GPS): distance unknown")
    return None


def read_tlog(path: Path, shown: str) -> LogData:
    """Read a MAVLink telemetry log, keeping only the vehicle's own messages.

    A tlog may hold several MAVLink sources (ground station, camera, companion computer): the
    vehicle is the source whose HEARTBEAT is an autopilot of a vehicle type, and the one with the
    most messages among those.

    Raises:
        LogError: pymavlink cannot read the file, or it holds no vehicle heartbeat.
    """
    try:
        with path.open("rb") as handle:
            data = handle.read()
    except OSError as exc:
        raise LogError(shown, f"cannot read: {exc.strerror or exc}") from None
    frames = scan_tlog(data)
    if not frames.packets:
        raise LogError(
            shown,
            f"no complete MAVLink packet in {len(data)} bytes: too short or not a tlog",
        )
    messages = _decode_tlog(data, frames)
    bad = sum(1 for m in messages if m[2] == "BAD_DATA")
    messages = [m for m in messages if m[2] != "BAD_DATA"]
    partial = bad > 0 or frames.skipped_bytes > 0 or frames.truncated
    if not messages:
        raise LogError(shown, "no MAVLink messages rollo uses (HEARTBEAT, SYS_STATUS, …)")
    heartbeats: Counter[tuple[int, int]] = Counter()
    kinds: dict[tuple[int, int], tuple[int, int]] = {}
    for sysid, compid, kind, _, msg in messages:
        if kind == "HEARTBEAT":
            heartbeats[(sysid, compid)] += 1
            kinds[(sysid, compid)] = (int(msg.type), int(msg.autopilot))
    counts = Counter((m[0], m[1]) for m in messages)
    candidates = [
        src
        for src, (mav_type, autopilot) in kinds.items()
        if mav_type not in _NOT_VEHICLE and autopilot != _MAV_AUTOPILOT_INVALID
    ]
    if not candidates:
        raise LogError(shown, "no vehicle heartbeat (only ground stations or peripherals)")
    vehicle_src = max(candidates, key=lambda s: counts[s])
    t0 = min(m[3] for m in messages)
    mine = [(kind, t - t0, msg) for s, c, kind, t, msg in messages if (s, c) == vehicle_src]
    notes: list[str] = []
    others = sorted(src for src in counts if src != vehicle_src)
    mav_type, autopilot = kinds[vehicle_src]
    vehicle = (
        f"MAVLink system {vehicle_src[0]} component {vehicle_src[1]} "
        f"({'ArduPilot' if autopilot == 3 else 'PX4' if autopilot == 12 else 'autopilot'} "
        f"{_MAV_TYPE_NAMES.get(mav_type, f'type {mav_type}')})"
    )
    if others:
        listed = ", ".join(
            f"{s}/{c}" + (f" (type {kinds[(s, c)][0]})" if (s, c) in kinds else "")
            for s, c in others
        )
        notes.append(
            f"{len(others) + 1} MAVLink sources; using {vehicle_src[0]}/{vehicle_src[1]}, "
            f"ignoring {listed}"
        )
    if bad:
        notes.append(f"{bad} corrupt MAVLink packets skipped (CRC)")
    if frames.skipped_bytes:
        notes.append(f"{frames.skipped_bytes} bytes between packets that frame no packet skipped")
    if frames.truncated:
        notes.append(
            f"the log ends inside a packet ({frames.tail_bytes} bytes left): it is truncated"
        )
    batteries = _tlog_batteries(mine, notes)
    track = _tlog_track(mine, notes)
    states = [
        (t, _LANDED_STATE.get(int(m.landed_state))) for k, t, m in mine if k == "EXTENDED_SYS_STATE"
    ]
    states = [(t, s) for t, s in states if s is not None]
    contact = None
    if states:
        contact = Contact(
            t_s=np.array([t for t, _ in states]),
            state=np.array([s for _, s in states], dtype="<U10"),
            source="EXTENDED_SYS_STATE.landed_state",
        )
    last = max(m[3] for m in messages) - t0
    return LogData(
        format="tlog",
        path=shown,
        vehicle=vehicle,
        duration_s=last,
        batteries=batteries,
        track=track,
        contact=contact,
        notes=tuple(notes),
        partial=partial,
        **_tlog_mode_inputs(mine),
    )


def _tlog_mode_inputs(mine: list[tuple[str, float, Any]]) -> dict[str, Any]:
    """Arming (HEARTBEAT), throttle (VFR_HUD), downward range and hover throttle (PARAM_VALUE)."""
    out: dict[str, Any] = {}
    beats = [
        (t, float(int(m.base_mode) & _MAV_MODE_FLAG_SAFETY_ARMED > 0))
        for k, t, m in mine
        if k == "HEARTBEAT"
    ]
    if beats:
        arr = np.array(beats, dtype=float)
        out["armed"] = Signal(arr[:, 0], arr[:, 1], "HEARTBEAT.base_mode (SAFETY_ARMED)")
    hud = [(t, float(m.throttle) / 100.0) for k, t, m in mine if k == "VFR_HUD"]
    if hud:
        arr = np.array(hud, dtype=float)
        out["thrust"] = Signal(arr[:, 0], arr[:, 1], "VFR_HUD.throttle (%)")
    down = [
        (t, float(m.current_distance) / 100.0 if m.current_distance > 0 else np.nan)
        for k, t, m in mine
        if k == "DISTANCE_SENSOR" and int(m.orientation) == _MAV_SENSOR_ROTATION_PITCH_270
    ]
    if down:
        arr = np.array(down, dtype=float)
        out["height_agl"] = Signal(arr[:, 0], arr[:, 1], "DISTANCE_SENSOR.current_distance (down)")
    for k, _, m in mine:
        if k != "PARAM_VALUE":
            continue
        name = m.param_id.rstrip("\x00") if isinstance(m.param_id, str) else ""
        if name in ("MPC_THR_HOVER", "MOT_THST_HOVER") and 0.0 < float(m.param_value) < 1.0:
            out["hover_thrust"] = float(m.param_value)
    return out


@dataclass(frozen=True)
class TlogFrames:
    """The framing of a tlog: where each packet is, and what did not frame.

    Attributes:
        packets: ``(offset of the timestamp, µs timestamp, message id, packet length)`` per
            packet, in file order (the packet starts 8 bytes after the offset).
        skipped_bytes: bytes skipped to find the next packet (corruption between packets).
        truncated: the file ends inside a record (a cut download, a power loss).
        tail_bytes: bytes of that last, incomplete record.
    """

    packets: list[tuple[int, int, int, int]]
    skipped_bytes: int
    truncated: bool
    tail_bytes: int


#: Largest step between two records' time stamps taken as the same log (a day): a corrupt
#: timestamp makes the record implausible and the scan resynchronises.
_TLOG_MAX_STEP_US = 86_400_000_000


def scan_tlog(data: bytes) -> TlogFrames:
    """Walk a tlog's records (8-byte big-endian µs time stamp, then one MAVLink 1 or 2 packet).

    A record is plausible when its start byte is a MAVLink marker and its time stamp is within a
    day of the previous one; anything else is skipped byte by byte to the next plausible record
    (what pymavlink's robust parser does, but counted). The content decides, never the name.
    """
    packets: list[tuple[int, int, int, int]] = []
    n = len(data)
    ofs = 0
    skipped = 0
    previous: int | None = None
    while ofs + 9 <= n:
        stx = data[ofs + 8]
        if stx == 0xFE:
            head = 6
        elif stx == 0xFD:
            head = 10
        else:
            ofs += 1
            skipped += 1
            continue
        stamp = int.from_bytes(data[ofs : ofs + 8], "big")
        plausible = 0 < stamp < 2**62 and (
            previous is None or abs(stamp - previous) <= _TLOG_MAX_STEP_US
        )
        if not plausible:
            ofs += 1
            skipped += 1
            continue
        if ofs + 8 + head > n:
            break  # the header itself is cut
        length = data[ofs + 9]
        if stx == 0xFE:
            msgid = data[ofs + 13]
            size = head + length + 2
        else:
            msgid = int.from_bytes(data[ofs + 15 : ofs + 18], "little")
            size = head + length + 2 + (13 if data[ofs + 10] & 0x01 else 0)
        if ofs + 8 + size > n:
            break
        packets.append((ofs, stamp, msgid, size))
        previous = stamp
        ofs += 8 + size
    tail = n - ofs
    return TlogFrames(packets, skipped, truncated=tail > 0 and packets != [], tail_bytes=tail)


def _decode_tlog(data: bytes, frames: TlogFrames) -> list[tuple[int, int, str, float, Any]]:
    """Decode (CRC-checked) only the packets of :data:`TLOG_TYPES`; a CRC failure is BAD_DATA."""
    from pymavlink.dialects.v20 import ardupilotmega as dialect  # noqa: PLC0415

    wanted = {getattr(dialect, f"MAVLINK_MSG_ID_{name}"): name for name in TLOG_TYPES}
    present = {msgid for _, _, msgid, _ in frames.packets}
    # Decode only what is used: BATTERY_STATUS supersedes SYS_STATUS, local position supersedes
    # the global one (decoding dominates the time).
    if dialect.MAVLINK_MSG_ID_BATTERY_STATUS in present:
        wanted.pop(dialect.MAVLINK_MSG_ID_SYS_STATUS)
    if dialect.MAVLINK_MSG_ID_LOCAL_POSITION_NED in present:
        wanted.pop(dialect.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
    parser = dialect.MAVLink(None)
    out: list[tuple[int, int, str, float, Any]] = []
    for ofs, stamp, msgid, size in frames.packets:
        if msgid not in wanted:
            continue
        packet = bytearray(data[ofs + 8 : ofs + 8 + size])
        t_s = stamp * 1.0e-6  # as pymavlink's tlog reader computes it
        try:
            msg = parser.decode(packet)
        except (dialect.MAVError, struct_error(), ValueError, IndexError, TypeError):
            out.append((0, 0, "BAD_DATA", t_s, None))
            continue
        out.append((msg.get_srcSystem(), msg.get_srcComponent(), msg.get_type(), t_s, msg))
    return out


def _tlog_batteries(mine: list[tuple[str, float, Any]], notes: list[str]) -> tuple[Battery, ...]:
    packs: dict[int, list[tuple[float, float, float, float, float]]] = defaultdict(list)
    for kind, t, msg in mine:
        if kind != "BATTERY_STATUS":
            continue
        cells = [
            v
            for v in list(msg.voltages) + list(getattr(msg, "voltages_ext", []) or [])
            if v not in (65535, 0)
        ]
        # ArduPilot puts 65534 in cells it cannot tell apart when the total exceeds 65.5 V.
        volt = sum(cells) / 1e3 if cells else np.nan
        current = np.nan if msg.current_battery == -1 else msg.current_battery / 100.0
        consumed = np.nan if msg.current_consumed == -1 else float(msg.current_consumed)
        # energy_consumed is in hectojoules (−1 unknown): 36 hJ = 1 Wh.
        energy = np.nan if msg.energy_consumed == -1 else float(msg.energy_consumed) / 36.0
        packs[int(msg.id)].append((t, volt, current, consumed, energy))
    out: list[Battery] = []
    for pack_id, rows in sorted(packs.items()):
        arr = np.array(rows, dtype=float)
        if not np.isfinite(arr[:, 1]).any():
            continue
        name = f"BATTERY_STATUS[{pack_id}]"
        unknown = int((~np.isfinite(arr[:, 1])).sum() + (~np.isfinite(arr[:, 2])).sum())
        if unknown:
            notes.append(f"{name}: {unknown} unknown values (65535 / −1) dropped")
        current, fixes = clean_current(arr[:, 2], name)
        notes.extend(fixes)
        if fixes and "flipped" in fixes[-1]:
            arr[:, 3:] = -arr[:, 3:]  # the counters count the same way as the current
        out.append(
            Battery(
                name=name,
                t_s=arr[:, 0],
                voltage_v=arr[:, 1],
                current_a=current,
                consumed_mah=arr[:, 3],
                consumed_wh=arr[:, 4] if np.isfinite(arr[:, 4]).any() else None,
                fields=(
                    "BATTERY_STATUS.voltages",
                    "BATTERY_STATUS.current_battery",
                    "BATTERY_STATUS.current_consumed",
                    "BATTERY_STATUS.energy_consumed",
                ),
            )
        )
    if out:
        return tuple(out)
    rows2 = [
        (
            t,
            np.nan if m.voltage_battery in (65535, 0) else m.voltage_battery / 1e3,
            np.nan if m.current_battery == -1 else m.current_battery / 100.0,
        )
        for k, t, m in mine
        if k == "SYS_STATUS"
    ]
    if not rows2:
        notes.append("no SYS_STATUS or BATTERY_STATUS: no current sensor in this log")
        return ()
    arr = np.array(rows2, dtype=float)
    unknown = int((~np.isfinite(arr[:, 1:])).sum())
    if unknown:
        notes.append(f"SYS_STATUS: {unknown} unknown values (65535 / −1) dropped")
    current, fixes = clean_current(arr[:, 2], "SYS_STATUS")
    notes.extend(fixes)
    return (
        Battery(
            name="SYS_STATUS",
            t_s=arr[:, 0],
            voltage_v=arr[:, 1],
            current_a=current,
            fields=("SYS_STATUS.voltage_battery", "SYS_STATUS.current_battery"),
        ),
    )


def _tlog_track(mine: list[tuple[str, float, Any]], notes: list[str]) -> Track | None:
    local = [(t, m.y, m.x, -m.z) for k, t, m in mine if k == "LOCAL_POSITION_NED"]
    if local:
        arr = np.array(local, dtype=float)
        return Track(
            t_s=arr[:, 0],
            p_enu_m=arr[:, 1:],
            source="LOCAL_POSITION_NED.x/y/z (NED → ENU)",
        )
    fixes = [
        (t, m.lat / 1e7 if m.lat or m.lon else np.nan, m.lon / 1e7, m.relative_alt / 1e3)
        for k, t, m in mine
        if k == "GLOBAL_POSITION_INT"
    ]
    if fixes:
        arr = np.array(fixes, dtype=float)
        return Track(
            t_s=arr[:, 0],
            p_enu_m=lla_to_local_enu(arr[:, 1], arr[:, 2], arr[:, 3]),
            source="GLOBAL_POSITION_INT.lat/lon/relative_alt",
        )
    notes.append("no LOCAL_POSITION_NED or GLOBAL_POSITION_INT: distance unknown")
    return None
