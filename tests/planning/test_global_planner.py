"""Hybrid A*: optimal (equals Dijkstra), admissible heuristic, energy-driven mode choices."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from rollocli.config import load_profile
from rollocli.config.profile import Profile
from rollocli.geometry import Box
from rollocli.mapping import MapView, OccupancyMap
from rollocli.planning import (
    EnergyModel,
    GlobalPlannerOptions,
    HybridPath,
    Lattice,
    LatticeOptions,
    Mobility,
    NoPathError,
    VehicleEnvelope,
    astar,
    local_goal,
    plan,
)
from rollocli.vehicle import Mode

PROFILE = load_profile()
ENVELOPE = VehicleEnvelope.from_profile(PROFILE)
ENERGY = EnergyModel.from_profile(PROFILE)


def _view(boxes: list[Box], bounds: tuple[tuple[float, ...], ...]) -> MapView:
    m = OccupancyMap.from_boxes(boxes, bounds, 0.1)  # type: ignore[arg-type]
    return MapView.build(m, ENVELOPE.rolling_radius_m, ENVELOPE.rolling_height_m)


box = st.builds(
    lambda x, y, sx, sy, h: Box((x, y, h / 2), (sx, sy, h)),
    st.floats(0.2, 2.8),
    st.floats(0.2, 2.2),
    st.floats(0.1, 1.2),
    st.floats(0.1, 1.2),
    st.floats(0.2, 1.6),
)


@settings(max_examples=25, deadline=None)
@given(
    st.lists(box, min_size=0, max_size=4),
    st.integers(0, 10**6),
    st.integers(0, 10**6),
    st.sampled_from(list(Mobility)),
)
def test_astar_cost_equals_dijkstra_and_heuristic_is_admissible(
    boxes: list[Box], seed_start: int, seed_goal: int, mobility: Mobility
) -> None:
    view = _view(boxes, ((0.0, 0.0, 0.0), (3.0, 2.4, 1.6)))
    lattice = Lattice.build(view, ENVELOPE, ENERGY, LatticeOptions(), mobility)
    usable = np.flatnonzero(np.isfinite(lattice.weight.reshape(-1)))
    if usable.shape[0] < 2:
        return
    start = int(usable[seed_start % usable.shape[0]])
    goal = int(usable[seed_goal % usable.shape[0]])
    gx, gy, _ = lattice.position_m(goal)

    src, dst, cost = lattice.edge_list()
    n = lattice.size
    assert np.unique(src * n + dst).shape[0] == src.shape[0]  # no duplicate edges
    assert np.all(cost > 0)
    graph = csr_matrix((cost, (src, dst)), shape=(n, n))
    truth = dijkstra(graph, indices=start)[goal]
    try:
        path, got, _ = astar(lattice, start, {goal}, (gx, gy))
    except NoPathError:
        assert math.isinf(truth)
        return
    assert_allclose(got, truth, rtol=1e-9)
    # The path's own edges add up to its cost.
    edge_cost = {(int(a), int(b)): float(c) for a, b, c in zip(src, dst, cost, strict=True)}
    assert_allclose(sum(edge_cost[e] for e in itertools.pairwise(path)), got, rtol=1e-9)
    # Admissible: h(u) ≤ true cost from u to the goal, for every node (reverse Dijkstra).
    to_goal = dijkstra(graph.T.tocsr(), indices=goal)
    h = lattice.heuristic_plane((gx, gy)).reshape(-1)
    h_nodes = np.tile(h, lattice.layers)
    # A ground goal: flight nodes carry the cheapest landing on top (the search's heuristic).
    h_nodes[lattice.plane :] += lattice.flight_heuristic_j([goal < lattice.plane])
    reach = np.isfinite(to_goal)
    assert np.all(h_nodes[reach] <= to_goal[reach] * (1 + 1e-9) + 1e-9)
    # Consistent: h(u) ≤ c(u, v) + h(v) on every edge.
    assert np.all(h_nodes[src] <= cost + h_nodes[dst] + 1e-6)


ROOM = ((0.0, 0.0, 0.0), (6.0, 3.0, 2.0))


def _corridor(obstacle_h: float | None, roof_z: float | None = None) -> list[Box]:
    """A 1.2 m corridor along x from y = 0.9 to 2.1, closed by a ceiling at 1.5 m."""
    boxes = [
        Box((3.0, 0.85, 0.75), (6.0, 0.1, 1.5)),
        Box((3.0, 2.15, 0.75), (6.0, 0.1, 1.5)),
        Box((3.0, 1.5, 1.55), (6.0, 3.0, 0.1), name="ceiling"),
    ]
    if obstacle_h is not None:
        boxes.append(Box((3.0, 1.5, obstacle_h / 2), (0.2, 1.2, obstacle_h), removable=True))
    if roof_z is not None:
        boxes.append(Box((3.0, 1.5, roof_z + 0.05), (1.0, 1.2, 0.1), name="tunnel"))
    return boxes


def test_flight_heuristic_adds_the_cheapest_landing_and_keeps_the_optimum(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A ground goal: flight nodes' heuristic carries the cheapest landing; the path's cost is
    Dijkstra's, and the search expands fewer nodes than with the plain distance heuristic."""
    view = _view(_corridor(0.4), ROOM)
    lattice = Lattice.build(view, ENVELOPE, ENERGY)
    landing = lattice.flight_heuristic_j([True])
    finite = lattice.landing_j[np.isfinite(lattice.landing_j)]
    assert landing == float(finite.min()) > 0.0
    assert lattice.flight_heuristic_j([True, False]) == 0.0  # a goal in the air: no landing owed
    a0 = int(np.argmin(np.abs(lattice.x_m - 0.5)))
    a1 = int(np.argmin(np.abs(lattice.x_m - 5.5)))
    b = int(np.argmin(np.abs(lattice.y_m - 1.5)))
    start, goal = lattice.node_id(0, a0, b), lattice.node_id(0, a1, b)
    gx, gy, _ = lattice.position_m(goal)
    path, cost, expanded = astar(lattice, start, {goal}, (gx, gy))
    src, dst, c = lattice.edge_list()
    graph = csr_matrix((c, (src, dst)), shape=(lattice.size, lattice.size))
    assert_allclose(cost, dijkstra(graph, indices=start)[goal], rtol=1e-9)
    assert any(u >= lattice.plane for u in path)  # it hops the obstacle
    monkeypatch.setattr(Lattice, "flight_heuristic_j", lambda self, goals: 0.0)
    _, plain_cost, plain_expanded = astar(lattice, start, {goal}, (gx, gy))
    assert plain_cost == cost
    assert expanded < plain_expanded


