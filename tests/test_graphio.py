"""Graph files: round trips, other tools' node-link variants, validation errors."""

from __future__ import annotations

import json

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import GraphError
from roadmap_stealth.graphio import read_graph, write_graph
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.roadmaps import grid_graph

coordinate = st.floats(-1e6, 1e6, allow_nan=False)


@pytest.fixture(scope="module")
def graph_folder(tmp_path_factory):
    """One folder for the property test's files (hypothesis reruns the test in one call)."""
    return tmp_path_factory.mktemp("graphio")


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 12), st.data())
def test_round_trip_keeps_nodes_positions_and_edges(graph_folder, n, data):
    edges = data.draw(st.sets(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)),
                              max_size=3 * n))
    graph = nx.Graph(method="test")
    for i in range(n):
        graph.add_node(i, pos=(data.draw(coordinate), data.draw(coordinate)), weight=i * 0.5)
    graph.add_edges_from((u, v, {"length": 1.0}) for u, v in edges if u != v)
    path = graph_folder / "g.json"
    try:
        write_graph(graph, path)
        back = read_graph(path)
    finally:
        path.unlink()
    assert list(back.nodes) == list(range(n))
    for i in range(n):
        assert back.nodes[i]["pos"] == graph.nodes[i]["pos"]  # floats survive JSON exactly
        assert back.nodes[i]["weight"] == i * 0.5
    assert {frozenset(e) for e in back.edges} == {frozenset(e) for e in graph.edges}
    assert back.graph["method"] == "test"


def test_grid_graph_round_trip_with_plan(tmp_path):
    plan = load_plan(bundled_map("paper_25x15"))
    graph = grid_graph(plan)
    write_graph(graph, tmp_path / "g.json")
    back = read_graph(tmp_path / "g.json", plan=plan)
    assert list(back.nodes(data="pos")) == list(graph.nodes(data="pos"))
    assert list(back.nodes(data="cell")) == list(graph.nodes(data="cell"))
    assert set(back.edges) == set(graph.edges)
    assert [p.name for p in tmp_path.iterdir()] == ["g.json"]  # no temporary file left


def dump(tmp_path, obj, name="g.json"):
    path = tmp_path / name
    path.write_text(obj if isinstance(obj, str) else json.dumps(obj))
    return path


def test_legacy_links_key_string_ids_and_file_order(tmp_path):
    doc = {"directed": True, "multigraph": False, "graph": {},
           "nodes": [{"id": "c", "pos": [2, 0]}, {"id": "a", "pos": [0, 0]},
                     {"id": "b", "pos": [1, 0]}],
           "links": [{"source": "a", "target": "b"}, {"source": "b", "target": "a"},
                     {"source": "c", "target": "c"}]}
    graph = read_graph(dump(tmp_path, doc))
    assert not graph.is_directed()
    assert [graph.nodes[i]["id"] for i in graph] == ["c", "a", "b"]
    assert list(graph.edges) == [(1, 2)]  # both directions merged, self-loop dropped
    assert graph.nodes[0]["pos"] == (2.0, 0.0)


def test_multigraph_and_list_ids(tmp_path):
    doc = {"directed": False, "multigraph": True, "graph": {},
           "nodes": [{"id": [0, 0], "pos": [0, 0]}, {"id": [0, 1], "pos": [1, 0]}],
           "edges": [{"source": [0, 0], "target": [0, 1], "key": 0},
                     {"source": [0, 0], "target": [0, 1], "key": 1}]}
    graph = read_graph(dump(tmp_path, doc))
    assert type(graph) is nx.Graph and graph.number_of_edges() == 1
    assert graph.nodes[1]["id"] == (0, 1)


NODE = {"id": 0, "pos": [0.5, 0.5]}


