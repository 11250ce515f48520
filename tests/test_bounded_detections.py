"""The guard's detection table is computed among the nodes the players can reach only.

A game's values read ``detect[g][a]`` for positions the players can stand on within the
horizon, so ``build_game`` computes sight among those nodes only (both players' reach) and
leaves the rest False; :meth:`StealthGame.with_starts` computes the whole table the first time
its players reach beyond. The reference is the same game built with the whole table
(``SIGHTED_FRACTION`` below 0): values, paths and node counts must agree, before and after
``with_starts``, and after pickling.
"""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest

from roadmap_stealth import build_roadmap, load_plan
from roadmap_stealth.game import GameOptions, build_game
from roadmap_stealth.game import build as game_build
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.search import solve

REAL = Path(__file__).parent / "data" / "real"


def _graph(plan):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_roadmap(plan, "grid")


def _games(monkeypatch, plan, graph, agent, guard, horizon, **kw):
    bounded = build_game(plan, graph, agent, guard, horizon, 3.0, **kw)
    monkeypatch.setattr(game_build, "SIGHTED_FRACTION", -1.0)  # always the whole table
    whole = build_game(plan, graph, agent, guard, horizon, 3.0, **kw)
    monkeypatch.undo()
    return bounded, whole


def _answer(game):
    result = solve(game, "minimax")
    return result.value, result.agent_positions, result.guard_positions, result.nodes


@pytest.mark.parametrize("where, agent, guard", [
    ("office.geojson", (5.0, 5.0), (20.0, 12.0)),
    ("ros/nav2_tb3_sandbox/tb3_sandbox.yaml", (-0.5, -0.5), (1.0, 1.0)),
])
def test_bounded_table_gives_the_whole_tables_answers(monkeypatch, where, agent, guard):
    plan = load_plan(REAL / where if "/" in where else bundled_map(where))
    graph = _graph(plan)
    options = GameOptions(guard_range=6.0)
    bounded, whole = _games(monkeypatch, plan, graph, agent, guard, 3, options=options)
    assert bounded.sighted is not None and whole.sighted is None
    assert len(bounded.sighted) < graph.number_of_nodes() / 2
    idx = np.array(sorted(bounded.sighted))
    assert (bounded.detect_matrix[np.ix_(idx, idx)] == whole.detect_matrix[np.ix_(idx, idx)]).all()
    assert _answer(bounded) == _answer(whole)
    # other starts, far away: the whole table is computed then, and the answers still agree
    far = int(np.argmax(np.hypot(*(np.asarray(whole.positions) - whole.positions[
        whole.agent_start]).T)))
    moved_b = bounded.with_starts(agent=far)
    moved_w = whole.with_starts(agent=far)
    assert moved_b.sighted is None
    assert (moved_b.detect_matrix == whole.detect_matrix).all()
    assert _answer(moved_b) == _answer(moved_w)
    # the game pickles with its way to the whole table
    again = pickle.loads(pickle.dumps(bounded)).with_starts(agent=far)
    assert (again.detect_matrix == whole.detect_matrix).all()


def test_a_mission_reach_is_covered_at_once(monkeypatch):
    plan = load_plan(bundled_map("office.geojson"))
    graph = _graph(plan)
    bounded, whole = _games(monkeypatch, plan, graph, (5.0, 5.0), (20.0, 12.0), 2,
                            reach_moves=4)
    if bounded.sighted is None:
        pytest.skip("the mission's reach is most of the graph")
    near = bounded.balls[2][bounded.agent_start][-1]  # a node within the mission's reach
    moved = bounded.with_starts(agent=near)
    assert moved.sighted is not None  # no recomputation inside the mission's reach
    assert _answer(moved) == _answer(whole.with_starts(agent=near))