def _plan(boxes: list[Box], mobility: Mobility, profile: Profile = PROFILE) -> HybridPath:
    return plan(
        _view(boxes, ROOM),
        (0.5, 1.5, 0.2),
        Mode.ROLLING,
        (5.5, 1.5, 0.2),
        profile,
        options=GlobalPlannerOptions(mobility=mobility),
    )


def test_open_corridor_is_rolled_and_costs_rolling_energy() -> None:
    path = _plan(_corridor(None), Mobility.HYBRID)
    assert path.takeoffs == 0
    assert all(mode is Mode.ROLLING for *_, mode in path.nodes)
    assert path.flying_distance_m == 0.0
    # Straight along the corridor's centre line: 0.5 → 5.5 on the 0.2 m lattice.
    assert_allclose(path.rolling_distance_m, 5.0, atol=0.21)
    assert_allclose(path.estimated_energy_j, path.rolling_distance_m * ENERGY.rolling_j_per_m)
    assert_allclose(path.estimated_time_s, path.rolling_distance_m / 0.3)
    assert path.to_dict()["path"][0][3] == "rolling"


def test_obstacle_across_the_corridor_is_hopped() -> None:
    path = _plan(_corridor(0.4), Mobility.HYBRID)
    assert path.takeoffs == 1
    modes = [mode for *_, mode in path.nodes]
    assert modes[0] is Mode.ROLLING
    assert modes[-1] is Mode.ROLLING
    # One flying stretch, short: the hop, not the corridor.
    changes = sum(a is not b for a, b in itertools.pairwise(modes))
    assert changes == 2
    assert 0.5 < path.flying_distance_m < 3.0
    with pytest.raises(NoPathError):
        _plan(_corridor(0.4), Mobility.ROLL_ONLY)


