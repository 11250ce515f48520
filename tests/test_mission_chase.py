"""Each alert guard's chase target in a mission against guards with behaviours: recorded per
step by the rule of docs/semantics.md "Guards with behaviours" (replayed here from the
mission's own detections), and drawn in the pictures with the routes."""

from __future__ import annotations

import functools
import os

import matplotlib.pyplot as plt
import pytest

from roadmap_stealth.game import GameOptions
from roadmap_stealth.game.behaviours import Patrol, RandomWalk
from roadmap_stealth.loaders import bundled_map, load_plan
from roadmap_stealth.online import MissionSpec, simulate
from roadmap_stealth.plotting.missions import draw_mission_frame
from roadmap_stealth.roadmaps import build_roadmap
from roadmap_stealth.viewer import mission_scene, write_page


@functools.cache
def paper():
    plan = load_plan(bundled_map("paper_25x15.txt"))
    return plan, build_roadmap(plan, "grid")


def _mission(seed: int, alert: bool = True):
    plan, graph = paper()
    return simulate(plan, graph, MissionSpec(
        (10.5, 6.5), [(14.5, 6.5), (3.5, 3.5)], 8, 2, 3.0, planner="minimax",
        behaviours=[Patrol(((14.5, 6.5), (3.5, 6.5)), alert=alert), RandomWalk(alert=alert)],
        seed=seed))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_chase_targets_follow_the_alert_rule(seed):
    """After a step in which guard i detected the agent, its target is the agent's node; else
    it keeps its target unless it stood on it at the step's start (the chase is dropped)."""
    mission = _mission(seed)
    paths = mission.guard_paths
    targets = [None, None]
    chased = 0
    for step in mission.steps:
        t = step.t
        for i in range(2):
            if targets[i] == paths[i][t - 1]:
                targets[i] = None  # standing on it at the start of the step: dropped
            if i in step.detected_by:
                targets[i] = step.agent
        assert list(step.chase) == targets, f"step {t}"
        chased += sum(v is not None for v in targets)
    data = mission.to_json()
    assert [s["chase_targets"] for s in data["steps"]] == [list(s.chase) for s in mission.steps]
    if seed == 0:
        assert chased, "the agent is detected in this mission: some guard chases"


def test_guards_without_alert_record_no_chase():
    mission = _mission(0, alert=False)
    assert all(step.chase == () for step in mission.steps)
    assert all("chase_targets" not in s for s in mission.to_json()["steps"])


def test_the_picture_marks_each_chase_target_and_route():
    plan, graph = paper()
    mission = _mission(0)
    t = next(s.t for s in mission.steps if any(v is not None for v in s.chase))
    fig, ax = plt.subplots()
    try:
        draw_mission_frame(ax, plan, mission, t)
        labels = [text.get_text() for text in ax.get_legend().get_texts()]
        dashed = [line for line in ax.get_lines() if line.get_linestyle() == "--"]
    finally:
        plt.close(fig)
    chasing = [k for k, v in enumerate(mission.steps[t - 1].chase) if v is not None]
    assert "guard 1 route" in labels
    assert [f"guard {k + 1} chase target" for k in chasing] == [
        label for label in labels if label.endswith("chase target")]
    assert len(dashed) == len(chasing)
    for line, k in zip(dashed, chasing, strict=True):
        guard = mission.guard_positions[k][t]
        target = graph.nodes[mission.steps[t - 1].chase[k]]["pos"]
        assert [tuple(p) for p in line.get_xydata()] == [tuple(guard), tuple(target)]


def _escaping_mission():
    """A mission in which guard 1, alert, detects the agent and then loses it (range 5)."""
    plan, graph = paper()
    return simulate(plan, graph, MissionSpec(
        (10.5, 6.5), [(14.5, 6.5), (3.5, 3.5)], 6, 3, 3.0, planner="minimax",
        behaviours=[RandomWalk(alert=True), Patrol(((3.5, 3.5), (20.5, 3.5)), alert=True)],
        seed=0, options=GameOptions(guard_range=5.0)))


def test_the_page_scene_holds_each_route_and_chase():
    plan, graph = paper()
    mission = _escaping_mission()
    scene = mission_scene(plan, graph, mission)
    guards = scene["guards"]
    pts = scene["pts"]

    def where(i):
        return pytest.approx(scene["origin"][0] + pts[2 * i] * scene["quantum"], abs=1e-6)

    assert "route" not in guards[0] and len(guards[1]["route"]) == 2
    chase = guards[0]["chase"]
    assert len(chase) == len(mission.steps) + 1 and chase[0] is None
    for t, step in enumerate(mission.steps, start=1):
        target = step.chase[0]
        assert (chase[t] is None) == (target is None)
        if target is not None:
            assert graph.nodes[target]["pos"][0] == where(chase[t])
    assert any(step.chase[0] not in (None, step.agent) for step in mission.steps), \
        "the agent escapes guard 1's sight at some step: it chases an old sighting"
    assert "chase" not in guards[1]  # the patroller never detects the agent here


def test_the_page_draws_the_chase_of_each_step(tmp_path):
    from browser import Browser, missing

    reason = missing()
    if reason:
        if os.environ.get("CI"):
            pytest.fail(f"CI is set but the browser tests cannot run: {reason}")
        pytest.skip(reason)
    plan, graph = paper()
    mission = _escaping_mission()
    page = write_page(tmp_path / "m.html", mission_scene(plan, graph, mission))
    browser = Browser()
    try:
        browser.open(page)
        for t in range(len(mission.steps) + 1):
            drawn = browser.driver.execute_script(f"""
                window.roadmapStealthViewer.show({t});
                var line = document.querySelector('#chases line');
                return [line.getAttribute('display'), document.querySelectorAll(
                    '#routes polyline').length];""")
            chasing = t > 0 and mission.steps[t - 1].chase[0] is not None
            assert drawn == ["inline" if chasing else "none", 1], t
        legend = browser.driver.find_element("id", "legend").text
        assert "guard 1 chase target" in legend and "guard 2 route" in legend
        assert browser.errors() == []
    finally:
        browser.close()
