"""What a sweep answers: one row per candidate, the best one, and the tables it writes
(sweep.csv, placement.csv, JSON), in the plan's frame or the plan file's own coordinates."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from .viewer import sweep_svg

#: Columns of sweep.csv, in order (against guards with behaviours one more: the chance of
#: at least one detection).
COLUMNS = ("node", "x", "y", "value", "area", "detections", "optimal")
EXPECTED_COLUMNS = (*COLUMNS, "detection_probability")


@dataclass(frozen=True)
class SweepRow:
    """One candidate's answer: the game value with that start, and the principal variation's
    seen area and detections (``optimal``: proven, not cut by a budget). Against guards with
    behaviours the value, area and detections are expected values under the optimal strategy,
    with ``detection_probability``, the chance of at least one detection."""

    node: int
    x: float | None
    y: float | None
    value: float
    area: float | None
    detections: int | float
    optimal: bool
    detection_probability: float | None = None

    def fields(self) -> dict[str, Any]:
        """The row's columns by name (``detection_probability`` only when known)."""
        data = asdict(self)
        if self.detection_probability is None:
            del data["detection_probability"]
        return data


@dataclass
class SweepResult:
    """A finished (or interrupted) sweep: rows in candidate order and the best row.

    ``fixed``: the fixed player's node and position (against a team, ``guards``: the fixed
    guards'); ``complete`` is False when Ctrl-C stopped the sweep (``rows`` then holds the
    candidates finished so far, ``best`` the best of them). A greedy placement
    (:func:`place`) is its last round's sweep, with ``posts``: each round's best post in order
    (its value: the game's after posting it and the ones before), and ``rounds``: every
    round's sweep.
    """

    vary: str
    rows: list[SweepRow]
    best: SweepRow | None
    fixed: dict[str, Any]
    candidates: list[int]
    horizon: int
    penalty: float
    method: str
    complete: bool = True
    notes: list[str] = field(default_factory=list)
    #: the plan the sweep ran on (plan frame), for pictures
    plan: Any = field(default=None, repr=False, compare=False)
    posts: list[SweepRow] = field(default_factory=list)
    rounds: list[SweepResult] = field(default_factory=list, repr=False)
    #: each guard's behaviour name, in team order (None: every guard an adversary)
    guard_behaviours: list[str] | None = None

    @property
    def columns(self) -> tuple[str, ...]:
        """The columns of sweep.csv: with guard behaviours also ``detection_probability``."""
        return COLUMNS if self.guard_behaviours is None else EXPECTED_COLUMNS

    def _repr_svg_(self) -> str | None:
        """The heat map, for notebooks (None without a plan to draw it on)."""
        return sweep_svg(self)

    def in_file_frame(self, plan: Any) -> SweepResult:
        """The same result with positions in the plan file's own coordinates (longitude/latitude
        for a geographic file; itself when the plan has no separate frame)."""
        if getattr(plan, "frame", None) is None:
            return self
        rows, posts = _rows_in_file_frame(plan, self.rows), _rows_in_file_frame(plan, self.posts)
        fixed = _where_in_file_frame(plan, self.fixed)
        if "guards" in fixed:
            fixed["guards"] = [_where_in_file_frame(plan, g) for g in fixed["guards"]]
        best = None if self.best is None else next(r for r in rows if r.node == self.best.node)
        return replace(self, rows=rows, best=best, fixed=fixed, posts=posts,
                       rounds=[r.in_file_frame(plan) for r in self.rounds])

    def records(self) -> np.recarray:
        """The rows as a numpy record array (one field per column of sweep.csv)."""
        expected = self.guard_behaviours is not None
        dtype = [("node", int), ("x", float), ("y", float), ("value", float), ("area", float),
                 ("detections", float if expected else int), ("optimal", bool),
                 *([("detection_probability", float)] if expected else [])]
        values = [tuple(_nan(getattr(r, c)) for c in self.columns) for r in self.rows]
        return np.rec.array(np.array(values, dtype=dtype))

    def to_json(self) -> dict[str, Any]:
        """``{"vary", "rows", "best", ...}``, JSON-ready (a placement adds ``posts`` and
        ``rounds``, each round's sweep without its own posts)."""
        data = {
            "vary": self.vary,
            "rows": [r.fields() for r in self.rows],
            "best": self.best.fields() if self.best is not None else None,
            "fixed": self.fixed,
            "horizon": self.horizon,
            "penalty": self.penalty,
            "method": self.method,
            "candidates": len(self.candidates),
            "solved": len(self.rows),
            "complete": self.complete,
            "notes": list(self.notes),
        }
        if self.guard_behaviours is not None:
            data["guard_behaviours"] = list(self.guard_behaviours)
        if self.posts:
            data["posts"] = [r.fields() for r in self.posts]
            data["rounds"] = [r.to_json() for r in self.rounds]
        return data

    def csv_text(self) -> str:
        """sweep.csv's text: the header and one row per candidate; floats in shortest
        round-trip form, so equal answers give byte-identical files. An interrupted sweep
        starts with a ``# incomplete`` comment line."""
        out = io.StringIO()
        if not self.complete:
            out.write(f"# incomplete: {len(self.rows)} of {len(self.candidates)} candidates "
                      "solved (interrupted)\n")
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(self.columns)
        for row in self.rows:
            writer.writerow([_cell(getattr(row, c)) for c in self.columns])
        return out.getvalue()

    def posts_csv_text(self) -> str:
        """placement.csv's text: one row per post, in posting order (``post`` 1..K, then the
        columns of sweep.csv: the post's node and position, the value after posting it)."""
        out = io.StringIO()
        if not self.complete:
            out.write(f"# incomplete: {len(self.posts)} posts (interrupted)\n")
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(("post", *self.columns))
        for k, row in enumerate(self.posts, start=1):
            writer.writerow([k, *(_cell(getattr(row, c)) for c in self.columns)])
        return out.getvalue()


def _rows_in_file_frame(plan: Any, rows: Sequence[SweepRow]) -> list[SweepRow]:
    """``rows`` with their positions in the plan file's coordinates."""
    located = [r for r in rows if r.x is not None]
    xy = plan.to_file([(r.x, r.y) for r in located]) if located else []
    moved = {r.node: (float(x), float(y)) for r, (x, y) in zip(located, xy, strict=True)}
    return [replace(r, x=moved[r.node][0], y=moved[r.node][1]) if r.node in moved else r
            for r in rows]


def _where_in_file_frame(plan: Any, where: dict[str, Any]) -> dict[str, Any]:
    """A copy of ``where`` (a node and its ``position``) in the plan file's coordinates."""
    where = dict(where)
    if where.get("position"):
        where["position"] = [float(c) for c in plan.to_file([where["position"]])[0]]
    return where


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def _nan(value: Any) -> Any:
    return math.nan if value is None else value
