"""The mission checks and the planner agree on where the vehicle goes (config/envelope.py).

h5's unseen missions found two disagreements: corridors 0.86-0.95 m wide that the checks accepted
(with the vehicle's 0.65 m width) and the planner refused (it needs its 0.78 m turning circle), and
fly-only goals on 0.6-1.0 m platforms that the planner refused because the flight layer nearest
the goal's height lies inside the platform. The corridors here are placed at several offsets
from the map's voxel grid, since the planner's success on a width depends on that alignment.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from rollocli.autonomy.estimate import estimate_mission
from rollocli.autonomy.pipeline import _mission_view
from rollocli.config import bounds, load_mission, load_profile
from rollocli.config.envelope import LATTICE_STRIDE, VehicleEnvelope
from rollocli.errors import ConfigError
from rollocli.planning.lattice import LatticeOptions

PROFILE = load_profile()


def _corridor(tmp_path: Path, width_m: float, offset_m: float, mobility: str) -> Path:
    """An 8 m corridor along x, faces at y = offset and offset + width, in a world whose edge
    stays at y = -0.3 (so the offset moves the faces against the map's voxels)."""
    lo, hi = offset_m, offset_m + width_m
    data = {
        "name": "corridor",
        "mobility": mobility,
        "world": {
            "x_m": [-0.3, 8.3],
            "y_m": [-0.3, hi + 0.3],
            "height_m": 2.0,
            "walls": [
                {"from_m": [-0.05, lo - 0.05], "to_m": [8.05, lo - 0.05], "height_m": 1.5},
                {"from_m": [-0.05, hi + 0.05], "to_m": [8.05, hi + 0.05], "height_m": 1.5},
            ],
        },
        "start": {"x_m": 1.0, "y_m": lo + width_m / 2},
        "goals": [{"x_m": 7.0, "y_m": lo + width_m / 2}],
    }
    path = tmp_path / f"corridor_{width_m:g}_{offset_m:g}.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    return path


def test_the_passage_is_the_turning_circle_plus_the_maps_rounding() -> None:
    envelope = VehicleEnvelope.from_profile(PROFILE)
    assert envelope.radius_m == pytest.approx(0.3895)
    # 0.78 m circle; 10 whole free voxels hold 2 node centres 0.39 m from both faces, which a
    # 1.10 m passage keeps at any alignment (1.10 / 0.1 - 1 voxels).
    assert envelope.passage_width_m() == pytest.approx(1.1)
    assert envelope.passage_width_m(stride=1) == pytest.approx(1.0)
    # The rule's spacing and voxel are the planner's (the map `rollo plan` plans on).
    assert LatticeOptions().stride == LATTICE_STRIDE
    view = _mission_view(load_mission("open_floor"), PROFILE, True)
    assert view.occupancy.resolution_m == bounds.MAP_RESOLUTION_M


@pytest.mark.parametrize("offset_m", [0.0, 0.05, 0.13])
@pytest.mark.parametrize("width_m", [0.86, 0.95, 1.06, 1.2])
def test_a_roll_only_corridor_the_checks_accept_is_one_the_planner_rolls(
    tmp_path: Path, width_m: float, offset_m: float
) -> None:
    mission = load_mission(_corridor(tmp_path, width_m, offset_m, "roll-only"))
    if width_m < 1.1:
        # Narrower than the planner's passage: refused at load, one line naming the field.
        with pytest.raises(ConfigError) as info:
            mission.check_against(PROFILE)
        assert info.value.field == "start"
        assert "passages at least 1.10 m wide" in info.value.message
        return
    assert mission.check_against(PROFILE) == []
    estimate = estimate_mission(mission, PROFILE)
    assert sum(leg.takeoffs for leg in estimate.legs) == 0


def test_a_gap_too_narrow_to_roll_is_flown_in_hybrid_and_refused_in_roll_only(
    tmp_path: Path,
) -> None:
    # A 0.8 m high divider with a 0.9 m gap between its ends (end points + half the 0.1 m
    # thickness): wide enough for the 0.65 m vehicle heading straight, not for the planner.
    data = {
        "name": "gap",
        "world": {
            "x_m": [0.0, 8.0],
            "y_m": [0.0, 3.0],
            "height_m": 3.0,
            "walls": [
                {"from_m": [4.0, 0.0], "to_m": [4.0, 1.0], "height_m": 0.8},
                {"from_m": [4.0, 2.0], "to_m": [4.0, 3.0], "height_m": 0.8},
            ],
        },
        "start": {"x_m": 1.5, "y_m": 1.5},
        "goals": [{"x_m": 6.5, "y_m": 1.5}],
    }
    path = tmp_path / "gap.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    mission = load_mission(path)
    warnings = mission.check_against(PROFILE)
    assert len(warnings) == 1
    assert "goals[0]: not reachable on the ground through passages at least 1.10 m" in warnings[0]
    assert warnings[0].endswith("the vehicle must fly part of the way")
    assert sum(leg.takeoffs for leg in estimate_mission(mission, PROFILE).legs) >= 1
    with pytest.raises(ConfigError) as info:
        load_mission(path, mobility="roll-only").check_against(PROFILE)
    assert info.value.field == "goals[0]"


@pytest.mark.parametrize("height_m", [0.3, 0.6, 0.8, 1.0])
def test_a_fly_only_goal_on_a_platform_is_flown_to_over_its_top(
    tmp_path: Path, height_m: float
) -> None:
    data = {
        "name": "platform",
        "mobility": "fly-only",
        "world": {
            "x_m": [0.0, 8.0],
            "y_m": [0.0, 4.0],
            "height_m": 3.0,
            "platforms": [{"center_m": [5.0, 2.0], "size_m": [2.0, 2.0], "height_m": height_m}],
        },
        "start": {"x_m": 1.0, "y_m": 2.0},
        "goals": [{"x_m": 5.0, "y_m": 2.0, "z_m": height_m}],
    }
    path = tmp_path / "platform.yaml"
    path.write_text(yaml.safe_dump(data), encoding="utf-8")
    mission = load_mission(path)
    mission.check_against(PROFILE)
    (leg,) = estimate_mission(mission, PROFILE).legs
    x, y, z, _ = leg.nodes[-1]
    # It ends flying over the goal (reached in x-y) with the cylinder's bottom above the top.
    assert (x - 5.0) ** 2 + (y - 2.0) ** 2 <= mission.tolerance_m**2
    half_height = VehicleEnvelope.from_profile(PROFILE).half_height_m
    assert z - half_height >= height_m
