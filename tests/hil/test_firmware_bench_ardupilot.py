"""``bench/firmware_in_loop.py`` judges an ArduCopter run against the sim that models its mixer."""

from __future__ import annotations

import dataclasses
import importlib.util
from pathlib import Path
from types import ModuleType

from rollocli.config import load_profile
from rollocli.config.profile import EmulatedAutopilot

BENCH = Path(__file__).resolve().parents[2] / "bench" / "firmware_in_loop.py"


def _bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("firmware_in_loop_ap", BENCH)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_ardupilot_sim_is_the_bundled_profile_with_ardupilots_mixer(tmp_path: Path) -> None:
    bench = _bench()
    assert bench._sim_profile("px4", tmp_path) == []
    flag, path = bench._sim_profile("ardupilot", tmp_path)
    assert flag == "--profile"
    profile = load_profile(path)
    assert profile.autopilot.emulate == "ardupilot"
    # Nothing else differs from the profile the plant (rollo sitl) is built from.
    assert dataclasses.replace(profile, autopilot=EmulatedAutopilot()) == load_profile()
