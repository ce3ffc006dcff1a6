"""Read a rollo recording back: metadata, attachments and every channel as numpy arrays.

The reader streams the file from the start and never seeks, so a recording without summary or
footer (the run was killed) still yields every complete chunk; such a run is ``partial``.
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Attachment, Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from numpy.typing import NDArray

from rollocli.errors import RecordingError
from rollocli.recording.writer import MCAP_PROFILE

__all__ = ["RunLog", "read_run"]

# What a damaged or truncated file makes the mcap stream reader raise.
_DAMAGE = (McapError, struct.error, zlib.error, ValueError, EOFError, MemoryError)


@dataclass
class _Raw:
    schema_name: str
    encoding: str
    log_time_ns: list[int] = field(default_factory=list)
    data: list[bytes] = field(default_factory=list)


@dataclass
class RunLog:
    """One recording, read into memory.

    Attributes:
        path: the file.
        library, profile: the MCAP header's fields (``rollo 0.1.0``, ``rollo``).
        metadata: the ``rollo`` metadata record (version, seed, command, profile, mission).
        metadata_records: every metadata record by name.
        attachments: attachment name → text (``profile.yaml``, ``mission.yaml``).
        partial: True when the file has no footer (killed run) or damaged chunks were skipped.
        topics: topics with at least one message, in order of first appearance.
        schema_names: topic → schema name (``rollo.State.v1``, ``foxglove.PointCloud``).
    """

    path: Path
    library: str
    profile: str
    metadata: dict[str, str]
    metadata_records: dict[str, dict[str, str]]
    attachments: dict[str, str]
    partial: bool
    topics: list[str]
    schema_names: dict[str, str]
    _raw: dict[str, _Raw] = field(repr=False)
    _decoded: dict[str, list[dict[str, Any]]] = field(default_factory=dict, repr=False)
    _columns: dict[str, dict[str, NDArray[Any]]] = field(default_factory=dict, repr=False)

    def log_times_ns(self, topic: str) -> NDArray[np.int64]:
        """Log times of the topic's messages, ns, in file order."""
        return np.asarray(self._get(topic).log_time_ns, dtype=np.int64)

    def messages(self, topic: str) -> list[dict[str, Any]]:
        """Decoded JSON payloads of the topic, in file order.

        Raises:
            RecordingError: the topic is not in the recording, or its messages are not JSON.
        """
        cached = self._decoded.get(topic)
        if cached is not None:
            return list(cached)
        raw = self._get(topic)
        if raw.encoding != "json":
            msg = f"{self.path}: {topic} is encoded as {raw.encoding!r}, not JSON"
            raise RecordingError(msg)
        try:
            # One parse of one JSON array is several times faster than a parse per message.
            decoded = json.loads(b"[" + b",".join(raw.data) + b"]")
        except (ValueError, UnicodeDecodeError):
            msg = f"{self.path}: {topic} holds a message that is not valid JSON"
            raise RecordingError(msg) from None
        self._decoded[topic] = decoded
        return list(decoded)

    def channel(self, topic: str) -> dict[str, NDArray[Any]]:
        """Columns of the topic: one array per top-level field, one row per message.

        Numbers become float arrays (null → NaN), fixed-length vectors (N, k) float arrays,
        booleans bool arrays, strings str arrays ("" for null), anything else object arrays.
        ``t_s`` is always present (from the log time when the payload has none).

        Raises:
            RecordingError: as :meth:`messages`.
        """
        cached = self._columns.get(topic)
        if cached is None:
            cached = _columns(self.messages(topic), self.log_times_ns(topic))
            self._columns[topic] = cached
        return dict(cached)

    def _get(self, topic: str) -> _Raw:
        raw = self._raw.get(topic)
        if raw is None:
            known = ", ".join(self.topics) or "none"
            msg = f"{self.path}: no messages on {topic} (topics: {known})"
            raise RecordingError(msg)
        return raw


def _column(values: list[Any]) -> NDArray[Any]:
    sample = next((v for v in values if v is not None), None)
    if isinstance(sample, bool):
        return np.array([bool(v) for v in values], dtype=bool)
    if isinstance(sample, int | float):
        return np.array(values, dtype=float)
    if isinstance(sample, str):
        return np.array(["" if v is None else v for v in values], dtype=str)
    if isinstance(sample, list) and all(isinstance(c, int | float) for c in sample):
        width = len(sample)
        rows = [[np.nan] * width if v is None else v for v in values]
        try:
            return np.array(rows, dtype=float).reshape(len(values), width)
        except (ValueError, TypeError):
            pass  # ragged or mixed: keep the rows as they are
    array = np.empty(len(values), dtype=object)
    array[:] = values
    return array


