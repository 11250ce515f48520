"""Reading a chance tree (:mod:`.mcts_chance`) out as a :class:`~.result.SolveResult`: the
recommended first move, the value (the first move's estimate clipped into the root's proven
interval, its lower end raised by the walks' floors), the *most likely line* as principal
variation (each behaving guard on its most probable outcome), and the step-2 policy."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..game.behaviours import CHANCE, BehaviourState
from ..game.core import AGENT, GUARD
from .base import build_result
from .expectimax import team_order_pv
from .mcts_chance import ChanceNode, ChanceTree


def chosen_child(tree: ChanceTree, node: ChanceNode,
                 floors: dict | None = None) -> ChanceNode | None:
    """The mover's recommended child at a decision node: proven to reach a proven node's
    value, else proven at least as good as every sibling, else the most visited among the
    children the bounds do not exclude (ties: the better mean); ``floors``: proven lower
    bounds of agent moves beyond the tree's (:func:`walk_floor`). At a chance node: the most
    probable outcome (the first among equals)."""
    kids = node.children
    if not kids:
        return None
    if node.player == CHANCE:
        return kids[max(range(len(kids)), key=lambda j: (node.probs[j], -j))]
    if tree.proven(node):
        for k in kids:
            if tree.reaches(node, k):
                return k
    sign, eps, floors = (1.0 if node.player == AGENT else -1.0), tree.eps, floors or {}

    def worst(k: ChanceNode) -> float:  # the mover's proven guarantee from k
        return sign * ((floors.get(k, k.lower) if sign > 0 else k.upper) - k.edge_penalty)

    def best(k: ChanceNode) -> float:  # the most the mover may get from k
        return sign * ((k.upper if sign > 0 else k.lower) - k.edge_penalty)

    cut = max(worst(k) for k in kids)
    live = [k for k in kids if best(k) > cut + eps or worst(k) >= cut - eps]
    for k in live:
        if all(worst(k) >= best(o) - eps for o in kids if o is not k):
            return k
    return max(live, key=lambda k: (k.explore_count, sign * (k.mean() - k.edge_penalty)))


def moved(node: ChanceNode, kid: ChanceNode) -> int:
    """The move from ``node`` to its child ``kid``: the agent's new node or the mover's."""
    if node.state.turn == AGENT:
        return kid.state.agent
    return kid.state.guard[node.state.turn - GUARD]


def completion_move(tree: ChanceTree, state: BehaviourState) -> int:
    """A move past the tree's frontier: the most probable outcome at a chance node, a
    detecting move (else the first) for an adversary, and for the agent the move of most
    reward minus P times the chance that the step detects it."""
    game = tree.game
    player = AGENT if state.turn == AGENT else game.current_player(state)
    if player == CHANCE:
        return game.chance_outcomes(state)[0][0]
    moves = game.legal_moves(state)
    if player == GUARD:
        rows = game.guard_detect[state.turn - GUARD]
        return next((h for h in moves if rows[h][state.agent]), moves[0])
    value, apply = game.reward.value, game.apply
    return max(moves, key=lambda b: value((after := apply(state, b)).token)
               - tree.P * tree.step_chance(after))


def likely_line(tree: ChanceTree, first: ChanceNode | None) -> tuple[tuple[int, ...], float]:
    """The most likely line in play order (agent, behaving guards, adversaries per step) and
    its probability: each behaving guard on its most probable outcome, the agent and the
    adversaries on the tree's recommended moves (``first``: the root's), completed past the
    tree's frontier by :func:`completion_move`."""
    game, node = tree.game, tree.root
    state, line, chance = node.state, [], 1.0
    while not (state.turn == AGENT and state.t >= tree.T):
        kid = None
        if node is not None:
            kid = first if node is tree.root and first is not None else chosen_child(tree, node)
        move = moved(node, kid) if kid is not None else completion_move(tree, state)
        if state.turn != AGENT and game.current_player(state) == CHANCE:
            chance *= float(dict(game.chance_outcomes(state))[move])
        line.append(move)
        state, node = game.apply(state, move), kid
    return tuple(line), chance


def walk_floor(tree: ChanceTree, walk: Sequence[int]) -> float:
    """A proven lower bound on the expected value of the root's move to ``walk[1]``: what the
    agent secures by walking ``walk`` (T + 1 nodes, the start first) whatever happens. Its
    reward minus P times an upper bound on its expected detections: a step counts 1 when some
    adversary can stand on a node that sees the agent then, else the chance that a behaving
    guard does (each behaving guard's walk is a Markov chain over its node and memory once
    the agent's walk is fixed, and the guards move independently)."""
    game, state = tree.game, tree.root.state
    chains = {i: {(state.guard[i], state.memory[i]): 1.0} for i in game.behaving}
    reach = {i: {state.guard[i]} for i in game.adversaries}
    expected, token = 0.0, state.token
    for a in walk[1:]:
        token = game.reward.advance(token, a)
        missed = 1.0
        for i, chain in chains.items():
            rows, after, caught = game.guard_detect[i], {}, 0.0
            for (g, memory), p in chain.items():
                candidates, memory = game.intent(i, g, memory)
                q = p / len(candidates)
                for h in candidates:
                    seen = rows[h][a]
                    if seen:
                        caught += q
                    key = (h, (memory[0], a) if seen and game.alert[i]
                           and game.component[a] == game.component[h] else memory)
                    after[key] = after.get(key, 0.0) + q
            chains[i] = after
            missed *= 1.0 - caught
        sure = False
        for i, nodes in reach.items():
            sure = sure or any((tree.hits[i][g] >> a) & 1 for g in nodes)
            reach[i] = {h for g in nodes for h in game.moves[g]}
        expected += 1.0 if sure else 1.0 - missed
    return game.reward.value(token) - tree.P * expected


