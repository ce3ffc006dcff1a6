"""MCAP files rollo did not write: JSON or protobuf channels (Foxglove schemas, ROS-like JSON).

ROS 2 MCAP bags (CDR messages) go to :mod:`rollocli.logs.rosbag`. Here a battery channel is
one whose schema ends in ``BatteryState`` (ROS sign: negative while discharging) or whose topic
mentions ``battery`` (fields ``voltage``/``voltage_v``, ``current``/``current_a``); a pose channel
is ``foxglove.PoseInFrame``, ``PoseStamped``, ``Odometry`` or ``foxglove.LocationFix``. Time base:
MCAP log time, from the first message.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from mcap.decoder import DecoderFactory
from mcap.reader import make_reader
from mcap.records import Schema

from rollocli.errors import LogError
from rollocli.logs.geo import lla_to_local_enu
from rollocli.logs.sanity import clean_current, sentinel_to_nan
from rollocli.logs.series import Battery, LogData, Track

__all__ = ["read_foreign_mcap"]

_POSE_PATHS = {
    "foxglove.PoseInFrame": "pose.position",
    "PoseStamped": "pose.position",
    "Odometry": "pose.pose.position",
}


class _JsonDecoder(DecoderFactory):
    def decoder_for(
        self, message_encoding: str, schema: Schema | None
    ) -> Callable[[bytes], Any] | None:
        if message_encoding == "json":
            return json.loads
        return None


def _factories() -> list[DecoderFactory]:
    factories: list[DecoderFactory] = [_JsonDecoder()]
    try:
        from mcap_protobuf.decoder import DecoderFactory as Protobuf  # noqa: PLC0415
    except ImportError:  # protobuf support is optional: JSON channels still read
        return factories
    factories.append(Protobuf())
    return factories


def _get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = obj.get(part) if isinstance(obj, dict) else getattr(obj, part, None)
        if obj is None:
            return None
    return obj


def _num(value: Any) -> float:
    return float(value) if isinstance(value, int | float) else np.nan


def read_foreign_mcap(
    path: Path, shown: str, battery_topic: str | None = None, pose_topic: str | None = None
) -> LogData:
    """Read a JSON/protobuf MCAP into the normalised series.

    Raises:
        LogError: no battery or pose channel, or a chosen topic is missing.
    """
    with path.open("rb") as handle:
        reader = make_reader(handle, decoder_factories=_factories())
        summary = reader.get_summary()
        if summary is None:
            raise LogError(shown, "MCAP without a summary section (truncated?)")
        schemas = {sid: s.name for sid, s in summary.schemas.items()}
        channels = {c.topic: schemas.get(c.schema_id, "") for c in summary.channels.values()}
        topics = ", ".join(sorted(channels)) or "none"
        battery = battery_topic or next(
            (t for t, s in channels.items() if s.endswith("BatteryState")),
            next((t for t in channels if "battery" in t.lower()), None),
        )
        pose = pose_topic or next(
            (
                t
                for t, s in channels.items()
                if s == "foxglove.LocationFix" or any(s.endswith(k) for k in _POSE_PATHS)
            ),
            None,
        )
        for chosen in (battery_topic, pose_topic):
            if chosen is not None and chosen not in channels:
                raise LogError(shown, f"no topic {chosen} in this MCAP (topics: {topics})")
        if battery is None and pose is None:
            raise LogError(shown, f"no battery or pose channel (topics: {topics})")
        rows: dict[str, list[tuple[float, ...]]] = {"battery": [], "pose": []}
        start = summary.statistics.message_start_time if summary.statistics else 0
        wanted = [t for t in (battery, pose) if t is not None]
        for _, channel, message, decoded in reader.iter_decoded_messages(topics=wanted):
            t_s = (message.log_time - start) / 1e9
            if channel.topic == battery:
                volt = _get(decoded, "voltage")
                volt = _get(decoded, "voltage_v") if volt is None else volt
                amps = _get(decoded, "current")
                amps = _get(decoded, "current_a") if amps is None else amps
                rows["battery"].append((t_s, _num(volt), _num(amps)))
            else:
                schema = channels[channel.topic]
                if schema == "foxglove.LocationFix":
                    rows["pose"].append(
                        (
                            t_s,
                            _num(_get(decoded, "latitude")),
                            _num(_get(decoded, "longitude")),
                            _num(_get(decoded, "altitude")),
                        )
                    )
                    continue
                where = next((v for k, v in _POSE_PATHS.items() if schema.endswith(k)), "position")
                p = _get(decoded, where)
                rows["pose"].append(
                    (t_s, _num(_get(p, "x")), _num(_get(p, "y")), _num(_get(p, "z")))
                )
        end = summary.statistics.message_end_time if summary.statistics else start
    notes: list[str] = []
    batteries: tuple[Battery, ...] = ()
    if battery is not None and rows["battery"]:
        arr = np.array(rows["battery"], dtype=float)
        current = sentinel_to_nan(arr[:, 2], [])
        if channels[battery].endswith("BatteryState"):
            current = -current
            notes.append(f"{battery}: current negated (ROS: negative while discharging)")
        current, fixes = clean_current(current, battery)
        notes.extend(fixes)
        batteries = (
            Battery(
                name=battery,
                t_s=arr[:, 0],
                voltage_v=sentinel_to_nan(arr[:, 1], []),
                current_a=current,
                fields=(f"{battery}.voltage", f"{battery}.current"),
            ),
        )
    else:
        notes.append("no battery channel: no current sensor in this log")
    track = None
    if pose is not None and rows["pose"]:
        arr = np.array(rows["pose"], dtype=float)
        if channels[pose] == "foxglove.LocationFix":
            up = arr[:, 3] - np.nanmin(arr[:, 3]) if np.isfinite(arr[:, 3]).any() else arr[:, 3]
            p = lla_to_local_enu(arr[:, 1], arr[:, 2], up)
        else:
            p = arr[:, 1:]
        track = Track(t_s=arr[:, 0], p_enu_m=p, source=f"{pose} ({channels[pose]})")
    return LogData(
        format="mcap",
        path=shown,
        vehicle=None,
        duration_s=max(0.0, (end - start) / 1e9),
        batteries=batteries,
        track=track,
        notes=tuple(notes),
    )
