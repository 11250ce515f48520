"""The floor plan: free space as one validated shapely (Multi)Polygon.

Every later stage (roadmaps, visibility, the game) reads a :class:`FloorPlan`; loaders in
:mod:`roadmap_stealth.loaders` produce one from files. The free space is *closed*: points on walls
count as free (see docs/semantics.md).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Point, Polygon
from shapely.geometry.base import BaseGeometry

from .errors import FloorPlanError

#: Largest number of polygon vertices a plan may have; beyond it a plan is refused, not processed.
MAX_PLAN_VERTICES = 200_000

#: Largest coordinate magnitude a plan may have (plan units, normally metres: far beyond any
#: building, and small enough that the exact geometry's products of coordinates never overflow).
MAX_COORDINATE = 1e9


#: Cell classes of :attr:`RasterMap.cells` (an occupancy map's three-way reading).
FREE_CELL, OCCUPIED_CELL, UNKNOWN_CELL = 0, 1, 2


@dataclass(frozen=True, eq=False)
class RasterMap:
    """How an occupancy raster (a ROS map_server map) was read: its pixels' classes and frame.

    ``cells`` is a read-only uint8 array (row 0 = top of the image) of :data:`FREE_CELL`,
    :data:`OCCUPIED_CELL` and :data:`UNKNOWN_CELL`; pixel (i, j) covers
    [j r, (j+1) r] x [(h-1-i) r, (h-i) r] in the image frame, which is rotated by ``yaw`` about
    its lower-left corner and placed there at ``origin`` (the map frame, in metres).
    """

    cells: np.ndarray = field(repr=False)
    resolution: float
    origin: tuple[float, float]
    yaw: float = 0.0
    #: How unknown pixels were read: "blocked" (the default) or "free".
    unknown: str = "blocked"
    #: The map_server settings that produced ``cells`` (mode, negate, thresholds, image).
    settings: dict = field(default_factory=dict)

    def count(self, kind: int) -> int:
        return int(np.count_nonzero(self.cells == kind))

    def as_dict(self) -> dict:
        rows, cols = self.cells.shape
        return {
            "rows": int(rows), "cols": int(cols), "cell_size": float(self.resolution),
            "origin": [float(v) for v in self.origin], "yaw": float(self.yaw),
            "unknown_read_as": self.unknown,
            "free_cells": self.count(FREE_CELL), "occupied_cells": self.count(OCCUPIED_CELL),
            "unknown_cells": self.count(UNKNOWN_CELL), **self.settings,
        }


@dataclass(frozen=True, eq=False)
class FloorPlan:
    """Free space of a building, plus where it came from.

    ``free`` is a valid, non-empty Polygon or MultiPolygon: outer walls are shells, obstacles are
    holes. ``grid`` is set for plans that came from an ASCII grid or a boolean array: a boolean
    array (row 0 = north/top) of free cells, each a unit square scaled by ``cell_size``, with the
    south-west corner of the grid at ``origin``.
    """

    free: Polygon | MultiPolygon
    units: str = "m"
    name: str = ""
    source: str | None = None
    grid: np.ndarray | None = field(default=None, repr=False)
    cell_size: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    notes: tuple[str, ...] = ()
    #: Name of the format the plan was read from ("ascii", "geojson", "svg", ...); "" if built
    #: in memory.
    format: str = ""
    #: Coordinate reference system of the *file's* coordinates (e.g. "OGC:CRS84"); None for a
    #: local frame.
    crs: str | None = None
    #: The sight space when it differs from ``free`` (the motion space): the plan minus only the
    #: obstacles that block sight (walls), so it contains ``free``. None: sight = motion.
    sight: Polygon | MultiPolygon | None = None
    #: A :class:`~roadmap_stealth.frames.PlanFrame` when the file's coordinates were projected
    #: to the local metric frame ``free`` is in (geographic files); None when they are used as
    #: they are.
    frame: Any = field(default=None, repr=False)
    #: How feature roles were read ("WRLD", "IMDF", ...; "" for formats without roles) and how
    #: many features got each role.
    reading: str = ""
    role_counts: dict[str, int] = field(default_factory=dict)
    #: For plans read from an occupancy raster: its pixel classes and frame; None otherwise.
    raster: RasterMap | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        validate_free_space(self.free, self.source)
        shapely.prepare(self.free)
        if self.sight is not None:
            validate_free_space(self.sight, self.source)
            shapely.prepare(self.sight)

    @property
    def sight_space(self) -> Polygon | MultiPolygon:
        """Where lines of sight may run: ``sight`` if the plan has motion-only obstacles, else
        the free space itself. Visibility reads this; roadmaps and moves read ``free``."""
        return self.free if self.sight is None else self.sight

    @property
    def sight_polygons(self) -> list[Polygon]:
        """The connected parts of the sight space, as Polygons."""
        space = self.sight_space
        return list(space.geoms) if isinstance(space, MultiPolygon) else [space]

    @cached_property
    def motion_plan(self) -> FloorPlan:
        """This plan with sight = motion: exact segment tests on it are motion tests (edges of
        a roadmap may not cross a window that sight passes). The plan itself when they agree."""
        if self.sight is None:
            return self
        return FloorPlan(free=self.free, units=self.units, name=self.name, source=self.source,
                         notes=self.notes, format=self.format, crs=self.crs, frame=self.frame)

    def _repr_svg_(self) -> str:
        """The plan as a picture, for notebooks (walls dark, motion-only obstacles blue)."""
        # the drawing modules themselves, not the viewer's front door, which also draws
        # visibility (and visibility imports this module)
        from .viewer.scene import plan_scene
        from .viewer.svg import scene_svg

        return scene_svg(plan_scene(self))

    def from_file(self, xy: Iterable) -> np.ndarray:
        """Points (n, 2) in the file's own coordinates -> the plan's frame (where ``free``
        lives). The one place user-typed points are converted."""
        arr = np.asarray(xy, dtype=float).reshape(-1, 2)
        return arr if self.frame is None else self.frame.to_local(arr)

    def to_file(self, xy: Iterable) -> np.ndarray:
        """Points (n, 2) in the plan's frame -> the file's own coordinates."""
        arr = np.asarray(xy, dtype=float).reshape(-1, 2)
        return arr if self.frame is None else self.frame.to_file(arr)

    def geometry_to_file(self, geom: BaseGeometry) -> BaseGeometry:
        """A geometry in the plan's frame, in the file's own coordinates (for output)."""
        return geom if self.frame is None else self.frame.geometry_to_file(geom)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """(minx, miny, maxx, maxy) of the free space."""
        return tuple(self.free.bounds)  # type: ignore[return-value]

    @property
    def area(self) -> float:
        return float(self.free.area)

    @property
    def polygons(self) -> list[Polygon]:
        """The connected parts of the free space, as Polygons."""
        return list(self.free.geoms) if isinstance(self.free, MultiPolygon) else [self.free]

    def contains(self, x: float, y: float) -> bool:
        """True when (x, y) lies in the closed free space (walls included)."""
        return bool(self.free.covers(Point(x, y)))

    def require_free(self, x: float, y: float, what: str = "point") -> None:
        """Raise a :class:`FloorPlanError` naming ``what`` unless (x, y) is in the free space."""
        try:
            x, y = float(x), float(y)
        except (TypeError, ValueError):
            raise FloorPlanError(f"{what} ({x!r}, {y!r}) is not a pair of numbers",
                                 self.source) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise FloorPlanError(f"{what} ({x}, {y}) is not a finite coordinate pair", self.source)
        if not self.contains(x, y):
            raise FloorPlanError(
                f"{what} {self.point_text(x, y)} is outside the free space (in a wall or off "
                "the plan)", self.source,
            )

    def point_text(self, x: float, y: float) -> str:
        """"(x, y)" of a point of the plan's frame as the user typed it: in the file's own
        coordinates (longitude/latitude for a geographic file), for messages."""
        if self.frame is None:
            return f"({x:g}, {y:g})"
        fx, fy = self.to_file([(x, y)])[0]
        return f"({fx:.10g}, {fy:.10g})"


def validate_free_space(geom: BaseGeometry, source: str | None = None) -> None:
    """Raise :class:`FloorPlanError` unless ``geom`` is usable free space."""
    if not isinstance(geom, Polygon | MultiPolygon):
        kind = getattr(geom, "geom_type", type(geom).__name__)
        raise FloorPlanError(f"free space must be a Polygon or MultiPolygon, got {kind}", source)
    if geom.is_empty or geom.area <= 0:
        raise FloorPlanError("the plan has no free space (empty or zero area)", source)
    coords = shapely.get_coordinates(geom)
    if not np.isfinite(coords).all():
        raise FloorPlanError("the plan has non-finite coordinates (NaN or infinity)", source)
    largest = float(np.abs(coords).max())
    if largest > MAX_COORDINATE:
        raise FloorPlanError(
            f"a coordinate of magnitude {largest:g} exceeds the limit of {MAX_COORDINATE:g} plan "
            "units; shift or rescale the plan", source)
    if len(coords) > MAX_PLAN_VERTICES:
        raise FloorPlanError(
            f"the plan has {len(coords)} vertices, more than the limit of {MAX_PLAN_VERTICES}",
            source,
        )
    if not geom.is_valid:
        reason = shapely.is_valid_reason(geom)
        raise FloorPlanError(
            f"invalid polygon ({reason}); pass `repair=True` to fix it", source
        )


def repair_free_space(
    geom: BaseGeometry, source: str | None = None
) -> tuple[Polygon | MultiPolygon, str]:
    """Fix an invalid geometry with shapely's ``make_valid``, keeping only its polygonal part.

    Returns the repaired geometry and a one-line account of what changed; a geometry with no
    polygonal part left raises :class:`FloorPlanError` naming ``source``.
    """
    if geom.is_valid:
        return geom, "geometry was already valid; nothing changed"  # type: ignore[return-value]
    before = shapely.is_valid_reason(geom)
    fixed = shapely.make_valid(geom)
    polys = [g for g in getattr(fixed, "geoms", [fixed]) if isinstance(g, Polygon | MultiPolygon)]
    if not polys:
        raise FloorPlanError(f"repair left no polygonal free space (was: {before})", source)
    merged = shapely.union_all(polys)
    merged = shapely.normalize(merged)
    if isinstance(merged, Polygon | MultiPolygon):
        note = (
            f"repaired invalid geometry ({before}); area {geom.area:g} -> {merged.area:g}, "
            f"{len(getattr(merged, 'geoms', [merged]))} part(s)"
        )
        return merged, note
    raise FloorPlanError(f"repair produced {merged.geom_type}, not a polygon (was: {before})",
                         source)
