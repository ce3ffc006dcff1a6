"""Write one run to one MCAP file: rollo's channels, Foxglove visuals, the run's inputs.

Layout of a recording:

* header ``profile="rollo"``, ``library="rollo <version>"``;
* attachments ``profile.yaml`` and ``mission.yaml`` (``application/yaml``), the exact input text;
* metadata record ``rollo``: ``version``, ``seed``, ``command``, ``profile``, ``mission``;
* messages in zstd chunks that never span more than 1 s of log time. Log and publish time are
  the simulated (or vehicle) time ``t_s`` in nanoseconds.

Each closed chunk is flushed to the operating system at once, so a run killed with ``kill -9``
loses at most the last second: :func:`rollocli.recording.read_run` recovers every complete chunk
and reports ``partial=True``. A clean stop needs :meth:`Recorder.close` (the ``with`` block does
it): the CLI turns SIGINT and SIGTERM into ``KeyboardInterrupt`` (a SIGTERM handler that raises
it), so the ``with`` block unwinds and writes the summary and footer.
"""

from __future__ import annotations

import json
import math
import signal
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from datetime import UTC, datetime
from enum import Enum
from pathlib import Path
from types import FrameType
from typing import IO, Any

import numpy as np
from mcap.writer import CompressionType, Writer

from rollocli import __version__
from rollocli.closing import Closing
from rollocli.errors import RecordingError
from rollocli.geometry import Box
from rollocli.recording import channels as ch
from rollocli.recording import foxglove
from rollocli.recording.foxglove import VehicleShape, foxglove_schema
from rollocli.recording.records import Record, schema_text
from rollocli.recording.sink import Sink

__all__ = ["CLOCK_RECORD", "CLOCK_ZERO_KEY", "MCAP_PROFILE", "Recorder"]

MCAP_PROFILE = "rollo"
#: Metadata record holding the run clock's zero, written with the first message.
CLOCK_RECORD = "rollo.clock"
#: Its key: the zero as Unix time in ns, so log time = zero + t_s · 1e9 (also as ISO 8601 UTC).
CLOCK_ZERO_KEY = "clock_zero_unix_ns"
CHUNK_SPAN_NS = 1_000_000_000
# Chunks close on time (1 s); the byte limit only guards against a pathological burst.
_CHUNK_BYTES = 64 * 1024 * 1024
_WORLD_PERIOD_S = 10.0
_VEHICLE_PERIOD_S = 0.1
# Rate limits compare float times: 0.1 s after 0.2 s must count as due.
_TIME_TOLERANCE_S = 1e-6


_DEFERRED_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT/SIGTERM while the mcap writer's state or a chunk's bytes are being written.

    The CLI's handlers raise ``KeyboardInterrupt``; raised inside the mcap writer it would leave
    counts, chunk builder and file out of step, and ``close`` would then write a wrong summary.
    Here a signal is only noted, and the original handler runs once the block is done. (Blocking
    with ``pthread_sigmask`` is not enough: a signal that arrived just before still has its
    Python handler pending.) Outside the main thread, where handlers cannot change, nothing
    is held.
    """
    caught: list[tuple[int, FrameType | None]] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        caught.append((signum, frame))

    previous: dict[int, Any] = {}
    try:
        for signum in _DEFERRED_SIGNALS:
            previous[signum] = signal.signal(signum, hold)
    except ValueError:  # not the main thread
        pass
    except BaseException:
        _restore(previous)
        raise
    try:
        yield
    finally:
        _restore(previous)
        for number, frame in caught:
            handler = previous.get(number)
            if callable(handler):
                handler(number, frame)
            elif handler == signal.SIG_DFL:
                signal.raise_signal(number)


def _restore(previous: dict[int, Any]) -> None:
    for signum, handler in previous.items():
        signal.signal(signum, signal.SIG_DFL if handler is None else handler)


def _to_ns(t_s: float) -> int:
    """Run-clock nanoseconds of ``t_s`` (the log time is the clock zero plus this)."""
    if not math.isfinite(t_s) or t_s < 0.0:
        msg = f"recording time must be a finite, non-negative number of seconds, got {t_s!r}"
        raise RecordingError(msg)
    return round(t_s * 1e9)


def _plain(value: Any) -> Any:
    """JSON fallback for numpy values and enums."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, tuple | list):
        return list(value)
    msg = f"cannot record a value of type {type(value).__name__}"
    raise TypeError(msg)


