"""Termination conditions (OMPL-style): a budget the search polls while it runs.

A solver calls :meth:`Termination.should_stop` every ``CHECK_EVERY`` created nodes; when it says
yes the solver unwinds and returns its best answer so far with ``optimal=False``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from ..errors import SolverError

#: How many created nodes pass between two budget checks (a clock read costs ~50 ns).
CHECK_EVERY = 2048


class BudgetExhausted(Exception):
    """Raised inside a search when its termination condition trips (never escapes a solver)."""


@dataclass
class Termination:
    """Stop after ``max_nodes`` created nodes or ``max_seconds`` of wall time (None: no limit).

    ``clock``: the time source (seconds; ``time.perf_counter``), replaceable so that tests can
    drive a search's budget deterministically."""

    max_nodes: int | None = None
    max_seconds: float | None = None
    started: float | None = None
    clock: Callable[[], float] = field(default=time.perf_counter, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.started is None:
            self.started = self.clock()
        if self.max_nodes is not None and (
            isinstance(self.max_nodes, bool) or not isinstance(self.max_nodes, int | float)
            or int(self.max_nodes) != self.max_nodes or self.max_nodes < 0
        ):
            raise SolverError(f"must be >= 0 (a whole number of nodes), got {self.max_nodes!r}",
                              "max_nodes")
        if self.max_seconds is not None and not (
            isinstance(self.max_seconds, int | float) and not isinstance(self.max_seconds, bool)
            and math.isfinite(self.max_seconds) and self.max_seconds >= 0
        ):
            raise SolverError(f"must be a finite number of seconds >= 0, got "
                              f"{self.max_seconds!r}", "max_seconds")

    @property
    def unlimited(self) -> bool:
        return self.max_nodes is None and self.max_seconds is None

    def restart(self) -> None:
        self.started = self.clock()

    def elapsed(self) -> float:
        return self.clock() - self.started

    def remaining(self) -> float:
        """Seconds left of ``max_seconds`` (never negative; inf without a time budget)."""
        if self.max_seconds is None:
            return math.inf
        return max(0.0, self.max_seconds - self.elapsed())

    def should_stop(self, nodes: int) -> bool:
        if self.max_nodes is not None and nodes >= self.max_nodes:
            return True
        return self.max_seconds is not None and self.elapsed() >= self.max_seconds

    def next_check(self, nodes: int) -> int:
        """Node count at which to poll next (never past ``max_nodes``)."""
        nxt = nodes + CHECK_EVERY
        if self.max_nodes is not None:
            nxt = min(nxt, self.max_nodes)
        return nxt if nxt > nodes else nodes + 1
