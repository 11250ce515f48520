"""Pictures of online missions: an animated GIF (one frame per step) and the final PNG.

Each frame shows the plan, the region the agent has seen so far (red, translucent), every
guard's current visibility region (faint, one colour per guard: blue for a single guard), the
trails up to that step, the current positions, and the steps at which the agent was detected
(black crosses); against guards with behaviours, each patrolling guard's route dotted and each
chasing alert guard's chase target (where it last detected the agent) starred and joined to
the guard by a dashed line, both in the guard's colour.
Written atomically; the GIF goes through matplotlib's Pillow writer.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from ..atomic import atomic_path
from ..viewer.scene import guard_tracks
from . import new_figure, plot_plan, plot_polygons, save_figure

AGENT_COLOR = "tab:red"
GUARD_COLOR = "tab:blue"
#: guard k's colour in a team (guard 1 keeps the single guard's blue)
TEAM_COLORS = (GUARD_COLOR, "tab:purple", "tab:green", "tab:orange", "tab:brown", "tab:pink",
               "tab:cyan", "tab:olive")


def draw_mission_frame(ax: Any, plan: Any, mission: Any, t: int) -> None:
    """Draw the state of ``mission`` after step ``t`` (0: the start) on ``ax``."""
    ax.clear()
    steps = mission.steps[:t]
    area = mission.initial_area if t == 0 else steps[-1].area
    detections = 0 if t == 0 else steps[-1].detections
    tracks = guard_tracks(mission)
    plot_plan(ax, plan, title=f"{mission.planner} vs {mission.opponents}: t = {t}, "
                              f"seen {area:.1f}, detected {detections}x")
    for k, (_, regions) in enumerate(tracks):
        if regions:
            plot_polygons(ax, [regions[t]], color=TEAM_COLORS[k % len(TEAM_COLORS)], alpha=0.12,
                          edgecolor="none")
    if mission.seen_regions:
        plot_polygons(ax, [mission.seen_regions[t]], color=AGENT_COLOR, alpha=0.22,
                      edgecolor="none")
    agent = np.asarray(mission.agent_positions[: t + 1], dtype=float)
    ax.plot(agent[:, 0], agent[:, 1], "-", color=AGENT_COLOR, lw=1.6, zorder=5)
    guards = [np.asarray(positions[: t + 1], dtype=float) for positions, _ in tracks]
    for k, guard in enumerate(guards):
        ax.plot(guard[:, 0], guard[:, 1], "-", color=TEAM_COLORS[k % len(TEAM_COLORS)], lw=1.6,
                zorder=5)
    draw_patrol_routes(ax, mission)
    draw_chase_targets(ax, mission, t)
    ax.scatter(*agent[-1], s=60, c=AGENT_COLOR, edgecolors="black", zorder=6, label="agent")
    for k, guard in enumerate(guards):
        ax.scatter(*guard[-1], s=60, c=TEAM_COLORS[k % len(TEAM_COLORS)], edgecolors="black",
                   marker="s", zorder=6, label="guard" if len(guards) == 1 else f"guard {k + 1}")
    hits = [s.t for s in steps if s.detected]
    if hits:
        where = np.asarray([mission.agent_positions[k] for k in hits], dtype=float)
        ax.scatter(where[:, 0], where[:, 1], s=70, c="black", marker="x", zorder=7,
                   label="detected")
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)


def draw_patrol_routes(ax: Any, mission: Any) -> None:
    """Each patrolling guard's cyclic route, dotted in its colour with its points marked (a
    mission against guards with behaviours only: the policies' pictures stay as they are)."""
    if getattr(mission, "plan_against", None) is None or mission.graph is None:
        return
    routes = mission.patrol_route if mission.team_size > 1 else [mission.patrol_route]
    for k, route in enumerate(routes):
        if not route:
            continue
        colour = TEAM_COLORS[k % len(TEAM_COLORS)]
        points = np.asarray([mission.graph.nodes[v]["pos"] for v in [*route, route[0]]],
                            dtype=float)
        ax.plot(points[:, 0], points[:, 1], ":", color=colour, lw=1.0, zorder=4,
                label=f"{_guard_name(mission, k)} route")
        ax.scatter(points[:-1, 0], points[:-1, 1], s=25, c=colour, marker="+", zorder=4)


def draw_chase_targets(ax: Any, mission: Any, t: int) -> None:
    """After step ``t``, each alert guard's chase target (a star where it last detected the
    agent) joined to the guard by a dashed line, in the guard's colour."""
    if t == 0 or not mission.steps[t - 1].chase or mission.graph is None:
        return
    tracks = guard_tracks(mission)
    for k, target in enumerate(mission.steps[t - 1].chase):
        if target is None:
            continue
        colour = TEAM_COLORS[k % len(TEAM_COLORS)]
        (gx, gy), (x, y) = tracks[k][0][t], mission.graph.nodes[target]["pos"]
        ax.plot([gx, x], [gy, y], "--", color=colour, lw=1.4, zorder=5.5)
        # under the players' markers: the target is often where the agent stands
        ax.scatter([x], [y], s=260, c=colour, marker="*", edgecolors="black", linewidths=0.6,
                   alpha=0.75, zorder=5.6, label=f"{_guard_name(mission, k)} chase target")


def _guard_name(mission: Any, k: int) -> str:
    return "guard" if mission.team_size == 1 else f"guard {k + 1}"


def plot_mission(plan: Any, mission: Any, path: str | os.PathLike[str], dpi: int = 120) -> str:
    """The final state of the mission as a PNG (or any format matplotlib knows by suffix)."""
    fig, axes = new_figure(plan)
    draw_mission_frame(axes[0, 0], plan, mission, len(mission.steps))
    return save_figure(fig, path, dpi=dpi)


def animate_mission(plan: Any, mission: Any, path: str | os.PathLike[str], fps: float = 2.0,
                    dpi: int = 80) -> str:
    """An animated GIF with one frame per step (t = 0..L), written atomically."""
    fig, axes = new_figure(plan)
    ax = axes[0, 0]
    with atomic_path(path) as tmp:  # the animation made only once the output can be written
        animation = FuncAnimation(  # (else matplotlib warns that it was never rendered)
            fig, lambda t: draw_mission_frame(ax, plan, mission, t),
            frames=len(mission.steps) + 1, repeat=False,
        )
        animation.save(tmp, writer=PillowWriter(fps=fps), dpi=dpi)
    return str(path)
