"""MCTS observed at several iteration budgets in one run.

A search stopped after N iterations is the same search as one that runs on past N and is looked
at when it reaches N (the tree, the random stream and the recommendation depend only on the
iterations done), so one run per seed gives the whole "success versus iterations" curve. The
tests check this against separate ``solve(..., method="mcts", iterations=N)`` calls.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from ..search.mcts import MCTSSolver, recommended_variation
from ..search.mcts_tree import SearchTree
from . import scenarios as S


def mcts_checkpoints(game: Any, checkpoints: Sequence[int], *, preset: str = "default",
                     seed: int = 0, max_seconds: float | None = None,
                     **options: Any) -> list[dict[str, Any]]:
    """Recommended first move (node id), the value of the principal variation played out
    (``pv_value``: the paper's "value of the solution found") and counters after each budget in
    ``checkpoints``.

    The search stops early when the root's value is proven (as ``solve`` does) or when
    ``max_seconds`` have passed; the remaining checkpoints then repeat the final state, with
    ``reached`` False for budgets the clock cut off.
    """
    solver = MCTSSolver(game, preset=preset, seed=seed, policy=False, **options)
    tree = SearchTree(game, solver.options, seed)
    out = []
    start = time.perf_counter()
    timed_out = False
    for budget in sorted(checkpoints):
        while not timed_out and tree.iterations < budget and not tree.proven(tree.root):
            tree.iterate()
            if max_seconds is not None and time.perf_counter() - start > max_seconds:
                timed_out = True
        proven = tree.proven(tree.root)
        pv = recommended_variation(tree)
        agent = [game.agent_start, *pv[0::2]]
        guard = [game.guard_start, *pv[1::2]]
        out.append({
            "budget": int(budget),
            "iterations": tree.iterations,
            "first_move": game.node_ids[pv[0]],
            "pv_value": game.play_value(agent, guard)[0],
            "proven": proven,
            "reached": proven or tree.iterations >= budget,
            "nodes": tree.nodes,
            "seconds": time.perf_counter() - start,
        })
    return out


#: MCTS presets the experiments compare: preset -> legend text.
MCTS_LABELS = {
    "uct": "without pruning (UCT, random rollouts)",
    "paper": "with pruning (paper: Theorems 1-2)",
    "default": "ours (bounds backed up, exact tail, greedy rollouts)",
}

#: Success criteria: name -> (row key set by :func:`judge`, legend text).
CRITERIA = {"move": ("optimal_move", "optimal first move"),
            "solution": ("solution_optimal", "solution value optimal (paper)")}


def instance_key(trial: dict[str, Any]) -> tuple:
    """What identifies a game instance inside a trial dict."""
    return (trial["map"], trial["agent"], trial["guard"], trial["T"], trial["P"])


def exact_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """Exact value of every first move of one instance (the reference MCTS is judged by)."""
    g = S.game(*instance_key(trial))
    start = time.perf_counter()
    values = S.first_move_values(g)
    return {"key": instance_key(trial),
            "values": {g.node_ids[a]: v for a, v in values.items()},
            "optimum": max(values.values()),
            "seconds": time.perf_counter() - start}


def mcts_trial(trial: dict[str, Any]) -> list[dict[str, Any]]:
    """One seeded MCTS run on one instance, observed at each budget in ``trial["budgets"]``."""
    g = S.game(*instance_key(trial))
    rows = mcts_checkpoints(g, trial["budgets"], preset=trial["preset"], seed=trial["seed"],
                            max_seconds=trial.get("max_seconds"))
    keep = {k: trial[k] for k in ("map", "agent", "guard", "T", "P", "preset", "seed")}
    return [{**keep, "instance": trial["instance"], **row} for row in rows]


def judge(rows: list[dict[str, Any]], exact: dict[tuple, dict[str, Any]]) -> None:
    """Mark each MCTS row with whether its first move is optimal and by how much it falls short
    (``gap``: optimum minus the chosen move's exact value), and whether the value of its
    principal variation equals the optimum (``solution_optimal``: the paper's criterion)."""
    for row in rows:
        ref = exact[instance_key(row)]
        value = ref["values"][row["first_move"]]
        tol = 1e-9 * max(1.0, abs(ref["optimum"]))
        row["gap"] = max(0.0, ref["optimum"] - value)
        row["optimal_move"] = bool(row["reached"] and row["gap"] <= tol)
        row["solution_optimal"] = bool(row["reached"]
                                       and abs(row["pv_value"] - ref["optimum"]) <= tol)


def wilson(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """95% Wilson score interval of a success fraction."""
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    denom = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * ((p * (1 - p) / trials + z * z / (4 * trials * trials)) ** 0.5) / denom
    lo = 0.0 if successes == 0 else max(0.0, min(p, centre - half))
    hi = 1.0 if successes == trials else min(1.0, max(p, centre + half))
    return lo, hi
