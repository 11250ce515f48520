"""Probabilistic roadmap (PRM) grown by OMPL's ``geometric.PRM``, with exact edges.

How the pieces fit:

* **Space.** A 2-D ``RealVectorStateSpace`` bounded by the plan's bounding box; the validity
  checker asks the prepared free-space polygon (closed: walls count as free).
* **Milestones.** Drawn beforehand from ``numpy.random.default_rng(seed)``: uniform by
  vectorised rejection sampling in the bounding box, plus a fraction ``axis`` (default 30 %) on
  the medial axis, which runs through every door: its bottlenecks first, then uniformly along it
  (as MAPRM does). They are fed to OMPL through a ``ValidStateSampler``. OMPL's own RNG is
  process-global and can be seeded only once, before first use, so it cannot give "same seed,
  same graph" twice in one process; with our sampler it is never consulted for anything that
  shapes the graph. User points (agent and
  guard starts, goals) are the first milestones, so they become nodes ``0..m-1`` in the order
  given.
* **Edges, ``connect="knn"``.** OMPL's PRM connection strategy: each new milestone is joined to
  its ``k`` nearest earlier milestones. OMPL checks motions by sampling at a resolution, which is
  not exact, so we give it a permissive motion validator and check every candidate afterwards,
  exactly and in one vectorised batch (:func:`checks.segments_in_free_space`). The strategy picks
  neighbours by distance alone, so this is the very roadmap OMPL would grow with an exact
  validator (the tests compare the two).
* **Edges, ``connect="radius"``.** The Python binding exposes no way to set PRM's connection
  strategy, so OMPL grows the milestones with no connection attempts and we join every pair
  closer than ``radius`` (scipy's k-d tree), with the same exact check.
* **Along the skeleton.** Axis milestones also try the axis milestones next to them along the
  skeleton, so a long thin corridor is carried by sight lines down its middle.
* **Bridging.** A k-nearest roadmap starves at narrow doors; components left apart are joined
  by the shortest exact edges between each milestone and its ``bridge`` nearest milestones in
  other components (deterministic: sorted by length, Kruskal-style, fewest edges).
* **Connectivity.** The graph keeps one connected component: the one holding the user's points
  (an error if they fall apart), else the largest (ties: the one with the lowest-numbered
  milestone). Dropped milestones are reported with a :class:`checks.RoadmapWarning`.
"""

from __future__ import annotations

import math
import warnings
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence

import networkx as nx
import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou
from scipy.spatial import cKDTree

from ..errors import GraphError
from ..floorplan import FloorPlan
from . import checks
from .medial_axis import medial_axis_graph

#: Candidates drawn per rejection-sampling batch (fixed: the milestones depend on it).
SAMPLE_BATCH = 1024
#: Give up after this many candidates per requested milestone (a plan with almost no free area).
MAX_DRAWS_PER_MILESTONE = 1000
#: Most milestones a PRM may ask for (a 1,000,000-node roadmap is far beyond what the game uses).
MAX_SAMPLES = 1_000_000


