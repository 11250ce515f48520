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

import csv
import io
import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import networkx as nx
import numpy as np

from .errors import GameError, InputError
from .executors import make_executor
from .game.build import GameOptions, build_game, guard_names, guard_start_list
from .game.protocol import GameProtocol
from .search import check_tree, solve, solver_class
from .search.base import check_seed
from .viewer import sweep_svg

VARY = ("guard", "agent")

#: Columns of sweep.csv, in order.
COLUMNS = ("node", "x", "y", "value", "area", "detections", "optimal")


@dataclass(frozen=True)
class SweepRow:
    """One candidate's answer: the game value with that start, and the principal variation's
    seen area and detections (``optimal``: proven, not cut by a budget)."""

    node: int
    x: float | None
    y: float | None
    value: float
    area: float | None
    detections: int
    optimal: bool


@dataclass
class SweepResult:
    """A finished (or interrupted) sweep: rows in candidate order and the best row.

    ``fixed``: the fixed player's node and position (against a team, ``guards``: the fixed
    guards'); ``complete`` is False when Ctrl-C stopped the sweep (``rows`` then holds the
    candidates finished so far, ``best`` the best of them). A greedy placement
    (:func:`place`) is its last round's sweep, with ``posts``: each round's best post in order
    (its value: the game's after posting it and the ones before), and ``rounds``: every
    round's sweep.
    """

    vary: str
    rows: list[SweepRow]
    best: SweepRow | None
    fixed: dict[str, Any]
    candidates: list[int]
    horizon: int
    penalty: float
    method: str
    complete: bool = True
    notes: list[str] = field(default_factory=list)
    #: the plan the sweep ran on (plan frame), for pictures
    plan: Any = field(default=None, repr=False, compare=False)
    posts: list[SweepRow] = field(default_factory=list)
    rounds: list[SweepResult] = field(default_factory=list, repr=False)

    def _repr_svg_(self) -> str | None:
        """The heat map, for notebooks (None without a plan to draw it on)."""
        return sweep_svg(self)

    def in_file_frame(self, plan: Any) -> SweepResult:
        """The same result with positions in the plan file's own coordinates (longitude/latitude
        for a geographic file; itself when the plan has no separate frame)."""
        if getattr(plan, "frame", None) is None:
            return self
        rows, posts = _rows_in_file_frame(plan, self.rows), _rows_in_file_frame(plan, self.posts)
        fixed = _where_in_file_frame(plan, self.fixed)
        if "guards" in fixed:
            fixed["guards"] = [_where_in_file_frame(plan, g) for g in fixed["guards"]]
        best = None if self.best is None else next(r for r in rows if r.node == self.best.node)
        return replace(self, rows=rows, best=best, fixed=fixed, posts=posts,
                       rounds=[r.in_file_frame(plan) for r in self.rounds])

    def records(self) -> np.recarray:
        """The rows as a numpy record array (one field per column of sweep.csv)."""
        dtype = [("node", int), ("x", float), ("y", float), ("value", float), ("area", float),
                 ("detections", int), ("optimal", bool)]
        values = [tuple(_nan(getattr(r, c)) for c in COLUMNS) for r in self.rows]
        return np.rec.array(np.array(values, dtype=dtype))

    def to_json(self) -> dict[str, Any]:
        """``{"vary", "rows", "best", ...}``, JSON-ready (a placement adds ``posts`` and
        ``rounds``, each round's sweep without its own posts)."""
        data = {
            "vary": self.vary,
            "rows": [asdict(r) for r in self.rows],
            "best": asdict(self.best) if self.best is not None else None,
            "fixed": self.fixed,
            "horizon": self.horizon,
            "penalty": self.penalty,
            "method": self.method,
            "candidates": len(self.candidates),
            "solved": len(self.rows),
            "complete": self.complete,
            "notes": list(self.notes),
        }
        if self.posts:
            data["posts"] = [asdict(r) for r in self.posts]
            data["rounds"] = [r.to_json() for r in self.rounds]
        return data

    def csv_text(self) -> str:
        """sweep.csv's text: the header and one row per candidate; floats in shortest
        round-trip form, so equal answers give byte-identical files. An interrupted sweep
        starts with a ``# incomplete`` comment line."""
        out = io.StringIO()
        if not self.complete:
            out.write(f"# incomplete: {len(self.rows)} of {len(self.candidates)} candidates "
                      "solved (interrupted)\n")
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(COLUMNS)
        for row in self.rows:
            writer.writerow([_cell(getattr(row, c)) for c in COLUMNS])
        return out.getvalue()

    def posts_csv_text(self) -> str:
        """placement.csv's text: one row per post, in posting order (``post`` 1..K, then the
        columns of sweep.csv: the post's node and position, the value after posting it)."""
        out = io.StringIO()
        if not self.complete:
            out.write(f"# incomplete: {len(self.posts)} posts (interrupted)\n")
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(("post", *COLUMNS))
        for k, row in enumerate(self.posts, start=1):
            writer.writerow([k, *(_cell(getattr(row, c)) for c in COLUMNS)])
        return out.getvalue()


