"""The roadmap's coarse structure for macro-actions: rooms (waypoints) and the doors between them.

MCTS with macro-actions (``macro=K``, docs/mcts.md "Macro-actions") offers the agent, next to
its primitive moves, *options*: walk a shortest path to one of ``K`` waypoints (the search
picks them, by what the walk would reveal or by distance). The waypoints come from the move
graph alone (no geometry), deterministically:

* **rooms**: farthest-point sampling on hop distances, started from node 0, until every node is
  within ``spacing`` hops of a waypoint; each node belongs to the cluster of its nearest waypoint
  (the lowest waypoint index on ties), the clusters are the "rooms";
* **doors**: for each pair of adjacent clusters, the boundary node of the lower-numbered cluster
  nearest to its own waypoint (lowest node id on ties) - where a walk from room to room crosses.

Both are waypoints of options. Everything is computed once per move graph (cached in
``game.shared``, which every game made by ``with_starts`` shares) and paths are the lowest-id
shortest paths, so the same graph always gives the same options.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..game import AGENT, GUARD
from ..game.core import hop_distances
from ..game.protocol import GameProtocol
from .mcts_node import COARSE, Node


def default_spacing(horizon: int) -> int:
    """Waypoint spacing used when none is given: a quarter of the horizon (at least 2 hops), so
    a chain of about four options spans the whole horizon."""
    return max(2, int(horizon) // 4)


@dataclass
class CoarseStructure:
    """Rooms and doors of a move graph, and shortest paths to them.

    ``spacing``: the rooms' covering radius in hops; ``waypoints``: node ids (rooms first, then
    doors); ``rooms``: how many of them are rooms;
    ``cluster[v]``: the room of node v (an index into ``waypoints``); ``dist[i][v]``: hops from
    node v to waypoint i (-1 when unreachable).
    """

    moves: tuple[tuple[int, ...], ...]
    spacing: int
    waypoints: tuple[int, ...]
    rooms: int
    cluster: np.ndarray
    dist: np.ndarray
    _near: dict[int, tuple[tuple[int, int], ...]] = field(default_factory=dict, repr=False)
    _hop: dict[tuple[int, int], int] = field(default_factory=dict, repr=False)
    _path: dict[tuple[int, int], tuple[int, ...]] = field(default_factory=dict, repr=False)

    def nearest(self, v: int, count: int, steps: int) -> list[int]:
        """Indices of the ``count`` nearest waypoints from v that an option can usefully walk to
        within ``steps`` moves: at least 2 hops away (one hop is a primitive move) and at most
        ``steps`` hops; ties by waypoint index."""
        near = self._near.get(v)
        if near is None:
            d = self.dist[:, v]
            order = np.lexsort((np.arange(len(d)), d))
            near = tuple((int(d[i]), int(i)) for i in order if d[i] >= 2)
            self._near[v] = near
        out = []
        for d, i in near:
            if d > steps or len(out) == count:
                break
            out.append(i)
        return out

    def within(self, v: int, steps: int) -> list[tuple[int, int]]:
        """(hops, index) of every waypoint from 2 to ``steps`` hops from v, nearest first."""
        self.nearest(v, 0, 0)  # fills the cache
        out = []
        for d, i in self._near[v]:
            if d > steps:
                break
            out.append((d, i))
        return out

    def path(self, i: int, v: int) -> tuple[int, ...]:
        """The walk from v to waypoint i (the nodes after v, waypoint last; empty when v is
        the waypoint or cannot reach it): :meth:`next_hop` repeatedly."""
        key = (i, v)
        out = self._path.get(key)
        if out is None:
            walk, u = [], v
            while self.dist[i][u] > 0:
                u = self.next_hop(i, u)
                walk.append(u)
            out = self._path[key] = tuple(walk)
        return out

    def next_hop(self, i: int, v: int) -> int:
        """The move from v one hop closer to waypoint i (the lowest node id on ties); v itself
        when v is the waypoint or cannot reach it."""
        key = (i, v)
        hop = self._hop.get(key)
        if hop is None:
            d = self.dist[i]
            if d[v] <= 0:
                hop = v
            else:
                hop = min(w for w in self.moves[v] if d[w] == d[v] - 1)
            self._hop[key] = hop
        return hop


def coarse_structure(game: GameProtocol, spacing: int) -> CoarseStructure:
    """The coarse structure of ``game``'s move graph (computed once per graph and spacing)."""
    shared = getattr(game, "shared", None)
    key = ("coarse_structure", int(spacing))
    if shared is not None and key in shared:
        return shared[key]
    out = build_coarse_structure(game.moves, int(spacing))
    if shared is not None:
        shared[key] = out
    return out


