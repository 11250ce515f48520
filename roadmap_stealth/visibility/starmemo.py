"""Stars shared within one piece of work: a viewpoint's star is swept once, however many
callers need it.

A game's build asks the same nodes twice: their stars decide the guard's detection table
(:func:`.sight.visibility_matrix`) and their rings are the agent's visibility polygons
(:func:`.exact.star_rings`). Inside :func:`sharing_stars` both read one memo per plan index,
keyed by the viewpoint's exact coordinates; outside it nothing is kept (a star holds arrays over
the plan's vertices, so an unbounded cache would grow with every node ever asked for).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

#: id(plan index) -> {(x, y): star}, only while a :func:`sharing_stars` block runs
_MEMOS: dict[int, dict[tuple[float, float], Any]] = {}


@contextmanager
def sharing_stars(index: Any) -> Iterator[None]:
    """Within the block, stars of ``index``'s plan are computed once per viewpoint (nested
    blocks share the outer memo; it is dropped when the outermost block ends)."""
    key = id(index)
    if key in _MEMOS:
        yield
        return
    _MEMOS[key] = {}
    try:
        yield
    finally:
        del _MEMOS[key]


def star_memo(index: Any) -> dict[tuple[float, float], Any] | None:
    """The memo of ``index`` inside a :func:`sharing_stars` block, else None."""
    return _MEMOS.get(id(index))
