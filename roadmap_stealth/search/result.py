"""What every solver returns: value, principal variation, policy, counts, exactness."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any


@dataclass
class SolveResult:
    """The answer of a solver.

    ``agent_path``/``guard_path``: the principal variation, T+1 node ids each (t = 0 included);
    against a team (docs/semantics.md "Several guards") ``guard_paths`` holds one such path per
    guard in guard order and ``guard_path`` is guard 1's (one-guard games: ``[guard_path]``);
    ``value``: the game value the agent can guarantee (exact when ``optimal``; otherwise the value
    of the best strategy found, a lower bound on the true value); ``detections`` and ``area``: of
    the principal variation; ``nodes``: tree nodes created, root excluded (see docs/solvers.md);
    ``policy``: the agent's best move at step 2 for each guard move at step 1 (empty when T = 1
    or when not computed; against a team the key is the guards' joint reply, a tuple of node
ids in guard order); ``value_lower``/``value_upper``: a proven interval that holds the
    game's exact value (None: that side is not known; both equal ``value`` when ``optimal``).
    """

    value: float
    agent_path: list[int]
    guard_path: list[int]
    detections: int
    area: float | None
    nodes: int
    seconds: float
    optimal: bool
    method: str
    prune: tuple[str, ...] = ()
    policy: dict[int, int] = field(default_factory=dict)
    agent_positions: list[tuple[float, float] | None] = field(default_factory=list)
    guard_positions: list[tuple[float, float] | None] = field(default_factory=list)
    interrupted: bool = False
    reward: float | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    value_lower: float | None = None
    value_upper: float | None = None
    tree: Any = field(default=None, repr=False, compare=False)
    """The MCTS search tree (for the next mission step's subtree reuse); not serialised."""
    drawing: Any = field(default=None, repr=False, compare=False)
    """A :class:`SolveDrawing`: what a picture of this result needs (set by the solvers)."""
    guard_paths: list[list[int]] = field(default_factory=list)
    guard_paths_positions: list[list[tuple[float, float] | None]] = field(default_factory=list)
    """Every guard's positions along ``guard_paths`` (one-guard games: ``[guard_positions]``)."""

    @property
    def team_size(self) -> int:
        """How many guards the game had (1 unless the result holds several guard paths)."""
        return max(1, len(self.guard_paths))

    @property
    def first_move(self) -> int | None:
        """The agent's proven first move (a node id; None for a zero-step path)."""
        return self.agent_path[1] if len(self.agent_path) > 1 else None

    def _repr_svg_(self) -> str | None:
        """The plan, both paths and the seen region, for notebooks (None: nothing to draw)."""
        from ..viewer import result_svg

        return result_svg(self)

    def __post_init__(self) -> None:
        if not self.guard_paths:
            self.guard_paths = [list(self.guard_path)]
            self.guard_paths_positions = [list(self.guard_positions)]
        if self.optimal and self.value_lower is None and self.value_upper is None:
            self.value_lower = self.value_upper = self.value

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (positions as [x, y] lists, policy keys as strings). Against a
        team, ``guard_paths`` and ``guard_nodes`` hold one list per guard and the policy keys
        are the joint replies' node ids joined by commas; one guard keeps ``guard_path`` and
        a single ``guard_nodes`` list."""
        def pts(seq: list) -> list:
            return [list(p) if p is not None else None for p in seq]

        if self.team_size == 1:
            paths: tuple[str, Any] = ("guard_path", pts(self.guard_positions))
            nodes: list = list(self.guard_path)
            policy = {str(k): v for k, v in self.policy.items()}
        else:
            paths = ("guard_paths", [pts(p) for p in self.guard_paths_positions])
            nodes = [list(p) for p in self.guard_paths]
            policy = {",".join(map(str, k)): v for k, v in self.policy.items()}
        return {
            "value": _finite(self.value),
            "value_lower": _finite(self.value_lower),
            "value_upper": _finite(self.value_upper),
            "agent_path": pts(self.agent_positions),
            paths[0]: paths[1],
            "agent_nodes": list(self.agent_path),
            "guard_nodes": nodes,
            "detections": self.detections,
            "area": _finite(self.area),
            "reward": _finite(self.reward),
            "nodes": self.nodes,
            "seconds": self.seconds,
            "optimal": self.optimal,
            "interrupted": self.interrupted,
            "method": self.method,
            "prune": list(self.prune),
            "policy": policy,
            "stats": self.stats,
        }


class SolveDrawing:
    """What a picture of a solve needs beyond node ids, read off its game when first asked:
    the plan, the roadmap, the agent's polygons along the principal variation (and those of
    nodes visited before the start), and the area and detections after every step. Holds the
    game while the result lives; a pickled result carries no drawing. ``guard`` is guard 1's
    node indices, ``guards`` every guard's (default: ``[guard]``)."""

    def __init__(self, game: Any, agent: list[int], guard: list[int],
                 guards: list[list[int]] | None = None) -> None:
        self.game, self.agent, self.guard = game, agent, guard
        self.guards = [guard] if guards is None else guards

    def __getstate__(self) -> dict:
        return {"game": None, "agent": self.agent, "guard": self.guard, "guards": self.guards}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.__dict__.setdefault("guards", [self.guard])

    @property
    def plan(self) -> Any:
        return getattr(self._build, "plan", None)

    @property
    def _build(self) -> Any:
        return getattr(self.game, "build_info", None)  # games made by build_game have one

    @property
    def graph(self) -> Any:
        return getattr(self.game, "graph", None)

    @property
    def penalty(self) -> float:
        return float(self.game.penalty)

    @property
    def guard_range(self) -> Any:
        """The range the game was built with: one for every guard, or one per guard."""
        return getattr(getattr(self._build, "options", None), "guard_range", None)

    def guard_regions(self, guard_range: Any = "game", guard: int = 0) -> list[Any] | None:
        """Guard ``guard``'s (0-based) visibility region at each step (None without a plan);
        ``guard_range``: its range (None: unlimited), or "game" for the one the game was built
        with. A position the guard stands on again shares one polygon."""
        from ..visibility import visibility_polygons

        plan = self.plan
        if plan is None:
            return None
        if guard_range == "game":
            guard_range = self.guard_range
            if isinstance(guard_range, list | tuple):
                guard_range = guard_range[guard]
        positions = [tuple(map(float, self.game.positions[g])) for g in self.guards[guard]]
        distinct = list(dict.fromkeys(positions))
        polygons = dict(zip(distinct, visibility_polygons(plan, distinct, range=guard_range),
                            strict=True))
        return [polygons[p] for p in positions]

    def _polygons(self, nodes: list[int]) -> list[Any]:
        polygons = getattr(self.game, "polygons", None)
        return [None if polygons is None else polygons[v] for v in nodes]

    @property
    def agent_regions(self) -> list[Any]:
        return self._polygons(self.agent)

    @property
    def base_regions(self) -> list[Any]:
        return [p for p in self._polygons(list(self.game.visited)) if p is not None]

    @property
    def areas(self) -> list[float | None]:
        seen = getattr(self.game, "seen_area", None)
        return [None if seen is None else seen(self.agent[: t + 1])
                for t in range(len(self.agent))]

    @property
    def values(self) -> list[float]:
        """The play's value after each step: reward so far minus P x detections so far (the
        seen area for the exploration reward, the goal reward for the goal)."""
        game = self.game
        reward, token = game.reward, game.initial_token()
        rewards = [reward.value(token)]
        for a in self.agent[1:]:
            token = reward.advance(token, a)
            rewards.append(reward.value(token))
        return [r - game.penalty * d for r, d in zip(rewards, self.detections, strict=True)]

    @property
    def detected(self) -> list[bool]:
        if len(self.guards) > 1:
            seen = self.game.detected
            return [False] + [bool(seen(a, joint)) for a, *joint in
                              zip(self.agent[1:], *(p[1:] for p in self.guards), strict=True)]
        det = self.game.detect
        return [False] + [bool(det[g][a]) for a, g in zip(self.agent[1:], self.guard[1:],
                                                          strict=True)]

    @property
    def detections(self) -> list[int]:
        out, total = [], 0
        for hit in self.detected:
            total += hit
            out.append(total)
        return out


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else float(x)
