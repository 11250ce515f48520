"""Online missions: the agent replans every step from the true state and executes its first move.

At each step t = 0..L-1 the agent's planner (:mod:`roadmap_stealth.planners`: a search of the
stealth game of horizon H from the current positions, everything already seen counting as seen,
or a one-step baseline) chooses its move, then the guard moves by its policy
(:mod:`roadmap_stealth.guards`: ``minimax``, ``random``, ``patrol``, ``chase``). Both are chosen
by name from their registries; a :class:`MissionSpec` says which, with the starts, the mission
length, the horizon and the penalty.

The agent is detected after the guard's move when it lies in the guard's visibility region (or on
its node), as in the game. The mission records both trajectories, the area seen so far and the
detections so far at every step, and the planning time of every step;
:func:`simulate` returns it as a :class:`MissionResult`; :func:`simulate_missions` runs several
seeded missions of one spec on one built game and gives their means (a :class:`MissionBatch`).

Against a team of guards (docs/semantics.md "Several guards") every guard follows its own policy
(one name for all, or one per guard), the agent is detected at a step when some guard detects it
(at most one detection per step), the agent's planner searches the game against the whole team,
and the result holds one path, one list of positions and one list of regions per guard.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import SimpleNamespace
from typing import Any

import networkx as nx
import numpy as np
import shapely

from .config import REUSE_DEFAULT
from .errors import InputError
from .game.build import (
    RANGE_ARC_TOLERANCE,
    BuildBudget,
    GameOptions,
    build_game,
    guard_start_list,
)
from .game.protocol import GameProtocol
from .guards import (
    GUARD_POLICIES,
    BehaviourGuard,
    GuardPolicy,
    GuardSetup,
    MinimaxGuard,
    behaving_game,
    guard_moves,
    guard_policy_class,
)
from .planners import PLANNERS, Planner, SearchPlanner, planner_class
from .search import exact_method, solver_class
from .search.base import check_seed
from .search.limits import check_mission
from .search.teams import detection_rows
from .viewer import mission_svg
from .visibility import visibility_polygons

__all__ = ["GUARD_POLICIES", "PLANNERS", "REUSE_DEFAULT", "MissionBatch", "MissionResult",
           "MissionSpec", "MissionStep", "simulate", "simulate_missions"]


@dataclass
class MissionStep:
    """One step of a mission: positions after the step, what was seen and suffered so far.
    ``guard``: the guard's node (against a team: a tuple, one node per guard);
    ``detected_by``: the guards (0-based, team order) that detected the agent at this step;
    ``chase``: against guards with behaviours, each guard's chase target after the step (the
    node where an alert guard last detected the agent, None when it chases nobody)."""

    t: int
    agent: int
    guard: Any
    detected: bool
    new_area: float
    area: float
    detections: int
    planning_seconds: float
    planned_value: float
    planner_optimal: bool
    detected_by: tuple[int, ...] = ()
    chase: tuple[Any, ...] = ()

    def to_json(self) -> dict[str, Any]:
        """The step, JSON-ready; against a team ``guards`` (one node per guard) instead of
        ``guard``, and ``detected_by`` (the guards' numbers, 1..k)."""
        team = isinstance(self.guard, tuple)
        where = {"guards": list(self.guard)} if team else {"guard": self.guard}
        data = {
            "t": self.t, "agent": self.agent, **where, "detected": self.detected,
            "new_area": self.new_area, "area": self.area, "detections": self.detections,
            "planning_seconds": self.planning_seconds, "planned_value": _finite(self.planned_value),
            "planner_optimal": self.planner_optimal,
        }
        if team:
            data["detected_by"] = [i + 1 for i in self.detected_by]
        if self.chase:
            data["chase_targets"] = list(self.chase)
        return data


@dataclass
class MissionResult:
    """A whole mission. ``agent_path``/``guard_path`` have L+1 nodes (t = 0 included);
    ``steps[i]`` is step i+1; ``seen_regions[t]`` is the union of what the agent saw up to t.

    Against a team, ``guard_path``, ``guard_positions``, ``guard_regions`` and ``patrol_route``
    hold one list per guard (``guard_positions[k][t]``), ``guard_policies`` each guard's
    policy; :attr:`guard_paths` is every guard's path in either case."""

    agent_path: list[int]
    guard_path: list[int]
    agent_positions: list[tuple[float, float]]
    guard_positions: list[tuple[float, float]]
    steps: list[MissionStep]
    initial_area: float
    penalty: float
    horizon: int
    planner: str
    guard_policy: str
    patrol_route: list[int] = field(default_factory=list)
    #: the planner's seen-area model (the mission's own areas are exact unions whatever it is)
    area_model: str | None = None
    notes: list[str] = field(default_factory=list)
    seen_regions: list[Any] = field(default_factory=list, repr=False)
    guard_regions: list[Any] = field(default_factory=list, repr=False)
    #: the agent's own visibility polygon at each step (the seen regions are their unions)
    agent_regions: list[Any] = field(default_factory=list, repr=False)
    #: the plan and roadmap the mission ran on, for pictures
    plan: Any = field(default=None, repr=False, compare=False)
    graph: Any = field(default=None, repr=False, compare=False)
    #: each guard's policy, in team order (one guard: ``[guard_policy]``)
    guard_policies: list[str] = field(default_factory=list)
    #: with guard behaviours: what the agent planned against (behaviour | adversary)
    plan_against: str | None = None

    @property
    def team_size(self) -> int:
        return max(1, len(self.guard_policies))

    @property
    def opponents(self) -> str:
        """Who the agent faced, for titles: "random guard", "2 guards (random, patrol)"."""
        if self.team_size == 1:
            return f"{self.guard_policy} guard"
        return f"{self.team_size} guards ({', '.join(self.guard_policies)})"

    @property
    def guard_paths(self) -> list[list[int]]:
        """Every guard's nodes, t = 0..L, in team order (one guard: ``[guard_path]``)."""
        return [list(self.guard_path)] if self.team_size == 1 else [list(p) for p in
                                                                    self.guard_path]

    def _repr_svg_(self) -> str | None:
        """The mission's last step as a picture, for notebooks."""
        return mission_svg(self)

    @property
    def area(self) -> float:
        return self.steps[-1].area if self.steps else self.initial_area

    @property
    def detections(self) -> int:
        return self.steps[-1].detections if self.steps else 0

    @property
    def value(self) -> float:
        """Area seen minus P times the detections: the game's value of the mission's play."""
        return self.area - self.penalty * self.detections

    @property
    def planning_seconds(self) -> float:
        return float(sum(s.planning_seconds for s in self.steps))

    def to_json(self) -> dict[str, Any]:
        """The mission, JSON-ready. Against a team, ``guard_paths`` (positions) and
        ``guard_nodes`` hold one list per guard, ``guard_policies`` and ``patrol_routes``
        replace ``guard_policy`` and ``patrol_route``; one guard keeps its one-guard keys."""
        team = self.team_size > 1
        if team:
            paths = {"guard_paths": [[list(p) for p in track] for track in self.guard_positions]}
            policy: dict[str, Any] = {
                "guard_policies": list(self.guard_policies),
                "patrol_routes": [list(r) for r in self.patrol_route]}
        else:
            paths = {"guard_path": [list(p) for p in self.guard_positions]}
            policy = {"guard_policy": self.guard_policy,
                      "patrol_route": list(self.patrol_route)}
        return {
            "agent_path": [list(p) for p in self.agent_positions],
            **paths,
            "agent_nodes": list(self.agent_path),
            "guard_nodes": self.guard_paths if team else list(self.guard_path),
            "area": self.area,
            "detections": self.detections,
            "value": self.value,
            "initial_area": self.initial_area,
            "area_over_time": [self.initial_area, *(s.area for s in self.steps)],
            "detections_over_time": [0, *(s.detections for s in self.steps)],
            "planning_seconds": [s.planning_seconds for s in self.steps],
            "planning_seconds_total": self.planning_seconds,
            "steps": [s.to_json() for s in self.steps],
            "penalty": self.penalty,
            "horizon": self.horizon,
            "planner": self.planner,
            **policy,
            "area_model": self.area_model,
            "notes": list(self.notes),
            **({} if self.plan_against is None else {
                "plan_against": self.plan_against,
                "detected_by": [[i + 1 for i in s.detected_by] for s in self.steps]}),
        }


@dataclass(frozen=True)
class MissionSpec:
    """What mission to run: the starts (node ids or points, snapped as for
    :func:`~roadmap_stealth.game.build.build_game`), ``steps`` (the mission's length L),
    ``horizon`` (H, of every replanning step) and ``penalty``; the ``planner``
    (:data:`~roadmap_stealth.planners.PLANNERS`) with its ``planner_options`` (to
    :func:`roadmap_stealth.search.solve`, e.g. ``iterations``, ``c``, ``max_seconds`` for mcts;
    ``max_seconds``/``max_nodes`` also bound each minimax guard reply); the ``guard_policy``
    (:data:`~roadmap_stealth.guards.GUARD_POLICIES`) with its ``patrol`` waypoints; ``seed``
    (None: 0; the MCTS seed of step t and the random moves are drawn from it); ``reuse`` (MCTS;
    None: :data:`~roadmap_stealth.config.REUSE_DEFAULT`: each step's search starts from the
    previous tree's statistics below the move played and the guard's reply); ``options``: the
    game's options (staying, ranges, snap tolerance, area model).

    Guards with behaviours (docs/semantics.md "Guards with behaviours"): ``behaviours`` one
    :mod:`~roadmap_stealth.game.behaviours` behaviour for every guard or one per guard (a
    patrol's route of node ids or points, snapped as the starts), instead of ``guard_policy``.
    The behaving guards draw their moves from the mission's random stream; an adversary moves
    as the ``minimax`` policy. ``plan_against``: ``behaviour`` (the search planners solve the
    expectimax game of the behaviours from the guards' current states) or ``adversary`` (the
    game against the worst case, every guard an adversary); the one-step baselines ignore it.

    A team: ``guard`` a sequence of starts, one per guard (as
    :func:`~roadmap_stealth.game.build.build_game` takes them), and ``guard_policy`` one name
    for every guard or a sequence of one per guard, in team order; the ``patrol`` waypoints
    are every route-following guard's.

    Checked when made (InputError naming the field): a positive step count within the mission
    limit, known planner and guard policies (one, or one per guard), a valid seed.
    """

    agent: int | tuple[float, float]
    guard: Any
    steps: int
    horizon: int
    penalty: float
    planner: str = "mcts"
    planner_options: Mapping[str, Any] | None = None
    guard_policy: str | Sequence[str] = "minimax"
    patrol: Sequence[int | tuple[float, float]] | None = None
    seed: int | None = None
    reuse: bool | None = None
    options: GameOptions = field(default_factory=GameOptions)
    behaviours: Any = None
    plan_against: str = "behaviour"

    def __post_init__(self) -> None:
        steps = self.steps
        if isinstance(steps, bool) or not isinstance(steps, int | np.integer) or steps < 1:
            raise InputError(f"must be a positive integer, got {steps!r}", "steps")
        check_mission(int(steps))
        planner_class(self.planner)
        self.policies()
        check_seed(self.seed)
        self.behaviour_list()

    def behaviour_list(self) -> tuple[Any, ...] | None:
        """Each guard's behaviour, in team order (None: the guards follow ``guard_policy``);
        InputError for a count or a combination that does not fit."""
        from .game.behaviours import Adversary, Patrol, RandomWalk

        if self.plan_against not in ("behaviour", "adversary"):
            raise InputError(f"must be behaviour or adversary, got {self.plan_against!r}",
                             "plan_against")
        if self.behaviours is None:
            return None
        if set(self.policies()) != {"minimax"}:
            raise InputError("give the guards either behaviours or guard policies, not both",
                             "guard_policy")
        kinds = Adversary | RandomWalk | Patrol
        items = (self.behaviours,) if isinstance(self.behaviours, kinds) else tuple(
            self.behaviours)
        guards = len(guard_start_list(self.guard))
        if len(items) not in (1, guards) or not all(isinstance(b, kinds) for b in items):
            raise InputError(f"give one behaviour for every guard or one per guard ({guards})",
                             "behaviours")
        planner = planner_class(self.planner)
        if (self.plan_against == "behaviour" and issubclass(planner, SearchPlanner)
                and not all(isinstance(b, Adversary) for b in items)
                and not solver_class(exact_method(SimpleNamespace(has_chance=True),
                                                  self.planner)).supports_chance):
            raise InputError(f"the {self.planner} planner cannot plan against guard "
                             "behaviours; use planner minimax or plan against the adversary",
                             "planner")
        if (self.plan_against == "behaviour" and self.reuse
                and not all(isinstance(b, Adversary) for b in items)):
            raise InputError("subtree reuse is not available when planning against guard "
                             "behaviours", "reuse")
        return items * guards if len(items) == 1 else items

    def policies(self) -> tuple[str, ...]:
        """Each guard's policy name, in team order (InputError for an unknown name or a count
        that is neither one nor the number of guards)."""
        guards = len(guard_start_list(self.guard))
        names = ((self.guard_policy,) if isinstance(self.guard_policy, str)
                 else tuple(self.guard_policy))
        for name in names:
            guard_policy_class(name)
        if len(names) not in (1, guards):
            raise InputError(f"{len(names)} guard policies for {guards} guards: give one policy "
                             "for every guard or one per guard", "guard_policy")
        return names * guards if len(names) == 1 else names

    @property
    def budget(self) -> dict[str, Any]:
        """The per-step search budget (``max_seconds``, ``max_nodes``) of ``planner_options``."""
        return {k: v for k, v in (self.planner_options or {}).items()
                if k in ("max_seconds", "max_nodes")}


def simulate(plan: Any, graph: nx.Graph, spec: MissionSpec, *,
             progress: Callable[[MissionStep], None] | None = None,
             notify: Callable[[str], None] | None = None) -> MissionResult:
    """Run the online mission ``spec`` on ``plan`` over the roadmap ``graph``, replanning with
    horizon ``spec.horizon`` each step.

    ``progress(step)``: called after each step; ``notify(text)``: called with each note as it
    arises (a long build is announced before it starts; ``MissionResult.notes`` keeps them).
    The game is built once, over the whole mission's reach; each step replans on
    :meth:`~roadmap_stealth.game.StealthGame.with_starts` of it (new starts, what was seen counts
    as seen).
    """
    notes: list[str] = []
    # The game validates everything (starts, T, P, ranges) and snaps the starts, once.
    game = _mission_game(plan, graph, spec, notes, notify)
    return _play(plan, graph, game, spec, notes, progress)


@dataclass
class MissionBatch:
    """Several missions of one spec, each with its own seed (``seeds[k]`` is
    ``missions[k]``'s), and what they give on average."""

    missions: list[MissionResult]
    seeds: list[int]

    @property
    def mean_value(self) -> float:
        return float(np.mean([m.value for m in self.missions]))

    @property
    def mean_area(self) -> float:
        return float(np.mean([m.area for m in self.missions]))

    @property
    def mean_detections(self) -> float:
        return float(np.mean([m.detections for m in self.missions]))

    @property
    def detected_share(self) -> float:
        """The share of the missions in which the agent was detected at least once."""
        return float(np.mean([m.detections > 0 for m in self.missions]))

    def summary(self) -> dict[str, Any]:
        """The means and the share detected, JSON-ready."""
        return {"missions": len(self.missions), "seeds": list(self.seeds),
                "mean_value": self.mean_value, "mean_area": self.mean_area,
                "mean_detections": self.mean_detections,
                "detected": sum(m.detections > 0 for m in self.missions),
                "detected_share": self.detected_share}


def simulate_missions(plan: Any, graph: nx.Graph, spec: MissionSpec, count: int, *,
                      progress: Callable[[int, MissionStep], None] | None = None,
                      notify: Callable[[str], None] | None = None) -> MissionBatch:
    """``count`` missions of ``spec`` seeded ``spec.seed``, ``spec.seed + 1``, ... (None:
    from 0), on one game built once: mission k is :func:`simulate` of the spec with its seed,
    step for step. ``progress(k, step)``: called after each step of mission k (0-based)."""
    if isinstance(count, bool) or not isinstance(count, int | np.integer) or count < 1:
        raise InputError(f"must be a positive integer, got {count!r}", "count")
    notes: list[str] = []
    game = _mission_game(plan, graph, spec, notes, notify)
    first = 0 if spec.seed is None else int(spec.seed)
    seeds = [first + k for k in range(int(count))]
    missions = []
    for k, seed in enumerate(seeds):
        def each(step: MissionStep, k: int = k) -> None:
            if progress is not None:
                progress(k, step)

        missions.append(_play(plan, graph, game, replace(spec, seed=seed), list(notes), each))
    return MissionBatch(missions, seeds)


def _play(plan: Any, graph: nx.Graph, game: GameProtocol, spec: MissionSpec,
          notes: list[str], progress: Callable[[MissionStep], None] | None) -> MissionResult:
    """The mission ``spec`` on its built ``game``: planner and guards made from the spec's
    seed, then the steps."""
    rng = np.random.default_rng(0 if spec.seed is None else spec.seed)  # reproducible
    reuse = REUSE_DEFAULT if spec.reuse is None else bool(spec.reuse)
    planner = planner_class(spec.planner)(spec.planner_options, rng, reuse)
    setups = [GuardSetup(game=game, plan=plan, options=spec.options, rng=rng,
                         patrol=spec.patrol, budget=spec.budget, index=i)
              for i in range(len(spec.policies()))]
    behaving = _behaviour_game(game, plan, spec)
    if behaving is None:
        guards = [guard_policy_class(name)(setup)
                  for name, setup in zip(spec.policies(), setups, strict=True)]
    else:
        guards = [BehaviourGuard(setup, behaving) if i in behaving.behaving
                  else MinimaxGuard(setup) for i, setup in enumerate(setups)]
    against = (behaving if behaving is not None and behaving.has_chance
               and spec.plan_against == "behaviour" and isinstance(planner, SearchPlanner)
               else None)
    planner.check(game if against is None else against)  # before step 1: a hopeless search
    for guard in guards:
        guard.check()
    mission = _Mission(game, plan, spec.options.guard_ranges(len(guards)), against)
    for _ in range(spec.steps):
        step = mission.step(planner, guards)
        if progress is not None:
            progress(step)
    return mission.result(spec, guards, notes, graph)


def _behaviour_game(game: Any, plan: Any, spec: MissionSpec) -> Any:
    """The mission's game with the spec's behaviours, patrol routes snapped to node labels
    (None: the guards follow policies)."""
    behaviours = spec.behaviour_list()
    if behaviours is None:
        return None
    return behaving_game(game, behaviours, plan, spec.options.snap_tolerance)


class _Mission:
    """A mission under way: the true positions, what the agent has seen, and the log (one
    path and one list of regions per guard)."""

    def __init__(self, game: GameProtocol, plan: Any,
                 guard_ranges: Sequence[float | None], against: Any = None) -> None:
        self.game, self.plan, self.guard_ranges = game, plan, tuple(guard_ranges)
        #: the behaviour game the agent plans against (None: ``game``, the adversaries')
        self.against = against
        self.team = len(self.guard_ranges) > 1
        self.a, self.g = game.agent_start, tuple(game.guard_starts)
        self.visited: list[int] = []
        self.visited_once: set[int] = set()
        self.seen = game.polygons[self.a]
        self.initial_area = float(self.seen.area)
        self.agent_path = [self.a]
        self.guard_paths: list[list[int]] = [[g] for g in self.g]
        self._guard_polygons: dict[tuple[int, float | None], Any] = {}
        self.seen_regions = [self.seen]
        self.guard_regions = [[self.guard_polygon(i, g)] for i, g in enumerate(self.g)]
        self.rows = detection_rows(game)
        self.log: list[MissionStep] = []

    def step(self, planner: Planner, guards: Sequence[GuardPolicy]) -> MissionStep:
        """Plan on the horizon-H game from the true state (what was seen counts as seen),
        execute the move, let the guards reply, log what the agent saw and suffered."""
        game, a = self.game, self.a
        current = game.with_starts(a, self._labels(self.g), visited=self.visited)
        planned_on = current
        if self.against is not None:
            ids = game.node_ids
            planned_on = self.against.with_starts(
                a, [ids[g] for g in self.g], visited=self.visited,
                memory=[p.memory for p in guards])
        t0 = time.perf_counter()
        a_next, planned, optimal = planner.plan(planned_on)
        planning = time.perf_counter() - t0
        g_next = guard_moves(guards, current, a_next)
        for guard in guards:
            guard.after_step(a_next, g_next)
        alert = any(isinstance(p, BehaviourGuard) and p.alert for p in guards)
        if a not in self.visited_once:  # seen once is seen: repeats would only lengthen
            self.visited_once.add(a)     # every re-start
            self.visited.append(a)
        self.a, self.g = a, g = a_next, g_next
        by = tuple(i for i, (rows, gi) in enumerate(zip(self.rows, g, strict=True)) if rows[gi][a])
        hit = bool(by)
        before = float(self.seen.area)
        if a not in self.visited_once:  # a polygon seen once is inside ``seen`` already
            self.seen = shapely.union(self.seen, game.polygons[a])
        step = MissionStep(
            t=len(self.log) + 1, agent=a, guard=g if self.team else g[0], detected=hit,
            new_area=float(self.seen.area) - before, area=float(self.seen.area),
            detections=(self.log[-1].detections if self.log else 0) + hit,
            planning_seconds=planning, planned_value=planned, planner_optimal=optimal,
            detected_by=by, chase=tuple(p.chase_target for p in guards) if alert else (),
        )
        self.log.append(step)
        self.agent_path.append(a)
        self.seen_regions.append(self.seen)
        for i, gi in enumerate(g):
            self.guard_paths[i].append(gi)
            self.guard_regions[i].append(self.guard_polygon(i, gi))
        return step

    def _labels(self, guards: Sequence[int]) -> Any:
        """The guards' nodes as ``with_starts`` takes them (one label for one guard)."""
        ids = self.game.node_ids
        return [ids[g] for g in guards] if self.team else ids[guards[0]]

    def guard_polygon(self, i: int, v: int) -> Any:
        """Guard i's visibility polygon at node v (its range), for the mission's log."""
        key = (v, self.guard_ranges[i])
        if key not in self._guard_polygons:
            self._guard_polygons[key] = visibility_polygons(
                self.plan, [self.game.positions[v]], range=key[1],
                arc_tolerance=RANGE_ARC_TOLERANCE)[0]
        return self._guard_polygons[key]

    def result(self, spec: MissionSpec, guards: Sequence[GuardPolicy], notes: list[str],
               graph: nx.Graph) -> MissionResult:
        """The finished mission, in the graph's own node labels (per guard for a team)."""
        game = self.game
        labels, positions = game.node_ids, game.positions
        for step in self.log:
            step.agent = labels[step.agent]
            step.guard = (tuple(labels[g] for g in step.guard) if self.team
                          else labels[step.guard])
            step.chase = tuple(None if v is None else labels[v] for v in step.chase)

        def each(values: list[Any]) -> Any:
            return values if self.team else values[0]

        return MissionResult(
            agent_path=[labels[v] for v in self.agent_path],
            guard_path=each([[labels[v] for v in p] for p in self.guard_paths]),
            agent_positions=[positions[v] for v in self.agent_path],
            guard_positions=each([[positions[v] for v in p] for p in self.guard_paths]),
            steps=self.log, initial_area=self.initial_area, penalty=float(spec.penalty),
            horizon=int(spec.horizon), planner=spec.planner,
            guard_policy=", ".join(dict.fromkeys(g.name for g in guards)),
            guard_policies=[g.name for g in guards],
            patrol_route=each([[labels[v] for v in g.route] for g in guards]),
            seen_regions=self.seen_regions, guard_regions=each(self.guard_regions),
            agent_regions=[game.polygons[v] for v in self.agent_path],
            area_model=game.area_model, notes=notes, plan=self.plan, graph=graph,
            plan_against=None if spec.behaviours is None else spec.plan_against,
        )


def _mission_game(plan: Any, graph: nx.Graph, spec: MissionSpec, notes: list[str],
                  notify: Callable[[str], None] | None) -> GameProtocol:
    """One game for the whole mission: it covers every node the agent can reach in the next
    ``steps - 1`` moves and its horizon, so no step rebuilds the seen-area model. Its build is
    estimated and announced (``notes``, ``notify``) when above the per-step budget, not held to
    it (docs/errors.md)."""
    step_budget = spec.budget.get("max_seconds")

    def announce(text: str) -> None:
        notes.append(text)
        if notify is not None:
            notify(text)

    def announce_estimate(estimate: Any) -> None:
        if step_budget is not None and estimate.seconds > step_budget:
            announce(f"{estimate.describe()}: once, before step 1 (every step shares the "
                     f"game), beyond the per-step budget of {step_budget:g} s")

    return build_game(plan, graph, spec.agent, spec.guard, spec.horizon, spec.penalty,
                      spec.options, reach_moves=spec.steps + spec.horizon - 1,
                      budget=BuildBudget(on_estimate=announce_estimate, notify=announce))


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None
