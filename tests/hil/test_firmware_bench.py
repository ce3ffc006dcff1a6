"""``bench/firmware_in_loop.py``: one line on what is missing, the per-mode 15 % verdict, and the
sim an ArduCopter run is judged against."""

from __future__ import annotations

import dataclasses
import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

from rollocli.config import load_profile
from rollocli.config.profile import EmulatedAutopilot

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench" / "firmware_in_loop.py"


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("firmware_in_loop", BENCH)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_without_builds_it_says_in_one_line_what_is_missing() -> None:
    env = {k: v for k, v in os.environ.items() if not k.startswith("ROLLO_")}
    env["PYTHONPATH"] = str(ROOT)
    run = subprocess.run(
        [sys.executable, str(BENCH)], capture_output=True, text=True, env=env, check=False
    )
    assert run.returncode == 2
    lines = run.stdout.strip().splitlines()
    assert len(lines) == 1
    assert "ROLLO_PX4_SITL" in lines[0]
    assert "ROLLO_ARDUPILOT_SITL" in lines[0]


SIM = {
    "rolling": {"time_s": 40.0, "energy_j": 7000.0, "energy_per_metre_j_m": 550.0},
    "flying": {"time_s": 9.0, "energy_j": 8400.0, "energy_per_metre_j_m": 2000.0},
}


def test_verdict_is_met_only_when_every_mode_of_every_log_is_within_15_percent() -> None:
    bench = _bench()
    close = {m: {k: 1.1 * v for k, v in q.items()} for m, q in SIM.items()}
    lines = bench.report(SIM, [("MCAP", close), ("px4 log", close)])
    assert lines[-1].startswith("  verdict: within 15 %")
    far = {**close, "flying": {**close["flying"], "time_s": 1.2 * SIM["flying"]["time_s"]}}
    lines = bench.report(SIM, [("MCAP", close), ("px4 log", far)])
    assert "NOT within 15 %" in lines[-1]
    assert "px4 log flying time > 15 %" in lines[-1]
    no_current = {m: {**q, "energy_j": None} for m, q in close.items()}
    lines = bench.report(SIM, [("MCAP", no_current)])
    assert "MCAP rolling energy unknown" in lines[-1]


def test_the_ardupilot_sim_is_the_bundled_profile_with_ardupilots_mixer(tmp_path: Path) -> None:
    bench = _bench()
    assert bench._sim_profile("px4", tmp_path) == []
    flag, path = bench._sim_profile("ardupilot", tmp_path)
    assert flag == "--profile"
    profile = load_profile(path)
    assert profile.autopilot.emulate == "ardupilot"
    # Nothing else differs from the profile the plant (rollo sitl) is built from.
    assert dataclasses.replace(profile, autopilot=EmulatedAutopilot()) == load_profile()
