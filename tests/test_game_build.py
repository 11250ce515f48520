"""The game apart from its construction: build_game/GameOptions, with_starts against games built
from scratch, the shared first-move values against brute force, and the layering (the game core
imports no geometry)."""

import ast
import functools
from pathlib import Path

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import roadmap_stealth.game.core as core
from roadmap_stealth.errors import GameError
from roadmap_stealth.game import (
    BuildInfo,
    GameOptions,
    GameProtocol,
    StealthGame,
    build_game,
    snap_point,
)
from roadmap_stealth.game.build import node_positions
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.search import solve
from roadmap_stealth.search.first_moves import best_reply, first_move_values

GEOMETRY = {"shapely", "visibility", "roadmaps", "pyvispoly", "loaders", "plotting", "regions"}


@functools.cache
def small():
    plan = load_plan(bundled_map("grid_10x10.txt"))
    return plan, build_roadmap(plan, "grid")


def test_core_imports_no_geometry():
    tree = ast.parse(Path(core.__file__).read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add(node.module or "")
    parts = {p for name in names for p in name.split(".")}
    assert not parts & GEOMETRY, names


def test_build_game_follows_the_protocol_and_records_its_build():
    plan, graph = small()
    options = GameOptions(agent_range=3.0, guard_range=4.0)
    game = build_game(plan, graph, (0.5, 0.5), (9.5, 9.5), 3, 5.0, options)
    assert isinstance(game, GameProtocol)
    info = game.build_info
    assert isinstance(info, BuildInfo) and set(info.snaps) == {"agent", "guard"}
    assert info.snaps["agent"].node == game.agent_start and info.estimate is not None
    assert {"estimate", "detection table", "region overlay"} <= set(info.seconds)
    assert set(info.cpu_seconds) == set(info.seconds)
    assert not info.over_budget and info.notes == ()
    # a game from other starts shares the build, but nothing was snapped for it
    other = game.with_starts(agent=game.guard_start)
    assert other.build_info.estimate is info.estimate and other.build_info.snaps == {}
    assert game.build_info.snaps  # the original's record is untouched
    # a game made from tables has no build record
    tables = StealthGame(game.graph, game.detect_matrix, 0, 1, 2, 1.0, reward=game.reward)
    assert tables.build_info is None and isinstance(tables, GameProtocol)
    with pytest.raises(GameError, match="agent_range must be a positive"):
        GameOptions(agent_range=-1.0)


def test_snap_point_is_public_and_refuses_points_in_walls():
    plan, graph = small()
    pts = node_positions(graph, graph.number_of_nodes())
    snap = snap_point(plan, pts, (0.6, 0.4), 1.0, "agent")
    assert snap.distance == pytest.approx(((0.6 - pts[snap.node][0]) ** 2
                                           + (0.4 - pts[snap.node][1]) ** 2) ** 0.5)
    with pytest.raises(GameError, match="outside the free space"):
        snap_point(plan, pts, (-1.0, -1.0), 1.0, "agent")


@settings(max_examples=12, deadline=None)
@given(st.data())
def test_with_starts_equals_a_game_built_from_scratch(data):
    """Same value, bounds and reward tables as a fresh build at the new starts, with the
    detection and move tables shared, not rebuilt."""
    plan, graph = small()
    n = graph.number_of_nodes()
    base = build_game(plan, graph, 0, 1, 3, 4.0)
    agent = data.draw(st.integers(0, n - 1))
    guard = data.draw(st.integers(0, n - 1))
    visited = data.draw(st.lists(st.integers(0, n - 1), max_size=3))
    horizon = data.draw(st.integers(1, 3))
    moved = base.with_starts(agent, guard, visited=visited, horizon=horizon)
    fresh = build_game(plan, graph, agent, guard, horizon, 4.0, GameOptions(
        allow_disconnected=True), visited=visited)
    assert moved.moves is base.moves
    if base.sighted is not None and moved.sighted is None:
        # starts beyond the nodes the build's table covers: the whole table, computed once
        again = base.with_starts(agent, guard, visited=visited, horizon=horizon)
        assert moved.detect is again.detect and moved.shared is again.shared
    else:
        assert moved.detect is base.detect and moved.shared is base.shared
    assert (moved.agent_start, moved.guard_start, moved.visited) == (agent, guard,
                                                                     tuple(visited))
    s0, f0 = moved.initial_state(), fresh.initial_state()
    assert moved.returns(s0) == pytest.approx(fresh.returns(f0), abs=1e-9)
    assert solve(moved, "minimax").value == pytest.approx(solve(fresh, "minimax").value,
                                                          abs=1e-9)
    # the original game is untouched
    assert (base.agent_start, base.guard_start, base.horizon, base.visited) == (0, 1, 3, ())


@settings(max_examples=10, deadline=None)
@given(st.data())
def test_a_cover_of_a_wider_reach_is_shared_and_changes_no_value(data):
    """A game built over a mission's wider reach (``reach_moves``) re-starts anywhere within it
    on the same arrangement, with the values of a game built from scratch there."""
    plan, graph = small()
    horizon = data.draw(st.integers(1, 3))
    extra = data.draw(st.integers(1, 4))
    wide = build_game(plan, graph, 0, 1, horizon, 4.0, reach_moves=horizon + extra)
    within = sorted(v for v, d in nx.single_source_shortest_path_length(graph, 0,
                                                                        cutoff=extra).items())
    agent = data.draw(st.sampled_from(within))
    guard = data.draw(st.integers(0, graph.number_of_nodes() - 1))
    visited = data.draw(st.lists(st.sampled_from(within), max_size=3))
    moved = wide.with_starts(agent, guard, visited=visited)
    assert moved.arrangement is wide.arrangement and moved.reward is wide.reward
    fresh = build_game(plan, graph, agent, guard, horizon, 4.0, GameOptions(
        allow_disconnected=True), visited=visited)
    assert moved.returns(moved.initial_state()) == pytest.approx(
        fresh.returns(fresh.initial_state()), abs=1e-9)
    assert solve(moved, "minimax").value == pytest.approx(solve(fresh, "minimax").value,
                                                          abs=1e-9)


def test_a_mission_builds_its_seen_area_model_once(monkeypatch):
    """No step of a mission rebuilds the arrangement (it covers the mission's whole reach)."""
    from roadmap_stealth.game.regions import PolygonCover
    from roadmap_stealth.online import MissionSpec, simulate

    plan, graph = small()
    calls = []
    original = PolygonCover.arrangement
    monkeypatch.setattr(PolygonCover, "arrangement",
                        lambda self, nodes: calls.append(len(nodes)) or original(self, nodes))
    mission = simulate(plan, graph, MissionSpec(
        (0.5, 0.5), (9.5, 9.5), 12, 2, 5.0, planner="greedy", guard_policy="minimax", seed=1))
    assert len(calls) == 1 and len(mission.steps) == 12
    assert mission.area_model == "exact" and mission.to_json()["area_model"] == "exact"


def test_an_exact_model_too_wide_for_one_overlay_keeps_the_horizon_and_says_so(monkeypatch):
    import roadmap_stealth.game.build as build

    plan, graph = small()
    monkeypatch.setattr(build, "EXACT_POLYGON_LIMIT", 8)
    game = build_game(plan, graph, 0, 1, 1, 4.0, GameOptions(area_model="exact"),
                      reach_moves=6)
    assert any("rebuilt as the reach moves" in text for text in game.build_info.notes)
    assert game._covered == frozenset(game.agent_reachable)
    auto = build_game(plan, graph, 0, 1, 1, 4.0, reach_moves=6)
    assert not auto.build_info.notes and len(auto._covered) > len(auto.agent_reachable)


def test_with_starts_refuses_longer_horizons_and_unknown_nodes():
    plan, graph = small()
    base = build_game(plan, graph, 0, 1, 2, 1.0)
    with pytest.raises(GameError, match="longer than the game's"):
        base.with_starts(horizon=3)
    with pytest.raises(GameError, match="not a node of the graph"):
        base.with_starts(agent=10_000)


def test_first_move_values_match_the_game_value_and_the_reply_is_best():
    plan, graph = small()
    game = build_game(plan, graph, (4.5, 5.5), (6.5, 4.5), 3, 10.0)
    values = first_move_values(game)
    assert set(values) == set(game.moves[game.agent_start])
    assert max(values.values()) == pytest.approx(solve(game, "bruteforce").value, abs=1e-9)
    a1 = max(values, key=values.get)
    h = best_reply(game, a1)
    assert h in game.moves[game.guard_start]


def test_baseline_planners_do_what_they_say():
    """greedy takes the most new area, cautious the most among undetectable moves, random is
    seeded."""
    from roadmap_stealth.online import MissionSpec, simulate

    plan, graph = small()
    for planner in ("greedy", "cautious", "random"):
        runs = [simulate(plan, graph, MissionSpec(
            (0.5, 0.5), (9.5, 9.5), 4, 2, 5.0, planner=planner, guard_policy="random",
            seed=5)) for _ in range(2)]
        assert runs[0].agent_path == runs[1].agent_path  # same seed, same mission
        mission = runs[0]
        game = build_game(plan, graph, mission.agent_path[0], mission.guard_path[0], 2, 5.0)
        for t in range(len(mission.steps)):
            here = game.with_starts(mission.agent_path[t], mission.guard_path[t],
                                    visited=mission.agent_path[:t])
            token = here.initial_token()
            gains = {b: here.reward.value(here.reward.advance(token, b))
                     for b in here.moves[here.agent_start]}
            chosen = mission.agent_path[t + 1]
            assert chosen in gains
            safe = [b for b in gains
                    if not any(here.detect[h][b] for h in here.moves[here.guard_start])]
            if planner == "greedy":
                assert gains[chosen] == pytest.approx(max(gains.values()))
            elif planner == "cautious":
                pool = safe or list(gains)
                assert chosen in pool
                assert gains[chosen] == pytest.approx(max(gains[b] for b in pool))


@pytest.mark.parametrize("area_model", ["exact", "raster"])
def test_a_built_game_pickles_to_an_equal_game(area_model):
    """A game from build_game pickles whole (to sweep workers): the copy solves the same, keeps
    its area model and cell, and still computes polygons for starts its original never needed."""
    import pickle

    plan = load_plan(bundled_map("office.geojson"))
    graph = build_roadmap(plan, "grid", cell=2.0)
    game = build_game(plan, graph, 0, 40, 2, 5.0, GameOptions(area_model=area_model))
    copy = pickle.loads(pickle.dumps(game))
    assert copy.area_model == game.area_model == area_model
    assert copy.arrangement.cell == game.arrangement.cell
    for method, options in (("alphabeta", {}), ("mcts", {"iterations": 300, "seed": 3})):
        want, got = solve(game, method, **options), solve(copy, method, **options)
        assert (got.value, got.agent_path, got.guard_path, got.optimal) == (
            want.value, want.agent_path, want.guard_path, want.optimal)
        assert got.stats["area_model"] == want.stats["area_model"]
        assert got.stats["area_error_bound"] == pytest.approx(want.stats["area_error_bound"])
    far = max(range(game.n), key=lambda v: game.positions[v][0])
    assert far not in game.agent_reachable and copy.polygons[far] is None
    moved, moved_copy = game.with_starts(agent=far), copy.with_starts(agent=far)
    assert moved_copy.polygons[far] is not None  # computed after unpickling
    assert solve(moved_copy).value == pytest.approx(solve(moved).value, rel=1e-12)
