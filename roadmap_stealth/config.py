"""Names and defaults shared by the command line and the library, in one light module.

This module imports nothing (not even numpy), so the command line builds its parser and prints
``--help`` from it without loading the game, the geometry or the search; the library modules
that validate these choices import the same names, so there is one spelling of each.

The registries themselves (:data:`roadmap_stealth.search.SOLVERS`,
:data:`roadmap_stealth.planners.PLANNERS`, :data:`roadmap_stealth.guards.GUARD_POLICIES`) live
beside their classes; the names here are the built-in entries the command line offers.

Imports inside functions
------------------------
Imports sit at the top of their module unless one of three reasons keeps them inside the
function that needs them (a test checks that no import, at any level, closes a cycle, and that
no pipeline stage imports the experiments, the plotting layer or the command line):

* **an optional dependency**, loaded only when asked for, with a message naming the extra to
  install: ``ray`` (:mod:`~roadmap_stealth.executors`), ``pyvispoly`` (the CGAL visibility
  backend), ``pyspiel`` (:mod:`~roadmap_stealth.openspiel_adapter`);
* **start-up cost**: the command line (``cli/``) builds its parser from light modules only and
  imports the stage a sub-command runs (loaders, game, search, plotting, viewer) inside its
  ``run``, so that ``--help`` and argument errors load no numpy, shapely or networkx; the
  package's top level exports its API lazily; a heavy reader's library is loaded by the reader
  (``ezdxf`` in the DXF loader, Pillow in the occupancy-map loader, ``pyproj`` for geographic
  frames); :func:`~roadmap_stealth.game.instances.grid_game` and
  :func:`~roadmap_stealth.graphio.read_graph` load the floor-plan readers (about a second:
  SciPy's image module) only when called, so importing the game or the graph I/O does not;
  the solver registry and the roadmap methods import a method's module on first use; the dodge
  bound of the behaviour game loads SciPy's sparse matrices when it first builds a table; the floor
  plan, which every module imports, loads the viewer's drawing code only when a notebook draws
  it;
* **a real cycle**: none is left inside the package. Where a lower module once reached up for a
  convenience, the convenience moved (``loaders.reading`` for the readers' shared file reading;
  ``build_game`` instead of a constructor on the game class).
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
