"""References and random instances shared by the test suite and the benchmark scripts.

Like ``numpy.testing``, this lives inside the package so that ``tests/`` and ``scripts/``
import one copy by its package name: no test module imports another, no script puts
``tests/`` on ``sys.path``, and a reference fixed here is fixed everywhere. No pipeline stage
imports it. Each reference shares no code with what it checks:

* the minimax references use only the game's public state interface (``initial_state``,
  ``legal_moves``, ``apply``, ``is_terminal``, ``returns``), never a solver;
  ``joint_minimax_value`` not even that: it plays joint guard moves from the raw tables, and
  ``expectimax_value`` expands the guards' behaviours from the raw tables and the semantics;
* ``grid_sees`` decides sight on a unit grid in exact rational arithmetic by walking the segment
  cell by cell (no shapely, no ray casting), a differential reference for the closed-space and
  pinch-point rules;
* random grids and free-point samples draw from the caller's ``numpy`` generator only, so a seed
  gives the same instance in a test and in a benchmark;
* :mod:`.real_plans` reads the real plans of ``tests/data/real`` without the loaders;
  :func:`plan_files` lists them (files, and IMDF folders as one plan).
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Callable, Hashable
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from shapely.geometry import Polygon, box

from ..floorplan import FloorPlan

AGENT = 0  # the game's player index of the agent (the maximiser)
CHANCE = -1  # the player index of a chance node (a guard following a behaviour)

#: Files beside the plans that are not plans themselves (sources, the images a YAML names).
_NOT_PLANS = {".md", ".pgm", ".png"}


def plan_files(folder: Path) -> list[Path]:
    """Every plan under ``folder`` (tests/data/real): files, and IMDF folders (holding a
    ``manifest.json``) as one plan, in sorted order."""
    plans = []
    for path in sorted(Path(folder).rglob("*")):
        if path.is_dir() and (path / "manifest.json").is_file():
            plans.append(path)
        elif (path.is_file() and path.suffix.lower() not in _NOT_PLANS
              and not (path.parent / "manifest.json").is_file()):
            plans.append(path)
    return plans

# ----------------------------------------------------------------------------- game values


def exact_values(game: Any) -> Callable[[Hashable], float]:
    """V(state): the plain minimax value of ``state``, its past detections included (the
    expectimax value when the game has chance nodes: the probability-weighted mean there).

    Memoised on the state itself, so it suits the small games of the tests (every state of the
    tree is kept); ``memo_minimax_value`` is the same recursion for larger games.
    """

    @functools.cache
    def value(state: Hashable) -> float:
        if game.is_terminal(state):
            return game.returns(state)
        player = game.current_player(state)
        if player == CHANCE:
            return sum(p * value(game.apply(state, m)) for m, p in game.chance_outcomes(state))
        vals = [value(game.apply(state, m)) for m in game.legal_moves(state)]
        return max(vals) if player == AGENT else min(vals)

    return value


def first_move_values(game: Any) -> tuple[dict, float]:
    """The exact value of each agent first move, and the game's value."""
    value = exact_values(game)
    s0 = game.initial_state()
    return {m: value(game.apply(s0, m)) for m in game.legal_moves(s0)}, value(s0)


def memo_minimax_value(game: Any) -> tuple[float, int]:
    """The game's minimax value and the number of memo entries, for games too big for
    ``exact_values``: the memo key (t, turn, agent, guard, seen bits) forgets past detections,
    which the recursion subtracts on the way down, so histories with equal seen sets share one
    entry. Needs a reward with ``seen_bits`` and ``value`` (the game's exploration rewards)."""
    reward, penalty = game.reward, game.penalty
    bits_of = reward.seen_bits
    memo: dict = {}

    def future(state) -> float:
        # value excluding past detections
        if game.is_terminal(state):
            return reward.value(state.token)
        key = (state.t, state.turn, state.agent, state.guard, bits_of(state.token))
        got = memo.get(key)
        if got is not None:
            return got
        maximise = game.current_player(state) == AGENT
        best = None
        for move in game.legal_moves(state):
            child = game.apply(state, move)
            v = future(child) - penalty * (child.detections - state.detections)
            if best is None or (v > best if maximise else v < best):
                best = v
        memo[key] = best
        return best

    return future(game.initial_state()), len(memo)


