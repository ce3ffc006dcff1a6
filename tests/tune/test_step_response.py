"""The paper's step experiments, closed loop in the plant (≈ 29 s simulated in all)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from rollocli.cli.main import cli
from rollocli.tune.fromlog import steps_from_log

AXES = ("pitch", "velocity", "yaw", "altitude")


@pytest.fixture(scope="module")
def tuned(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, object], Path]:
    out = tmp_path_factory.mktemp("tune")
    result = CliRunner().invoke(
        cli, ["tune", "step-response", "--axis", "all", "--out", str(out), "--json"]
    )
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout), out


def test_every_axis_settles_without_much_overshoot(tuned: tuple[dict[str, object], Path]) -> None:
    doc, out = tuned
    axes = doc["axes"]
    assert isinstance(axes, dict)
    assert set(axes) == set(AXES)
    for name, m in axes.items():
        assert set(m) == {"rise_time_s", "overshoot_pct", "settling_time_s", "steady_state_error"}
        assert m["settling_time_s"] is not None, f"{name} did not settle: {m}"
        assert m["overshoot_pct"] < 20.0, f"{name} overshoots: {m}"
        assert m["rise_time_s"] > 0.0
        assert (out / f"step_{name}.png").stat().st_size > 10_000
        assert (out / f"step_{name}.mcap").is_file()


def test_metrics_from_the_log_match_the_run(tuned: tuple[dict[str, object], Path]) -> None:
    doc, out = tuned
    axes = doc["axes"]
    assert isinstance(axes, dict)
    for name in AXES:
        found = steps_from_log(out / f"step_{name}.mcap")
        assert name in found
        got = found[name].metrics.as_dict()
        want = axes[name]
        for key in ("rise_time_s", "overshoot_pct", "settling_time_s"):
            assert got[key] == pytest.approx(want[key], abs=0.03), (name, key)


def test_log_without_steps_and_missing_log(tmp_path: Path) -> None:
    missing = CliRunner().invoke(cli, ["tune", "step-response", str(tmp_path / "no.mcap")])
    assert missing.exit_code == 2
    assert missing.output.startswith("error: ")
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    result = CliRunner().invoke(cli, ["tune", "step-response", str(bad)])
    assert result.exit_code == 2
    assert result.output.count("\n") == 1


def test_amplitude_needs_one_axis() -> None:
    result = CliRunner().invoke(cli, ["tune", "step-response", "--amplitude", "5"])
    assert result.exit_code == 2
    assert "--amplitude needs one --axis" in result.output
