"""CLI: visibility, plot and demo commands, and how bad input is reported (one line, exit 2)."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest
import shapely.geometry
from PIL import Image

from roadmap_stealth.cli import main
from roadmap_stealth.loaders import bundled_map

OFFICE = str(bundled_map("office.geojson"))
GRID = str(bundled_map("grid_10x10"))


@pytest.fixture
def square(tmp_path):
    """A 10 x 10 room with a 2 x 2 pillar at [6, 8] x [6, 8]."""
    path = tmp_path / "room.geojson"
    path.write_text(json.dumps({"type": "Polygon", "coordinates": [
        [[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]],
        [[6, 6], [8, 6], [8, 8], [6, 8], [6, 6]]]}))
    return str(path)


def run_json(capsys, argv):
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1  # exactly one JSON object on one line
    return json.loads(out)


def test_visibility_json_areas_and_order(capsys, square, tmp_path):
    csv = tmp_path / "pts.csv"
    csv.write_text("x,y\n\n# a comment\n1, 9\n9,1\n")
    doc = run_json(capsys, ["visibility", square, "--at", "1,1", "--points", str(csv),
                            "--json"])
    assert list(doc) == ["results"]
    assert [(r["x"], r["y"]) for r in doc["results"]] == [(1, 1), (1, 9), (9, 1)]
    # from (1, 1) the rays past the pillar's corners (8, 6) and (6, 8) meet the far walls at
    # y = x = 1 + 5 * 9 / 7; the shadow behind the pillar is cut off, the rest is seen
    far = 1 + 45 / 7
    shadow = shapely.geometry.Polygon([(8, 6), (10, far), (10, 10), (far, 10), (6, 8), (8, 8)])
    first = doc["results"][0]
    assert math.isclose(first["area"], 96 - shadow.area, rel_tol=1e-9)
    for row in doc["results"]:
        poly = shapely.geometry.shape(row["polygon"])
        assert math.isclose(poly.area, row["area"], rel_tol=1e-9)
        assert poly.covers(shapely.geometry.Point(row["x"], row["y"]))


def test_visibility_range_area_is_exact_disc(capsys, square):
    doc = run_json(capsys, ["visibility", square, "--at", "3,3", "--range", "2", "--json"])
    assert math.isclose(doc["results"][0]["area"], math.pi * 4, rel_tol=1e-9)


def test_visibility_backends_agree(capsys):
    pytest.importorskip("pyvispoly")
    exact = run_json(capsys, ["visibility", OFFICE, "--at", "12,10", "--json"])
    cgal = run_json(capsys, ["visibility", OFFICE, "--at", "12,10", "--backend", "cgal",
                             "--json"])
    assert math.isclose(exact["results"][0]["area"], cgal["results"][0]["area"], rel_tol=1e-6)


def test_visibility_table(capsys, square):
    assert main(["visibility", square, "--at", "1,1", "--at", "9,9"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].split()[:4] == ["#", "x", "y", "area"]
    assert len(lines) == 3 and lines[1].split()[0] == "1" and lines[2].split()[0] == "2"


def expect_error(capsys, argv, *fragments):
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err.startswith("roadmap-stealth: error:") and "\n" not in err
    for fragment in fragments:
        assert fragment in err
    return err


def test_visibility_bad_input_is_one_line_exit_2(capsys, square, tmp_path):
    expect_error(capsys, ["visibility", str(tmp_path / "nope.geojson"), "--at", "1,1"],
                 "nope.geojson", "no such floor plan file")
    expect_error(capsys, ["visibility", square, "--at", "7,7"], "outside the free space")
    expect_error(capsys, ["visibility", square, "--at", "50,1"], "outside the free space")
    expect_error(capsys, ["visibility", square], "--at")
    bad_csv = tmp_path / "bad.csv"
    bad_csv.write_text("x,y\n1,1\n2;2\n")
    expect_error(capsys, ["visibility", square, "--points", str(bad_csv)], "bad.csv",
                 "line 3")
    expect_error(capsys, ["visibility", square, "--points", str(tmp_path / "none.csv")],
                 "none.csv")
    broken = tmp_path / "broken.geojson"
    broken.write_text('{"type": "Polygon", "coordinates": [[[0,0],[2,2],[2,0],[0,2],[0,0]]]}')
    expect_error(capsys, ["visibility", str(broken), "--at", "0.2,1"], "broken.geojson",
                 "invalid polygon")
    assert main(["visibility", str(broken), "--repair", "--at", "0.2,1", "--json"]) == 0
    repaired = capsys.readouterr()
    assert json.loads(repaired.out)["results"][0]["area"] > 0
    assert "note: " in repaired.err and "repaired" in repaired.err


def test_entry_point_subprocess_reports_one_line(tmp_path):
    missing = tmp_path / "missing.svg"
    proc = subprocess.run([sys.executable, "-m", "roadmap_stealth", "visibility", str(missing),
                           "--at", "1,1"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and "missing.svg" in proc.stderr


def png_size(path):
    with Image.open(path) as image:
        assert image.format == "PNG"
        return image.size


def test_plot_with_graph_and_points(capsys, tmp_path):
    out = tmp_path / "p.png"
    assert main(["plot", GRID, "--graph", "grid", "--at", "0.5,0.5", "-o", str(out)]) == 0
    message = capsys.readouterr().out
    assert str(out) in message and "88 nodes" in message
    width, height = png_size(out)
    assert width > 200 and height > 200
    assert [p.name for p in tmp_path.iterdir()] == ["p.png"]  # no temporary file left


def test_plot_with_a_graph_file_and_default_output(capsys, tmp_path, monkeypatch):
    from roadmap_stealth.graphio import write_graph
    from roadmap_stealth.loaders import load_plan
    from roadmap_stealth.roadmaps import grid_graph

    graph_file = tmp_path / "g.json"
    write_graph(grid_graph(load_plan(GRID), cell=2.0), graph_file)
    monkeypatch.chdir(tmp_path)
    assert main(["plot", GRID, "--graph", str(graph_file)]) == 0
    assert (tmp_path / "grid_10x10.png").exists()
    capsys.readouterr()
    other = tmp_path / "o.json"
    write_graph(grid_graph(load_plan(OFFICE)), other)  # office nodes fall in the 10x10's walls
    expect_error(capsys, ["plot", GRID, "--graph", str(other), "-o", "x.png"], "o.json",
                 "outside the free space")
    expect_error(capsys, ["plot", GRID, "-o", str(tmp_path / "no" / "dir" / "x.png")])


def test_demo_writes_its_picture(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["demo"]) == 0
    out = capsys.readouterr().out
    assert "demo.png" in out and "(optimal)" in out and "agent path:" in out
    png_size(tmp_path / "demo.png")


def test_run_demo_solves_its_instance_exactly(tmp_path):
    """The demo reports a proven optimum whose value is its area less the detection penalty."""
    from roadmap_stealth.cli.cmd_demo import run_demo

    summary = run_demo(str(tmp_path / "d.png"))
    result, game = summary["result"], summary["game"]
    png_size(tmp_path / "d.png")
    assert result.optimal
    assert len(result.agent_positions) == len(result.guard_positions) == game.horizon + 1
    assert result.value == pytest.approx(result.area - game.penalty * result.detections)
    assert 0 < result.area <= summary["plan"].area


def test_plot_plan_paints_walls_dark_and_free_space_light():
    import numpy as np
    from matplotlib.colors import to_rgb

    from roadmap_stealth.loaders import load_plan
    from roadmap_stealth.plotting import FREE_COLOR, WALL_COLOR, new_figure, plot_plan

    plan = load_plan(bundled_map("office.svg"))
    fig, axes = new_figure(plan)
    ax = axes[0, 0]
    plot_plan(ax, plan)
    fig.canvas.draw()
    image = np.asarray(fig.canvas.buffer_rgba())[..., :3] / 255.0
    height = image.shape[0]

    def colour_at(x, y):
        px, py = ax.transData.transform((x, y))
        return image[height - int(round(py)), int(round(px))]

    assert np.allclose(colour_at(4.5, 4.0), to_rgb(WALL_COLOR), atol=0.02)  # the table
    assert np.allclose(colour_at(15.0, 10.0), to_rgb(WALL_COLOR), atol=0.02)  # the column
    assert np.allclose(colour_at(10.0, 5.0), to_rgb(FREE_COLOR), atol=0.02)  # room floor
    assert np.allclose(colour_at(29.0, 10.0), to_rgb(FREE_COLOR), atol=0.02)  # corridor


CONSOLE = """
import atexit, sys
atexit.register(lambda: print("exit handler ran", flush=True))
from roadmap_stealth.cli import console_main
console_main(sys.argv[1:])
"""


@pytest.mark.parametrize("argv, code", [(["info", GRID], 0), (["no-such-command"], 2),
                                        (["info", "missing.txt"], 2)])
def test_the_installed_command_exits_with_the_code_output_and_exit_handlers(argv, code, tmp_path):
    """console_main skips the heap's teardown, not the exit handlers nor buffered output."""
    proc = subprocess.run([sys.executable, "-c", CONSOLE, *argv], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    assert proc.returncode == code, proc.stderr
    assert proc.stdout.endswith("exit handler ran\n")
    if code == 0:
        assert "free area" in proc.stdout  # the command's own output, flushed before the exit
    else:
        assert "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr


def test_the_installed_command_reports_a_closed_stdout_as_main_does(tmp_path):
    """The reader is gone before the output is flushed (``| true``): exit code 141, silent."""
    proc = subprocess.run(["bash", "-c", f"{sys.executable} -m roadmap_stealth info {GRID} | true;"
                           " echo ${PIPESTATUS[0]}"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=120)
    assert proc.stdout.strip() == "141", proc.stderr
    assert proc.stderr == ""
