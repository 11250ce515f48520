"""Roadmaps through the dispatcher: every method on every plan gives a valid connected graph,
checked exactly against the plan; builds are deterministic across processes."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings

import networkx as nx
import pytest
import shapely
import shapely.affinity
from conftest import (
    OFFICE_ROOMS,
    all_plans,
    office,
    reference_valid,
    slanted_plans,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from roadmap_stealth.roadmaps import build_roadmap, checks, medial_axis, prm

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


def test_office_rooms_match_the_plan():
    plan = office()
    rooms = shapely.union_all(list(OFFICE_ROOMS.values()))
    leftover = plan.free.difference(rooms).area  # only the door openings in the walls
    assert 0 < leftover < 0.01 * plan.area  # together they are (nearly) the whole free space...
    for name, room in OFFICE_ROOMS.items():  # ...and each is mostly free
        assert plan.free.intersection(room).area >= 0.8 * room.area, name


@settings(max_examples=20, deadline=None)
@given(plan=slanted_plans(), seed=st.integers(0, 1000))
def test_both_roadmaps_valid_on_random_slanted_plans(plan, seed):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", checks.RoadmapWarning)
        reference_valid(plan, medial_axis.medial_axis_graph(plan))
        reference_valid(plan, prm.prm_graph(plan, samples=50, seed=seed, k=6))
