"""Names and defaults shared by the command line and the library, in one light module.

This module imports nothing (not even numpy), so the command line builds its parser and prints
``--help`` from it without loading the game, the geometry or the search; the library modules
that validate these choices import the same names, so there is one spelling of each.

The registries themselves (:data:`roadmap_stealth.search.SOLVERS`,
:data:`roadmap_stealth.planners.PLANNERS`, :data:`roadmap_stealth.guards.GUARD_POLICIES`) live
beside their classes; the names here are the built-in entries the command line offers.

Imports inside functions
------------------------
Most imports are at the top of their module. Those left inside functions each have one of three
reasons:

* **an optional dependency**: ``ray`` (executors), ``pyvispoly`` (the CGAL visibility backend),
  ``pyspiel`` (the OpenSpiel adapter), ``trimesh`` (a comparison script), ``matplotlib`` (only
  the plotting and experiments layers import it, and only when a picture is asked for);
* **start-up cost**: the command line (``cli/``) imports a sub-command's heavy modules (the
  loaders, the game, the search, plotting) inside its ``run`` function, so that
  ``roadmap-stealth --help`` and argument errors stay fast; the package's top level exports its
  API lazily for the same reason; the solver registry loads a solver's module on first use;
* **a real cycle**: none remain inside the package (a test checks that no import chain, at any
  level, leads back to its start); where a lower stage needs a higher one only to offer a
  convenience, the convenience lives in the higher stage instead.
"""

from __future__ import annotations

# ----- roadmaps --------------------------------------------------------------------------------
#: Roadmap methods (``build_roadmap(plan, method)``, ``--method``): name -> (module of
#: :mod:`roadmap_stealth.roadmaps`, builder function), imported when first used.
ROADMAP_METHODS: dict[str, tuple[str, str]] = {
    "grid": ("grid", "grid_graph"),
    "prm": ("prm", "prm_graph"),
    "medial-axis": ("medial_axis", "medial_axis_graph"),
}

# ----- the game ---------------------------------------------------------------------------------
#: How seen areas are computed (``GameOptions.area_model``, ``--area-model``), default first.
AREA_MODELS = ("auto", "exact", "raster")

# ----- MCTS -------------------------------------------------------------------------------------
#: MCTS iterations run when neither ``iterations`` nor a budget is given.
MCTS_DEFAULT_ITERATIONS = 20_000
#: MCTS iterations per planning step of a mission (``simulate --planner mcts``).
MISSION_MCTS_ITERATIONS = 2000
#: MCTS presets (``--preset``), default first.
MCTS_PRESETS = ("default", "paper", "uct", "macro")
#: Macro-actions offered per free agent node by the ``macro`` preset and a bare ``--macro``.
MACRO_OPTIONS = 4
#: How macro-actions pick their waypoints (``MCTSOptions.macro_choice``), default first.
MACRO_CHOICES = ("reveal", "nearest")

# ----- online missions --------------------------------------------------------------------------
#: The built-in mission planners (:data:`roadmap_stealth.planners.PLANNERS`), searches first.
PLANNER_NAMES = ("minimax", "mcts", "greedy", "cautious", "random")
#: The built-in guard policies (:data:`roadmap_stealth.guards.GUARD_POLICIES`).
GUARD_POLICY_NAMES = ("minimax", "random", "patrol", "chase")
#: Whether MCTS missions reuse the subtree of the played move and reply when not told
#: (off: docs/scale.md measured no gain on a sample of missions; ``simulate --reuse``).
REUSE_DEFAULT = False

# ----- sweeps and experiments -------------------------------------------------------------------
#: Trial executors (:func:`roadmap_stealth.executors.make_executor`).
EXECUTORS = ("local", "ray")
#: The paper's experiments (``reproduce``): name -> module of :mod:`roadmap_stealth.experiments`.
EXPERIMENTS: dict[str, str] = {
    "qualitative": "qualitative",
    "table1": "table1",
    "time": "timing",
    "mcts-success": "mcts_success",
    "mcts-horizon": "mcts_horizon",
    "discretisations": "discretisations",
    "online": "online",
}
#: Experiment sizes, smallest first.
EXPERIMENT_SIZES = ("smoke", "quick", "full")
