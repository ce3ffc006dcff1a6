"""The bundled decision missions: each forces one decision, asserted on its plan (fast)."""

from __future__ import annotations

import itertools

from rollocli.autonomy.estimate import estimate_mission
from rollocli.config import load_mission, load_profile
from rollocli.config.envelope import VehicleEnvelope
from rollocli.vehicle import Mode

PROFILE = load_profile()
ENVELOPE = VehicleEnvelope.from_profile(PROFILE)


def _nodes(name: str, **overrides: object) -> tuple[list[tuple[float, float, float, Mode]], int]:
    mission = load_mission(name, **overrides)  # type: ignore[arg-type]
    mission.check_against(PROFILE)
    legs = estimate_mission(mission, PROFILE).legs
    return [n for leg in legs for n in leg.nodes], sum(leg.takeoffs for leg in legs)


def test_roll_around_a_half_blocking_box_rather_than_hop_it() -> None:
    nodes, takeoffs = _nodes("roll_around")
    assert takeoffs == 0
    assert all(mode is Mode.ROLLING for *_, mode in nodes)
    # It passes the box (x 3.9-4.1, y 0-1.2) on its open side, with the vehicle's radius spare.
    beside = [y for x, y, _, _ in nodes if 3.8 < x < 4.2]
    assert beside
    assert min(beside) >= 1.2 + ENVELOPE.radius_m - 0.06


def test_hop_rather_than_an_80_m_way_round() -> None:
    nodes, takeoffs = _nodes("hop_detour")
    assert takeoffs == 1
    assert max(x for x, *_ in nodes) < 23.0  # never goes round
    flown = [(x, z) for x, _, z, mode in nodes if mode is Mode.FLYING]
    assert min(x for x, _ in flown) > 20.0
    assert max(x for x, _ in flown) < 22.0
    # On the ground alone the way round is about 80 m.
    ground, _ = _nodes("hop_detour", mobility="roll-only")
    length = sum(
        ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5
        for (x0, y0, *_), (x1, y1, *_) in itertools.pairwise(ground)
    )
    assert 75.0 < length < 90.0


def test_fly_through_a_window_level() -> None:
    nodes, takeoffs = _nodes("window")
    assert takeoffs == 1
    through = [z for x, _, z, mode in nodes if 3.7 <= x <= 4.3]
    assert through
    assert all(mode is Mode.FLYING for x, _, _, mode in nodes if 3.7 <= x <= 4.3)
    # Level through the window, the envelope inside the opening (0.6-1.6 m).
    assert max(through) - min(through) < 1e-9
    assert 0.6 + ENVELOPE.half_height_m <= through[0] <= 1.6 - ENVELOPE.half_height_m
    assert nodes[-1][3] is Mode.ROLLING  # lands again to roll to the goal


def test_sim_flies_through_the_window_and_spends_what_it_planned() -> None:
    # The whole stack on the plant: the wall below and above the window is solid, so reaching
    # the goal without a collision means the vehicle went through the 1.0 m opening.
    from rollocli.simulation.mission import run_mission  # noqa: PLC0415 (pybullet)

    result = run_mission(PROFILE, load_mission("window"), seed=1)
    assert result.outcome.value == "goal_reached"
    assert result.collisions == 0
    assert result.takeoffs == 1
    assert result.per_mode["flying"].distance_m > 1.0
    assert result.per_mode["rolling"].distance_m > 3.0
    # A single hop's energy as planned (the take-off ramp, the climb in place to the window's
    # level, level flight, descent, landed hold, the rolling stretches), within 10 %.
    assert result.predicted_energy_j is not None
    assert abs(result.energy_j / result.predicted_energy_j - 1.0) < 0.10
