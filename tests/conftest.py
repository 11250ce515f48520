"""Helpers shared by the test modules: the plans the roadmap and visibility tests draw on, an
independent roadmap validator, a float comparison, a CLI runner, real processes to interrupt
and toy reward models (references shared with the scripts are in ``roadmap_stealth.testing``).

Plain functions (plans are used at collection time, in ``parametrize``) are imported by the test
modules with ``from conftest import ...``; ``run_cli`` and ``build_threads`` are fixtures.
"""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import assume
from hypothesis import strategies as st
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

from roadmap_stealth.cli import main
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.threads import set_build_threads
from roadmap_stealth.visibility import sees

# ---------------------------------------------------------------- numbers and the CLI


def close(a: float, b: float, tol: float = 1e-9) -> bool:
    """``a`` equals ``b`` up to a relative tolerance (absolute below magnitude 1)."""
    return abs(a - b) <= tol * max(1.0, abs(b))


@pytest.fixture()
def run_cli(capsys):
    """Run the CLI in-process: ``code, out, err = run_cli("solve", path, ...)``."""

    def run(*argv: str) -> tuple[int, str, str]:
        code = main(list(argv))
        out, err = capsys.readouterr()
        return code, out, err

    return run


# ---------------------------------------------------------------- the build's threads


@contextmanager
def threads_for_build(count: int | None = None) -> Iterator:
    """The build's threads for a block (``count``: set at once), back to the default after
    it; yields :func:`~roadmap_stealth.threads.set_build_threads` to change them inside (a
    hypothesis test cannot take a function-scoped fixture)."""
    if count is not None:
        set_build_threads(count)
    try:
        yield set_build_threads
    finally:
        set_build_threads(None)


@pytest.fixture
def build_threads():
    """Set the build's threads for one test, back to the default afterwards."""
    with threads_for_build() as set_threads:
        yield set_threads


# ---------------------------------------------------------------- toy reward models


class ZeroReward:
    """A reward model worth nothing anywhere: the tree's shape alone (node counts)."""

    def initial(self, node):
        return 0

    def advance(self, token, node):
        return 0

    def value(self, token):
        return 0.0

    def gain_bound(self, token, node, steps, tight=True):
        return 0.0

    def transfer_bound(self, src, dst):
        return 0.0


class VisitedNodesReward:
    """A user reward model: the token is the set of nodes visited, worth ``worth(token)``; each
    step gains at most ``step_gain``; ``transfer=False`` offers no transfer bound (``None``)."""

    def __init__(self, worth=len, step_gain: float = 1.0, transfer: bool = True):
        self.worth, self.step_gain, self.transfer = worth, step_gain, transfer

    def initial(self, node):
        return frozenset([node])

    def advance(self, token, node):
        return token | {node}

    def value(self, token):
        return float(self.worth(token))

    def gain_bound(self, token, node, steps, tight=True):
        return float(steps * self.step_gain)

    def transfer_bound(self, src, dst):
        return float(self.worth(dst - src)) if self.transfer else None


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


def plan_digest(plan: FloorPlan) -> str:
    """A short hash of what a plan reads as: its free and sight geometry byte for byte (WKB),
    its notes and role counts. Pins a reader's output where a faster reading must not change
    it by a single float."""
    import hashlib

    sight = b"" if plan.sight is None else shapely.to_wkb(plan.sight)
    text = repr((plan.notes, sorted((plan.role_counts or {}).items()))).encode()
    return hashlib.sha256(shapely.to_wkb(plan.free) + b"|" + sight + b"|" + text).hexdigest()[:16]


#: GEOS and ezdxf of the pinned DXF digests: other versions may round a float differently.
PINNED_DXF_VERSIONS = ((3, 14, 1), "1.4.5")


def skip_unless_pinned_versions() -> None:
    import ezdxf

    if (shapely.geos_version, ezdxf.__version__) != PINNED_DXF_VERSIONS:
        pytest.skip(f"digests pinned under GEOS and ezdxf {PINNED_DXF_VERSIONS}")