def walk_floors(tree: ChanceTree) -> dict[ChanceNode, float]:
    """Each root child's lower bound raised by :func:`walk_floor` of its most likely line's
    walk (the tree's own lower bounds back up from leaves that assume an agent gaining
    nothing more and detected at every step)."""
    out = {}
    for kid in tree.root.children or ():
        line, _ = likely_line(tree, kid)
        walk = [tree.root.state.agent, *line[::tree.game.team_size + 1]]
        out[kid] = max(kid.lower, walk_floor(tree, walk))
    return out


def second_moves(tree: ChanceTree, first: ChanceNode | None) -> dict[Any, int]:
    """The agent's recommended step-2 move after each step-1 outcome of the behaving guards
    the tree expanded (the adversaries on their recommended replies); key: the guard's node,
    or the guards' nodes against a team."""
    if first is None or tree.T < 2:
        return {}
    level, out = [first], {}
    while level:
        nxt = []
        for node in level:
            if node.state.turn == AGENT:
                kid = chosen_child(tree, node)
                if kid is not None:
                    g = node.state.guard
                    out[g if len(g) > 1 else g[0]] = kid.state.agent
            elif node.children:
                nxt.extend(node.children if node.player == CHANCE
                           else [chosen_child(tree, node)])
        level = nxt
    return out


def chance_result(solver: Any, tree: ChanceTree, seconds: float, interrupted: bool) -> Any:
    """The :class:`~.result.SolveResult` of a chance tree: the recommended first move, the
    value (the first move's estimate clipped into the root's proven interval; exact, and
    ``optimal``, when the interval has closed on a first move proven to reach it), the most
    likely line, the step-2 policy and the interval (``value_lower``/``value_upper``)."""
    game, root = tree.game, tree.root
    optimal = tree.settled() and not interrupted
    floors = {} if tree.proven(root) else walk_floors(tree)
    lower = max([root.lower, *floors.values()])
    first = chosen_child(tree, root, floors)
    if tree.proven(root):
        value = root.lower
    elif first is not None:
        value = min(max(first.mean() - first.edge_penalty, lower), root.upper)
    else:
        value = root.mean()
    line, chance = likely_line(tree, first)
    pv = team_order_pv(game, line)
    policy = second_moves(tree, first) if solver.want_policy else {}
    finite = _finite
    stats = {
        "iterations": tree.iterations,
        "rollouts": tree.rollouts,
        "value_estimate": value,
        "value_lower": finite(lower),
        "value_upper": finite(root.upper),
        "c": tree.c,
        "first_move": game.node_ids[pv[0]],
        "move_proven": first is not None and (
            tree.reaches(root, first) if tree.proven(root)
            else _dominates(tree, root, first, floors)),
        "root_children": [
            {"move": game.node_ids[k.state.agent], "visits": k.explore_count,
             "mean": finite(k.mean()), "lower": finite(floors.get(k, k.lower)),
             "upper": finite(k.upper)}
            for k in root.children or ()],
        "skipped_rules": list(tree.skipped),
        "chance_nodes": "sampled",
        "line_probability": chance,
        "readout": "MCTS samples the chance nodes; method minimax computes them",
        "options": {
            "transpositions": solver.options.transpositions, "tail": solver.options.tail,
            "rollout": solver.options.rollout, "epsilon": solver.options.epsilon,
            "order": solver.options.order, "ordering": solver.options.ordering,
        },
    }
    result = build_result(game, value, pv, tree.nodes, seconds, optimal, solver.name,
                          solver.prune, policy, interrupted, stats)
    if not optimal:
        result.value_lower, result.value_upper = stats["value_lower"], stats["value_upper"]
    if solver.keep_tree:
        result.tree = tree
    return result


def _dominates(tree: ChanceTree, node: ChanceNode, kid: ChanceNode, floors: dict) -> bool:
    """``kid``'s proven lower bound (``floors``' when higher) is at least every sibling's
    upper bound."""
    low = floors.get(kid, kid.lower) - kid.edge_penalty
    return all(low >= k.upper - k.edge_penalty - tree.eps
               for k in node.children if k is not kid)


def _finite(x: float) -> float | None:
    """JSON has no infinities: an unbounded side is reported as None."""
    return float(x) if math.isfinite(x) else None