def joint_minimax_value(game: Any) -> float:
    """The game's value against its whole guard side by brute force over *joint* guard moves.

    Independent of the team game's sub-move play interface: it reads only the raw tables
    (``moves``, each guard's detection rows, the reward model) and, at every step, lets the agent
    pick a move and then the guards pick one joint move from the product of their move lists,
    the step detected when any guard's new node sees the agent (docs/semantics.md "Several
    guards"). Memoised on (t, agent, guards, reward token); for the tests' small games."""
    detects = getattr(game, "guard_detect", None) or (game.detect,)
    moves, reward, P, T = game.moves, game.reward, game.penalty, game.horizon

    @functools.cache
    def future(t: int, a: int, guards: tuple[int, ...], token: Hashable) -> float:
        if t == T:
            return reward.value(token)
        best = -math.inf
        for a2 in moves[a]:
            tok2 = reward.advance(token, a2)
            worst = math.inf
            for joint in itertools.product(*(moves[g] for g in guards)):
                seen = any(rows[g][a2] for rows, g in zip(detects, joint, strict=True))
                worst = min(worst, future(t + 1, a2, joint, tok2) - P * seen)
            best = max(best, worst)
        return best

    return future(0, game.agent_start, tuple(game.guard_starts), game.initial_token())


#: Teams of behaviours the property tests draw from (``random_behaviour_game``'s kinds): one
#: behaving guard alone, with an adversary, two behaviours, and all three kinds together.
BEHAVIOUR_MIXES: tuple[tuple[str, ...], ...] = (
    ("random",), ("patrol",), ("random", "adversary"), ("patrol", "adversary"),
    ("random", "patrol"), ("adversary", "random"), ("adversary", "patrol", "random"))


def expectimax_value(game: Any) -> float:
    """The expected value of a game with guard behaviours by brute force over *joint* moves.

    Independent of :class:`~roadmap_stealth.game.behaviours.BehaviourGame`'s play interface and
    of its move rules: it reads the raw tables (``moves``, each guard's detection rows, the
    reward model, the behaviours as given, routes as node labels) and applies
    docs/semantics.md "Guards with behaviours" itself: each step the agent picks a move, then
    every joint outcome of the behaving guards is weighed by its probability (the product of
    their uniform choices) and the adversaries answer it with the worst joint move. A guard's
    memory is (route index, chase target or None). Memoised; for the tests' small games."""
    moves, detects = game.moves, game.guard_detect
    reward, P, T = game.reward, game.penalty, game.horizon
    index = {v: i for i, v in enumerate(game.node_ids)}
    names = [b.name for b in game.behaviours]
    routes = [tuple(index[p] for p in b.route) if b.name == "patrol" else ()
              for b in game.behaviours]
    alert = [b.name != "adversary" and b.alert for b in game.behaviours]
    behaving = [i for i, name in enumerate(names) if name != "adversary"]
    adversaries = [i for i, name in enumerate(names) if name == "adversary"]

    @functools.cache
    def hops_to(target: int) -> dict[int, int]:
        dist, frontier = {target: 0}, [target]
        while frontier:
            nxt = []
            for u in frontier:
                for w in moves[u]:
                    if w not in dist:
                        dist[w] = dist[u] + 1
                        nxt.append(w)
            frontier = nxt
        return dist

    def outcomes(i: int, node: int, memory: tuple) -> list[tuple[int, float, tuple]]:
        step, chase = memory
        if chase == node:
            chase = None
        if chase is not None:
            target = chase
        elif names[i] == "patrol":
            if node == routes[i][step]:
                step = (step + 1) % len(routes[i])
            target = routes[i][step]
        else:
            target = None
        if target is None:
            options = list(moves[node])
        else:
            dist = hops_to(target)
            closest = min(dist[m] for m in moves[node])
            options = [m for m in moves[node] if dist[m] == closest]
        return [(m, 1.0 / len(options), (step, chase)) for m in options]

    @functools.cache
    def future(t: int, a: int, guards: tuple, memory: tuple, token: Hashable) -> float:
        if t == T:
            return reward.value(token)
        best = -math.inf
        for a2 in moves[a]:
            tok2 = reward.advance(token, a2)
            expected = 0.0
            for combo in itertools.product(*(outcomes(i, guards[i], memory[i])
                                             for i in behaving)):
                places, memo = list(guards), list(memory)
                prob = 1.0
                for i, (m, p, after) in zip(behaving, combo, strict=True):
                    places[i], memo[i], prob = m, after, prob * p
                worst = math.inf
                for joint in itertools.product(*(moves[guards[i]] for i in adversaries)):
                    for i, m in zip(adversaries, joint, strict=True):
                        places[i] = m
                    seen = [bool(detects[i][places[i]][a2]) for i in range(len(guards))]
                    later = tuple((memo[i][0], a2) if alert[i] and seen[i]
                                  and a2 in hops_to(places[i]) else memo[i]
                                  for i in range(len(guards)))
                    worst = min(worst, future(t + 1, a2, tuple(places), later, tok2)
                                - P * any(seen))
                expected += prob * worst
            best = max(best, expected)
        return best

    start_memory = tuple((0, None) for _ in game.guard_starts)
    return future(0, game.agent_start, tuple(game.guard_starts), start_memory,
                  game.initial_token())


