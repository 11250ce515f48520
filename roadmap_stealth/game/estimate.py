"""What building a game will cost, before it is built, and a clock that holds the build to a budget.

Building a game on a plan (:func:`~roadmap_stealth.game.build.build_game`) has three expensive
stages: the guard's detection table (one visibility star per node and a sight test per node
pair), the agent's visibility polygons of every node it can reach within the horizon, and their
overlay into atomic regions (or their rasterisation, for the raster area model). Their cost is
predicted from sizes known before the work: the graph's node count n, the m nodes the agent can
reach within T moves, the plan's vertex count V and what a few sample polygons (computed here
and kept, so they are not wasted) say: their vertices, their window edges (not on a wall) and
how often the window edges of two polygons cross, which decides the overlay's size in an open
floor (:func:`polygon_sizes`). The coefficients were fitted to
measured builds by ``scripts/calibrate_build_estimate.py``; the measurements, the fit and the
command are in docs/errors.md ("The game-build estimate"). The prediction is honest to within
a factor of a few on an idle machine (tested to a factor of 10), not a promise.

:class:`BuildClock` runs alongside the build: each stage reports in, and once the time budget
is spent the build stops between stages with a :class:`~roadmap_stealth.errors.BudgetError`
(nothing is half-built: the game object is never returned). The overlay reports in between its
own stages (noding, polygonising, each polygon's faces); each of those is one call into the
geometry library that cannot be stopped inside, which is why a build the estimate says cannot
fit is refused before it starts.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely

from ..errors import BudgetError
from .regions import overlay_tiles, window_edges

#: CPU seconds per unit of each cost term (the sizes of :func:`cost_terms`), fitted by
#: scripts/calibrate_build_estimate.py to measured builds (rounded; table and command in
#: docs/errors.md). ``star``: one visibility star, per plan vertex; ``pair``: one sight test of
#: a node pair of a roadmap; ``lattice_pair``: the same for lattice nodes, per plan vertex (their
#: sight lines graze wall corners exactly, the slow exact case); ``polygon``: one exact
#: visibility polygon, per polygon vertex; ``sample_edge``: sorting a sample polygon's edges into
#: walls and windows (per edge); ``overlay_edge``: the same for every polygon of the overlay;
#: ``overlay``: noding, polygonising and assigning faces, per noded segment (window edges, their
#: crossings and shared lines, the walls) times log2 of their number per overlay tile
#: (:func:`~.regions.overlay_tiles`); ``raster``: rasterising, per polygon vertex, plus
#: ``raster_grid`` once; ``fixed``: what every build pays (snapping, the plan's index, tables).
COEFFICIENTS = {
    "star": 2e-7,
    "pair": 1e-6,
    "lattice_pair": 3e-8,
    "polygon": 3.5e-6,
    "sample_edge": 1e-6,
    "overlay_edge": 1.2e-6,
    "overlay": 3e-6,
    "raster": 1e-5,
    "raster_grid": 0.2,
    "fixed": 0.05,
}
#: Peak bytes a build adds, per unit of the same sizes: ``pair`` per node pair (the detection
#: tables and their temporaries), ``star`` per node and plan vertex (the guard's visibility
#: stars), ``polygon`` per polygon vertex, ``segment`` per segment the exact overlay nodes (its
#: lines, faces and membership matrix), ``raster_polygon`` per rasterised polygon (a bit set of
#: about 2**18 cells, 32 kB, and its temporaries). Fitted to peak resident sets measured by
#: scripts/measure_build_memory.py (table in docs/errors.md).
BYTES = {"fixed": 2**20, "pair": 20, "star": 120, "polygon": 900, "segment": 1000,
         "raster_polygon": 2**17}
#: Sample polygons computed to learn their typical size (kept in the game's cover afterwards).
SAMPLE_POLYGONS = 6
#: A build estimated over its time budget is still run (announced by a note; the search then
#: gets what is left of the budget, if anything) when the estimate is within the larger of this
#: factor times the budget and :data:`ANNOUNCED_BUILD_SECONDS`, and stopped past that; beyond,
#: it is refused.
REFUSE_FACTOR = 3.0
ANNOUNCED_BUILD_SECONDS = 60.0
#: Just before the overlay (one stage the clock cannot stop inside) the build is stopped when,
#: at the pace the build has had so far, the overlay would end past this factor times the budget.
OVERRUN_FACTOR = 2.0


@dataclass
class BuildEstimate:
    """Predicted cost of a game build: ``seconds``, ``bytes``, the parts (seconds by stage) and
    the sizes they were computed from."""

    seconds: float
    bytes: int
    parts: dict[str, float]
    sizes: dict[str, Any]

    def describe(self) -> str:
        """One line: the estimate and the sizes behind it."""
        s = self.sizes
        return (f"building the game is estimated at {self.seconds:.2g} s and "
                f"{self.bytes / 2**20:.0f} MiB ({s['nodes']:,} nodes, {s['reachable']:,} reachable "
                f"within T = {s['horizon']}, plan of {s['plan_vertices']:,} vertices, "
                f"visibility polygons of about {s['polygon_vertices']:.0f} vertices, "
                f"{s['area_model']} areas)")

    def remedy(self) -> str:
        """What makes a build cheaper, in library terms (the CLI spells its own options)."""
        return ("a shorter horizon, a coarser roadmap (fewer nodes) or the raster area model "
                "make it cheaper; a larger `max_seconds` lets it run")


def sample_nodes(reachable: Sequence[int], count: int = SAMPLE_POLYGONS) -> list[int]:
    """Up to ``count`` nodes spread evenly over ``reachable`` (deterministic)."""
    nodes = sorted(reachable)
    if len(nodes) <= count:
        return nodes
    step = len(nodes) / count
    return [nodes[int(k * step)] for k in range(count)]


def estimate_build(*, nodes: int, reachable: int, plan_vertices: int,
                   sighted: int | None = None,
                   polygon_vertices: float, horizon: int, area_model: str,
                   exact_limit: int, lattice: bool = False, window_edges: float | None = None,
                   pair_crossings: float = 0.0, pair_overlaps: float = 0.0,
                   detection_tables: int = 1) -> BuildEstimate:
    """The predicted seconds and bytes of a build with these sizes (see the module docstring).

    ``area_model`` is the game's option ("auto" is resolved with ``exact_limit``, the most
    polygons overlaid exactly); ``polygon_vertices``, ``window_edges`` and ``pair_crossings``:
    what :func:`polygon_sizes` measured on sample polygons (window edges default to every edge,
    crossings to none); ``lattice``: the nodes sit on an axis-aligned grid (see
    :data:`COEFFICIENTS`); ``sighted``: the nodes whose detection table is computed (default:
    all); ``detection_tables``: how many detection tables are computed (a team's guards of
    distinct ranges each need one). Seconds are CPU seconds (an idle machine's wall time).
    """
    model = area_model if area_model != "auto" else (
        "exact" if reachable <= exact_limit else "raster")
    sizes = {"nodes": nodes, "sighted": nodes if sighted is None else sighted,
             "reachable": reachable, "horizon": horizon,
             "plan_vertices": plan_vertices, "polygon_vertices": polygon_vertices,
             "area_model": model, "lattice": lattice,
             "window_edges": polygon_vertices if window_edges is None else window_edges,
             "pair_crossings": pair_crossings, "pair_overlaps": pair_overlaps,
             "detection_tables": detection_tables}
    parts: dict[str, float] = {}
    for term, size in cost_terms(sizes).items():
        stage = TERM_STAGES[term]
        parts[stage] = parts.get(stage, 0.0) + COEFFICIENTS[term] * size
    n, m, v = float(nodes), float(reachable), max(float(plan_vertices), 3.0)
    b = BYTES
    total_bytes = (b["fixed"] + b["pair"] * n * n * detection_tables + b["star"] * n * v
                   + b["polygon"] * m * max(float(polygon_vertices), 3.0)
                   + (b["segment"] * overlay_size(sizes) if model == "exact"
                      else b["raster_polygon"] * m))
    return BuildEstimate(seconds=sum(parts.values()), bytes=int(total_bytes), parts=parts,
                         sizes=sizes)


#: The build stage each cost term of :data:`COEFFICIENTS` belongs to.
TERM_STAGES = {"star": "detections", "pair": "detections", "lattice_pair": "detections",
               "polygon": "polygons", "sample_edge": "polygons", "overlay_edge": "overlay",
               "overlay": "overlay", "raster": "raster", "raster_grid": "raster",
               "fixed": "fixed"}


def overlay_size(sizes: dict[str, Any]) -> float:
    """The segments the exact overlay nodes: every window edge, every crossing or overlap of
    two (scaled from the sample's pairs to all pairs of the m polygons) and the walls."""
    m = sizes["reachable"]
    pairs = (sizes["pair_crossings"] + sizes.get("pair_overlaps", 0.0)) * m * (m - 1) / 2
    return m * sizes["window_edges"] + pairs + max(sizes["plan_vertices"], 3)


def cost_terms(sizes: dict[str, Any]) -> dict[str, float]:
    """The size each coefficient of :data:`COEFFICIENTS` multiplies, for a build of ``sizes``
    (the keys of :attr:`BuildEstimate.sizes`); the calibration script fits on the same terms."""
    # the detection terms count the nodes whose table is computed (older sizes: every node)
    n, m = float(sizes.get("sighted", sizes["nodes"])), float(sizes["reachable"])
    v, pv = max(float(sizes["plan_vertices"]), 3.0), max(float(sizes["polygon_vertices"]), 3.0)
    lattice = sizes["lattice"] in (True, "True")
    # the sample's and the overlay's edges are sorted into walls and windows by their end
    # points' distances to the nearby wall segments (a tree query: about constant per edge)
    tables = float(sizes.get("detection_tables", 1))  # one per distinct guard range
    terms = {"star": tables * n * v, "pair": 0 if lattice else tables * n * n,
             "lattice_pair": tables * n * n * v if lattice else 0, "polygon": m * pv,
             "sample_edge": min(m, SAMPLE_POLYGONS) * pv, "fixed": 1.0}
    if sizes["area_model"] == "exact":
        segments = overlay_size(sizes)
        # a large overlay is noded, polygonised and assigned in tiles x tiles pieces of about
        # segments / tiles**2 segments each (regions.overlay_tiles)
        tiles = overlay_tiles(m * float(sizes["window_edges"]), m)
        terms.update(overlay_edge=m * pv,
                     overlay=segments * math.log2(segments / tiles**2 + 2))
    else:
        terms.update(raster_grid=1.0, raster=m * pv)
    return {k: float(x) for k, x in terms.items()}


def is_lattice(points: Any, edges: Sequence[tuple[int, int]]) -> bool:
    """True when nearly all edges (90%) are axis-parallel: a grid roadmap's lattice."""
    if not len(edges):
        return False
    straight = sum(1 for u, v in edges
                   if points[u][0] == points[v][0] or points[u][1] == points[v][1])
    return straight >= 0.9 * len(edges)


def polygon_vertex_count(polygons: Sequence[Any]) -> float:
    """Mean vertex count of ``polygons`` (3 for none)."""
    counts = [shapely.get_num_coordinates(p) for p in polygons if p is not None]
    return float(sum(counts) / len(counts)) if counts else 3.0


def polygon_sizes(polygons: Sequence[Any], walls: Any) -> dict[str, float]:
    """What the sample ``polygons`` say about the overlay of all of them: their mean vertex
    count, their mean count of window edges (edges not on a wall, the only ones the exact
    overlay nodes), and per pair of polygons the mean number of window edges that cross (each
    crossing makes a vertex, and about a face, of the overlay: in an open floor where every
    polygon overlaps every other they dwarf the edges) or share a piece of line (noded too).
    Edges of one polygon never count against each other."""
    present = [p for p in polygons if p is not None and not p.is_empty]
    sizes = {"polygon_vertices": polygon_vertex_count(present), "window_edges": 0.0,
             "pair_crossings": 0.0, "pair_overlaps": 0.0}
    if not present or walls is None:
        return sizes
    edges, owner = window_edges(present, walls)
    sizes["window_edges"] = len(edges) / len(present)
    if len(present) > 1 and len(edges):
        tree, pairs = shapely.STRtree(edges), len(present) * (len(present) - 1) / 2

        def count(predicate: str) -> int:  # pairs of edges of different polygons
            a, b = tree.query(edges, predicate=predicate)
            return int(np.count_nonzero(owner[a] < owner[b]))

        # two segments that meet either cross, touch (at an end) or share a piece of line
        crossings = count("crosses")
        sizes["pair_crossings"] = crossings / pairs
        sizes["pair_overlaps"] = (count("intersects") - crossings - count("touches")) / pairs
    return sizes


@dataclass
class BuildClock:
    """Stage times of one build, and the budget they are held to (None: no limit).

    ``lap(stage)`` records the time since the previous lap and raises
    :class:`~roadmap_stealth.errors.BudgetError` when the budget is spent; ``check(stage)`` only
    checks; ``check_ahead(stage, cpu_seconds)`` stops before a stage that would overrun.
    ``estimate`` (if known) is quoted in the error. ``spent``: seconds of the budget used before
    the build began (a command counts reading the plan and building the roadmap).
    """

    max_seconds: float | None = None
    estimate: BuildEstimate | None = None
    spent: float = 0.0
    started: float = field(default_factory=time.perf_counter)
    stages: dict[str, float] = field(default_factory=dict)
    #: the same stages in CPU seconds of this process (what the estimate is calibrated on: on a
    #: loaded machine wall time runs longer)
    cpu_stages: dict[str, float] = field(default_factory=dict)
    _last: float = 0.0
    _cpu_last: float = field(default_factory=time.process_time)
    #: laps come from the build's threads too (:mod:`roadmap_stealth.threads`): each interval
    #: is counted once, in the stage of the lap that ends it
    _lap_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def __post_init__(self) -> None:
        self._last = self.spent  # the first stage starts when the build does

    def elapsed(self) -> float:
        """Seconds of the budget used: before the build and since it began."""
        return self.spent + time.perf_counter() - self.started

    def pace(self) -> float:
        """Wall seconds per CPU second of this build so far (at least 1): how much the machine's
        load stretches the estimate, which is in CPU seconds."""
        wall, cpu = sum(self.stages.values()), sum(self.cpu_stages.values())
        return max(1.0, wall / cpu) if cpu > 0 else 1.0

    def lap(self, stage: str, check: bool = True) -> None:
        with self._lap_lock:
            now, cpu = self.elapsed(), time.process_time()
            self.stages[stage] = self.stages.get(stage, 0.0) + now - self._last
            self.cpu_stages[stage] = self.cpu_stages.get(stage, 0.0) + cpu - self._cpu_last
            self._last, self._cpu_last = now, cpu
        if check:
            self.check(stage)

    def check(self, stage: str) -> None:
        if self.max_seconds is None:
            return
        spent = self.elapsed()
        if spent <= self.max_seconds:
            return
        predicted = (f"; the estimate was {self.estimate.seconds:.2g} s"
                     if self.estimate is not None else "")
        raise BudgetError(
            f"the time budget of {self.max_seconds:g} s ran out while building the game "
            f"(after the {stage}, {spent:.2g} s{self._before()}{predicted}); nothing was "
            f"searched. {_CHEAPER}", "max_seconds")

    def check_ahead(self, stage: str, cpu_seconds: float) -> None:
        """Stop now (BudgetError) when ``stage``, estimated at ``cpu_seconds`` of CPU and one
        call the clock cannot stop inside, would end past :data:`OVERRUN_FACTOR` times the
        budget at the build's pace so far (:meth:`pace`)."""
        if self.max_seconds is None:
            return
        pace, spent = self.pace(), self.elapsed()
        if spent + pace * cpu_seconds <= OVERRUN_FACTOR * self.max_seconds:
            return
        slower = f", {pace:.1f} x its CPU time at this machine's pace so far" if pace > 1.05 else ""
        raise BudgetError(
            f"the time budget of {self.max_seconds:g} s would run out while building the game: "
            f"the {stage} (which cannot be stopped half-way) is estimated at "
            f"{pace * cpu_seconds:.2g} s{slower}, after {spent:.2g} s spent{self._before()}; "
            f"nothing was searched. {_CHEAPER}", "max_seconds")

    def _before(self) -> str:
        return f", {self.spent:.2g} s of it before the build" if self.spent >= 0.05 else ""


_CHEAPER = ("A shorter horizon, a coarser roadmap or the raster area model make the build "
            "cheaper; a larger max_seconds lets it finish")


def build_limit(max_seconds: float) -> float:
    """The most a build estimated over the budget ``max_seconds`` may take before it is stopped
    (and the most its estimate may be for it to be tried at all)."""
    return max(REFUSE_FACTOR * max(max_seconds, 1e-3), ANNOUNCED_BUILD_SECONDS)


def check_build_budget(estimate: BuildEstimate, max_seconds: float | None,
                       spent: float = 0.0) -> tuple[str | None, float | None]:
    """(note, deadline) of a build against the time budget ``max_seconds`` (``spent`` of it
    already used): a build estimated to fit is held to the budget (no note); one estimated over
    it but within :func:`build_limit` is announced and held to that limit, the search then getting
    what is left of the budget; one estimated beyond the limit is refused (BudgetError)."""
    if max_seconds is None:
        return None, None
    if spent + estimate.seconds <= max_seconds:
        return None, max_seconds
    before = f" ({spent:.2g} s of it spent before the build)" if spent >= 0.05 else ""
    limit = build_limit(max_seconds)
    if spent + estimate.seconds > limit:
        raise BudgetError(f"{estimate.describe()}, more than the time budget of "
                          f"{max_seconds:g} s{before} and more than the {limit:g} s a build "
                          f"over its budget may take; {estimate.remedy()}", "max_seconds")
    return (f"{estimate.describe()}, more than the time budget of {max_seconds:g} s{before}: "
            f"the game is built anyway (stopped past {limit:g} s) and the search then gets what "
            "is left of the budget (none: its proven fallback answers)", limit)
