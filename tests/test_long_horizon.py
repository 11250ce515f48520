"""The long-horizon comparison's judge and bookkeeping: the open-loop plan's worst case against
brute force over every guard walk, its area against a shapely union, paired summaries."""

import itertools
import math

import shapely
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.experiments.long_horizon import (
    open_loop_value,
    run_long_horizon,
    summary,
    worst_case_detections,
)
from roadmap_stealth.experiments.planner_comparison import plans_by_label
from roadmap_stealth.game.instances import random_graph_game


def _walks(game, start, length):
    """Every walk of ``length`` moves from ``start`` (t = 0 included)."""
    out = [[start]]
    for _ in range(length):
        out = [w + [h] for w in out for h in game.moves[w[-1]]]
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10**6), st.integers(1, 4), st.integers(0, 10**6))
def test_worst_case_detections_is_the_fewest_over_every_guard_walk(game_seed, horizon, seed):
    game = random_graph_game(game_seed, n=6, horizon=horizon, extra_edges=2)
    agent = _walks(game, game.agent_start, horizon)
    path = agent[seed % len(agent)]
    brute = min(sum(game.detect[g][a] for a, g in zip(path[1:], walk[1:], strict=True))
                for walk in _walks(game, game.guard_start, horizon))
    assert worst_case_detections(game, path) == brute


def test_open_loop_area_is_the_union_of_the_path_polygons():
    game = random_graph_game(3, n=7, horizon=4, extra_edges=3)
    for path in itertools.islice(_walks(game, game.agent_start, 4), 0, None, 7):
        area, detections = open_loop_value(game, [game.node_ids[v] for v in path])
        union = shapely.union_all([game.polygons[v] for v in path]).area
        assert math.isclose(area, union, rel_tol=1e-9, abs_tol=1e-9)
        assert detections == worst_case_detections(game, path)


def test_plan_rows_are_paired_and_summarised():
    rows = run_long_horizon(plans_by_label(["paper_25x15"]), (3,), 2, seconds=0.05,
                            variants=("plain", "macro", "macro-nearest"))
    assert [(r["start"], r["variant"]) for r in rows] == [  # the order rotates per start
        (0, "plain"), (0, "macro"), (0, "macro-nearest"),
        (1, "macro"), (1, "macro-nearest"), (1, "plain")]
    for r in rows:
        assert r["kind"] == "plan"
        assert math.isclose(r["value"], r["area"] - 10.0 * r["detections"], abs_tol=1e-9)
    stats = summary(rows)
    assert sorted(s["variant"] for s in stats) == ["macro", "macro-nearest"]
    for s in stats:
        assert s["games"] == 2 and s["wins"] + s["ties"] + s["losses"] == 2
        assert math.isclose(s["gain"], s["other"] - s["plain"], abs_tol=1e-9)


def test_missions_only_skips_the_plans():
    # the mission's build is held to the per-step budget too: 2 s leaves room for it
    rows = run_long_horizon(plans_by_label(["paper_25x15"]), (3,), 1, seconds=2.0,
                            mission_steps=1, variants=("plain",), plans_too=False)
    assert [r["kind"] for r in rows] == ["mission"]
    assert math.isclose(rows[0]["value"], rows[0]["area"] - 10.0 * rows[0]["detections"])
