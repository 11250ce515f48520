"""Real maps from robotics packages and the MovingAI benchmark (tests/data/real, see SOURCES.md)
checked against independent readings: free pixels counted with numpy straight from the image or
text, pixel centres placed with the map_server formula, visibility compared with CGAL's.

Maps marked ``heldout`` were not used while the loaders were developed.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import yaml
from PIL import Image

from roadmap_stealth.cli import main
from roadmap_stealth.loaders import load_plan
from roadmap_stealth.visibility import visibility_area

REAL = Path(__file__).parent / "data" / "real"

MAPS = {
    "movingai/den312d.map": "dev",
    "movingai/arena.map": "dev",
    "movingai/AR0411SR.map": "heldout",
    "movingai/lak303d.map": "heldout",
    "ros/nav2_tb3_sandbox/tb3_sandbox.yaml": "dev",
    "ros/nav2_depot/depot.yaml": "dev",
    "ros/nav2_testmap/testmap.yaml": "dev",
    "ros/nav2_warehouse/warehouse.yaml": "dev",
    "ros/aws_small_warehouse/map.yaml": "heldout",
    "ros/aws_small_warehouse_002/map.yaml": "heldout",
    "ros/turtlebot3_world/map.yaml": "heldout",
}
PARAMS = [pytest.param(REAL / name, id=f"{kind}-{Path(name).stem}") for name, kind in MAPS.items()]


def independent_reading(path: Path):
    """(free mask with row 0 at the top, cell size, (ox, oy, yaw)) without the loaders."""
    if path.suffix == ".map":
        lines = path.read_text().splitlines()
        height, width = int(lines[1].split()[1]), int(lines[2].split()[1])
        rows = lines[4:4 + height]
        assert all(len(row) == width for row in rows)
        return np.array([[ch in ".GS" for ch in row] for row in rows]), 1.0, (0.0, 0.0, 0.0)
    meta = yaml.safe_load(path.read_text())
    assert meta.get("mode", "trinary") == "trinary"
    image = np.asarray(Image.open(path.parent / meta["image"]), dtype=float)
    grey = image if image.ndim == 2 else image[..., :3].mean(axis=2)
    occupancy = grey / 255 if meta.get("negate", 0) else (255 - grey) / 255
    ox, oy, yaw = (float(v) for v in meta["origin"])
    return occupancy < float(meta["free_thresh"]), float(meta["resolution"]), (ox, oy, yaw)


def pixel_centres(shape, cell, frame, rows, cols) -> np.ndarray:
    """Map-frame centres of pixels (rows[k], cols[k]): map_server's placement, rotated by yaw."""
    h = shape[0]
    ox, oy, yaw = frame
    lx, ly = (cols + 0.5) * cell, (h - rows - 0.5) * cell
    c, s = math.cos(yaw), math.sin(yaw)
    return np.stack([ox + c * lx - s * ly, oy + s * lx + c * ly], axis=1)


def sample(mask: np.ndarray, k: int, seed: int = 0):
    rr, cc = np.nonzero(mask)
    pick = np.random.default_rng(seed).choice(len(rr), size=min(k, len(rr)), replace=False)
    return rr[pick], cc[pick]


@pytest.mark.parametrize("path", PARAMS)
def test_free_area_is_the_free_pixel_count(path, capsys):
    free, cell, _ = independent_reading(path)
    assert main(["info", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    expected = int(free.sum()) * cell * cell
    assert abs(doc["free_area"] - expected) <= 1e-6 * expected
    assert doc["grid"]["rows"] == free.shape[0] and doc["grid"]["cols"] == free.shape[1]
    assert doc["grid"]["free_cells"] == int(free.sum())
    assert doc["crs"] is None and doc["units"] in ("m", "cell")


@pytest.mark.parametrize("path", PARAMS)
def test_pixels_land_where_the_map_frame_puts_them(path):
    free, cell, frame = independent_reading(path)
    plan = load_plan(path)
    inside = pixel_centres(free.shape, cell, frame, *sample(free, 300, seed=1))
    assert all(plan.contains(x, y) for x, y in inside)
    if (~free).any():
        outside = pixel_centres(free.shape, cell, frame, *sample(~free, 300, seed=2))
        assert not any(plan.contains(x, y) for x, y in outside)


@pytest.mark.parametrize("path", PARAMS)
def test_visibility_equals_cgal_at_random_free_points(path):
    pytest.importorskip("pyvispoly")
    free, cell, frame = independent_reading(path)
    plan = load_plan(path)
    for x, y in pixel_centres(free.shape, cell, frame, *sample(free, 4, seed=3)):
        ours = visibility_area(plan, (x, y))
        ref = visibility_area(plan, (x, y), backend="cgal")
        assert abs(ours - ref) <= 1e-6 * ref, (x, y, ours, ref)


def _starts(path: Path) -> tuple[str, str]:
    """Two far-apart nodes of the default grid graph's largest component, as X,Y."""
    import warnings

    from roadmap_stealth.roadmaps import build_roadmap

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        graph = build_roadmap(load_plan(path), "grid")
    nodes = sorted(max(nx.connected_components(graph), key=len))
    a, b = (graph.nodes[v]["pos"] for v in (nodes[0], nodes[-1]))
    return f"{a[0]!r},{a[1]!r}", f"{b[0]!r},{b[1]!r}"


@pytest.mark.slow
@pytest.mark.parametrize("path", PARAMS)
def test_plain_solve_runs_on_every_real_map(path, capsys):
    agent, guard = _starts(path)
    code = main(["solve", str(path), f"--agent={agent}", f"--guard={guard}", "-T", "4", "-P",
                 "5", "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    doc = json.loads(captured.out)
    assert len(doc["agent_path"]) == 5 and math.isfinite(doc["value"])
