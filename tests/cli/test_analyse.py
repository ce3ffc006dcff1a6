"""``rollo analyse`` through click's CliRunner, and one real subprocess run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from rollocli.cli.main import cli
from tests.logs.conftest import shared

PAPER = ["analyse", "--roll-power", "194.5", "--fly-power", "971.9", "--drone-power", "650"]


def _run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(cli, list(args))
    return result.exit_code, result.stdout, result.stderr


def test_no_log_prints_the_papers_break_even() -> None:
    code, out, _ = _run(*PAPER)
    assert code == 0
    assert "41.4%" in out


def test_no_log_json() -> None:
    code, out, _ = _run(*PAPER, "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["break_even"]["time_fraction"] == pytest.approx(0.41407, abs=1e-5)
    assert doc["energy_j"] is None


def test_json_document_shape() -> None:
    log = shared("px4/auterion_esc_status_log.ulg")
    code, out, _ = _run("analyse", str(log), "--json")
    assert code == 0
    doc = json.loads(out)
    assert set(doc["source"]) == {"format", "path", "vehicle"}
    for key in ("duration_s", "energy_j", "distance_m", "mean_power_w", "energy_per_metre_j_m"):
        assert key in doc
    for mode in ("rolling", "flying"):
        assert {
            "time_s",
            "energy_j",
            "mean_power_w",
            "std_power_w",
            "distance_m",
            "energy_per_metre_j_m",
        } <= set(doc["per_mode"][mode])
    assert {"time_fraction", "distance_fraction", "rolling_time_fraction", "verdict"} <= set(
        doc["break_even"]
    )
    assert doc["quality"]["duration_s"] == pytest.approx(43.94, abs=0.01)
    assert doc["energy_j"] == pytest.approx(48206, rel=1e-3)


def test_no_current_sensor_is_said_not_zero() -> None:
    code, out, _ = _run("analyse", str(shared("px4/sample.ulg")))
    assert code == 0
    assert "no current sensor in this log" in out
    assert " 0 W" not in out


@pytest.mark.parametrize(
    ("content", "message"),
    [(b"", "empty file"), (b"garbage" * 50, "unknown format"), (b"ULog\x01\x12\x35", "ULog")],
)
def test_bad_input_is_one_line_exit_2(tmp_path: Path, content: bytes, message: str) -> None:
    bad = tmp_path / "bad.bin"
    bad.write_bytes(content)
    code, out, err = _run("analyse", str(bad))
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1
    assert err.startswith("error: ")
    assert message in err
    assert "Traceback" not in err


def test_bag_without_topics_exit_2() -> None:
    code, _, err = _run("analyse", str(shared("ros2/talker_sqlite3")))
    assert code == 2
    assert "no battery" in err
    assert err.count("\n") == 1


def test_usage_errors() -> None:
    code, _, err = _run("analyse")
    assert code == 2
    assert "give a log" in err
    code, _, err = _run("analyse", "--roll-power", "100", "--fly-power", "900", "--mass", "-1")
    assert code == 2
    assert "--mass" in err


def test_csv_plot_and_compare(tmp_path: Path) -> None:
    a = shared("px4/auterion_esc_status_log.ulg")
    b = shared("ardupilot/pymavlink_test.BIN")
    csv_file = tmp_path / "series.csv"
    code, out, _ = _run("analyse", str(a), "--csv", str(csv_file))
    assert code == 0
    lines = csv_file.read_text().splitlines()
    assert lines[0].startswith("t_s,power_w,voltage_v[battery_status[0]]")
    assert len(lines) == 1 + 73  # one row per battery_status sample
    code, out, err = _run("analyse", str(a), str(b), "--compare", "--plot", str(tmp_path / "p"))
    assert code == 0
    assert "break-even (time)" in out
    assert (tmp_path / "p" / "compare.png").stat().st_size > 1000
    assert (tmp_path / "p" / "auterion_esc_status_log_ulg_power_time.png").is_file()
    assert "partial" in err  # pymavlink's test.BIN stops inside its last message


def test_subprocess_bad_input_and_help(tmp_path: Path) -> None:
    bad = tmp_path / "empty.ulg"
    bad.write_bytes(b"")
    run = subprocess.run(
        [sys.executable, "-m", "rollocli", "analyse", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert run.returncode == 2
    assert run.stderr.strip() == f"error: {bad}: empty file (0 bytes)"
    assert "Traceback" not in run.stderr
    help_run = subprocess.run(
        [sys.executable, "-m", "rollocli", "analyse", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert help_run.returncode == 0
    assert "--drone-power" in help_run.stdout
