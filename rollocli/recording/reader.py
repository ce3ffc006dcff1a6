"""Read a rollo recording back: metadata, attachments and every channel as numpy arrays.

The reader goes through the file front to back and never uses the summary, so a recording without
summary or footer (the run was killed) still yields every complete chunk; such a run is
``partial``. Reading stops at the first torn record; a chunk that fails its CRC is skipped.
"""

from __future__ import annotations

import io
import json
import struct
import zlib
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Chunk, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from numpy.typing import NDArray

from rollocli.errors import RecordingError
from rollocli.recording.channels import CHANNELS
from rollocli.recording.records import Record
from rollocli.recording.records import columns as record_columns
from rollocli.recording.writer import CLOCK_RECORD, CLOCK_ZERO_KEY, MCAP_PROFILE

__all__ = ["RunLog", "read_run"]

R = TypeVar("R", bound=Record)

# What a damaged or truncated file makes the mcap stream reader (or zstd) raise.
_DAMAGE = (McapError, struct.error, zlib.error, zstandard.ZstdError, ValueError, EOFError)
_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length
_MESSAGE_HEAD = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time


def _decompress(chunk: Chunk) -> bytes:
    if chunk.compression == "zstd":
        data: bytes = zstandard.ZstdDecompressor().decompress(
            chunk.data, max_output_size=chunk.uncompressed_size
        )
    elif chunk.compression == "lz4":
        import lz4.frame  # noqa: PLC0415

        data = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        data = chunk.data
    else:
        msg = f"unsupported chunk compression {chunk.compression!r}"
        raise ValueError(msg)
    if len(data) != chunk.uncompressed_size or (
        chunk.uncompressed_crc != 0 and zlib.crc32(data) != chunk.uncompressed_crc
    ):
        msg = "chunk fails its size or CRC check"
        raise ValueError(msg)
    return data


def _chunk_records(chunk: Chunk) -> list[Any]:
    """Records of a chunk: ``(channel_id, log_time_ns, data)`` for messages, else mcap records.

    Messages are sliced with ``struct`` directly: mcap's generic record reader costs several
    times more per message, and a run holds hundreds of thousands of them.
    """
    data = _decompress(chunk)
    view = memoryview(data)
    records: list[Any] = []
    offset, end = 0, len(data)
    while offset < end:
        opcode, length = _RECORD_HEAD.unpack_from(data, offset)
        body = offset + _RECORD_HEAD.size
        offset = body + length
        if offset > end:
            msg = "chunk record runs past the chunk"
            raise ValueError(msg)
        if opcode == Opcode.MESSAGE:
            channel_id, _, log_time, _ = _MESSAGE_HEAD.unpack_from(data, body)
            records.append((channel_id, log_time, bytes(view[body + _MESSAGE_HEAD.size : offset])))
        elif opcode == Opcode.SCHEMA:
            records.append(Schema.read(ReadDataStream(io.BytesIO(view[body:offset]))))
        elif opcode == Opcode.CHANNEL:
            records.append(Channel.read(ReadDataStream(io.BytesIO(view[body:offset]))))
    return records


@dataclass
class _Raw:
    schema_name: str
    encoding: str
    schema: dict[str, Any] | None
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
        clock_zero_unix_ns: Unix time (ns) of the run clock's zero, from the ``rollo.clock``
            metadata record (0 for a recording without one: its log times are the run clock).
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
    clock_zero_unix_ns: int
    _raw: dict[str, _Raw] = field(repr=False)
    _decoded: dict[str, list[dict[str, Any]]] = field(default_factory=dict, repr=False)
    _columns: dict[str, dict[str, NDArray[Any]]] = field(default_factory=dict, repr=False)

    def log_times_ns(self, topic: str) -> NDArray[np.int64]:
        """Log times of the topic's messages, Unix ns, in file order."""
        return np.asarray(self._get(topic).log_time_ns, dtype=np.int64)

    def times_s(self, topic: str) -> NDArray[np.float64]:
        """Log times of the topic's messages on the run clock (zero subtracted), seconds."""
        ns = self.log_times_ns(topic) - self.clock_zero_unix_ns
        return np.asarray(ns.astype(float) * 1e-9, dtype=np.float64)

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

    def records(self, topic: str, record: type[R]) -> list[R]:
        """The topic's messages as typed records.

        Raises:
            RecordingError: as :meth:`columns`, or a message lacks one of the record's fields.
        """
        self._check_schema(topic, record)
        try:
            return [record.from_json(m) for m in self.messages(topic)]
        except (KeyError, TypeError) as error:
            msg = f"{self.path}: a {record.SCHEMA_NAME} message on {topic} lacks {error}"
            raise RecordingError(msg) from None

    def columns(self, topic: str, record: type[Record]) -> dict[str, NDArray[Any]]:
        """Columns of the topic typed by ``record``: one array per field, one row per message.

        Every field of the record has a column (see :func:`rollocli.recording.records.columns`);
        ``t_s`` is the run clock.

        Raises:
            RecordingError: the topic is absent, or it carries another schema than the record's
                (a newer ``.v2`` message is refused rather than misread).
        """
        self._check_schema(topic, record)
        return self.channel(topic)

    def _check_schema(self, topic: str, record: type[Record]) -> None:
        found = self._get(topic).schema_name
        if found != record.SCHEMA_NAME:
            msg = f"{self.path}: {topic} carries {found or 'no schema'}, not {record.SCHEMA_NAME}"
            raise RecordingError(msg)

    def channel(self, topic: str) -> dict[str, NDArray[Any]]:
        """Columns of the topic: one array per top-level field, one row per message.

        A rollo channel is typed by its record (:data:`rollocli.recording.channels.CHANNELS`);
        any other by its embedded JSON Schema, else by its values. Numbers become float arrays
        (null → NaN), fixed-length vectors (N, k) float arrays, booleans bool arrays, strings str
        arrays ("" for null), anything else object arrays. ``t_s`` is always present and on the
        run clock (from the log time, less the clock zero, when the payload has none).

        Raises:
            RecordingError: as :meth:`messages`.
        """
        cached = self._columns.get(topic)
        if cached is None:
            raw = self._get(topic)
            record = CHANNELS.get(topic)
            if record is not None and raw.schema_name == record.SCHEMA_NAME:
                cached = record_columns(record, self.messages(topic))
            else:
                cached = _columns(self.messages(topic), raw.schema)
            if "t_s" not in cached or cached["t_s"].dtype != float:
                cached["t_s"] = self.times_s(topic)
            self._columns[topic] = cached
        return dict(cached)

    def _get(self, topic: str) -> _Raw:
        raw = self._raw.get(topic)
        if raw is None:
            known = ", ".join(self.topics) or "none"
            msg = f"{self.path}: no messages on {topic} (topics: {known})"
            raise RecordingError(msg)
        return raw


