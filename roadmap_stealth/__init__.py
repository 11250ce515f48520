"""roadmap_stealth: stealthy reconnaissance planning on floor plans.

An agent scouts a known floor plan while an adversarial guard hunts it; the agent maximises the
area it sees minus a penalty per detection, against the worst-case guard, over a finite horizon.
The public API is re-exported here lazily, so importing the package stays cheap and each stage
(floor plans, visibility, roadmaps, the game, solvers) can be used alone.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_EXPORTS = {
    "FloorPlan": "floorplan",
    "RoadmapStealthError": "errors",
    "InputError": "errors",
    "FloorPlanError": "errors",
    "GraphError": "errors",
    "GameError": "errors",
    "SolverError": "errors",
    "load_plan": "loaders",
    "plan_from_ascii": "loaders",
    "plan_from_array": "loaders",
    "visibility_polygon": "visibility",
    "visibility_polygons": "visibility",
    "sees": "visibility",
    "visibility_matrix": "visibility",
    "visibility_area": "visibility",
    "grid_graph": "roadmaps",
    "build_roadmap": "roadmaps",
    "read_graph": "graphio",
    "write_graph": "graphio",
    "StealthGame": "game",
    "GameOptions": "game",
    "build_game": "game",
    "solve": "search",
    "simulate": "online",
    "MissionSpec": "online",
    "sweep": "sweeps",
    "sweep_game": "sweeps",
    "SweepSpec": "sweeps",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'roadmap_stealth' has no attribute {name!r}")
    return getattr(importlib.import_module(f".{module}", __name__), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