def tree_nodes(root: Any) -> list:
    """Every node of a search tree reachable through ``children``, each once (transpositions
    make it a graph)."""
    seen, stack = {id(root): root}, [root]
    while stack:
        node = stack.pop()
        for kid in node.children or ():
            if id(kid) not in seen:
                seen[id(kid)] = kid
                stack.append(kid)
    return list(seen.values())


# ----------------------------------------------------------------------------- random plans


def grid_plan(free_cells: np.ndarray, name: str = "test grid") -> FloorPlan:
    """The plan whose free space is the union of the free unit cells (row 0 = north)."""
    h, w = free_cells.shape
    cells = [
        box(c, h - r - 1, c + 1, h - r) for r in range(h) for c in range(w) if free_cells[r, c]
    ]
    return FloorPlan(shapely.union_all(cells), name=name)


def random_grid(rng: np.random.Generator, h: int, w: int, blocked: float) -> np.ndarray:
    """An h x w boolean grid of free cells, each blocked with probability ``blocked`` (at least
    one cell free)."""
    cells = rng.random((h, w)) >= blocked
    if not cells.any():
        cells[0, 0] = True
    return cells


def cell_centres(free_cells: np.ndarray) -> np.ndarray:
    """The centres of the free cells of a grid, in plan coordinates (row 0 = north)."""
    h, _ = free_cells.shape
    r, c = np.nonzero(free_cells)
    return np.column_stack([c + 0.5, h - r - 0.5])


def random_holes_plan(rng: np.random.Generator, n_holes: int = 6) -> FloorPlan:
    """A random star-shaped room with random non-overlapping convex obstacles (general
    position)."""
    k = int(rng.integers(5, 12))
    ang = np.sort(rng.uniform(0, 2 * math.pi, k))
    rad = rng.uniform(4.0, 10.0, k)
    outer = Polygon(np.column_stack([rad * np.cos(ang), rad * np.sin(ang)]))
    if not outer.is_valid or outer.area < 1:
        outer = box(-5, -5, 5, 5)
    holes: list[Polygon] = []
    inner = outer.buffer(-0.3)
    for _ in range(n_holes * 5):
        if len(holes) == n_holes:
            break
        c = rng.uniform(-8, 8, 2)
        pts = c + rng.normal(0, 0.9, (int(rng.integers(3, 6)), 2))
        hole = shapely.convex_hull(shapely.multipoints(pts))
        if hole.geom_type != "Polygon" or hole.area < 0.05 or not inner.contains(hole):
            continue
        if all(hole.distance(other) > 0.05 for other in holes):
            holes.append(hole)
    free = Polygon(outer.exterior.coords, [h.exterior.coords for h in holes])
    return FloorPlan(free, name="random holes")


