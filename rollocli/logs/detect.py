"""Find a log's format from its content (the file name only breaks ties)."""

from __future__ import annotations

from pathlib import Path

from rollocli.errors import LogError

__all__ = ["FORMATS", "detect_format"]

#: Every format ``detect_format`` can return.
FORMATS = ("ulog", "mcap", "rosbag1", "rosbag2", "dataflash", "dataflash-text", "tlog")

_ULOG_MAGIC = b"ULog\x01\x12\x35"
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_ROSBAG1_MAGIC = b"#ROSBAG V2.0\n"
_SQLITE_MAGIC = b"SQLite format 3\x00"
_DATAFLASH_HEAD = b"\xa3\x95\x80"  # message header then the FMT message id (128)
_MAVLINK_STX = (0xFE, 0xFD)  # MAVLink 1 and 2 start bytes


def _looks_like_tlog(head: bytes) -> bool:
    # A tlog is a sequence of (8-byte big-endian µs timestamp, MAVLink packet).
    if len(head) < 10 or head[8] not in _MAVLINK_STX:
        return False
    stamp = int.from_bytes(head[:8], "big")
    return 0 < stamp < 2**62


def detect_format(path: Path, shown: str) -> str:
    """Return the format of a log (one of :data:`FORMATS`).

    A folder is a ROS 2 bag when it holds ``metadata.yaml`` or a ``.db3``/``.mcap`` file.

    Raises:
        LogError: missing, empty, unreadable, or not a format rollo reads.
    """
    if path.is_dir():
        if (
            (path / "metadata.yaml").is_file()
            or any(path.glob("*.db3"))
            or any(path.glob("*.mcap"))
        ):
            return "rosbag2"
        raise LogError(shown, "a folder that is not a ROS 2 bag (no metadata.yaml, .db3 or .mcap)")
    try:
        with path.open("rb") as handle:
            head = handle.read(64)
    except FileNotFoundError:
        raise LogError(shown, "no such file") from None
    except OSError as exc:
        raise LogError(shown, f"cannot read: {exc.strerror or exc}") from None
    if not head:
        raise LogError(shown, "empty file (0 bytes)")
    if head.startswith(_ULOG_MAGIC):
        return "ulog"
    if head.startswith(_MCAP_MAGIC):
        return "mcap"
    if head.startswith(_ROSBAG1_MAGIC):
        return "rosbag1"
    if head.startswith(_SQLITE_MAGIC):
        return "rosbag2"
    if head.startswith(_DATAFLASH_HEAD):
        return "dataflash"
    if head.startswith(b"FMT,") or head.startswith(b"FMT, "):
        return "dataflash-text"
    if _looks_like_tlog(head):
        return "tlog"
    raise LogError(
        shown,
        "unknown format (not ULog, MCAP, ROS bag, ArduPilot DataFlash or MAVLink telemetry)",
    )