def build_coarse_structure(moves: tuple[tuple[int, ...], ...], spacing: int) -> CoarseStructure:
    """Rooms by farthest-point sampling (covering radius ``spacing`` hops), then doors."""
    if spacing < 1:
        raise ValueError(f"waypoint spacing must be at least 1 hop, got {spacing}")
    n = len(moves)

    def hops_from(v: int) -> np.ndarray:
        # breadth-first search in Python: a few dozen of them cost milliseconds, where
        # scipy's import alone took 1-2 s in the first search of a process
        row = np.full(n, -1, dtype=np.int64)
        for u, d in hop_distances(moves, v).items():
            row[u] = d
        return row

    rows = [hops_from(0)]
    rooms = [0]
    nearest = np.where(rows[0] >= 0, rows[0], np.iinfo(np.int64).max)
    while True:
        far = int(np.argmax(nearest))  # the first node farthest from every room so far
        if nearest[far] <= spacing:
            break
        rooms.append(far)
        rows.append(hops_from(far))
        reach = rows[-1] >= 0
        nearest = np.where(reach, np.minimum(nearest, rows[-1]), nearest)
    dist = np.array(rows)
    masked = np.where(dist >= 0, dist, np.iinfo(np.int64).max)
    cluster = np.argmin(masked, axis=0)  # first (lowest index) waypoint on ties
    doors = [v for v in _doors(moves, cluster, dist) if v not in set(rooms)]
    extra = [hops_from(v) for v in doors]
    if extra:
        dist = np.vstack([dist, np.array(extra)])
    return CoarseStructure(moves=tuple(tuple(m) for m in moves), spacing=spacing,
                           waypoints=(*rooms, *doors), rooms=len(rooms), cluster=cluster,
                           dist=dist)


def _doors(moves, cluster: np.ndarray, dist: np.ndarray) -> list[int]:
    """One door per pair of adjacent rooms: the node on the lower room's side of the boundary
    nearest to that room's waypoint (lowest node id on ties)."""
    best: dict[tuple[int, int], tuple[int, int]] = {}
    for v, ms in enumerate(moves):
        c = int(cluster[v])
        for w in ms:
            o = int(cluster[w])
            if o > c:
                key, cand = (c, o), (int(dist[c][v]), v)
                if key not in best or cand < best[key]:
                    best[key] = cand
    doors = sorted({v for _, v in best.values()})
    return doors