def prm_graph(
    plan: FloorPlan,
    samples: int = 500,
    seed: int = 0,
    connect: str = "knn",
    k: int = 10,
    radius: float | None = None,
    extra_points: Iterable[Sequence[float]] = (),
    bridge: int = 30,
    axis: float = 0.3,
) -> nx.Graph:
    """PRM roadmap of ``plan`` with ``samples`` random milestones plus ``extra_points``.

    ``connect="knn"`` joins each milestone to its ``k`` nearest earlier ones (OMPL's strategy);
    ``connect="radius"`` joins all pairs closer than ``radius`` (default: PRM*'s radius, see
    :func:`prm_star_radius`). Components left apart (narrow doors starve a k-nearest roadmap) are
    then bridged: each milestone tries its ``bridge`` nearest milestones in other components, and
    the shortest exact edges that join components are added (0 turns this off). A fraction
    ``axis`` of the samples lies on the medial axis (:func:`sample_axis_points`), so doors get
    milestones, and these also try their neighbours along it (:func:`skeleton_neighbour_pairs`).
    Same plan, options and seed give the same graph, node for node.
    """
    _check_options(samples, seed, connect, k, radius, bridge, axis)
    extras = _extra_milestones(plan, extra_points)
    on_axis, skeleton, doors = _axis_milestones(plan, round(axis * samples), seed)
    drawn = np.concatenate(
        [extras, sample_free_points(plan, samples - len(on_axis), seed), on_axis]
    )
    kept = _first_occurrences(drawn)
    milestones = drawn[kept]
    if connect == "knn":
        candidates = grow_ompl_roadmap(plan, milestones, k)
    else:
        grow_ompl_roadmap(plan, milestones, 0)  # milestones only: OMPL cannot connect by radius
        if radius is None:
            radius = prm_star_radius(plan.area, len(milestones))
        candidates = radius_pairs(milestones, radius)
    along = _along_skeleton(skeleton, milestones, kept, len(drawn) - len(on_axis), doors)
    candidates = _union_pairs(candidates, along)
    if len(candidates):
        ok = checks.segments_in_free_space(
            plan, milestones[candidates[:, 0]], milestones[candidates[:, 1]]
        )
        edges = candidates[ok]
    else:
        edges = candidates
    if bridge:
        edges = bridge_components(plan, milestones, edges, int(bridge))
    graph = _component_graph(milestones, edges, len(extras), samples)
    graph.graph.update(
        method="prm", samples=int(samples), seed=int(seed), connect=connect,
        k=int(k), radius=None if connect == "knn" else float(radius), bridge=int(bridge),
        axis=float(axis),
    )
    return graph


def bridge_components(
    plan: FloorPlan, points: np.ndarray, edges: np.ndarray, tries: int
) -> np.ndarray:
    """Add the fewest, shortest exact edges that join components (Kruskal over candidates).

    Candidates: each point with its ``tries`` nearest points that lie in another component.
    Returns all edges, sorted.
    """
    full = nx.Graph()
    full.add_nodes_from(range(len(points)))
    full.add_edges_from(map(tuple, edges.tolist()))
    label = np.empty(len(points), dtype=np.int64)
    for c, component in enumerate(nx.connected_components(full)):
        label[list(component)] = c
    if label.max(initial=0) == 0:
        return edges
    _, near = cKDTree(points).query(points, k=min(tries + 1, len(points)))
    near = np.asarray(near).reshape(len(points), -1)
    rows = np.repeat(np.arange(len(points)), near.shape[1])
    cols = near.ravel()
    apart = label[rows] != label[cols]
    pairs = np.unique(np.sort(np.column_stack([rows[apart], cols[apart]]), axis=1), axis=0)
    if len(pairs) == 0:
        return edges
    ok = checks.segments_in_free_space(plan, points[pairs[:, 0]], points[pairs[:, 1]])
    pairs = pairs[ok]
    length = np.hypot(*(points[pairs[:, 0]] - points[pairs[:, 1]]).T)
    parent = list(range(int(label.max()) + 1))

    def root(c: int) -> int:
        while parent[c] != c:
            parent[c] = parent[parent[c]]
            c = parent[c]
        return c

    added = []
    for i in np.lexsort((pairs[:, 1], pairs[:, 0], length)):
        a, b = root(int(label[pairs[i, 0]])), root(int(label[pairs[i, 1]]))
        if a != b:
            parent[a] = b
            added.append(pairs[i])
    if not added:
        return edges
    both = np.concatenate([edges.reshape(-1, 2), np.asarray(added, dtype=np.int64)])
    return both[np.lexsort((both[:, 1], both[:, 0]))]


