"""Sweeps: one solve per candidate start, the other player's start fixed.

Two building-wide questions, each many independent solves of one built game:

* **guard placement** (``vary="guard"``, the agent's start fixed): each candidate post's value is
  the agent's optimal value against a guard starting there; the best post is the *lowest* value
  (where a scout learns the least);
* **exposure** (``vary="agent"``, the guard's start fixed): each candidate start's value, area and
  detections; the best start is the *highest* value (where a scout is safest and sees most).

Either question also has a team form (docs/semantics.md "Several guards"): guard placement with
guards already posted (each candidate is the post of *one more* guard: where should the next
guard stand?) and exposure against a whole team; :func:`place` posts K guards greedily, each at
the best post given the ones before. A one-guard sweep is the game against one guard.

The game is built once (:func:`sweep_game`: visibility, detections, the seen-area arrangement, the
detection tables); each candidate only re-starts it, so a sweep costs one build plus one search
per candidate. :func:`sweep` takes that built game and a :class:`SweepSpec`. The searches go
through an executor (:mod:`roadmap_stealth.executors`: a local process pool or Ray), which ships
the built game once per worker, never once per candidate.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import networkx as nx
import numpy as np

from .errors import GameError, InputError, SolverError
from .executors import make_executor
from .game.behaviours import Adversary, Patrol, RandomWalk
from .game.build import GameOptions, build_game, guard_names, guard_start_list
from .game.protocol import GameProtocol
from .guards import behaving_game
from .search import check_tree, exact_method, solve, solver_class
from .search.base import check_seed, has_behaviours
from .sweep_results import COLUMNS, EXPECTED_COLUMNS, SweepResult, SweepRow  # noqa: F401

VARY = ("guard", "agent")


def best_play(game: Any, result: SweepResult, options: dict[str, Any] | None = None,
              seed: int = 0) -> Any:
    """The solve of the best candidate, with its principal variation (a sweep keeps only each
    candidate's numbers): the same method, options and seed as its row, so the same value."""
    if result.best is None:
        return None
    node = result.best.node
    if result.vary == "agent":
        game = covering(game, [node])
    return _solve_from(game, result.vary, node, result.method, options or {},
                       candidate_seed(seed, node))


# ----- candidates ------------------------------------------------------------------------------
def spread_sample(positions: Sequence[Sequence[float]], nodes: Sequence[int], count: int,
                  seed: int = 0) -> list[int]:
    """``count`` of ``nodes`` spread over the plan: a seeded first node, then each next the one
    farthest (straight-line) from those chosen so far (ties: the lowest node). Sorted."""
    nodes = sorted(nodes)
    if count >= len(nodes):
        return nodes
    pts = np.array([positions[v] for v in nodes], dtype=float)
    first = int(np.random.default_rng(seed).integers(len(nodes)))
    chosen = [first]
    gap = np.hypot(*(pts - pts[first]).T)
    for _ in range(count - 1):
        nxt = int(np.argmax(gap))  # argmax returns the first maximum: the lowest node
        chosen.append(nxt)
        gap = np.minimum(gap, np.hypot(*(pts - pts[nxt]).T))
    return sorted(nodes[i] for i in chosen)


def choose_candidates(game: GameProtocol, vary: str, candidates: str | int | Sequence[int] = "all",
                      seed: int = 0) -> tuple[list[int], list[str]]:
    """Candidate nodes for the moving player and notes on what was left out.

    ``"all"``: every node in the fixed player's connected component (elsewhere the two players
    could never meet; against a team, in some fixed guard's component); an int N: a seeded,
    spread-out sample of N of those; a sequence: those node indices. Nodes with no legal move
    (staying off, no edges) are left out.
    """
    fixed = [game.agent_start] if vary == "guard" else list(fixed_guards(game, vary))
    index = _index_graph(game)
    component = sorted(set().union(*(nx.node_connected_component(index, v) for v in fixed)))
    notes = []
    usable = [v for v in component if game.moves[v]]
    if len(usable) < game.n:
        notes.append(f"{game.n - len(usable)} of {game.n} nodes are not candidates (another "
                     "connected component than the fixed start, or no legal move)")
    if isinstance(candidates, str):
        if candidates != "all":
            raise InputError(f"candidates must be 'all' or a count, got {candidates!r}")
        return usable, notes
    if isinstance(candidates, int | np.integer) and not isinstance(candidates, bool):
        if candidates < 1:
            raise InputError(f"the candidate count must be at least 1, got {candidates}")
        if candidates > len(usable):
            notes.append(f"asked for {candidates} candidates, the graph has {len(usable)}: "
                         "all of them")
        return spread_sample(game.positions, usable, int(candidates), seed), notes
    chosen = sorted({int(v) for v in candidates})
    if not chosen:
        raise InputError("no candidate nodes given")
    bad = [v for v in chosen if v not in set(usable)]
    if bad:
        raise InputError(f"candidate nodes {bad[:5]} are not usable starts (not nodes of the "
                         "fixed start's component, or without a legal move)")
    return chosen, notes


def team_of(game: GameProtocol) -> bool:
    """Whether ``game`` is played against a team (its guard side is a tuple of starts)."""
    return getattr(game, "team_size", 1) > 1


def fixed_guards(game: GameProtocol, vary: str) -> tuple[int, ...]:
    """The guards a sweep keeps where they are: every guard for exposure; for guard placement
    all but the last, whose post is the candidate (none against one guard)."""
    starts = tuple(game.guard_starts) if team_of(game) else (game.guard_start,)
    return starts if vary == "agent" else starts[:-1]


def _starts(game: GameProtocol, vary: str, node: int) -> tuple[int, Any]:
    """(agent, guard) starts of the candidate ``node``: the other starts kept."""
    if vary == "agent":
        return node, (game.guard_starts if team_of(game) else game.guard_start)
    return game.agent_start, ((*fixed_guards(game, vary), node) if team_of(game) else node)


def _index_graph(game: GameProtocol) -> nx.Graph:
    graph = nx.Graph()
    graph.add_nodes_from(range(game.n))
    graph.add_edges_from((u, v) for u, moves in enumerate(game.moves) for v in moves if u != v)
    return graph


# ----- the game, built once --------------------------------------------------------------------
def restart(game: GameProtocol, *, agent: int, guard: int | Sequence[int]) -> GameProtocol:
    """``game`` from other starts (node indices; ``guard``: one per guard of a team game),
    sharing every table (:meth:`~roadmap_stealth.game.StealthGame.with_starts`).

    GameError when the seen-area arrangement lacks a node the agent could reach from ``agent``
    and cannot compute it (see :func:`covering`)."""
    ids = game.node_ids
    guards = ids[guard] if isinstance(guard, int | np.integer) else [ids[g] for g in guard]
    if has_behaviours(game) and not isinstance(guards, list):
        guards = [guards]  # its states hold every guard's node in a tuple
    out = game.with_starts(agent=ids[agent], guard=guards)
    missing = _uncovered(out, out.agent_reachable)
    if missing:
        raise GameError(f"the game has no visibility polygons for nodes {missing[:5]}, which an "
                        f"agent starting on node {agent} can reach; cover every candidate start "
                        "first (sweeps.covering)")
    return out


def covering(game: GameProtocol, agent_starts: Sequence[int]) -> GameProtocol:
    """``game``, or the same game whose seen-area arrangement also covers every node an agent
    starting on one of ``agent_starts`` can reach: one arrangement for all of them, instead of
    one per start (a game overlays only the polygons its own agent reaches). GameError when the
    game cannot compute the missing polygons."""
    needed = sorted(set(game.visited).union(*(game.balls[game.horizon][s]
                                              for s in agent_starts)))
    if not _uncovered(game, needed):
        return game
    ids = game.node_ids
    if getattr(game, "cover", None) is not None:
        wide = game.with_starts(visited=[ids[v] for v in needed])  # computes the missing ones
        game = wide.with_starts(visited=[ids[v] for v in game.visited])
    missing = _uncovered(game, needed)
    if missing:
        raise GameError(f"the game has no visibility polygons for nodes {missing[:5]}, which "
                        "candidate agent starts can reach; build it on a floor plan or with "
                        "every polygon (PolygonCover)")
    return game


def _uncovered(game: GameProtocol, nodes: Sequence[int]) -> list[int]:
    """Nodes whose visibility the arrangement lacks (no region bits, yet a non-empty or unknown
    polygon)."""
    arrangement = getattr(game, "arrangement", None)
    if arrangement is None:
        return []  # a reward without seen areas: nothing to cover
    polygons = getattr(game, "polygons", None)
    bits = arrangement.node_bits
    return [v for v in nodes if not bits[v] and (
        polygons is None or polygons[v] is None or not polygons[v].is_empty)]


def sweep_game(plan: Any, graph: nx.Graph, vary: str, fixed: Any, horizon: int, penalty: float,
               options: GameOptions | None = None, guards: Sequence[Any] = (),
               behaviours: Sequence[Any] | None = None) -> GameProtocol:
    """The game a sweep re-starts, built once on ``plan`` and ``graph``: every player on
    ``fixed`` (a point, snapped as for ``solve``, or a node; for exposure also a sequence of
    guard starts, a team), the fixed starts' snaps kept in ``game.build_info.snaps``.
    ``guards``: for guard placement, the guards already posted (starts as ``fixed``): the game
    is then against them and one more guard, the candidate. ``options``: a
    :class:`~roadmap_stealth.game.GameOptions` (its ``guard_range``: one for every guard, or one
    per guard, the posted ones first and the candidate's last). ``behaviours``: the guards'
    (docs/behaviours.md), one for every guard or one per guard in the same order (a patrol's
    route in points or node indices, snapped as the starts); values are then expected values
    (:func:`sweep` lets a posted candidate hunt or walk at random, not patrol)."""
    _check_vary(vary)
    guards = list(guards)
    if guards and vary != "guard":
        raise InputError("guards already posted apply to guard placement (vary='guard'); "
                         "for exposure against a team give every guard start as fixed",
                         "guards")
    if guards:
        options = _posted_options(options or GameOptions(), len(guards), 1)
    team = [*guards, fixed] if guards else fixed
    agent = fixed if vary == "guard" else guard_start_list(fixed)[0]  # a stand-in for exposure
    if vary == "agent" and len(guard_start_list(fixed)) > 1:  # the stand-in meets no guard:
        options = replace(options or GameOptions(), allow_disconnected=True)  # each its own part
    game = build_game(plan, graph, agent, team, horizon, penalty, options)
    snaps = game.build_info.snaps
    if vary == "guard":
        keep = ["agent", *guard_names(len(guards) + 1)[:len(guards)]]
    else:
        keep = [name for name in snaps if name != "agent"]
    game.build_info = replace(game.build_info, snaps={name: snaps[name] for name in keep})
    if behaviours is None:
        return game
    return behaving_game(game, _each_guard(behaviours, game.team_size), plan,
                         (options or GameOptions()).snap_tolerance)


def _check_posted(behaviour: Any) -> None:
    """A posted guard may hunt or walk at random; a patrol's route, not its post, would decide
    where it walks (InputError)."""
    if isinstance(behaviour, Patrol):
        raise InputError("the posted guard cannot patrol: its route, not its post, would "
                         "decide where it walks; give it adversary or random", "behaviours")


def _each_guard(behaviours: Any, k: int) -> list[Any]:
    """One behaviour per guard of ``k``, from one for all or one per guard."""
    items = [behaviours] if isinstance(behaviours, Adversary | RandomWalk | Patrol) else list(
        behaviours)
    if len(items) not in (1, k):
        raise InputError(f"give one behaviour for every guard or one per guard ({k}), got "
                         f"{len(items)}", "behaviours")
    return items * k if len(items) == 1 else items


def _check_vary(vary: str) -> None:
    if vary not in VARY:
        raise InputError(f"vary must be 'guard' (guard placement) or 'agent' (exposure), "
                         f"got {vary!r}")


# ----- one candidate (runs in a worker) --------------------------------------------------------
def solve_candidate(trial: dict[str, Any], game: GameProtocol) -> tuple:
    """Solve ``game`` with the trial's candidate as the varying player's start; a row tuple."""
    node = trial["node"]
    result = _solve_from(game, trial["vary"], node, trial["method"], trial["options"],
                         trial.get("seed"))
    x, y = game.positions[node] if game.positions[node] is not None else (None, None)
    stats = result.stats
    if getattr(game, "behaviours", None) is not None:  # expected values (None: not read out)
        return (node, x, y, float(result.value), stats.get("expected_area"),
                stats.get("expected_detections"), bool(result.optimal),
                stats.get("detection_probability"))
    return (node, x, y, float(result.value), result.area, int(result.detections),
            bool(result.optimal))


def _solve_from(game: GameProtocol, vary: str, node: int, method: str,
                options: Mapping[str, Any], seed: int | None) -> Any:
    """Solve ``game`` with ``node`` as the ``vary`` player's start (the other player's kept),
    its solver seeded with ``seed`` unless None."""
    agent, guard = _starts(game, vary, node)
    started = restart(game, agent=agent, guard=guard)
    options = dict(options)
    if seed is not None:
        options["seed"] = seed
    return solve(started, method, policy=False, **options)


def candidate_seed(seed: int, node: int) -> int:
    """An independent, reproducible stream per candidate (MCTS, random orders)."""
    return int(np.random.SeedSequence([seed, node]).generate_state(1)[0])


# ----- the sweep -------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepSpec:
    """What to sweep: the ``vary`` player (``"guard"``: guard placement, ``"agent"``:
    exposure), its ``candidates`` (``"all"``, a count N of spread-out nodes, or node indices,
    see :func:`choose_candidates`), the solver ``method`` and its ``solver_options`` (to
    ``solve``: prune, order, budgets, MCTS iterations, ...), and ``seed``, which seeds the
    candidate sample and each candidate's solver. Checked when made."""

    vary: str
    candidates: str | int | Sequence[int] = "all"
    method: str = "minimax"
    solver_options: Mapping[str, Any] | None = None
    seed: int = 0

    def __post_init__(self) -> None:
        _check_vary(self.vary)
        check_seed(self.seed)


def sweep(game: GameProtocol, spec: SweepSpec, *, executor: Any = "local",
          workers: int | None = None, progress: bool = False) -> SweepResult:
    """Solve the built ``game`` once per candidate start of ``spec.vary``; rows and the best.

    The fixed player's start and the previously visited nodes of ``game`` are kept (build it
    with :func:`sweep_game`); for exposure its arrangement is extended to every node a candidate
    agent reaches, see :func:`covering`. ``executor``: ``"local"`` (a process pool of
    ``workers``), ``"ray"``, or an executor object with ``map``
    (:mod:`roadmap_stealth.executors`). Ctrl-C returns the finished rows with
    ``complete=False``.
    """
    vary = spec.vary
    solver = solver_class(exact_method(game, spec.method))
    solver.check_team(getattr(game, "team_size", 1))  # before any work
    if has_behaviours(game) and not solver.supports_chance:
        raise SolverError(f"method {spec.method} does not solve games with guard behaviours; "
                          "use minimax (exact expectimax)", "method")
    if vary == "guard" and has_behaviours(game):
        _check_posted(game.behaviours[-1])
    nodes, notes = choose_candidates(game, vary, spec.candidates, spec.seed)
    if vary == "agent":
        game = covering(game, nodes)
    _prepare_evasion(game)  # computed once here, shipped with the game (games pickle whole)
    options = dict(spec.solver_options or {})
    notes += _tree_notes(game, spec.method, options)
    trials = [{"node": v, "vary": vary, "method": spec.method, "options": options,
               "seed": candidate_seed(spec.seed, v)} for v in nodes]
    finished: dict[int, tuple] = {}
    runner, owned = _executor(executor, workers)
    complete = True
    try:
        runner.map(solve_candidate, trials, desc=f"sweep ({vary})", progress=progress,
                   shared=game, on_result=lambda i, row: finished.__setitem__(i, row))
    except KeyboardInterrupt:
        complete = False
    finally:
        if owned:
            runner.close()
    rows = [SweepRow(*finished[i]) for i in sorted(finished)]
    return SweepResult(
        vary=vary, rows=rows, best=best_row(rows, vary), fixed=_fixed(game, vary),
        candidates=nodes, horizon=game.horizon, penalty=game.penalty, method=spec.method,
        complete=complete, notes=notes, plan=getattr(game.build_info, "plan", None),
        guard_behaviours=([b.name for b in game.behaviours] if has_behaviours(game) else None))


def place(plan: Any, graph: nx.Graph, agent: Any, count: int, horizon: int, penalty: float,
          spec: SweepSpec, options: GameOptions | None = None, guards: Sequence[Any] = (),
          behaviours: Sequence[Any] | None = None, *, executor: Any = "local",
          workers: int | None = None, progress: bool = False) -> tuple[SweepResult, GameProtocol]:
    """Post ``count`` guards greedily against the agent starting on ``agent``: round k sweeps
    the post of one more guard (``spec``, ``vary="guard"``) against ``guards`` (already
    posted, kept) and the k - 1 guards posted so far, and posts the best candidate.

    Returns the last round's sweep with ``posts`` (the best of each round: the value after
    posting it and the ones before) and ``rounds``, and the game it re-started (for
    :func:`best_play`). ``fixed`` is the first round's (the given guards only). Each round
    builds its game (the team grows by one guard); one executor serves every round. Ctrl-C
    stops at the round under way (``complete=False``, the posts finished so far).
    ``options.guard_range`` and ``behaviours`` (see :func:`sweep_game`): one for every guard,
    or one per given guard and one for the posted guards."""
    if spec.vary != "guard":
        raise InputError("placement posts guards: it varies the guard (vary='guard')", "vary")
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
        raise InputError(f"must be a positive integer, got {count!r}", "place")
    options = options or GameOptions()
    guards = list(guards)
    solver_class(spec.method).check_team(len(guards) + int(count))  # the last round's team
    if behaviours is not None:  # the posted guards' behaviour repeated, checked up front
        behaviours = _each_guard(behaviours, len(guards) + 1)
        _check_posted(behaviours[-1])
    runner, owned = _executor(executor, workers)
    rounds: list[SweepResult] = []
    try:
        for k in range(int(count)):
            game = sweep_game(plan, graph, "guard", agent, horizon, penalty,
                              _posted_options(options, len(guards), k + 1),
                              guards=[*guards, *((r.best.x, r.best.y) for r in rounds)],
                              behaviours=None if behaviours is None
                              else [*behaviours[:len(guards)], *behaviours[-1:] * (k + 1)])
            rounds.append(sweep(game, spec, executor=runner, progress=progress))
            if not rounds[-1].complete or rounds[-1].best is None:
                break
    finally:
        if owned:
            runner.close()
    posts = [r.best for r in rounds if r.complete and r.best is not None]
    notes = list(dict.fromkeys(text for r in rounds for text in r.notes))
    last = replace(rounds[-1], fixed=rounds[0].fixed, posts=posts, rounds=rounds, notes=notes,
                   complete=all(r.complete for r in rounds))
    return last, game


def _posted_options(options: GameOptions, given: int, posted: int) -> GameOptions:
    """``options`` for ``given`` guards and ``posted`` more: per-guard ranges (one per given
    guard and one for the posted ones) repeat the posted guards' range."""
    ranges = options.guard_range
    if not isinstance(ranges, tuple):
        return options
    if len(ranges) != given + 1:
        raise InputError(f"{len(ranges)} guard ranges for {given} given guard"
                         f"{'s' if given != 1 else ''} and the posted ones: give one range for "
                         "every guard, or one per given guard and one for the posted guards",
                         "guard_range")
    return replace(options, guard_range=ranges[:given] + ranges[given:] * posted)


def _prepare_evasion(game: GameProtocol) -> None:
    """Every guard kind's hide-and-seek tables, before the game is shipped to the workers."""
    if team_of(game):
        for kind in range(len(game.kind_detect)):
            game.kind_evasion_tables(kind)
    else:
        game.evasion_tables()


def _fixed(game: GameProtocol, vary: str) -> dict[str, Any]:
    """What the sweep keeps fixed: the player, its node and position; against a team also
    ``guards``, the fixed guards' nodes and positions (for exposure, the whole team)."""
    def where(v: int) -> dict[str, Any]:
        return {"node": v, "position": list(game.positions[v] or ())}

    if not team_of(game):
        return {"player": "agent" if vary == "guard" else "guard",
                **where(game.agent_start if vary == "guard" else game.guard_start)}
    guards = [where(g) for g in fixed_guards(game, vary)]
    if vary == "guard":
        return {"player": "agent", **where(game.agent_start), "guards": guards}
    return {"player": "guards", "guards": guards}


def _tree_notes(game: GameProtocol, method: str, options: dict[str, Any]) -> list[str]:
    """Refuse up front (SolverError) a method whose tree cannot finish, as ``solve`` would for
    every candidate; a note when it may take long (the fixed start's tree stands for all)."""
    advice = check_tree(game, method, max_nodes=options.get("max_nodes"),
                        max_seconds=options.get("max_seconds"),
                        iterations=options.get("iterations"))
    return [f"{advice} (per candidate)"] if advice else []


def best_row(rows: Sequence[SweepRow], vary: str) -> SweepRow | None:
    """The lowest value (guard placement) or the highest (exposure); ties: the lowest node."""
    if not rows:
        return None
    sign = 1.0 if vary == "guard" else -1.0
    return min(rows, key=lambda r: (sign * r.value, r.node))


def _executor(executor: Any, workers: int | None):
    if isinstance(executor, str):
        return make_executor(executor, workers), True
    return executor, False
