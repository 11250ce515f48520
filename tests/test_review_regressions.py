"""Regressions found in review: node labels added out of order, truncated detection tables."""

import networkx as nx
import pytest

from roadmap_stealth import StealthGame, solve
from roadmap_stealth.game import core
from roadmap_stealth.game.instances import random_graph_game
from roadmap_stealth.loaders import plan_from_ascii
from roadmap_stealth.roadmaps import grid_graph

ROOMS = "....#...\n....#...\n........\n....#...\n"


def test_labels_added_in_reverse_order_give_the_same_game():
    plan = plan_from_ascii(ROOMS)
    graph = grid_graph(plan)
    reverse = nx.Graph()
    for v in reversed(list(graph.nodes)):
        reverse.add_node(v, **graph.nodes[v])
    reverse.add_edges_from(graph.edges)
    args = {"agent": (0.5, 0.5), "guard": (7.5, 3.5), "horizon": 3, "penalty": 2.0}
    a = solve(StealthGame.from_plan(plan, graph, **args))
    b = solve(StealthGame.from_plan(plan, reverse, **args))
    assert b.value == pytest.approx(a.value, rel=1e-12)
    assert b.agent_path == a.agent_path


@pytest.mark.parametrize("seed", range(12))
def test_detection_tables_too_big_to_hold_are_not_truncated(monkeypatch, seed):
    game = random_graph_game(seed, horizon=4)
    monkeypatch.setattr(core, "MAX_EVASION_ENTRIES", game.n * game.n * 3)  # < n^2 (T + 2)
    assert game.evasion_tables() is None
    exact = solve(game, "bruteforce").value
    assert solve(game, "minimax").value == pytest.approx(exact, rel=1e-9, abs=1e-9)
    mcts = solve(game, "mcts", iterations=2_000, seed=seed)
    tol = 1e-9 * max(1.0, abs(exact))
    assert mcts.stats["value_lower"] - tol <= exact <= mcts.stats["value_upper"] + tol
    if mcts.optimal:
        assert mcts.value == pytest.approx(exact, rel=1e-9, abs=1e-9)


def test_graph_files_take_any_json_id(tmp_path):
    import json

    from roadmap_stealth import read_graph

    doc = {"nodes": [{"id": {"a": 1}, "pos": [0, 0]}, {"id": 1, "pos": [1, 0]},
                     {"id": 1.0, "pos": [2, 0]}, {"id": True, "pos": [3, 0]}],
           "edges": [{"source": {"a": 1}, "target": 1}, {"source": 1, "target": 1.0},
                     {"source": 1.0, "target": True}]}
    path = tmp_path / "g.json"
    path.write_text(json.dumps(doc))
    graph = read_graph(path)
    assert [graph.nodes[v]["id"] for v in graph] == [{"a": 1}, 1, 1.0, True]
    assert sorted(graph.edges) == [(0, 1), (1, 2), (2, 3)]


def test_graph_command_accepts_a_disconnected_grid(tmp_path, capsys):
    from roadmap_stealth.cli import main

    plan = tmp_path / "two.txt"
    plan.write_text("..#..\n..#..\n")
    assert main(["graph", str(plan), "--method", "grid", "-o", str(tmp_path / "g.json")]) == 0
    assert (tmp_path / "g.json").exists()


def test_openspiel_state_strings_tell_seen_sets_apart():
    pytest.importorskip("pyspiel")
    from roadmap_stealth.openspiel_adapter import as_openspiel

    game = random_graph_game(3, horizon=3)
    spiel = as_openspiel(game)
    by_string: dict[str, float] = {}

    def walk(state):
        if state.is_terminal():
            key = str(state)
            value = state.returns()[0]
            assert by_string.setdefault(key, value) == pytest.approx(value)
            return
        for action in state.legal_actions():
            walk(state.child(action))

    walk(spiel.new_initial_state())
    assert by_string