def _check_options(samples, seed, connect, k, radius, bridge, axis) -> None:
    """Raise a GraphError naming the CLI option of the first bad value."""

    def whole(value, least: int) -> bool:
        integer = isinstance(value, int | np.integer) and not isinstance(value, bool)
        return integer and value >= least

    def number(value) -> bool:
        real = isinstance(value, int | float | np.floating) and not isinstance(value, bool)
        return real and math.isfinite(value)

    problems = [
        (not whole(samples, 1), "samples", f"must be a positive integer, got {samples!r}"),
        (whole(samples, MAX_SAMPLES + 1), "samples",
         f"must be at most {MAX_SAMPLES:,}, got {samples!r}"),
        (not whole(seed, 0), "seed", f"must be a non-negative integer, got {seed!r}"),
        (connect not in ("knn", "radius"), "connect",
         f"must be 'knn' or 'radius', got {connect!r}"),
        (not whole(k, 1), "k", f"must be a positive integer, got {k!r}"),
        (whole(k, MAX_SAMPLES + 1), "k",
         f"must be at most {MAX_SAMPLES:,} (the most milestones), got {k!r}"),
        (radius is not None and not (number(radius) and radius > 0), "radius",
         f"must be a positive number, got {radius!r}"),
        (radius is not None and connect != "radius", "radius",
         "a radius needs `connect='radius'`"),
        (not whole(bridge, 0), "bridge", f"must be an integer >= 0, got {bridge!r}"),
        (whole(bridge, MAX_SAMPLES + 1), "bridge",
         f"must be at most {MAX_SAMPLES:,}, got {bridge!r}"),
        (not (number(axis) and 0 <= axis <= 1), "axis",
         f"must be a fraction in [0, 1], got {axis!r}"),
    ]
    for bad, parameter, message in problems:
        if bad:
            raise GraphError(f"prm: {message}", parameter)


def _first_occurrences(points: np.ndarray) -> np.ndarray:
    """Indices of the rows to keep, in order: each repeat of an earlier row is dropped (an extra
    point that is also an axis sample must not become two nodes at one place)."""
    _, first = np.unique(points, axis=0, return_index=True)
    return np.sort(first)