def _kind(schema: dict[str, Any] | None) -> tuple[str, int]:
    """What a field's JSON Schema says its column is: ("number"|"vector"|..., vector width)."""
    if not schema:
        return "", 0
    kinds = schema.get("type", [])
    kinds = {kinds} if isinstance(kinds, str) else set(kinds)
    if kinds & {"number", "integer"}:
        return "number", 0
    if "boolean" in kinds:
        return "boolean", 0
    if "string" in kinds:
        return "string", 0
    items = schema.get("items", {})
    width = schema.get("minItems")
    if "array" in kinds and items.get("type") == "number" and width == schema.get("maxItems"):
        return "vector", int(width or 0)
    return "", 0


def _column(values: list[Any], schema: dict[str, Any] | None) -> NDArray[Any]:
    kind, width = _kind(schema)
    sample = next((v for v in values if v is not None), None)
    if not kind:
        if sample is None:
            kind = "number"  # all null: NaN
        elif isinstance(sample, bool):
            kind = "boolean"
        elif isinstance(sample, int | float):
            kind = "number"
        elif isinstance(sample, str):
            kind = "string"
        elif isinstance(sample, list) and all(
            isinstance(c, int | float) and not isinstance(c, bool) for c in sample
        ):
            kind, width = "vector", len(sample)
    try:
        if kind == "number":
            return np.array(values, dtype=float)
        if kind == "boolean":
            return np.array([bool(v) for v in values], dtype=bool)
        if kind == "string":
            return np.array(["" if v is None else str(v) for v in values], dtype=str)
        if kind == "vector":
            rows = [[np.nan] * width if v is None else v for v in values]
            return np.array(rows, dtype=float).reshape(len(values), width)
    except (ValueError, TypeError):
        pass  # ragged or mixed values: keep them as they are
    array = np.empty(len(values), dtype=object)
    array[:] = values
    return array


def _columns(messages: list[dict[str, Any]], schema: dict[str, Any] | None) -> dict[str, Any]:
    keys: dict[str, None] = {}
    for message in messages:
        keys.update(dict.fromkeys(message))
    properties = (schema or {}).get("properties", {})
    extra = (schema or {}).get("additionalProperties")
    extra = extra if isinstance(extra, dict) else None
    return {
        key: _column([m.get(key) for m in messages], properties.get(key, extra)) for key in keys
    }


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
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    raw: dict[str, _Raw] = {}
    metadata: dict[str, dict[str, str]] = {}
    attachments: dict[str, str] = {}

    def message(channel_id: int, log_time_ns: int, data: bytes) -> None:
        channel = channels.get(channel_id)
        if channel is None or (wanted is not None and channel.topic not in wanted):
            return
        entry = raw.get(channel.topic)
        if entry is None:
            entry = _new_raw(schemas.get(channel.schema_id), channel.message_encoding)
            raw[channel.topic] = entry
        entry.log_time_ns.append(log_time_ns)
        entry.data.append(data)

    def take(record: Any) -> None:
        nonlocal header, footer_seen
        if isinstance(record, tuple):
            message(*record)
        elif isinstance(record, Message):  # outside chunks (other writers)
            message(record.channel_id, record.log_time, record.data)
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, Schema):
            schemas[record.id] = record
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
                        inner = _chunk_records(record)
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
    try:
        zero = int(metadata.get(CLOCK_RECORD, {}).get(CLOCK_ZERO_KEY, "0"))
    except ValueError:
        zero = 0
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
        clock_zero_unix_ns=zero,
        _raw=raw,
    )


def _new_raw(schema: Schema | None, encoding: str) -> _Raw:
    if schema is None:
        return _Raw("", encoding, None)
    parsed: dict[str, Any] | None = None
    if schema.encoding == "jsonschema":
        try:
            loaded = json.loads(schema.data)
        except (ValueError, UnicodeDecodeError):
            loaded = None
        parsed = loaded if isinstance(loaded, dict) else None
    return _Raw(schema.name, encoding, parsed)


def _describe(error: BaseException) -> str:
    text = str(error).strip()
    if not text or type(error).__name__ == "EndOfFile":
        return "the file ends before the MCAP magic and header"
    return text.splitlines()[0]