class MacroActions:
    """The search tree's macro-actions (``MCTSOptions.macro``): expansion with options, the
    committed agent's bounds, a committed walk played out past the tree, and the refinement of
    a coarse node. ``tree`` is the :class:`~.mcts_tree.SearchTree` they serve."""

    def __init__(self, tree: Any) -> None:
        self.tree = tree
        options = tree.options
        self.count, self.choice, self.fine = (options.macro, options.macro_choice,
                                              options.macro_fine_steps)
        self.coarse = coarse_structure(tree.game,
                                       options.macro_spacing or default_spacing(tree.T))

    def expand(self, node: Node) -> list[Node]:
        """Children with macro-actions. A free agent node gets its primitive moves plus one
        child per option (the first step of the walk to a nearby waypoint, committed to the
        rest of it); a committed agent node gets the walk's next step only; guard nodes keep
        all their replies (the guard is never restricted, so values stay the game's)."""
        tree, coarse = self.tree, self.coarse
        advance, new = tree.advance, tree.new_node
        t, a, g, token, i = node.t, node.agent, node.guard, node.token, node.option
        if node.turn == AGENT:
            if i >= 0:
                b = coarse.next_hop(i, a)
                arrived = b == coarse.waypoints[i]  # the walk ends: the agent is free again
                kids = [new(t, GUARD, b, g, advance(token, b), 0.0, None, -1 if arrived else i)]
            else:
                options = self.options(a, token, tree.T - t)
                if options and self.fine is not None and t >= self.fine:
                    node.option, kids = COARSE, []  # far ahead: the options only, for now
                else:
                    kids = [new(t, GUARD, b, g, advance(token, b), 0.0) for b in tree.moves[a]]
                for w in options:
                    b = coarse.next_hop(w, a)
                    kids.append(new(t, GUARD, b, g, advance(token, b), 0.0, None, w))
        elif tree.team is not None:  # a guard's sub-ply: the commitment carries through
            last = -1 if i < 0 or t + 1 == tree.T else i
            kids = tree.team.children(tree, node, i, last)
        else:
            detect, P, t = tree.detect, tree.P, t + 1
            final = (tree.value(token),) * 2 if t == tree.T else None
            commit = -1 if i < 0 or final is not None else i
            kids = [new(t, AGENT, a, h, token, P if detect[h][a] else 0.0, final, commit)
                    for h in tree.moves[g]]
        return tree.order(node, kids)

    def options(self, a: int, token: Hashable, steps: int) -> list[int]:
        """The waypoints (indices) of a free agent node's options, at most ``count`` of them,
        among those 2 to ``steps`` hops away. ``nearest``: the nearest. ``reveal``: those whose
        walk gains the most reward per hop from this node's token (the walk's nodes added to
        the seen set), walks that gain nothing left out, ties to the nearer, then the lower
        index. Either way an option is only a walk the agent could make move by move, so the
        free node's value is the game's (docs/mcts.md "Macro-actions")."""
        coarse = self.coarse
        if self.choice == "nearest":
            return coarse.nearest(a, self.count, steps)
        advance, value, eps = self.tree.advance, self.tree.value, self.tree.eps
        base = value(token)
        scored = []
        for d, w in coarse.within(a, steps):
            seen = token
            for v in coarse.path(w, a):
                seen = advance(seen, v)
            gain = value(seen) - base
            if gain > eps:
                scored.append((-gain / d, d, w))
        scored.sort()
        return [w for _, _, w in scored[:self.count]]

    def bounds(self, t: int, turn: int, a: int, g: int, token: Hashable,
               option: int) -> tuple[float, float]:
        """Interval of the committed agent's value: exact in the solved tail (the walk's step
        is forced), else the game's upper bound (it holds for any agent play) and, below, the
        reward so far minus a detection at every remaining step (the game's lower bound
        assumes an agent free to hide)."""
        tree = self.tree
        k, value, P, tail = tree.T - t, tree.value, tree.P, tree.options.tail
        if turn == AGENT and k == 1 and tail >= 2:
            b = self.coarse.next_hop(option, a)
            hits = tree.can_hit[g] if tree.team is None else tree.team.reach(g)
            v = value(tree.advance(token, b)) - (P if (hits >> b) & 1 else 0.0)
            return v, v
        lo, hi = tree.static_bounds(t, turn, a, g, token)
        if (turn != AGENT and k == 1 and tail >= 1) or not math.isfinite(lo):
            return lo, hi  # the guard's last reply (no agent move left), or no bounds at all
        return value(token) - P * k, hi

    def walk(self, node: Node) -> tuple[Node, int]:
        """Play a committed node's walk to its waypoint (the guard replying by the rollout
        policy): the free agent-turn node where the walk ends (or the horizon), and the
        detections on the way (against a team: :meth:`_team_walk`)."""
        tree = self.tree
        if tree.team is not None:
            return self._team_walk(node)
        T, moves, detect, advance = tree.T, tree.moves, tree.detect, tree.advance
        evaluator, n = tree.evaluator, tree.game.n
        eps, hitting = evaluator.guard_epsilon, evaluator.guard_replies
        t, a, g, token = node.t, node.agent, node.guard, node.token
        target, hop = self.coarse.waypoints[node.option], self.coarse.next_hop
        s = tree.streams
        need = 2 * (T - t) + 2
        if s.ui + need > len(s.uniforms):
            s.refill(need)
        u, i = s.uniforms, s.ui
        hits = 0
        pending = node.turn == GUARD
        while t < T:
            if not pending:
                if a == target:
                    break
                a = hop(node.option, a)
                token = advance(token, a)
            pending = False
            m = hitting[g * n + a] if u[i] >= eps else moves[g]
            g = m[int(u[i + 1] * len(m))]
            i += 2
            hits += detect[g][a]
            t += 1
        s.ui = i
        return Node(t, AGENT, a, g, token, 0.0), hits

    def _team_walk(self, node: Node) -> tuple[Node, int]:
        """:meth:`walk` against a team: after each step of the walk every guard still to move
        replies by the rollout policy (its own detecting replies unless an epsilon draw says
        uniform); a step counts one detection, whoever sees the agent."""
        tree, team = self.tree, self.tree.team
        T, moves, advance, n = tree.T, tree.moves, tree.advance, tree.game.n
        eps, hitting = tree.evaluator.guard_epsilon, tree.evaluator.guard_replies
        t, a, g, token = node.t, node.agent, list(node.guard), node.token
        target, hop, option = self.coarse.waypoints[node.option], self.coarse.next_hop, node.option
        s = tree.streams
        need = 2 * team.size * (T - t + 1)
        if s.ui + need > len(s.uniforms):
            s.refill(need)
        u, i = s.uniforms, s.ui
        hits = 0
        pending = node.turn != AGENT  # the step's remaining sub-plies come first
        first = node.turn - GUARD if pending else 0
        while t < T:
            if not pending:
                if a == target:
                    break
                a = hop(option, a)
                token = advance(token, a)
            for j in range(first, team.size):
                m = hitting[j][g[j] * n + a] if u[i] >= eps else moves[g[j]]
                g[j] = m[int(u[i + 1] * len(m))]
                i += 2
            first, pending = 0, False
            hits += team.detected(a, g)
            t += 1
        s.ui = i
        return Node(t, AGENT, a, tuple(g), token, 0.0), hits

    def refine(self, node: Node) -> None:
        """A coarse node whose options are all settled or excluded gets its primitive moves
        too (variable resolution refines where the search needs it): a free node again."""
        tree = self.tree
        advance, token, g, t = tree.advance, node.token, node.guard, node.t
        node.option = -1
        kids = [tree.new_node(t, GUARD, b, g, advance(token, b), 0.0)
                for b in tree.moves[node.agent]]
        tree.order(node, kids + node.children)
        if tree.backup:
            tree.refresh(node)