def test_fly_only_flies_and_costs_about_five_times_more() -> None:
    rolled = _plan(_corridor(None), Mobility.HYBRID)
    flown = _plan(_corridor(None), Mobility.FLY_ONLY)
    assert flown.takeoffs == 1
    assert flown.rolling_distance_m == 0.0
    ratio = flown.estimated_energy_j / rolled.estimated_energy_j
    # Flying 3 240 J/m against rolling at 0.3 m/s: adaptive thrust (the profile's) 225 J/m,
    # ≈ 14×, plus one take-off (the paper's fixed thrust: 643 J/m, ≈ 5×).
    per_m = ENERGY.flying_j_per_m / ENERGY.rolling_j_per_m
    assert 13.0 < per_m < 16.0
    assert per_m < ratio < 1.3 * per_m


def test_low_tunnel_forbids_flight_under_it() -> None:
    # Roof at 0.6-0.7 m: rolling fits under (0.45 m needed), no flight layer does. Between the
    # roof and the 1.5 m cover there is 0.8 m: the 0.45 m tall envelope flies over it (a sphere
    # holding the vehicle, 0.78 m, would not).
    path = _plan(_corridor(None, roof_z=0.6), Mobility.HYBRID)
    assert path.takeoffs == 0
    flown = _plan(_corridor(None, roof_z=0.6), Mobility.FLY_ONLY)
    over = [z for x, _, z, _ in flown.nodes if 2.3 < x < 3.7]
    assert over
    assert min(over) >= 0.7 + ENVELOPE.half_height_m
    assert max(z for *_, z, _ in flown.nodes) + ENVELOPE.half_height_m <= 1.5
    lower = _corridor(None, roof_z=0.6)
    lower[2] = Box((3.0, 1.5, 1.15), (6.0, 3.0, 0.1), name="ceiling")  # cover at 1.1 m
    with pytest.raises(NoPathError):
        _plan(lower, Mobility.FLY_ONLY)


def test_goal_inside_a_wall_is_refused() -> None:
    with pytest.raises(NoPathError, match="goal"):
        plan(
            _view(_corridor(None), ROOM),
            (0.5, 1.5, 0.2),
            Mode.ROLLING,
            (3.0, 0.3, 0.2),
            PROFILE,
        )


def _toy_path() -> HybridPath:
    r, f = Mode.ROLLING, Mode.FLYING
    nodes = [
        (0.0, 0.0, 0.2, r),
        (0.2, 0.0, 0.2, r),
        (0.4, 0.0, 0.2, r),
        (0.4, 0.0, 0.8, f),
        (0.6, 0.0, 0.8, f),
        (0.8, 0.0, 0.8, f),
    ]
    return HybridPath(nodes, 1.4, 0.4, 1.0, 1, 0.0, 0.0, 0.0, 0.0)


def test_local_goal_is_the_nth_node_ahead() -> None:
    goal = local_goal(_toy_path(), [0.21, 0.0, 0.2], 1)
    assert_allclose(goal.point_m, [0.4, 0.0, 0.2])
    assert goal.mode is Mode.ROLLING
    assert not goal.mode_change_ahead


def test_local_goal_stops_at_a_mode_change() -> None:
    goal = local_goal(_toy_path(), [0.0, 0.0, 0.2], 4)
    assert_allclose(goal.point_m, [0.4, 0.0, 0.2])  # the take-off spot
    assert goal.mode is Mode.FLYING
    assert goal.mode_change_ahead
    airborne = local_goal(_toy_path(), [0.4, 0.0, 0.75], 2)
    assert_allclose(airborne.point_m, [0.8, 0.0, 0.8])
    assert airborne.mode is Mode.FLYING
    assert not airborne.mode_change_ahead