def _columns(messages: list[dict[str, Any]], log_time_ns: NDArray[np.int64]) -> dict[str, Any]:
    keys: dict[str, None] = {}
    for message in messages:
        keys.update(dict.fromkeys(message))
    columns = {key: _column([m.get(key) for m in messages]) for key in keys}
    if "t_s" not in columns or columns["t_s"].dtype != float:
        columns["t_s"] = log_time_ns.astype(float) * 1e-9
    return columns


def read_run(path: str | Path, topics: Iterable[str] | None = None) -> RunLog:
    """Read a recording, recovering what a killed run left.

    Args:
        path: the ``.mcap`` file.
        topics: keep only these topics' messages (None keeps all; lidar scans are large).

    Returns:
        The run; ``partial`` is True when it ends without a footer or damaged chunks were skipped.

    Raises:
        RecordingError: the file cannot be opened, is empty, or is not an MCAP file.
    """
    file = Path(path)
    wanted = None if topics is None else set(topics)
    try:
        handle = file.open("rb")
    except OSError as error:
        msg = f"{file}: cannot read the recording: {error.strerror or error}"
        raise RecordingError(msg) from None
    header: Header | None = None
    footer_seen = False
    damaged = False
    schemas: dict[int, str] = {}
    channels: dict[int, Channel] = {}
    raw: dict[str, _Raw] = {}
    metadata: dict[str, dict[str, str]] = {}
    attachments: dict[str, str] = {}

    def take(record: Any) -> None:
        nonlocal header, footer_seen
        if isinstance(record, Message):
            channel = channels.get(record.channel_id)
            if channel is None or (wanted is not None and channel.topic not in wanted):
                return
            entry = raw.get(channel.topic)
            if entry is None:
                entry = _Raw(schemas.get(channel.schema_id, ""), channel.message_encoding)
                raw[channel.topic] = entry
            entry.log_time_ns.append(record.log_time)
            entry.data.append(record.data)
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Schema):
            schemas[record.id] = record.name
        elif isinstance(record, Header):
            header = record
        elif isinstance(record, Metadata):
            metadata[record.name] = dict(record.metadata)
        elif isinstance(record, Attachment):
            attachments[record.name] = record.data.decode("utf-8", errors="replace")
        elif isinstance(record, Footer):
            footer_seen = True

    with handle:
        if handle.read(1) == b"":
            msg = f"{file}: the recording is empty (0 bytes)"
            raise RecordingError(msg)
        handle.seek(0)
        stream = StreamReader(handle, emit_chunks=True, record_size_limit=2**31)
        try:
            for record in stream.records:
                if header is None and not isinstance(record, Header):
                    msg = f"{file}: not an MCAP recording (no header after the magic)"
                    raise RecordingError(msg)
                if isinstance(record, Chunk):
                    try:
                        inner = breakup_chunk(record, validate_crc=True)
                    except _DAMAGE:
                        damaged = True  # framing is intact: skip this chunk, keep reading
                        continue
                    for item in inner:
                        take(item)
                else:
                    take(record)
        except RecordingError:
            raise
        except _DAMAGE as error:
            if header is None:
                msg = f"{file}: not an MCAP recording ({_describe(error)})"
                raise RecordingError(msg) from None
            # A truncated tail (killed run): keep everything read before it.
    if header is None:
        msg = f"{file}: not an MCAP recording (no header)"
        raise RecordingError(msg)
    return RunLog(
        path=file,
        library=header.library,
        profile=header.profile,
        metadata=metadata.get(MCAP_PROFILE, {}),
        metadata_records=metadata,
        attachments=attachments,
        partial=damaged or not footer_seen,
        topics=list(raw),
        schema_names={topic: entry.schema_name for topic, entry in raw.items()},
        _raw=raw,
    )


def _describe(error: BaseException) -> str:
    text = str(error).strip()
    if not text or type(error).__name__ == "EndOfFile":
        return "the file ends before the MCAP magic and header"
    return text.splitlines()[0]