def _rows_in_file_frame(plan: Any, rows: Sequence[SweepRow]) -> list[SweepRow]:
    """``rows`` with their positions in the plan file's coordinates."""
    located = [r for r in rows if r.x is not None]
    xy = plan.to_file([(r.x, r.y) for r in located]) if located else []
    moved = {r.node: (float(x), float(y)) for r, (x, y) in zip(located, xy, strict=True)}
    return [replace(r, x=moved[r.node][0], y=moved[r.node][1]) if r.node in moved else r
            for r in rows]


def _where_in_file_frame(plan: Any, where: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``where`` (a node and its ``position``) in the plan file's coordinates."""
    where = dict(where)
    if where.get("position"):
        where["position"] = [float(c) for c in plan.to_file([where["position"]])[0]]
    return where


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


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def _nan(value: Any) -> Any:
    return math.nan if value is None else value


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
               options: GameOptions | None = None, guards: Sequence[Any] = ()) -> GameProtocol:
    """The game a sweep re-starts, built once on ``plan`` and ``graph``: every player on
    ``fixed`` (a point, snapped as for ``solve``, or a node; for exposure also a sequence of
    guard starts, a team), the fixed starts' snaps kept in ``game.build_info.snaps``.
    ``guards``: for guard placement, the guards already posted (starts as ``fixed``): the game
    is then against them and one more guard, the candidate. ``options``: a
    :class:`~roadmap_stealth.game.GameOptions` (its ``guard_range``: one for every guard, or one
    per guard, the posted ones first and the candidate's last)."""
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
    return game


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
    solver_class(spec.method).check_team(getattr(game, "team_size", 1))  # before any work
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
        complete=complete, notes=notes, plan=getattr(game.build_info, "plan", None))


def place(plan: Any, graph: nx.Graph, agent: Any, count: int, horizon: int, penalty: float,
          spec: SweepSpec, options: GameOptions | None = None, guards: Sequence[Any] = (), *,
          executor: Any = "local", workers: int | None = None,
          progress: bool = False) -> tuple[SweepResult, GameProtocol]:
    """Post ``count`` guards greedily against the agent starting on ``agent``: round k sweeps
    the post of one more guard (``spec``, ``vary="guard"``) against ``guards`` (already
    posted, kept) and the k - 1 guards posted so far, and posts the best candidate.

    Returns the last round's sweep with ``posts`` (the best of each round: the value after
    posting it and the ones before) and ``rounds``, and the game it re-started (for
    :func:`best_play`). ``fixed`` is the first round's (the given guards only). Each round
    builds its game (the team grows by one guard); one executor serves every round. Ctrl-C
    stops at the round under way (``complete=False``, the posts finished so far).
    ``options.guard_range``: one for every guard, or one per given guard and one for the
    posted guards."""
    if spec.vary != "guard":
        raise InputError("placement posts guards: it varies the guard (vary='guard')", "vary")
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
        raise InputError(f"must be a positive integer, got {count!r}", "place")
    options = options or GameOptions()
    guards = list(guards)
    solver_class(spec.method).check_team(len(guards) + int(count))  # the last round's team
    runner, owned = _executor(executor, workers)
    rounds: list[SweepResult] = []
    try:
        for k in range(int(count)):
            game = sweep_game(plan, graph, "guard", agent, horizon, penalty,
                              _posted_options(options, len(guards), k + 1),
                              guards=[*guards, *((r.best.x, r.best.y) for r in rounds)])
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
