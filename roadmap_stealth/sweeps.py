"""Sweeps: one solve per candidate start, the other player's start fixed.

Two building-wide questions, each many independent solves of one built game:

* **guard placement** (``vary="guard"``, the agent's start fixed): each candidate post's value is
  the agent's optimal value against a guard starting there; the best post is the *lowest* value
  (where a scout learns the least);
* **exposure** (``vary="agent"``, the guard's start fixed): each candidate start's value, area and
  detections; the best start is the *highest* value (where a scout is safest and sees most).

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
from .game.build import GameOptions, build_game
from .game.protocol import GameProtocol
from .search import check_tree, solve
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

    ``fixed``: the fixed player's node and position; ``complete`` is False when Ctrl-C stopped
    the sweep (``rows`` then holds the candidates finished so far, ``best`` the best of them).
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

    def _repr_svg_(self) -> str | None:
        """The heat map, for notebooks (None without a plan to draw it on)."""
        return sweep_svg(self)

    def in_file_frame(self, plan: Any) -> SweepResult:
        """The same result with positions in the plan file's own coordinates (longitude/latitude
        for a geographic file; itself when the plan has no separate frame)."""
        if getattr(plan, "frame", None) is None:
            return self
        located = [r for r in self.rows if r.x is not None]
        xy = plan.to_file([(r.x, r.y) for r in located]) if located else []
        moved = {r.node: (float(x), float(y)) for r, (x, y) in zip(located, xy, strict=True)}
        rows = [replace(r, x=moved[r.node][0], y=moved[r.node][1]) if r.node in moved else r
                for r in self.rows]
        fixed = dict(self.fixed)
        if fixed.get("position"):
            fixed["position"] = [float(c) for c in plan.to_file([fixed["position"]])[0]]
        best = None if self.best is None else next(r for r in rows if r.node == self.best.node)
        return replace(self, rows=rows, best=best, fixed=fixed)

    def records(self) -> np.recarray:
        """The rows as a numpy record array (one field per column of sweep.csv)."""
        dtype = [("node", int), ("x", float), ("y", float), ("value", float), ("area", float),
                 ("detections", int), ("optimal", bool)]
        values = [tuple(_nan(getattr(r, c)) for c in COLUMNS) for r in self.rows]
        return np.rec.array(np.array(values, dtype=dtype))

    def to_json(self) -> dict[str, Any]:
        """``{"vary", "rows", "best", ...}``, JSON-ready."""
        return {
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
    could never meet); an int N: a seeded, spread-out sample of N of those; a sequence: those
    node indices. Nodes with no legal move (staying off, no edges) are left out.
    """
    fixed = game.agent_start if vary == "guard" else game.guard_start
    component = sorted(nx.node_connected_component(_index_graph(game), fixed))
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


def _index_graph(game: GameProtocol) -> nx.Graph:
    graph = nx.Graph()
    graph.add_nodes_from(range(game.n))
    graph.add_edges_from((u, v) for u, moves in enumerate(game.moves) for v in moves if u != v)
    return graph


# ----- the game, built once --------------------------------------------------------------------
def restart(game: GameProtocol, *, agent: int, guard: int) -> GameProtocol:
    """``game`` from other starts (node indices), sharing every table
    (:meth:`~roadmap_stealth.game.StealthGame.with_starts`).

    GameError when the seen-area arrangement lacks a node the agent could reach from ``agent``
    and cannot compute it (see :func:`covering`)."""
    ids = game.node_ids
    out = game.with_starts(agent=ids[agent], guard=ids[guard])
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
               options: GameOptions | None = None) -> GameProtocol:
    """The game a sweep re-starts, built once on ``plan`` and ``graph``: both players on
    ``fixed`` (a point, snapped as for ``solve``, or a node), the fixed player's snap kept in
    ``game.build_info.snaps``. ``options``: a :class:`~roadmap_stealth.game.GameOptions`."""
    _check_vary(vary)
    game = build_game(plan, graph, fixed, fixed, horizon, penalty, options)
    who = "agent" if vary == "guard" else "guard"
    game.build_info = replace(game.build_info, snaps={who: game.build_info.snaps[who]})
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
    if vary == "guard":
        started = restart(game, agent=game.agent_start, guard=node)
    else:
        started = restart(game, agent=node, guard=game.guard_start)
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
    nodes, notes = choose_candidates(game, vary, spec.candidates, spec.seed)
    if vary == "agent":
        game = covering(game, nodes)
    game.evasion_tables()  # computed once here, shipped with the game (games pickle whole)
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
    fixed_node = game.agent_start if vary == "guard" else game.guard_start
    return SweepResult(
        vary=vary, rows=rows, best=best_row(rows, vary),
        fixed={"player": "agent" if vary == "guard" else "guard", "node": fixed_node,
               "position": list(game.positions[fixed_node] or ())},
        candidates=nodes, horizon=game.horizon, penalty=game.penalty, method=spec.method,
        complete=complete, notes=notes, plan=getattr(game.build_info, "plan", None))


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