@pytest.mark.parametrize("doc, fragment", [
    ("{", "not valid JSON"),
    ([1], "nodes"),
    ({"nodes": {}}, "nodes"),
    ({"nodes": [{"pos": [0, 0]}]}, "'id'"),
    ({"nodes": [{"id": 0}]}, "pos"),
    ({"nodes": [{"id": 0, "pos": [0, 0, 0]}]}, "pair"),
    ({"nodes": [{"id": 0, "pos": [True, 0]}]}, "pair"),
    ({"nodes": [{"id": 0, "pos": ["0", 0]}]}, "pair"),
    ('{"nodes": [{"id": 0, "pos": [NaN, 0]}]}', "not finite"),
    ({"nodes": [NODE, NODE]}, "unique"),
    ({"nodes": [NODE], "edges": [{"source": 0, "target": 9}]}, "not a node"),
    ({"nodes": [NODE], "edges": [{"source": 0}]}, "'target'"),
    ({"nodes": [NODE], "edges": {}}, "must be a list"),
])
def test_read_errors_name_the_file(tmp_path, doc, fragment):
    path = dump(tmp_path, doc)
    with pytest.raises(GraphError, match=fragment) as info:
        read_graph(path)
    assert str(path) in str(info.value)


def test_missing_and_undecodable_files(tmp_path):
    with pytest.raises(GraphError, match="no such graph file"):
        read_graph(tmp_path / "none.json")
    bad = tmp_path / "bad.json"
    bad.write_bytes(b'{"nodes": ["\xff"]}')
    with pytest.raises(GraphError, match="UTF-8"):
        read_graph(bad)


def test_node_outside_the_plan_is_named(tmp_path):
    plan = load_plan(bundled_map("grid_10x10"))
    blocked = np.argwhere(~plan.grid)[0]  # a blocked cell (row, col)
    x, y = blocked[1] + 0.5, 10 - blocked[0] - 0.5
    doc = {"nodes": [{"id": "ok", "pos": [0.5, 0.5]}, {"id": "inwall", "pos": [x, y]}],
           "edges": []}
    with pytest.raises(GraphError, match="'inwall'.*outside the free space"):
        read_graph(dump(tmp_path, doc), plan=plan)
    assert read_graph(dump(tmp_path, doc)).number_of_nodes() == 2  # without a plan: fine


def test_write_refuses_nodes_without_pos_and_leaves_nothing(tmp_path):
    graph = nx.Graph()
    graph.add_node(0, pos=(0, 0))
    graph.add_node(1)
    with pytest.raises(GraphError, match="node 1 has no 'pos'"):
        write_graph(graph, tmp_path / "g.json")
    graph.nodes[1]["pos"] = (1, float("inf"))
    with pytest.raises(GraphError, match="not finite"):
        write_graph(graph, tmp_path / "g.json")
    graph.nodes[1]["pos"] = (1, 1)
    graph.nodes[1]["thing"] = object()
    with pytest.raises(GraphError, match="JSON"):
        write_graph(graph, tmp_path / "g.json")
    assert list(tmp_path.iterdir()) == []


def test_numpy_attributes_are_written(tmp_path):
    graph = nx.Graph()
    graph.add_node(0, pos=np.array([1.5, 2.0]), cell=(np.int64(1), np.int64(2)))
    write_graph(graph, tmp_path / "g.json")
    back = read_graph(tmp_path / "g.json")
    assert back.nodes[0]["pos"] == (1.5, 2.0) and back.nodes[0]["cell"] == (1, 2)


def test_graph_files_take_any_json_id(tmp_path):
    import json

    from roadmap_stealth import read_graph

    doc = {"nodes": [{"id": {"a": 1}, "pos": [0, 0]}, {"id": 1, "pos": [1, 0]},
                     {"id": 1.0, "pos": [2, 0]}, {"id": True, "pos": [3, 0]}],
           "edges": [{"source": {"a": 1}, "target": 1}, {"source": 1, "target": 1.0},
                     {"source": 1.0, "target": True}]}
    path = tmp_path / "g.json"
    path.write_text(json.dumps(doc))
    graph = read_graph(path)
    assert [graph.nodes[v]["id"] for v in graph] == [{"a": 1}, 1, 1.0, True]
    assert sorted(graph.edges) == [(0, 1), (1, 2), (2, 3)]
