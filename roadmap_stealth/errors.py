"""The one exception family the library raises for bad input or impossible requests.

The CLI turns any :class:`RoadmapStealthError` into a single line on stderr and exit code 2;
Python users catch the base class or a subclass. Nothing here prints.
"""

from __future__ import annotations

import copy
import re

#: A parameter named in a message, in backticks: ```samples``` or ```repair=True```. The library
#: speaks of its parameters; the command line says each as the option the user typed
#: (``--samples``, ``--repair``), see ``cli.spelled_as_typed``.
PARAMETER = re.compile(r"`([A-Za-z_][A-Za-z0-9_]*)(?:=([^`]*))?`")


class RoadmapStealthError(Exception):
    """Base class of every error the library raises on purpose.

    ``source`` names the input at fault so the message can say which input was wrong: a file
    path, or the parameter whose value is wrong (``max_nodes``); other parameters the message
    names are in backticks (:data:`PARAMETER`). Library messages never name command-line
    options: the command line re-spells parameters as its options.
    """

    def __init__(self, message: str, source: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.source = source

    def __str__(self) -> str:
        return f"{self.source}: {self.message}" if self.source else self.message

    def rewritten(self, message: str, source: str | None) -> RoadmapStealthError:
        """A copy of this error (same class and attributes) with another message and source."""
        out = copy.copy(self)
        out.message, out.source = message, source
        out.args = (message,)
        return out


class InputError(RoadmapStealthError):
    """A file or value given by the user cannot be used as it is."""


class FloorPlanError(InputError):
    """A floor plan file is unreadable, malformed, or describes no usable free space."""


class GraphError(InputError):
    """A roadmap graph is malformed, disconnected where it must not be, or does not fit the plan."""


class GameError(InputError):
    """A game cannot be set up: start outside the free space, T < 1, P < 0, and so on."""


class SolverError(RoadmapStealthError):
    """A solver was asked for something it cannot do (unknown method or pruning rule)."""


class BudgetError(RoadmapStealthError):
    """A time budget cannot hold, or ran out, before there was any answer to return: the game's
    build is estimated far above it, or overran it (a search that runs out of budget returns
    its best answer instead)."""