def _finite_or_none(value: Any) -> Any:
    """Replace NaN and ±inf (not JSON) by null, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite_or_none(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_none(v) for v in value]
    if isinstance(value, np.ndarray | np.generic):
        return _finite_or_none(_plain(value))
    return value


def _encode(payload: Mapping[str, Any]) -> bytes:
    try:
        text = json.dumps(payload, separators=(",", ":"), allow_nan=False, default=_plain)
    except ValueError:
        # Rare: a NaN or inf somewhere; the slow path turns it into null.
        text = json.dumps(_finite_or_none(dict(payload)), separators=(",", ":"), default=_plain)
    return text.encode()


class Recorder(Closing, Sink):
    """Write one rollo run to an MCAP file.

    Use it as a context manager; leaving the block writes the summary and footer even when an
    exception (``KeyboardInterrupt`` from SIGINT/SIGTERM) unwinds it.

    Time: callers give the run clock ``t_s`` (simulated time, or the vehicle's time in a flight);
    log, publish and Foxglove message times are the clock zero plus ``t_s``, in Unix
    nanoseconds, so viewers show the date of the run. The zero is written in the metadata record
    ``rollo.clock`` (:data:`CLOCK_ZERO_KEY`, with the first message) and readers subtract it.

    Args:
        path: the ``.mcap`` file to create (overwritten).
        seed: the run's random seed (metadata).
        command: the command line that made the run (metadata).
        profile_name, mission_name: names of the profile and mission (metadata).
        profile_yaml, mission_yaml: their exact text, attached as ``profile.yaml``/``mission.yaml``
            (an attachment is left out when its text is None).
        vehicle_shape: what :meth:`vehicle_scene` draws; None draws nothing.
        clock_zero_unix_ns: Unix time (ns) of ``t_s = 0``. None takes it from the wall clock when
            the first message is written, minus that message's ``t_s``: for a simulation that is
            the recording's start, for a flight the autopilot's boot.

    Raises:
        RecordingError: the file cannot be created.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        seed: int | None = None,
        command: str = "",
        profile_name: str = "",
        mission_name: str = "",
        profile_yaml: str | None = None,
        mission_yaml: str | None = None,
        vehicle_shape: VehicleShape | None = None,
        clock_zero_unix_ns: int | None = None,
    ) -> None:
        self.path = Path(path)
        try:
            self._stream: IO[bytes] = self.path.open("wb")
        except OSError as error:
            msg = f"{self.path}: cannot create the recording: {error.strerror or error}"
            raise RecordingError(msg) from None
        self._writer = Writer(
            self._stream, chunk_size=_CHUNK_BYTES, compression=CompressionType.ZSTD
        )
        self._writer.start(profile=MCAP_PROFILE, library=f"rollo {__version__}")
        self._closed = False
        self._schemas: dict[str, bytes] = {}
        self._schema_ids: dict[str, int] = {}
        self._channels: dict[str, tuple[int, str]] = {}
        self._pending: list[tuple[int, int, bytes]] = []
        self._chunk_min_ns: int | None = None
        self._chunk_max_ns = 0
        self._vehicle_shape = vehicle_shape
        self._last_vehicle_s = -math.inf
        self._world: tuple[Box, ...] | None = None
        self._last_world_s = -math.inf
        for name, text in (("profile.yaml", profile_yaml), ("mission.yaml", mission_yaml)):
            if text is not None:
                self._writer.add_attachment(0, 0, name, "application/yaml", text.encode())
        self._writer.add_metadata(
            MCAP_PROFILE,
            {
                "version": __version__,
                "seed": "" if seed is None else str(seed),
                "command": command,
                "profile": profile_name,
                "mission": mission_name,
            },
        )
        self._zero_ns: int | None = None
        if clock_zero_unix_ns is not None:
            self._anchor(int(clock_zero_unix_ns))
        self._stream.flush()  # the inputs are on disk before the first chunk

    def _anchor(self, zero_ns: int) -> int:
        """Fix the clock zero and write the metadata record that carries it."""
        self._zero_ns = zero_ns
        utc = datetime.fromtimestamp(zero_ns // 1_000_000_000, tz=UTC)
        iso = f"{utc:%Y-%m-%dT%H:%M:%S}.{zero_ns % 1_000_000_000:09d}Z"
        with _signals_deferred():
            self._writer.add_metadata(
                CLOCK_RECORD, {CLOCK_ZERO_KEY: str(zero_ns), "clock_zero_utc": iso}
            )
        return zero_ns

    def _log_ns(self, t_s: float) -> int:
        """Log time (Unix ns) of run-clock time ``t_s``; the first call may fix the zero."""
        t_ns = _to_ns(t_s)
        zero = self._zero_ns
        if zero is None:
            zero = self._anchor(max(0, time.time_ns() - t_ns))
        return zero + t_ns

    @property
    def clock_zero_unix_ns(self) -> int | None:
        """Unix time (ns) of ``t_s = 0``; None until the first message fixes it."""
        return self._zero_ns

    # --- lifecycle --------------------------------------------------------------------------

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has run."""
        return self._closed

    def close(self) -> None:
        """Write the last chunk, the summary and the footer, and close the file (idempotent)."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._zero_ns is None:
                self._anchor(time.time_ns())
            with _signals_deferred():
                self._commit()
                self._writer.finish()  # type: ignore[no-untyped-call]
        finally:
            self._stream.close()

    def flush(self) -> None:
        """Close the chunk in progress and hand everything written so far to the OS."""
        self._check_open()
        self._commit()

    # --- generic channel --------------------------------------------------------------------

    def register_schema(self, schema_name: str, schema: Mapping[str, Any]) -> None:
        """Make a JSON Schema known under ``schema_name`` for later :meth:`json` calls.

        rollo's records and Foxglove's schemas are known without registering.

        Raises:
            RecordingError: the name is already known with a different schema.
        """
        text = schema_text(schema)
        known = self._schemas.get(schema_name) or self._builtin(schema_name)
        if known is not None and known != text:
            msg = f"schema {schema_name} is already registered with a different definition"
            raise RecordingError(msg)
        self._schemas[schema_name] = text

    @staticmethod
    def _builtin(schema_name: str) -> bytes | None:
        record = ch.RECORDS.get(schema_name)
        if record is not None:
            return schema_text(record.json_schema())
        if schema_name in ch.FOXGLOVE_CHANNELS.values():
            return schema_text(foxglove_schema(schema_name))
        return None

    def write(self, topic: str, record: Record) -> None:
        """Write one typed record on ``topic`` at log time ``record.t_s``.

        Raises:
            RecordingError: as :meth:`json`.
        """
        self.json(topic, record.SCHEMA_NAME, record.t_s, record.to_json())

    def json(
        self,
        topic: str,
        schema_name: str,
        t_s: float,
        payload: Mapping[str, Any],
        schema: Mapping[str, Any] | None = None,
    ) -> None:
        """Write one JSON message on ``topic`` at run-clock time ``t_s``.

        The channel is created on first use with ``schema_name``; its JSON Schema is a record's,
        a Foxglove one, one given to :meth:`register_schema`, or ``schema``. A topic keeps its
        first schema. Numpy arrays and enums in ``payload`` are written as lists and values, NaN
        as null.

        Raises:
            RecordingError: the recorder is closed, the topic has another schema, the schema is
                unknown, or ``t_s`` is negative.
        """
        self._check_open()
        channel_id = self._channel(topic, schema_name, schema)
        self._write(channel_id, t_s, self._log_ns(t_s), _encode(payload))

    def _channel(self, topic: str, schema_name: str, schema: Mapping[str, Any] | None) -> int:
        """The topic's channel id, opened on first use; a topic keeps its first schema."""
        channel = self._channels.get(topic)
        if channel is None:
            return self._open_channel(topic, schema_name, schema)
        channel_id, known = channel
        if known != schema_name:
            msg = f"topic {topic} carries {known}, not {schema_name}"
            raise RecordingError(msg)
        return channel_id

    def _open_channel(self, topic: str, schema_name: str, schema: Mapping[str, Any] | None) -> int:
        if schema is not None:
            self.register_schema(schema_name, schema)
        schema_id = self._schema_ids.get(schema_name)
        if schema_id is None:
            text = self._schemas.get(schema_name) or self._builtin(schema_name)
            if text is None:
                msg = f"unknown schema {schema_name} for {topic}: register it first"
                raise RecordingError(msg)
            with _signals_deferred():
                schema_id = self._writer.register_schema(schema_name, "jsonschema", text)
                self._schema_ids[schema_name] = schema_id
        with _signals_deferred():
            channel_id = self._writer.register_channel(topic, "json", schema_id)
            self._channels[topic] = (channel_id, schema_name)
        return channel_id

    def _write(self, channel_id: int, t_s: float, log_ns: int, data: bytes) -> None:
        # Messages wait in a list until the chunk is complete: they go to the mcap writer in one
        # go with SIGINT/SIGTERM held, so an interrupt can never leave the writer half-updated.
        low = self._chunk_min_ns
        if low is not None and max(self._chunk_max_ns, log_ns) - min(low, log_ns) > CHUNK_SPAN_NS:
            self._commit()
            low = None
        self._pending.append((channel_id, log_ns, data))
        if low is None:
            self._chunk_min_ns, self._chunk_max_ns = log_ns, log_ns
        else:
            self._chunk_min_ns = min(low, log_ns)
            self._chunk_max_ns = max(self._chunk_max_ns, log_ns)
        world_due = self._last_world_s + _WORLD_PERIOD_S - _TIME_TOLERANCE_S
        if self._world is not None and t_s >= world_due:
            self._write_world(t_s)

    def _commit(self) -> None:
        """Write the pending messages as one chunk and hand it to the OS (recoverable on kill)."""
        with _signals_deferred():
            add = self._writer.add_message
            for channel_id, log_ns, data in self._pending:
                add(channel_id, log_time=log_ns, data=data, publish_time=log_ns)
            self._writer.flush()  # type: ignore[no-untyped-call]
            self._pending = []
            self._chunk_min_ns = None

    def _check_open(self) -> None:
        if self._closed:
            msg = f"{self.path}: the recording is closed"
            raise RecordingError(msg)

    # --- Foxglove visuals -------------------------------------------------------------------

    def write_foxglove(
        self, topic: str, t_s: float, build: Callable[..., Mapping[str, Any]], *args: Any
    ) -> None:
        """Write a Foxglove message whose stamps are its log time (``build(log_ns, *args)``).

        Raises:
            RecordingError: as :meth:`json`.
        """
        self._check_open()
        log_ns = self._log_ns(t_s)
        channel_id = self._channel(topic, ch.FOXGLOVE_CHANNELS[topic], None)
        self._write(channel_id, t_s, log_ns, _encode(build(log_ns, *args)))

    def world(self, t_s: float, boxes: Sequence[Box]) -> None:
        """Write the world's boxes on ``/rollo/scene`` now and again every 10 s of log time.

        The repeats let a viewer that seeks into the middle of the file still draw the world.
        """
        self._world = tuple(boxes)
        self._write_world(t_s)

    def _write_world(self, t_s: float) -> None:
        if self._world is None:
            return
        self._last_world_s = t_s
        world = self._world
        self.write_foxglove(
            ch.TOPIC_SCENE,
            t_s,
            lambda log_ns: foxglove.scene_update(foxglove.world_entity(log_ns, world)),
        )

    def vehicle_scene(self, t_s: float) -> None:
        """Draw the vehicle on ``/rollo/scene`` in base_link, at most every 0.1 s.

        Call it as often as convenient (every controller cycle): calls within 0.1 s of the last
        drawing, and every call without a ``vehicle_shape``, do nothing.
        """
        due = self._last_vehicle_s + _VEHICLE_PERIOD_S - _TIME_TOLERANCE_S
        shape = self._vehicle_shape
        if shape is None or t_s < due:
            return
        self._last_vehicle_s = t_s
        self.write_foxglove(
            ch.TOPIC_SCENE,
            t_s,
            lambda log_ns: foxglove.scene_update(foxglove.vehicle_entity(log_ns, shape)),
        )