#: The office's rooms and corridor, from its layout (walls 0.2 thick; see maps/office.geojson).
OFFICE_ROOMS = {
    "A": box(0, 11.2, 10, 20), "B": box(10.2, 11.2, 20, 20), "C": box(20.2, 11.2, 30, 20),
    "corridor": box(0, 9, 30, 11), "D": box(0, 0, 15, 8.8), "E": box(15.2, 0, 30, 8.8),
}


#: Door openings of the bundled office (centres), from its walls' gaps.
OFFICE_DOORS = [(4.5, 11.1), (14.5, 11.1), (24.5, 11.1), (6.5, 8.9), (22.5, 8.9)]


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


# ---------------------------------------------------------------- real processes, interrupted


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # background jobs may inherit SIGINT ignored


def start(args: list[str], cwd: Path, python: str | None = None) -> subprocess.Popen:
    """The CLI (or a ``python -c`` script) in its own process group, output piped as bytes."""
    command = ["-c", python] if python else ["-m", "roadmap_stealth", *args]
    return subprocess.Popen([sys.executable, *command], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=_default_sigint)


def wait_for(proc: subprocess.Popen, fragment: str, timeout: float = 120) -> str:
    """Read stderr until it contains ``fragment`` (the long part has begun); what was read."""
    seen = b""
    deadline = time.monotonic() + timeout
    fd = proc.stderr.fileno()
    while time.monotonic() < deadline and fragment.encode() not in seen:
        ready, _, _ = select.select([fd], [], [], 1.0)
        if ready:
            chunk = os.read(fd, 65536)
            if not chunk:
                break
            seen += chunk
    if fragment.encode() not in seen:
        os.killpg(proc.pid, signal.SIGKILL)
        raise AssertionError(f"never saw {fragment!r}; stderr so far: {seen!r}")
    return seen.decode()


def interrupt(proc: subprocess.Popen, after: float, timeout: float = 60,
              seen: str = "") -> tuple[int, str, str]:
    """Ctrl-C as a terminal sends it (to the whole process group) after ``after`` seconds."""
    time.sleep(after)
    assert proc.poll() is None, "finished before the interrupt: make the work longer"
    os.killpg(proc.pid, signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise AssertionError(f"still running {timeout} s after Ctrl-C") from None
    return proc.returncode, out.decode(), seen + err.decode()


def leftovers(folder: Path) -> list[str]:
    """Temporary files the atomic writers would leave if they failed (``.name.*``)."""
    return sorted(p.name for p in folder.rglob(".*") if p.is_file())


# ---------------------------------------------------------------- measurements in the summary


def pytest_terminal_summary(terminalreporter):
    """Print what tests measured with ``record_property("viewer_open_seconds", ...)`` (the
    browser tests' page-opening times): reported, never asserted. Properties travel with the
    reports, so this works under xdist too."""
    lines = [value for report in terminalreporter.stats.get("passed", [])
             for name, value in getattr(report, "user_properties", ())
             if name == "viewer_open_seconds"]
    if lines:
        terminalreporter.section("viewer: seconds to open each page in headless Chromium")
        for line in sorted(lines):
            terminalreporter.write_line(line)


# ---------------------------------------------------------------- real plans


def assert_sight_stops_at(plan, walls, *, seed: int, pairs: int, depth: float) -> int:
    """Random pairs of free points (seeded): a segment running more than ``depth`` through
    ``walls`` (the reference's walls, in the plan's frame) is never a line of sight. Returns
    how many segments crossed a wall, so a caller can insist the check checked something."""
    rng = np.random.default_rng(seed)
    minx, miny, maxx, maxy = plan.bounds
    pts = rng.uniform((minx, miny), (maxx, maxy), size=(20 * pairs, 2))
    pts = pts[shapely.contains_xy(plan.free, pts[:, 0], pts[:, 1])][:2 * pairs]
    crossed = 0
    for p, q in zip(pts[0::2], pts[1::2], strict=False):
        if LineString([p, q]).intersection(walls).length > depth:
            crossed += 1
            assert not sees(plan, tuple(p), tuple(q)), (p, q)
    return crossed
