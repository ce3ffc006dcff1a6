"""Flight layers every 0.1 m: a plan under a ceiling keeps room above the envelope (issue 10, J).

h5's generated seed 51 flew a 0.59 m wall under a 1.2 m ceiling. With layers every 0.2 m the only
one that fitted over the wall was 0.95 m, 0.025 m of envelope under the ceiling; one noisy voxel
under the ceiling (the up sensor's hits) then closed it for every replan. A layer every voxel lets
the plan fly the gap a voxel below the ceiling when the gap has it.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from rollocli.autonomy.estimate import estimate_mission
from rollocli.config import load_mission, load_profile
from rollocli.config.envelope import VehicleEnvelope
from rollocli.vehicle import Mode

PROFILE = load_profile()
HALF_H = VehicleEnvelope.from_profile(PROFILE).half_height_m
VOXEL_M = 0.1


def _under_a_ceiling(tmp_path: Path, ceiling_m: float, wall_m: float) -> Path:
    """A 1.5 m corridor under a ceiling, closed by a wall across it ``wall_m`` high."""
    data = {
        "name": "under_a_ceiling",
        "world": {
            "x_m": [-0.3, 8.3],
            "y_m": [-0.3, 1.8],
            "height_m": ceiling_m + 0.5,
            "ceiling_m": ceiling_m,
            "walls": [
                {"from_m": [-0.05, -0.05], "to_m": [8.05, -0.05], "height_m": ceiling_m},
                {"from_m": [-0.05, 1.55], "to_m": [8.05, 1.55], "height_m": ceiling_m},
                {"from_m": [4.0, -0.05], "to_m": [4.0, 1.55], "height_m": wall_m},
            ],
        },
        "start": {"x_m": 1.0, "y_m": 0.75},
        "goals": [{"x_m": 7.0, "y_m": 0.75}],
    }
    path = tmp_path / f"ceiling_{ceiling_m:g}_{wall_m:g}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def _flight_heights(path: Path) -> list[float]:
    mission = load_mission(path)
    mission.check_against(PROFILE)
    nodes = [n for leg in estimate_mission(mission, PROFILE).legs for n in leg.nodes]
    return [z for _, _, z, mode in nodes if mode is Mode.FLYING]


@pytest.mark.parametrize(("ceiling_m", "wall_m"), [(1.2, 0.59), (1.0, 0.35), (1.6, 0.95)])
def test_a_plan_under_a_ceiling_keeps_a_voxel_between_the_envelope_and_the_ceiling(
    tmp_path: Path, ceiling_m: float, wall_m: float
) -> None:
    heights = _flight_heights(_under_a_ceiling(tmp_path, ceiling_m, wall_m))
    assert heights, "the wall is hopped"
    # With 0.2 m layers these flew with 0.025 m between the envelope and the ceiling.
    assert max(heights) + HALF_H <= ceiling_m - VOXEL_M + 1e-9


def test_a_gap_only_the_envelope_fits_is_still_flown(tmp_path: Path) -> None:
    # 0.65 m wall under a 1.2 m ceiling: the wall's voxels reach 0.7 m, the envelope (0.45 m)
    # fits the 0.5 m left at one height only. The buffer is a preference, not a refusal.
    heights = _flight_heights(_under_a_ceiling(tmp_path, 1.2, 0.65))
    assert max(heights) + HALF_H <= 1.2 + 1e-9
    assert max(heights) - HALF_H >= 0.7 - 1e-9
