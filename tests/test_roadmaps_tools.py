"""Roadmap comparison, drawing, and the ``graph`` command."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import networkx as nx
import pytest
from shapely.geometry import box

from roadmap_stealth.errors import GraphError
from roadmap_stealth.experiments import roadmap_comparison as compare
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.plotting.graphs import plot_graph

ROOT = Path(__file__).resolve().parents[1]
GRID_MAP = "..........\n..........\n....##....\n....##....\n..........\n"


def l_shape() -> FloorPlan:
    return FloorPlan(free=box(0, 0, 10, 2).union(box(0, 0, 2, 10)))


def one_node(x: float, y: float) -> nx.Graph:
    graph = nx.Graph(method="hand")
    graph.add_node(0, pos=(x, y))
    return graph


def test_metrics_of_hand_made_graphs():
    plan = l_shape()  # area 36
    corner = compare.roadmap_metrics(plan, one_node(1.0, 1.0))
    assert corner["coverage"] == pytest.approx(1.0)
    # from (9, 1): the whole 10 x 2 arm plus the triangle (0,2) (2,2) (0, 2 + 2/7)
    east = compare.roadmap_metrics(plan, one_node(9.0, 1.0))
    assert east["coverage"] == pytest.approx((20 + 2 / 7) / 36)
    assert east["min_clearance"] == pytest.approx(1.0)
    graph = one_node(1.0, 1.0)
    graph.add_node(1, pos=(1.0, 9.0))
    graph.add_node(2, pos=(9.0, 1.5))
    graph.add_edges_from([(0, 1), (0, 2)])
    row = compare.roadmap_metrics(plan, graph, seconds=0.25)
    assert row["edges"] == 2 and row["nodes"] == 3
    assert row["mean_edge_length"] == pytest.approx((8 + (64 + 0.25) ** 0.5) / 2)
    assert row["min_clearance"] == pytest.approx(0.5)  # (9, 1.5) is 0.5 from the top wall
    assert row["median_clearance"] == pytest.approx(0.75)  # edges: 1.0 and 0.5
    assert row["build_seconds"] == 0.25


def test_compare_builds_each_method_and_rejects_stray_options():
    plan = l_shape()
    rows = compare.compare_roadmaps(plan, ("prm", "medial-axis"), prm={"samples": 80, "seed": 3})
    assert [r["method"] for r in rows] == ["prm", "medial-axis"]
    assert rows[0]["nodes"] <= 80 and rows[1]["median_clearance"] > rows[0]["min_clearance"]
    for row in rows:
        assert 0.99 <= row["coverage"] <= 1.0 + 1e-9  # an L is seen whole from its corner square
    with pytest.raises(GraphError, match="not compared"):
        compare.compare_roadmaps(plan, ("prm",), medial_axis={"step": 1.0})
    with pytest.raises(GraphError, match="unknown"):
        compare.compare_roadmaps(plan, ("voronoi",))


def test_table_round_trips_through_csv(tmp_path):
    rows = [
        {"method": "a", "nodes": 3, "edges": 2, "mean_edge_length": 1.5, "coverage": 0.5,
         "min_clearance": 0.1, "median_clearance": 0.2, "build_seconds": 0.01},
    ]
    text = compare.write_table(rows, tmp_path / "t.csv", tmp_path / "t.md")
    assert (tmp_path / "t.md").read_text() == text
    assert text.splitlines()[0].startswith("| method | nodes")
    with open(tmp_path / "t.csv", newline="") as handle:
        back = list(csv.DictReader(handle))
    assert back[0]["method"] == "a" and float(back[0]["coverage"]) == 0.5


def test_plot_graph_draws_every_edge_and_node():
    graph = nx.path_graph(4)
    for i in graph:
        graph.nodes[i]["pos"] = (float(i), float(i % 2))
    fig, ax = plt.subplots()
    plot_graph(ax, graph, highlight=[0])
    lines = ax.collections[0]
    assert len(lines.get_segments()) == 3
    assert len(ax.collections[1].get_offsets()) == 4
    assert len(ax.collections[2].get_offsets()) == 1
    plt.close(fig)


# ---------------------------------------------------------------- the graph command


def cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "roadmap_stealth", *args], cwd=cwd, capture_output=True, text=True
    )


@pytest.fixture
def grid_map(tmp_path):
    path = tmp_path / "room.txt"
    path.write_text(GRID_MAP)
    return path


def test_graph_command_prm_is_silent_and_deterministic(grid_map, tmp_path):
    pytest.importorskip("roadmap_stealth.graphio")
    outs = []
    for name in ("a.json", "b.json"):
        run = cli("graph", str(grid_map), "--method", "prm", "--samples", "60",
                  "--point", "0.5,0.5", "-o", name, cwd=tmp_path)
        assert run.returncode == 0, run.stderr
        assert run.stderr == ""  # no OMPL output, no leak report at exit
        assert run.stdout.startswith("prm: ") and "nodes" in run.stdout
        outs.append((tmp_path / name).read_bytes())
    assert outs[0] == outs[1]
    from roadmap_stealth import graphio
    from roadmap_stealth.loaders import load_plan

    graph = graphio.read_graph(str(tmp_path / "a.json"), plan=load_plan(str(grid_map)))
    assert graph.nodes[0]["pos"] == (0.5, 0.5)


def test_graph_command_json_summary_and_medial_axis(grid_map, tmp_path):
    pytest.importorskip("roadmap_stealth.graphio")
    run = cli("graph", str(grid_map), "--method", "medial-axis", "--json", "-o", "m.json",
              cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    summary = json.loads(run.stdout)
    assert summary["method"] == "medial-axis" and summary["nodes"] > 0
    assert summary["output"] == "m.json" and (tmp_path / "m.json").exists()


def test_graph_command_prints_a_summary_and_nothing_else(grid_map, tmp_path):
    for method in ("prm", "medial-axis"):
        run = cli("graph", str(grid_map), "--method", method, "--samples", "50", cwd=tmp_path)
        assert run.returncode == 0, run.stderr
        assert run.stderr == ""  # no OMPL log lines, no binding leak report at exit
        assert run.stdout.count("\n") == 1 and run.stdout.startswith(f"{method}: ")


def test_graph_command_notes_dropped_samples_and_reports_bad_input(grid_map, tmp_path):
    islands = tmp_path / "islands.txt"
    islands.write_text("...#....\n...#....\n")
    run = cli("graph", str(islands), "--method", "prm", "--samples", "40", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert "note: prm: dropped" in run.stderr
    bad = cli("graph", str(grid_map), "--method", "prm", "--point", "4.5,2.5", cwd=tmp_path)
    assert bad.returncode == 2 and "extra point 0" in bad.stderr
    assert "Traceback" not in bad.stderr


def run_compare_script(plan_name: str, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "compare_roadmaps.py"), plan_name, "-o", str(out),
         "--samples", "150"],
        capture_output=True, text=True,
    )


def check_compare_outputs(run: subprocess.CompletedProcess, out: Path) -> None:
    assert run.returncode == 0, run.stderr
    with open(out / "roadmaps.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["method"] for r in rows] == ["grid", "prm", "medial-axis"]
    for row in rows:
        assert int(row["nodes"]) > 0 and 0 < float(row["coverage"]) <= 1 + 1e-9
    assert (out / "roadmaps.md").read_text() in run.stdout
    assert (out / "roadmaps.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_compare_script_writes_table_and_figure(tmp_path):
    check_compare_outputs(run_compare_script("grid_10x10.txt", tmp_path), tmp_path)


@pytest.mark.slow
def test_compare_script_on_the_office(tmp_path):
    check_compare_outputs(run_compare_script("office.geojson", tmp_path), tmp_path)


def test_comparison_figure_has_one_panel_per_graph(tmp_path):
    plan = l_shape()
    graphs = {"a": one_node(1.0, 1.0), "b": one_node(9.0, 1.0)}
    path = compare.comparison_figure(plan, graphs, str(tmp_path / "f.png"))
    from PIL import Image

    with Image.open(path) as image:
        width, height = image.size
    assert width > 1.5 * height  # two panels side by side
    with pytest.raises(GraphError, match="at least one"):
        compare.comparison_figure(plan, {}, str(tmp_path / "g.png"))