def sample_free(plan: FloorPlan, n: int, rng: np.random.Generator) -> np.ndarray:
    """n uniform random points of the free space (rejection sampling), as an (n, 2) array."""
    x0, y0, x1, y1 = plan.bounds
    out: list[np.ndarray] = []
    got = 0
    while got < n:
        pts = rng.uniform((x0, y0), (x1, y1), (2 * n, 2))
        pts = pts[shapely.contains_xy(plan.free, pts[:, 0], pts[:, 1])]
        out.append(pts)
        got += len(pts)
    return np.concatenate(out)[:n]


# ----------------------------------------------------------------------------- grid sight
def _free(cells: np.ndarray, col: int, row_from_south: int) -> bool:
    h, w = cells.shape
    if not (0 <= col < w and 0 <= row_from_south < h):
        return False
    return bool(cells[h - 1 - row_from_south, col])


def _point_closed_free(cells: np.ndarray, x: Fraction, y: Fraction) -> bool:
    """(x, y) lies in a closed free cell."""
    cols = [math.floor(x)] + ([math.floor(x) - 1] if x == math.floor(x) else [])
    rows = [math.floor(y)] + ([math.floor(y) - 1] if y == math.floor(y) else [])
    return any(_free(cells, c, r) for c in cols for r in rows)


def grid_sees(cells: np.ndarray, p, q) -> bool:
    """Exact reference: does p see q in the grid ``cells`` (closed free space, pinch rule)?"""
    px, py, qx, qy = (Fraction(float(v)) for v in (*p, *q))
    if not (_point_closed_free(cells, px, py) and _point_closed_free(cells, qx, qy)):
        raise ValueError("endpoint outside the free space")
    if (px, py) == (qx, qy):
        return True
    dx, dy = qx - px, qy - py
    # parameters where the segment meets a grid line
    ts = {Fraction(0), Fraction(1)}
    for a, d in ((px, dx), (py, dy)):
        if d != 0:
            lo, hi = sorted((a, a + d))
            for k in range(math.ceil(lo), math.floor(hi) + 1):
                ts.add((k - a) / d)
    ts = sorted(t for t in ts if 0 <= t <= 1)
    # every open piece between grid crossings must lie in the closed free space: test its middle
    for t0, t1 in zip(ts, ts[1:], strict=False):
        tm = (t0 + t1) / 2
        if not _point_closed_free(cells, px + tm * dx, py + tm * dy):
            return False
    # at lattice points strictly inside the segment: blocked cells on both sides -> pinch blocks
    for t in ts[1:-1]:
        x, y = px + t * dx, py + t * dy
        if x != math.floor(x) or y != math.floor(y):
            continue
        left = right = False
        for cx, cy in ((0, 0), (-1, 0), (-1, -1), (0, -1)):  # quadrants around (x, y)
            if _free(cells, int(x) + cx, int(y) + cy):
                continue
            sx, sy = 2 * cx + 1, 2 * cy + 1  # quadrant's bounding directions: (sx, 0), (0, sy)
            for bx, by in ((sx, 0), (0, sy)):
                side = dx * by - dy * bx
                left |= side > 0
                right |= side < 0
        if left and right:
            return False
    return True


def without_times(mission: dict[str, Any]) -> dict[str, Any]:
    """A mission's JSON (``MissionResult.to_json()``) without its timings, which differ from
    run to run: what two runs of the same mission must share."""
    data = {k: v for k, v in mission.items() if "seconds" not in k}
    data["steps"] = [{k: v for k, v in s.items() if k != "planning_seconds"}
                     for s in data["steps"]]
    return data