# Issue 10 B: a 1.075 m corridor whose faces fall on the map's voxel edges holds 10 free voxels
# (1.0 m) on the map, and the lattice's nodes (every second voxel centre) fall 0.45 m from one
# face and 0.55 m from the other: 5.5 cm beyond the envelope's 0.39 m on one side.
TIGHT = ((0.0, 0.0, 0.0), (6.0, 3.0, 2.0))
TIGHT_LO, TIGHT_HI = 1.0, 2.0  # the corridor's faces (voxel edges)


def _tight_corridor(hurdle_h: float | None) -> list[Box]:
    boxes = [
        Box((3.0, TIGHT_LO - 0.5, 1.0), (6.0, 1.0, 2.0)),
        Box((3.0, TIGHT_HI + 0.5, 1.0), (6.0, 1.0, 2.0)),
    ]
    if hurdle_h is not None:
        boxes.append(Box((3.0, 1.5, hurdle_h / 2), (0.2, 1.0, hurdle_h), removable=True))
    return boxes


def _room_m(p: tuple[float, float, float, Mode]) -> float:
    return min(p[1] - TIGHT_LO, TIGHT_HI - p[1])


@pytest.mark.parametrize("mobility", [Mobility.HYBRID, Mobility.FLY_ONLY])
def test_a_tight_corridor_is_flown_along_its_middle(mobility: Mobility) -> None:
    # Hybrid: a 0.6 m hurdle across it is hopped; fly-only: all of it is flown.
    view = _view(_tight_corridor(0.6), TIGHT)
    start, goal = np.array([0.7, 1.5, 0.2]), np.array([5.3, 1.5, 0.2])
    mode = Mode.ROLLING if mobility is Mobility.HYBRID else Mode.FLYING
    raw_opts = GlobalPlannerOptions(mobility=mobility, centre_flight=False)
    raw = plan(view, start, mode, goal, PROFILE, options=raw_opts)
    path = plan(view, start, mode, goal, PROFILE, options=GlobalPlannerOptions(mobility=mobility))
    assert [n[3] for n in path.nodes] == [n[3] for n in raw.nodes]
    flown = [i for i, n in enumerate(raw.nodes) if n[3] is Mode.FLYING]
    assert flown
    # The lattice alone: 0.45 m on one side (6 cm of spare), wherever the line falls.
    assert min(_room_m(raw.nodes[i]) for i in flown) == pytest.approx(0.45, abs=1e-6)
    # Centred: the middle of the free band, 0.5 m from both faces, except a take-off's or a
    # landing's column (the lattice's checked spot); rolling nodes are not moved.
    moved = [i for i, (n, r) in enumerate(zip(path.nodes, raw.nodes, strict=True)) if n != r]
    assert moved
    assert all(path.nodes[i][3] is Mode.FLYING for i in moved)
    assert all(_room_m(path.nodes[i]) == pytest.approx(0.5, abs=1e-6) for i in moved)
    for n, r in zip(path.nodes, raw.nodes, strict=True):
        assert abs(n[0] - r[0]) <= 0.1 + 1e-9
        assert abs(n[1] - r[1]) <= 0.1 + 1e-9
        assert n[2] == r[2]
    for a, b in itertools.pairwise(path.nodes):
        if a[3] is not b[3]:  # a take-off or a landing goes straight up or down
            assert a[:2] == b[:2]


def test_in_the_open_the_path_is_not_moved() -> None:
    # The nearest solid 1 m from the line: more room than the radius and the buffer everywhere.
    view = _view([Box((3.0, 0.3, 0.2), (0.4, 0.4, 0.4))], ROOM)
    start, goal = np.array([0.5, 1.5, 0.2]), np.array([5.5, 1.5, 0.2])
    raw = plan(
        view, start, Mode.ROLLING, goal, PROFILE, options=GlobalPlannerOptions(centre_flight=False)
    )
    assert plan(view, start, Mode.ROLLING, goal, PROFILE).nodes == raw.nodes
