"""Format from content, and bad input: one LogError, or a report marked partial."""

from __future__ import annotations

from pathlib import Path

import pytest

from rollocli.errors import LogError
from rollocli.logs import detect_format, read_log
from tests.logs.conftest import shared


@pytest.mark.parametrize(
    ("relative", "fmt"),
    [
        ("px4/sample.ulg", "ulog"),
        ("ardupilot/pymavlink_test.BIN", "dataflash"),
        ("tlog/ardusub_log_tools_small.tlog", "tlog"),
        ("ros2/talker_mcap/talker.mcap", "mcap"),
        ("ros2/talker_sqlite3/talker.db3", "rosbag2"),
        ("ros2/talker_sqlite3", "rosbag2"),
    ],
)
def test_format_from_content(relative: str, fmt: str) -> None:
    path = shared(relative)
    assert detect_format(path, relative) == fmt


def test_format_ignores_a_misleading_name(tmp_path: Path) -> None:
    renamed = tmp_path / "flight.tlog"
    renamed.write_bytes(shared("px4/sample_log_small.ulg").read_bytes())
    assert detect_format(renamed, "x") == "ulog"


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"", "empty file"),
        (b"hello, this is not a log\n" * 10, "unknown format"),
        (b"ULog\x01\x12\x35", "not a readable ULog"),
        (b"\x89MCAP0\r\n\x00\x01", "cannot read"),
        (b"#ROSBAG V2.0\n" + b"\x00" * 40, "cannot read"),
    ],
)
def test_bad_input_is_one_log_error(tmp_path: Path, content: bytes, message: str) -> None:
    path = tmp_path / "bad.ulg"
    path.write_bytes(content)
    with pytest.raises(LogError, match=message):
        read_log(path)


def test_missing_file() -> None:
    with pytest.raises(LogError, match="no such file"):
        read_log("/nonexistent/flight.ulg")


def test_corrupt_ulog_is_partial(tmp_path: Path) -> None:
    data = shared("px4/auterion_esc_status_log.ulg").read_bytes()
    broken = tmp_path / "broken.ulg"
    # Zero a block after the definitions: pyulog skips it, rollo marks the report partial.
    broken.write_bytes(data[:200_000] + b"\x00" * 5_000 + data[205_000:])
    log = read_log(broken)
    assert log.partial
    assert log.batteries  # what was readable is still there


def test_truncated_dataflash_is_partial(tmp_path: Path) -> None:
    data = shared("ardupilot/ardusub_log_tools_small.BIN").read_bytes()
    cut = tmp_path / "cut.BIN"
    cut.write_bytes(data[: len(data) // 2 + 7])  # mid-message
    log = read_log(cut)
    assert log.partial
    full = read_log(shared("ardupilot/ardusub_log_tools_small.BIN"))
    assert 0 < len(log.batteries[0].t_s) < len(full.batteries[0].t_s)
