"""Roadmaps (PRM through OMPL, medial axis, grid via the dispatcher): every graph is checked
exactly against the plan, PRM is checked against brute-force references and for determinism."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import networkx as nx
import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

from roadmap_stealth.errors import FloorPlanError, GraphError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.roadmaps import build_roadmap, checks, medial_axis, prm
from roadmap_stealth.visibility import sees

# ---------------------------------------------------------------- plans


def three_rooms() -> FloorPlan:
    """30 x 20: three rooms side by side joined by 2 m doors, a pillar in the west room."""
    free = box(0, 0, 30, 20)
    for wall in (box(10, 0, 11, 8), box(10, 10, 11, 20), box(20, 5, 21, 20), box(4, 4, 6, 6)):
        free = free.difference(wall)
    return FloorPlan(free=free, name="three-rooms")


THREE_ROOMS = [box(0, 0, 10, 20), box(11, 0, 20, 20), box(21, 0, 30, 20)]


def pinch_plan() -> FloorPlan:
    """Grid plan with two blocked cells touching at a corner: a pinch point at (3, 3)."""
    from roadmap_stealth.loaders.grid_text import plan_from_ascii

    return plan_from_ascii("......\n......\n..#...\n...#..\n......\n......\n", name="pinch")


def corridor_with_rooms(rooms_per_side: int = 6) -> FloorPlan:
    """A 1 m corridor between two rows of 10 x 4.5 m rooms, each behind a 0.8 m door in a
    0.2 m wall: the narrow-passage case uniform PRM samples handle worst."""
    length = 10 * rooms_per_side
    walls = [box(0, 4.5, length, 4.7), box(0, 5.7, length, 5.9)]
    for x in range(10, length, 10):
        walls += [box(x, 0, x + 0.2, 4.5), box(x, 5.9, x + 0.2, 10)]
    doors = [box(x + 4, 4.4, x + 4.8, 4.8) for x in range(0, length, 10)]
    doors += [box(x + 6, 5.6, x + 6.8, 6.0) for x in range(0, length, 10)]
    outer = box(0, 0, length, 10)
    free = outer.difference(shapely.union_all(walls)).union(shapely.union_all(doors))
    return FloorPlan(free=shapely.normalize(free.intersection(outer)), name="corridor-rooms")


def two_islands() -> FloorPlan:
    return FloorPlan(free=MultiPolygon([box(0, 0, 10, 10), box(20, 0, 24, 4)]), name="islands")


def room_with_boxes(boxes) -> FloorPlan:
    """A 20 x 12 room minus rectangular obstacles (x, y, w, h); the largest part if it splits."""
    free = box(0, 0, 20, 12)
    for x, y, w, h in boxes:
        free = free.difference(box(x, y, x + w, y + h))
    if free.geom_type != "Polygon":
        free = max(free.geoms, key=lambda g: g.area)
    return FloorPlan(free=shapely.normalize(free))


@st.composite
def slanted_plans(draw) -> FloorPlan:
    """A random star-shaped hall minus rotated walls: no axis-aligned luck."""
    count = draw(st.integers(5, 12))
    jitter = draw(st.lists(st.floats(0, 0.8), min_size=count, max_size=count))
    angles = (np.arange(count) + np.asarray(jitter)) * (2 * np.pi / count)
    radii = np.asarray(draw(st.lists(st.floats(4, 10), min_size=count, max_size=count)))
    hall = Polygon(np.column_stack([radii * np.cos(angles), radii * np.sin(angles)]))
    walls = []
    for _ in range(draw(st.integers(0, 3))):
        x, y = draw(st.floats(-3, 3)), draw(st.floats(-3, 3))
        length, angle = draw(st.floats(1, 5)), draw(st.floats(0, np.pi))
        wall = shapely.affinity.rotate(box(-length / 2, -0.1, length / 2, 0.1), angle,
                                       use_radians=True)
        walls.append(shapely.affinity.translate(wall, x, y))
    free = hall.difference(shapely.union_all(walls)) if walls else hall
    if free.geom_type != "Polygon":
        free = max(free.geoms, key=lambda g: g.area)
    assume(free.is_valid and free.area > 10)
    return FloorPlan(free=shapely.normalize(free))


def bundled_plans() -> list[FloorPlan]:
    from roadmap_stealth.loaders import bundled_map, bundled_maps, load_plan

    return [load_plan(bundled_map(name)) for name in bundled_maps()]


def office() -> FloorPlan:
    from roadmap_stealth.loaders import bundled_map, load_plan

    return load_plan(bundled_map("office.geojson"))


#: The office's rooms and corridor, from its layout (walls 0.2 thick; see maps/office.geojson).
OFFICE_ROOMS = {
    "A": box(0, 11.2, 10, 20), "B": box(10.2, 11.2, 20, 20), "C": box(20.2, 11.2, 30, 20),
    "corridor": box(0, 9, 30, 11), "D": box(0, 0, 15, 8.8), "E": box(15.2, 0, 30, 8.8),
}


def all_plans() -> list[FloorPlan]:
    return [three_rooms(), pinch_plan(), corridor_with_rooms(3), *bundled_plans()]


def json_bytes(graph: nx.Graph) -> str:
    return json.dumps(nx.node_link_data(graph, edges="edges"), sort_keys=True)


def reference_valid(plan: FloorPlan, graph: nx.Graph, most: int = 400) -> None:
    """Independent of checks.py: the public ``sees`` per edge (all edges, or a seeded sample of
    ``most`` of them on big graphs, to keep the suite fast), shapely ``covers`` per node."""
    assert graph.number_of_nodes() > 0
    assert sorted(graph.nodes) == list(range(graph.number_of_nodes()))
    for _, pos in graph.nodes(data="pos"):
        assert isinstance(pos[0], float) and isinstance(pos[1], float)
        assert plan.free.covers(Point(pos))
    edges = list(graph.edges)
    assert all(u != v for u, v in edges)
    if len(edges) > most:
        pick = np.random.default_rng(len(edges)).choice(len(edges), size=most, replace=False)
        edges = [edges[i] for i in sorted(pick)]
    for u, v in edges:
        assert sees(plan, graph.nodes[u]["pos"], graph.nodes[v]["pos"]), (u, v)
    assert nx.is_connected(graph)


# ---------------------------------------------------------------- every plan, every method

METHOD_OPTIONS = {
    "grid": {},
    "prm": {"samples": 300, "seed": 1},
    "medial-axis": {},
}


@pytest.mark.parametrize("method", sorted(METHOD_OPTIONS))
@pytest.mark.parametrize("plan", all_plans(), ids=lambda p: p.name)
def test_every_method_gives_a_valid_connected_roadmap(plan, method):
    if method == "grid":
        pytest.importorskip("roadmap_stealth.roadmaps.grid")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = build_roadmap(plan, method, **METHOD_OPTIONS[method])
    reference_valid(plan, graph)
    checks.check_roadmap(plan, graph)  # every edge, exactly
    assert graph.graph["method"] == method


# ---------------------------------------------------------------- exact checks


def random_segments(plan: FloorPlan, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    pts = prm.sample_free_points(plan, 2 * n, seed)
    return pts[:n], pts[n:]


@pytest.mark.parametrize("plan", [three_rooms(), pinch_plan()], ids=lambda p: p.name)
def test_segment_check_matches_sees_one_by_one(plan):
    a, b = random_segments(plan, 300, seed=7)
    # segments through the pinch point, a hair beside it, along walls and a hair inside them:
    # float geometry cannot decide these, the exact predicate must
    eps = 1e-12
    a = np.vstack([a, [[2.5, 2.5], [2.5, 2.5 + eps], [2.5 + eps, 2.5], [0.0, 0.0], [0.5, 4.0],
                       [1.5, 3.5], [1.5, 3.5 - eps], [1.5, 3.5 + eps]]])
    b = np.vstack([b, [[3.5, 3.5], [3.5, 3.5 + eps], [3.5 + eps, 3.5], [0.0, 6.0], [5.5, 4.0],
                       [2.5, 4.5], [2.5, 4.5 - eps], [2.5, 4.5 + eps]]])
    got = checks.segments_in_free_space(plan, a, b)
    want = np.array([sees(plan, tuple(p), tuple(q)) for p, q in zip(a, b, strict=True)])
    np.testing.assert_array_equal(got, want)
    assert want.any() and not want.all()


@pytest.mark.parametrize("plan", bundled_plans(), ids=lambda p: p.name)
def test_segment_check_matches_sees_on_bundled_plans(plan):
    a, b = random_segments(plan, 150, seed=3)
    b = a + (b - a) * np.random.default_rng(4).uniform(0.05, 1.0, size=(len(a), 1))
    free = checks.points_in_free_space(plan, b)
    a, b = a[free], b[free]
    # and segments between wall vertices: along walls, through corners, across doors
    corners = np.unique(shapely.get_coordinates(plan.free.boundary), axis=0)
    pick = np.random.default_rng(5).integers(0, len(corners), size=(150, 2))
    a = np.vstack([a, corners[pick[:, 0]]])
    b = np.vstack([b, corners[pick[:, 1]]])
    got = checks.segments_in_free_space(plan, a, b)
    want = [sees(plan, tuple(p), tuple(q)) for p, q in zip(a, b, strict=True)]
    np.testing.assert_array_equal(got, want)
    assert any(want[-150:]) and not all(want[-150:])


def test_segment_check_rejects_the_pinch_and_accepts_grazing():
    plan = pinch_plan()
    starts = [[2.5, 2.5], [0.5, 4.0], [0.0, 0.0], [2.5, 2.5]]
    ends = [[3.5, 3.5], [5.5, 4.0], [6.0, 0.0], [3.5, 1.5]]
    ok = checks.segments_in_free_space(plan, starts, ends)
    # through the pinch: blocked; along a blocked edge, the outer wall, or via a corner: free
    assert ok.tolist() == [False, True, True, True]
    into_wall = checks.segments_in_free_space(plan, [[2.5, 2.5]], [[3.5, 2.5]])  # end in a wall
    assert not into_wall[0]


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 10_000))
def test_segment_check_matches_shapely_where_there_are_no_pinches(seed):
    plan = three_rooms()
    a, b = random_segments(plan, 20, seed)
    want = [plan.free.covers(LineString([p, q])) for p, q in zip(a, b, strict=True)]
    np.testing.assert_array_equal(checks.segments_in_free_space(plan, a, b), want)


def test_check_roadmap_names_each_problem():
    plan = three_rooms()
    good = nx.Graph()
    good.add_node(0, pos=(1.0, 1.0))
    good.add_node(1, pos=(9.0, 1.0))
    good.add_edge(0, 1)
    checks.check_roadmap(plan, good)
    through_wall = good.copy()
    through_wall.add_node(2, pos=(15.0, 1.0))
    through_wall.add_edge(1, 2)
    with pytest.raises(GraphError, match="leave the closed free space"):
        checks.check_roadmap(plan, through_wall)
    outside = good.copy()
    outside.nodes[1]["pos"] = (10.5, 1.0)
    with pytest.raises(GraphError, match="outside the free space"):
        checks.check_roadmap(plan, outside)
    apart = good.copy()
    apart.add_node(2, pos=(15.0, 15.0))
    with pytest.raises(GraphError, match="not connected"):
        checks.check_roadmap(plan, apart)
    looped = good.copy()
    looped.add_edge(0, 0)
    with pytest.raises(GraphError, match="self-loops"):
        checks.check_roadmap(plan, looped)


def test_clearances_against_hand_computed_values():
    plan = FloorPlan(free=box(0, 0, 10, 4))
    graph = nx.Graph()
    graph.add_node(0, pos=(2.0, 2.0))
    graph.add_node(1, pos=(8.0, 1.0))
    graph.add_edge(0, 1)
    assert checks.edge_clearances(plan, graph) == pytest.approx([1.0])
    assert checks.node_clearances(plan, [(2.0, 2.0), (9.5, 3.0)]) == pytest.approx([2.0, 0.5])
    assert checks.largest_clearance(plan) == pytest.approx(2.0, rel=1e-2)


# ---------------------------------------------------------------- PRM


def brute_force_knn_candidates(points: np.ndarray, k: int) -> set[tuple[int, int]]:
    """Each milestone i joined to its k nearest among 0..i-1 (OMPL PRM's strategy)."""
    pairs = set()
    for i in range(1, len(points)):
        d = np.hypot(*(points[:i] - points[i]).T)
        for j in np.argsort(d, kind="stable")[:k]:
            pairs.add((int(j), i))
    return pairs


def test_ompl_knn_candidates_match_brute_force():
    plan = three_rooms()
    pts = prm.sample_free_points(plan, 200, seed=3)
    got = {tuple(e) for e in prm.grow_ompl_roadmap(plan, pts, 6).tolist()}
    assert got == brute_force_knn_candidates(pts, 6)


def test_checking_after_ompl_equals_an_exact_validator_inside_ompl():
    plan = pinch_plan()
    pts = prm.sample_free_points(plan, 150, seed=5)
    candidates = prm.grow_ompl_roadmap(plan, pts, 8)
    ok = checks.segments_in_free_space(plan, pts[candidates[:, 0]], pts[candidates[:, 1]])
    inside = prm.grow_ompl_roadmap(plan, pts, 8, motion_check=lambda p, q: sees(plan, p, q))
    assert {tuple(e) for e in candidates[ok].tolist()} == {tuple(e) for e in inside.tolist()}
    assert not ok.all()  # some candidates cross a wall or the pinch


def test_radius_connection_matches_brute_force():
    plan = three_rooms()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = prm.prm_graph(plan, samples=150, seed=2, connect="radius", radius=2.5, bridge=0,
                              axis=0.0)
    pts = checks.positions(graph)
    want = set()
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            if np.hypot(*(pts[i] - pts[j])) <= 2.5 and sees(plan, tuple(pts[i]), tuple(pts[j])):
                want.add((i, j))
    assert {tuple(sorted(e)) for e in graph.edges} == want
    assert graph.graph["radius"] == 2.5


def test_bridging_everything_gives_the_minimum_spanning_tree_of_the_visibility_graph():
    plan = three_rooms()
    pts = prm.sample_free_points(plan, 60, seed=9)
    edges = prm.bridge_components(plan, pts, np.zeros((0, 2), dtype=np.int64), tries=59)
    complete = nx.Graph()
    for i in range(len(pts)):
        for j in range(i + 1, len(pts)):
            if sees(plan, tuple(pts[i]), tuple(pts[j])):
                complete.add_edge(i, j, weight=float(np.hypot(*(pts[i] - pts[j]))))
    mst = nx.minimum_spanning_tree(complete)
    assert {tuple(e) for e in edges.tolist()} == {tuple(sorted(e)) for e in mst.edges}


def test_bridging_joins_rooms_a_sparse_roadmap_misses():
    plan = three_rooms()
    pts = prm.sample_free_points(plan, 120, seed=1)
    candidates = prm.grow_ompl_roadmap(plan, pts, 2)
    ok = checks.segments_in_free_space(plan, pts[candidates[:, 0]], pts[candidates[:, 1]])
    before = nx.Graph(candidates[ok].tolist())
    before.add_nodes_from(range(len(pts)))
    bridged = prm.bridge_components(plan, pts, candidates[ok], tries=30)
    after = nx.Graph(bridged.tolist())
    after.add_nodes_from(range(len(pts)))
    assert set(before.edges) <= set(after.edges)
    added = after.number_of_edges() - before.number_of_edges()
    joined = nx.number_connected_components(before) - nx.number_connected_components(after)
    assert added == joined > 0
    assert checks.segments_in_free_space(plan, pts[bridged[:, 0]], pts[bridged[:, 1]]).all()


def test_axis_samples_lie_on_the_medial_axis():
    plan = FloorPlan(free=box(0, 0, 20, 2))  # the axis is y = 1 between x = 1 and x = 19
    pts = prm.sample_axis_points(plan, 50, seed=3)
    np.testing.assert_allclose(pts[:, 1], 1.0, atol=1e-9)
    assert pts[:, 0].min() >= 1.0 - 1e-9 and pts[:, 0].max() <= 19.0 + 1e-9
    assert np.array_equal(pts, prm.sample_axis_points(plan, 50, seed=3))


def test_samples_are_uniform_in_free_space_and_seeded():
    plan = three_rooms()
    a = prm.sample_free_points(plan, 2000, seed=11)
    assert np.array_equal(a, prm.sample_free_points(plan, 2000, seed=11))
    assert not np.array_equal(a, prm.sample_free_points(plan, 2000, seed=12))
    assert checks.points_in_free_space(plan, a).all()
    west = np.mean(a[:, 0] < 10)  # the west room is 10x20 minus a 2x2 pillar
    expected = (200 - 4) / plan.area
    assert abs(west - expected) < 4 * np.sqrt(expected * (1 - expected) / len(a))


def test_prm_is_deterministic_twice_in_one_process():
    plan = three_rooms()
    first = prm.prm_graph(plan, samples=200, seed=4, extra_points=[(1, 1)])
    second = prm.prm_graph(plan, samples=200, seed=4, extra_points=[(1, 1)])
    assert json_bytes(first) == json_bytes(second)
    other = prm.prm_graph(plan, samples=200, seed=5, extra_points=[(1, 1)])
    assert json_bytes(first) != json_bytes(other)


SUBPROCESS_BUILD = """
import json, sys, networkx as nx
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import build_roadmap
plan = load_plan(bundled_map("office.geojson"))
graphs = [
    build_roadmap(plan, "prm", samples=200, seed=4, connect="knn", k=10, radius=None,
                  extra_points=[(1, 1)]),
    build_roadmap(plan, "medial-axis", step=None),
]
sys.stdout.write(json.dumps([nx.node_link_data(g, edges="edges") for g in graphs], sort_keys=True))
"""


def test_roadmaps_are_deterministic_across_processes_and_silent():
    runs = [
        subprocess.run([sys.executable, "-c", SUBPROCESS_BUILD], capture_output=True, text=True)
        for _ in range(2)
    ]
    for run in runs:
        assert run.returncode == 0, run.stderr
        assert run.stderr == ""  # no OMPL log lines, no binding leak report at exit
    assert runs[0].stdout == runs[1].stdout
    plan = office()
    here = [
        prm.prm_graph(plan, samples=200, seed=4, extra_points=[(1, 1)]),
        medial_axis.medial_axis_graph(plan),
    ]
    data = [nx.node_link_data(g, edges="edges") for g in here]
    assert runs[0].stdout == json.dumps(data, sort_keys=True)


def test_extra_points_become_the_first_nodes_and_are_connected():
    plan = three_rooms()
    extras = [(1.0, 1.0), (29.0, 19.0), (15.0, 10.0), (1.0, 1.0)]
    graph = prm.prm_graph(plan, samples=300, seed=0, extra_points=extras)
    assert [graph.nodes[i]["pos"] for i in range(3)] == extras[:3]  # duplicate dropped
    reference_valid(plan, graph)


def test_an_extra_point_on_an_axis_sample_is_one_node():
    plan = office()
    door = tuple(medial_axis.medial_axis_graph(plan).graph["bottlenecks"][0])  # an axis sample
    graph = prm.prm_graph(plan, samples=100, seed=1, extra_points=[door])
    pts = checks.positions(graph)
    assert len(np.unique(pts, axis=0)) == len(pts) == 100
    assert graph.nodes[0]["pos"] == door
    reference_valid(plan, graph)


def test_extra_point_in_a_wall_is_refused():
    with pytest.raises(FloorPlanError, match="extra point 1"):
        prm.prm_graph(three_rooms(), samples=20, extra_points=[(1, 1), (10.5, 1.0)])


def test_extra_points_that_cannot_be_joined_raise():
    with pytest.raises(GraphError, match="does not connect"):
        prm.prm_graph(two_islands(), samples=100, extra_points=[(1, 1), (21, 1)])


def test_largest_component_is_kept_with_a_warning():
    plan = two_islands()
    with pytest.warns(checks.RoadmapWarning, match="dropped"):
        graph = prm.prm_graph(plan, samples=200, seed=1)
    pts = checks.positions(graph)
    assert (pts[:, 0] <= 10).all()  # the big island
    assert graph.graph["dropped"] == 200 - graph.number_of_nodes()
    assert graph.graph["dropped"] > 0


def test_extra_points_choose_the_kept_component():
    with pytest.warns(checks.RoadmapWarning):
        graph = prm.prm_graph(two_islands(), samples=200, seed=1, extra_points=[(21, 1)])
    assert (checks.positions(graph)[:, 0] >= 20).all()


@pytest.mark.parametrize(
    "options, option",
    [
        ({"samples": 0}, "--samples"),
        ({"k": 0}, "--k"),
        ({"connect": "nearest"}, "--connect"),
        ({"radius": -1.0, "connect": "radius"}, "--radius"),
        ({"seed": -3}, "--graph-seed"),
        ({"axis": 1.5}, "--axis"),
        ({"bridge": -1}, "--bridge"),
        ({"radius": 2.0}, "--radius"),  # a radius with connect="knn" would be ignored
        ({"radius": "3", "connect": "radius"}, "--radius"),
        ({"samples": True}, "--samples"),
        ({"axis": float("nan")}, "--axis"),
    ],
)
def test_prm_rejects_bad_options(options, option):
    """Each bad option raises a GraphError naming the CLI option."""
    with pytest.raises(GraphError) as info:
        prm.prm_graph(three_rooms(), **options)
    assert info.value.source == option


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    k=st.integers(1, 8),
    connect=st.sampled_from(["knn", "radius"]),
    holes=st.lists(
        st.tuples(st.floats(1, 17), st.floats(1, 9), st.floats(0.3, 3), st.floats(0.3, 3)),
        max_size=4,
    ),
)
def test_prm_property_valid_on_random_plans(seed, k, connect, holes):
    plan = room_with_boxes(holes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = prm.prm_graph(plan, samples=60, seed=seed, k=k, connect=connect)
    reference_valid(plan, graph)


# ---------------------------------------------------------------- medial axis


def test_medial_axis_keeps_clear_of_walls_and_reaches_every_room():
    plan = three_rooms()
    graph = medial_axis.medial_axis_graph(plan)
    clearance = checks.edge_clearances(plan, graph)
    assert np.median(clearance) >= 0.3 * checks.largest_clearance(plan)
    pts = shapely.points(checks.positions(graph))
    for room in THREE_ROOMS:
        core = room.buffer(-1.0)  # well inside the room, away from its doors
        assert shapely.contains(core, pts).any(), room


def test_medial_axis_runs_down_a_corridor_centre():
    plan = FloorPlan(free=box(0, 0, 40, 3))
    graph = medial_axis.medial_axis_graph(plan, step=1.0)
    pts = checks.positions(graph)
    np.testing.assert_allclose(pts[:, 1], 1.5, atol=1e-6)
    assert pts[:, 0].min() <= 1.6 and pts[:, 0].max() >= 38.4  # ends a half-width from the walls
    assert nx.is_connected(graph) and max(d for _, d in graph.degree) == 2
    lengths = [np.hypot(*(pts[u] - pts[v])) for u, v in graph.edges]
    assert np.allclose(lengths, np.mean(lengths)) and 0.7 <= np.mean(lengths) <= 1.4


def test_medial_axis_step_sets_edge_length():
    plan = three_rooms()
    for step in (0.5, 2.0):
        graph = medial_axis.medial_axis_graph(plan, step=step)
        pts = checks.positions(graph)
        lengths = np.array([np.hypot(*(pts[u] - pts[v])) for u, v in graph.edges])
        assert 0.5 * step <= np.median(lengths) <= 1.5 * step


def test_medial_axis_is_deterministic_and_sorted():
    plan = three_rooms()
    a, b = medial_axis.medial_axis_graph(plan), medial_axis.medial_axis_graph(plan)
    assert json_bytes(a) == json_bytes(b)
    pts = [a.nodes[i]["pos"] for i in a]
    assert pts == sorted(pts)


def test_medial_axis_without_pruning_keeps_the_corner_branches():
    plan = FloorPlan(free=box(0, 0, 12, 6))
    pruned = medial_axis.medial_axis_graph(plan, step=0.5)
    raw = medial_axis.medial_axis_graph(plan, step=0.5, prune=0)
    leaves = sum(1 for _, d in raw.degree if d == 1)
    assert leaves == 4 and sum(1 for _, d in pruned.degree if d == 1) == 2
    pts = checks.positions(pruned)
    np.testing.assert_allclose(pts[:, 1], 3.0, atol=1e-6)  # only the central segment y = 3


#: Door openings of the bundled office (centres), from its walls' gaps.
OFFICE_DOORS = [(4.5, 11.1), (14.5, 11.1), (24.5, 11.1), (6.5, 8.9), (22.5, 8.9)]


def test_bottlenecks_find_the_office_doors_and_no_corridor():
    plan = office()
    found = np.asarray(medial_axis.medial_axis_graph(plan).graph["bottlenecks"])
    for door in OFFICE_DOORS:
        assert np.hypot(*(found - door).T).min() <= 0.3, door
    assert checks.points_in_free_space(plan, found).all()
    corridor = FloorPlan(free=box(0, 0, 40, 3))
    assert medial_axis.medial_axis_graph(corridor).graph["bottlenecks"] == []


def test_prm_puts_milestones_in_the_office_doors():
    plan = office()
    graph = prm.prm_graph(plan, samples=100, seed=1)  # 30 on the axis, bottlenecks first
    pts = checks.positions(graph)
    near = [np.hypot(*(pts - door).T).min() for door in OFFICE_DOORS]
    assert max(near) <= 0.3
    assert graph.graph["dropped"] == 0
    for seed in range(3):  # with axis samples every room joins even at 100 samples...
        assert prm.prm_graph(plan, samples=100, seed=seed).graph["dropped"] == 0
    with pytest.warns(checks.RoadmapWarning, match="dropped"):  # ...which uniform ones miss
        prm.prm_graph(plan, samples=100, seed=1, axis=0.0)


def test_skeleton_neighbours_are_the_next_points_along_it():
    corridor = FloorPlan(free=box(0, 0, 40, 3))
    skeleton = medial_axis.medial_axis_graph(corridor, step=1.0)
    points = np.array([[2.0, 1.5], [10.0, 1.5], [30.0, 1.5], [38.0, 1.5]])
    pairs = prm.skeleton_neighbour_pairs(skeleton, points)
    assert pairs.tolist() == [[0, 1], [1, 2], [2, 3]]
    through = prm.skeleton_neighbour_pairs(skeleton, points, stops=[True, False, True, True])
    assert through.tolist() == [[0, 1], [0, 2], [1, 2], [2, 3]]  # walks pass point 1


def test_prm_joins_every_room_along_a_long_corridor():
    plan = corridor_with_rooms()
    for seed in range(3):
        assert prm.prm_graph(plan, samples=500, seed=seed).graph["dropped"] == 0
    with pytest.warns(checks.RoadmapWarning, match="dropped"):  # uniform samples alone do not
        prm.prm_graph(plan, samples=500, seed=0, axis=0.0)


def test_medial_axis_of_a_square_room_is_its_centre():
    graph = medial_axis.medial_axis_graph(FloorPlan(free=box(0, 0, 10, 10)))
    assert graph.number_of_nodes() == 1 and graph.number_of_edges() == 0
    assert graph.nodes[0]["pos"] == pytest.approx((5.0, 5.0))
    square = prm.prm_graph(FloorPlan(free=box(0, 0, 10, 10)), samples=50, seed=0)
    pts = checks.positions(square)
    assert len(np.unique(pts, axis=0)) == len(pts) == 50  # no axis samples on a lone node


def test_medial_axis_of_a_split_plan_keeps_the_larger_part():
    with pytest.warns(checks.RoadmapWarning, match="dropped"):
        graph = medial_axis.medial_axis_graph(two_islands(), step=0.5)
    assert (checks.positions(graph)[:, 0] <= 10).all()


@pytest.mark.parametrize(
    "name, bad",
    [(name, bad) for name in ("step", "spacing") for bad in (0.0, -1.0, float("nan"), "wide")]
    + [("prune", bad) for bad in (-1.0, float("inf"), "wide")],  # prune=0 keeps every branch
)
def test_medial_axis_rejects_bad_options(name, bad):
    with pytest.raises(GraphError, match=name) as info:
        medial_axis.medial_axis_graph(three_rooms(), **{name: bad})
    assert info.value.source == f"--{name}"


@settings(max_examples=15, deadline=None)
@given(
    holes=st.lists(
        st.tuples(st.floats(2, 16), st.floats(2, 8), st.floats(0.5, 2.5), st.floats(0.5, 2.5)),
        max_size=4,
    ),
    step=st.floats(0.4, 2.0),
)
def test_medial_axis_property_valid_and_clear(holes, step):
    plan = room_with_boxes(holes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = medial_axis.medial_axis_graph(plan, step=step)
    reference_valid(plan, graph)
    # nodes sit on the skeleton: at least a sampling spacing away from every wall
    assert checks.node_clearances(plan, checks.positions(graph)).min() > 0


def test_office_rooms_match_the_plan():
    plan = office()
    rooms = shapely.union_all(list(OFFICE_ROOMS.values()))
    leftover = plan.free.difference(rooms).area  # only the door openings in the walls
    assert 0 < leftover < 0.01 * plan.area  # together they are (nearly) the whole free space...
    for name, room in OFFICE_ROOMS.items():  # ...and each is mostly free
        assert plan.free.intersection(room).area >= 0.8 * room.area, name


def test_medial_axis_reaches_every_office_room():
    plan = office()
    graph = medial_axis.medial_axis_graph(plan)
    pts = shapely.points(checks.positions(graph))
    for name, room in OFFICE_ROOMS.items():
        core = room.buffer(-0.5)  # inside the room, not just at its door
        assert shapely.contains(core, pts).any(), name


@settings(max_examples=20, deadline=None)
@given(plan=slanted_plans(), seed=st.integers(0, 1000))
def test_both_roadmaps_valid_on_random_slanted_plans(plan, seed):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        reference_valid(plan, medial_axis.medial_axis_graph(plan))
        reference_valid(plan, prm.prm_graph(plan, samples=50, seed=seed, k=6))


@pytest.mark.parametrize("plan", bundled_plans(), ids=lambda p: p.name)
def test_medial_axis_clearance_on_bundled_plans(plan):
    """Median edge clearance >= 0.3 x the largest inscribed radius; on grid mazes, whose free
    space is mostly one-cell corridors, no graph can beat half a cell, so that is the bar."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        graph = medial_axis.medial_axis_graph(plan)
    median = float(np.median(checks.edge_clearances(plan, graph)))
    bar = 0.3 * checks.largest_clearance(plan)
    if plan.grid is not None:
        bar = min(bar, 0.49 * plan.cell_size)
    assert median >= bar