def _union_pairs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Sorted unique union of two (m, 2) pair arrays."""
    both = np.concatenate([a.reshape(-1, 2), b.reshape(-1, 2)]).astype(np.int64)
    return np.unique(both, axis=0) if len(both) else both


def _extra_milestones(plan: FloorPlan, extra_points: Iterable[Sequence[float]]) -> np.ndarray:
    """User points as an (m, 2) array, duplicates removed (first kept), each checked free."""
    seen: dict[tuple[float, float], None] = {}
    for i, point in enumerate(extra_points):
        try:
            x, y = (float(c) for c in point)
        except (TypeError, ValueError):
            raise GraphError(f"prm: extra point {i} is not an (x, y) pair: {point!r}") from None
        plan.require_free(x, y, what=f"prm extra point {i}")
        seen.setdefault((x, y), None)
    return np.asarray(list(seen), dtype=float).reshape(-1, 2)


def sample_free_points(plan: FloorPlan, count: int, seed: int) -> np.ndarray:
    """``count`` points uniform in the free space: rejection sampling in the bounding box."""
    return _rejection_sample(plan, count, np.random.default_rng(seed), _uniform_candidates)


def sample_axis_points(plan: FloorPlan, count: int, seed: int) -> np.ndarray:
    """``count`` points on the plan's medial-axis roadmap: its bottlenecks first, then uniform by
    length along it (as MAPRM does).

    Uniform samples rarely land in a door, and a k-nearest roadmap then misses the room behind
    it; the medial axis runs through every door, and its bottlenecks (``graph["bottlenecks"]``,
    see :func:`medial_axis.bottlenecks`) are the doors and the gaps beside furniture.
    """
    return _axis_milestones(plan, count, seed)[0]


def _axis_milestones(
    plan: FloorPlan, count: int, seed: int
) -> tuple[np.ndarray, nx.Graph, int]:
    """:func:`sample_axis_points`, the skeleton they lie on (an empty graph if none), and how
    many of the points (the first ones) are bottlenecks."""
    none = (np.zeros((0, 2)), nx.Graph(), 0)
    if count == 0:
        return none
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", checks.RoadmapWarning)
            skeleton = medial_axis_graph(plan)
    except GraphError:  # no skeleton to speak of: the uniform samples will do
        return none
    pos = checks.positions(skeleton)
    edges = checks.edge_array(skeleton)
    if len(edges) == 0:  # a lone centre point (a square room) is no passage
        return none
    doors = np.asarray(skeleton.graph["bottlenecks"], dtype=float).reshape(-1, 2)[:count]
    rest = count - len(doors)
    rng = np.random.default_rng([seed, 1])  # a stream independent of the uniform one
    lengths = np.hypot(*(pos[edges[:, 0]] - pos[edges[:, 1]]).T)
    pick = rng.choice(len(edges), size=rest, p=lengths / lengths.sum())
    t = rng.uniform(0.0, 1.0, size=(rest, 1))
    points = np.concatenate([doors, pos[edges[pick, 0]] * (1 - t) + pos[edges[pick, 1]] * t])
    free = checks.points_in_free_space(plan, points)
    return points[free], skeleton, int(free[: len(doors)].sum())


def _along_skeleton(
    skeleton: nx.Graph, milestones: np.ndarray, kept: np.ndarray, first_axis: int, doors: int
) -> np.ndarray:
    """Candidate edges between axis milestones that are neighbours along the skeleton.

    ``kept`` maps milestones to the drawn points (axis points start at ``first_axis``, the first
    ``doors`` of them bottlenecks, which do not stop the walks).
    """
    axis_ids = np.flatnonzero(kept >= first_axis)
    stops = kept[axis_ids] - first_axis >= doors
    return axis_ids[skeleton_neighbour_pairs(skeleton, milestones[axis_ids], stops)]


def skeleton_neighbour_pairs(
    skeleton: nx.Graph, points: np.ndarray, stops: np.ndarray | None = None
) -> np.ndarray:
    """Pairs of points that are next to each other along the skeleton, as sorted (i, j), i < j.

    Each point hangs on its nearest skeleton node; from there the skeleton is walked in every
    direction up to the first nodes that carry ``stops`` points (default: all), pairing it with
    every point met on the way. Along a corridor that is the next milestone down the corridor,
    however far; by straight-line distance the nearest milestones are mostly behind its walls.
    Door milestones see little of the corridor they open on, so they should not be stops.
    """
    if len(points) < 2 or skeleton.number_of_edges() == 0:
        return np.zeros((0, 2), dtype=np.int64)
    stops = np.ones(len(points), dtype=bool) if stops is None else np.asarray(stops, dtype=bool)
    _, node_of = cKDTree(checks.positions(skeleton)).query(points)
    carried: dict[int, list[int]] = defaultdict(list)
    for i, node in enumerate(node_of.tolist()):
        carried[node].append(i)
    stop_nodes = {int(node_of[i]) for i in np.flatnonzero(stops)}
    pairs = set()
    for start, mine in sorted(carried.items()):
        pairs.update((a, b) for a in mine for b in mine if a < b)  # points on one node
        seen, frontier = {start}, [start]
        while frontier:
            onward = []
            for node in frontier:
                for nxt in skeleton.neighbors(node):
                    if nxt in seen:
                        continue
                    seen.add(nxt)
                    pairs.update(tuple(sorted((a, b))) for a in mine for b in carried.get(nxt, ()))
                    if nxt not in stop_nodes:  # the first stop this way ends the walk
                        onward.append(nxt)
            frontier = onward
    return np.asarray(sorted(pairs), dtype=np.int64).reshape(-1, 2)


def _uniform_candidates(plan: FloorPlan, rng: np.random.Generator) -> np.ndarray:
    minx, miny, maxx, maxy = plan.bounds
    batch = rng.uniform((minx, miny), (maxx, maxy), size=(SAMPLE_BATCH, 2))
    return batch[checks.points_in_free_space(plan, batch)]


def _rejection_sample(plan: FloorPlan, count: int, rng: np.random.Generator, propose) -> np.ndarray:
    """Draw batches from ``propose(plan, rng)`` (accepted points) until ``count`` are found."""
    found: list[np.ndarray] = []
    have, drawn = 0, 0
    while have < count:
        if drawn > MAX_DRAWS_PER_MILESTONE * count:
            raise GraphError(
                f"prm: found only {have} of {count} samples in {drawn} draws; the free space "
                "fills too little of its bounding box (or has no narrow passages)"
            )
        keep = propose(plan, rng)
        drawn += SAMPLE_BATCH
        found.append(keep)
        have += len(keep)
    return np.concatenate(found)[:count] if found else np.zeros((0, 2))


def prm_star_radius(free_area: float, n: int) -> float:
    """PRM*'s connection radius in 2-D (Karaman and Frazzoli 2011), with which the roadmap is
    asymptotically connected wherever the free space is: ``gamma * sqrt(log n / n)`` with
    ``gamma = 2 * sqrt(1.5) * sqrt(free_area / pi)``."""
    n = max(n, 2)
    return 2.0 * math.sqrt(1.5) * math.sqrt(free_area / math.pi) * math.sqrt(math.log(n) / n)


def radius_pairs(points: np.ndarray, radius: float) -> np.ndarray:
    """All index pairs (i < j) closer than ``radius``, sorted."""
    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    pairs = np.sort(np.asarray(pairs, dtype=np.int64).reshape(-1, 2), axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def grow_ompl_roadmap(
    plan: FloorPlan,
    milestones: np.ndarray,
    k: int,
    motion_check: Callable[[tuple[float, float], tuple[float, float]], bool] | None = None,
) -> np.ndarray:
    """Grow OMPL's PRM over exactly ``milestones`` (in order), each joined to ``k`` nearest earlier.

    Returns the roadmap's edges as sorted (i, j) index pairs into ``milestones``, i < j.
    ``motion_check`` is OMPL's motion validator; the default accepts every motion, leaving the
    exact check to the caller (see the module docstring for why that gives the same roadmap).
    OMPL's log is silenced for the duration and restored afterwards. Every OMPL object lives in
    this call's scope, so nothing is left for the binding to report as leaked at exit.
    """
    previous_level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:  # every OMPL object dies inside the call, before the log level comes back
        return _grow(plan, milestones, k, motion_check or _accept_motion)
    finally:
        ou.setLogLevel(previous_level)


def _grow(plan: FloorPlan, milestones: np.ndarray, k: int, motion_check) -> np.ndarray:
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    minx, miny, maxx, maxy = plan.bounds
    bounds.setLow(0, minx)
    bounds.setLow(1, miny)
    bounds.setHigh(0, maxx)
    bounds.setHigh(1, maxy)
    space.setBounds(bounds)
    info = ob.SpaceInformation(space)
    info.setStateValidityChecker(lambda state: plan.contains(state[0], state[1]))
    info.setMotionValidator(_MotionValidator(info, motion_check))
    feed = _MilestoneFeed(milestones)
    info.setValidStateSamplerAllocator(lambda si: _FeedSampler(si, feed))
    info.setup()
    planner = og.PRM(info)
    problem = ob.ProblemDefinition(info)  # PRM computes edge costs from the objective
    problem.setOptimizationObjective(ob.PathLengthOptimizationObjective(info))
    planner.setProblemDefinition(problem)
    planner.setMaxNearestNeighbors(int(k))
    planner.setup()
    total = len(milestones)
    planner.growRoadmapPtc(
        ob.PlannerTerminationCondition(lambda: planner.milestoneCount() >= total or feed.exhausted)
    )
    data = ob.PlannerData(info)
    planner.getPlannerData(data)
    return _planner_data_edges(data, milestones)


def _accept_motion(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return True


def _planner_data_edges(data, milestones: np.ndarray) -> np.ndarray:
    """Map PlannerData vertices back to milestone indices (states are exact copies)."""
    index = {(float(x), float(y)): i for i, (x, y) in enumerate(milestones)}
    vertex_to_milestone = []
    for v in range(data.numVertices()):
        state = data.getVertex(v).getState()
        key = (state[0], state[1])
        if key not in index:  # pragma: no cover - OMPL moved a state: never seen
            raise GraphError(f"prm: OMPL returned a vertex {key} that is not a milestone")
        vertex_to_milestone.append(index[key])
    pairs = {
        tuple(sorted((vertex_to_milestone[v], vertex_to_milestone[w])))
        for v in range(data.numVertices())
        for w in data.getEdges(v)
    }
    return np.asarray(sorted(pairs), dtype=np.int64).reshape(-1, 2)


class _MilestoneFeed:
    """The precomputed milestones, handed out one by one."""

    def __init__(self, milestones: np.ndarray) -> None:
        self.points = [(float(x), float(y)) for x, y in milestones]
        self.next = 0

    @property
    def exhausted(self) -> bool:
        return self.next >= len(self.points)


class _FeedSampler(ob.ValidStateSampler):
    """Valid-state sampler that returns the next precomputed milestone."""

    def __init__(self, si, feed: _MilestoneFeed) -> None:
        super().__init__(si)
        self.feed = feed

    def sample(self, state) -> bool:
        if self.feed.exhausted:
            return False
        state[0], state[1] = self.feed.points[self.feed.next]
        self.feed.next += 1
        return True

    def sampleNear(self, state, near, distance) -> bool:  # OMPL's name
        return False  # only PRM's expansion step asks, and we never expand


class _MotionValidator(ob.MotionValidator):
    """Motion validator that asks a Python predicate on the two end points."""

    def __init__(self, si, check) -> None:
        super().__init__(si)
        self.check = check

    def checkMotion(self, s1, s2, *rest) -> bool:  # OMPL's name
        return bool(self.check((s1[0], s1[1]), (s2[0], s2[1])))


def _component_graph(
    milestones: np.ndarray, edges: np.ndarray, n_extra: int, samples: int
) -> nx.Graph:
    """The connected component that matters, relabelled 0..n-1 in milestone order."""
    full = nx.Graph()
    full.add_nodes_from(range(len(milestones)))
    full.add_edges_from(map(tuple, edges.tolist()))
    if n_extra:
        keep = nx.node_connected_component(full, 0)
        missing = [i for i in range(n_extra) if i not in keep]
        if missing:
            raise GraphError(
                f"prm: the roadmap does not connect extra point 0 with extra point(s) {missing} "
                f"({samples} samples); raise `samples` or `k`, or check that they share a room "
                "system"
            )
    else:
        keep = max(nx.connected_components(full), key=lambda c: (len(c), -min(c)))
    kept = sorted(keep)
    dropped = len(milestones) - len(kept)
    if dropped:
        checks.warn(
            f"prm: dropped {dropped} of {len(milestones)} milestones outside the kept connected "
            "component"
        )
    relabel = {old: new for new, old in enumerate(kept)}
    graph = nx.Graph()
    for old in kept:
        x, y = milestones[old]
        graph.add_node(relabel[old], pos=(float(x), float(y)))
    kept_edges = sorted(
        (relabel[u], relabel[v]) for u, v in edges.tolist() if u in relabel and v in relabel
    )
    graph.add_edges_from(kept_edges)
    graph.graph["dropped"] = int(dropped)
    return graph
