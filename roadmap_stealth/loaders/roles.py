"""What the features of a vector floor plan mean: roles, built-in readings, and assembly.

Every polygon of a plan gets a **role**:

* ``floor`` - walkable area, unioned into the plan;
* ``wall``, ``obstacle`` - blocks motion and sight;
* ``window``, ``glass``, ``railing``, ``barrier`` - blocks motion only (a robot stops, a line
  of sight passes);
* ``door`` - passable: cuts an opening through walls and barriers (it adds no floor);
* ``ignore`` - contributes nothing.

Files from indoor-mapping tools do not say ``role``; a **reading** maps their own properties to
roles: the ``role`` convention of this project, WRLD indoor maps (``type``), IMDF
(``feature_type`` and ``category``) and OSM indoor tagging (``indoor=*``, ``door=*``). The reading
is chosen from the properties present (and named in a note); ``KEY=VALUE:ROLE`` rules given by
the user come first. :func:`assemble` turns classified polygons into the motion space (floor
minus everything that blocks motion) and the sight space (floor minus what blocks sight).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import shapely
from shapely.geometry import MultiPolygon, Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import FloorPlanError

FLOOR = "floor"
SIGHT_BLOCKING = frozenset({"wall", "obstacle"})
MOTION_ONLY = frozenset({"window", "glass", "railing", "barrier"})
PASSABLE = frozenset({"door"})
#: Motion-only roles that, set in a wall, make it transparent there.
GLAZING = frozenset({"window", "glass"})
ROLES = ("floor", "wall", "obstacle", "window", "glass", "railing", "barrier", "door", "ignore")

#: The project's own convention (``properties.role``); "free" is an old name of "floor".
ROLE_ALIASES = {"free": "floor"}

#: WRLD Indoor Map Format feature types (``properties.type``).
WRLD_TYPES = {
    "building_outline": "floor", "room": "floor", "bathroom": "floor", "hallway": "floor",
    "corridor": "floor", "stairs": "floor", "elevator": "floor", "escalator": "floor",
    "no_geometry": "floor", "area": "floor", "entrance": "floor", "garden": "floor",
    "placeholder": "barrier", "highlight": "ignore",
    "wall": "wall", "inaccessible_space": "obstacle", "inaccessible space": "obstacle",
    "window": "window", "glass": "glass", "railing": "railing", "floor_opening": "railing",
    "door": "door", "unit": "floor",
}

#: IMDF feature types and the unit/fixture categories that are not plain floor.
IMDF_FEATURES = {"unit": "floor", "fixture": "obstacle", "opening": "door", "level": "ignore",
                 "kiosk": "obstacle", "section": "ignore", "geofence": "ignore",
                 "detail": "ignore", "footprint": "ignore", "venue": "ignore",
                 "building": "ignore", "amenity": "ignore", "anchor": "ignore",
                 "occupant": "ignore", "address": "ignore", "relationship": "ignore"}
IMDF_UNIT_CATEGORIES = {"structure": "wall", "column": "wall", "shaftway": "obstacle",
                        "opentobelow": "railing", "nonpublic": "floor"}

#: OSM indoor tagging (Simple Indoor Tagging): ``indoor=*`` values, then ``door``.
OSM_INDOOR = {"room": "floor", "corridor": "floor", "area": "floor", "level": "floor",
              "yes": "floor", "wall": "wall", "column": "obstacle", "door": "door",
              "window": "window", "glass": "glass", "no": "ignore"}


@dataclass(frozen=True)
class RoleRule:
    """A user rule: features whose property ``key`` equals ``value`` get ``role``."""

    key: str
    value: str
    role: str

    def matches(self, props: Mapping) -> bool:
        have = props.get(self.key)
        return have is not None and str(have) == self.value


def parse_role_rules(text: str, source: str | None = "roles") -> tuple[RoleRule, ...]:
    """``KEY=VALUE:ROLE,...`` -> rules (the text of ``--roles``)."""
    rules = []
    for item in (part.strip() for part in text.split(",")):
        if not item:
            continue
        left, colon, role = item.rpartition(":")
        key, equals, value = left.partition("=")
        if not colon or not equals or not key.strip():
            raise FloorPlanError(f"role rule {item!r} is not KEY=VALUE:ROLE", source)
        role = role.strip().lower()
        if role not in ROLES:
            raise FloorPlanError(f"role rule {item!r}: unknown role {role!r} (use one of "
                                 f"{', '.join(ROLES)})", source)
        rules.append(RoleRule(key.strip(), value.strip(), role))
    if not rules:
        raise FloorPlanError("no role rule given (expected KEY=VALUE:ROLE,...)", source)
    return tuple(rules)


#: OSM ``indoor=*`` values of the areas a floor is made of; when a file has any, building
#: footprints and ``indoor=level`` outlines are not floor (they cover the walls between rooms).
OSM_AREAS = frozenset({"room", "corridor", "area"})


@dataclass(frozen=True)
class Reading:
    """A built-in way of reading roles from feature properties.

    ``footprints``: OSM building footprints, ``indoor=level`` outlines and ``indoor=yes`` areas
    are floor (a file that maps no rooms); False when rooms, corridors or areas are mapped.
    """

    name: str
    footprints: bool = True

    def role(self, props: Mapping) -> str | None:
        """The role of a feature with these properties; None when the value is unrecognised."""
        if self.name == "role":
            value = props.get("role", "floor")
            value = ROLE_ALIASES.get(value, value) if isinstance(value, str) else value
            return value if value in ROLES else None
        if self.name == "WRLD":
            return WRLD_TYPES.get(str(props.get("type", "")).lower())
        if self.name == "IMDF":
            kind = str(props.get("feature_type", "")).lower()
            category = str(props.get("category", "")).lower()
            if kind == "unit":
                return IMDF_UNIT_CATEGORIES.get(category, "floor")
            return IMDF_FEATURES.get(kind)
        if self.name == "OSM indoor":
            indoor = props.get("indoor")
            if props.get("door") not in (None, "no") and indoor in (None, "door", "yes"):
                return "door"
            if indoor is not None:
                role = OSM_INDOOR.get(str(indoor).lower())
                if not self.footprints and str(indoor).lower() in ("level", "yes"):
                    return "ignore"  # outlines and "is indoors" marks, not rooms
                return role
            footprint = props.get("building") not in (None, "no")
            return "floor" if footprint and self.footprints else "ignore"
        raise ValueError(self.name)

    def outlined(self, props: Mapping) -> bool:
        """Whether the feature's outline is a wall where it is not the plan's outline: IMDF
        units, OSM rooms (``indoor=room``) and WRLD units, drawn without wall thickness."""
        if self.name == "IMDF":
            return str(props.get("feature_type", "")).lower() == "unit"
        if self.name == "OSM indoor":
            return str(props.get("indoor", "")).lower() == "room"
        if self.name == "WRLD":
            return str(props.get("type", "")).lower() == "unit"
        return False

    def key(self) -> str:
        return {"role": "role", "WRLD": "type", "IMDF": "category",
                "OSM indoor": "indoor"}[self.name]


def choose_reading(props_list: Sequence[Mapping]) -> Reading:
    """The reading the properties call for: ``role`` if any feature says it, else IMDF
    (``feature_type``), OSM indoor (``indoor``/``door``), WRLD (``type`` with WRLD values)."""
    if any("role" in p for p in props_list):
        return Reading("role")
    if any("feature_type" in p for p in props_list):
        return Reading("IMDF")
    if any("indoor" in p or "door" in p for p in props_list):
        areas = any(str(p.get("indoor", "")).lower() in OSM_AREAS for p in props_list)
        return Reading("OSM indoor", footprints=not areas)
    if any(str(p.get("type", "")).lower() in WRLD_TYPES for p in props_list):
        return Reading("WRLD")
    return Reading("role")


@dataclass
class Classified:
    """Polygons of a plan, each with its role, plus what the reading reported."""

    parts: list[tuple[str, BaseGeometry]]
    counts: Counter
    reading: str
    notes: list[str]
    #: Floor polygons whose outlines are walls (see :meth:`Reading.outlined`).
    outlined: list[BaseGeometry] = field(default_factory=list)


def classify(
    features: Sequence[tuple[str, Mapping, list[Polygon]]],
    rules: Sequence[RoleRule] = (),
    source: str | None = None,
    walls_elsewhere: bool = False,
) -> Classified:
    """Give every feature's polygons a role: user ``rules`` first, then the chosen reading.

    A rule that matches no feature, or (in the ``role`` convention) an unknown role value, raises
    :class:`FloorPlanError`; unrecognised values of other readings become floor and are listed
    in a note. ``walls_elsewhere``: the walls come from elsewhere (IMDF unit boundaries), so no
    note that walls may be missing.
    """
    reading = choose_reading([props for _, props, _ in features])
    used = [False] * len(rules)
    parts: list[tuple[str, BaseGeometry]] = []
    counts: Counter = Counter()
    unknown: Counter = Counter()
    outlined: list[BaseGeometry] = []
    for where, props, polys in features:
        role = None
        for k, rule in enumerate(rules):
            if rule.matches(props):
                role, used[k] = rule.role, True
                break
        if role is None:
            role = reading.role(props)
        if role is None:
            if reading.name == "role":
                raise FloorPlanError(f"{where}: unknown role {props.get('role')!r} (use one of "
                                     f"{', '.join(('free',) + ROLES)})", source)
            unknown[str(props.get(reading.key()))] += 1
            role = FLOOR
        counts[role] += 1
        parts.extend((role, p) for p in polys)
        if role == FLOOR and reading.outlined(props):
            outlined.extend(polys)
    for rule, hit in zip(rules, used, strict=True):
        if not hit:
            raise FloorPlanError(f"role rule {rule.key}={rule.value}:{rule.role} names no "
                                 "feature of the plan", source)
    notes = []
    label = reading.name + (" plus the given rules" if rules else "")
    if reading.name != "role" or rules:
        notes.append(f"feature roles read as {label}: " + _count_text(counts))
    if unknown:
        listed = ", ".join(f"{v!r} x{n}" for v, n in sorted(unknown.items()))
        notes.append(f"unrecognised {reading.key()} values taken as floor: {listed}")
    blocking = sum(counts[r] for r in SIGHT_BLOCKING | MOTION_ONLY)
    if len(features) >= 10 and blocking == 0 and not (walls_elsewhere or outlined):
        notes.append(f"{len(features)} features but no wall or obstacle among them: walls may "
                     "be missing (give roles with KEY=VALUE:ROLE rules)")
    return Classified(parts, counts, label, notes, outlined)


def _count_text(counts: Mapping[str, int]) -> str:
    return ", ".join(f"{counts[r]} {r}" for r in ROLES if counts.get(r))


@dataclass(frozen=True)
class Spaces:
    """The motion space, and the sight space when it differs (motion-only obstacles)."""

    motion: BaseGeometry
    sight: BaseGeometry | None


def assemble(parts: Iterable[tuple[str, BaseGeometry]], source: str | None = None) -> Spaces:
    """:func:`_assemble`, with GEOS's topology failures (degenerate input it cannot node)
    reported as a FloorPlanError naming the file."""
    try:
        return _assemble(parts, source)
    except shapely.errors.GEOSException as exc:
        raise FloorPlanError(f"the plan's polygons cannot be combined ({exc}); try `repair=True`",
                             source) from None


def _assemble(parts: Iterable[tuple[str, BaseGeometry]], source: str | None = None) -> Spaces:
    """Floor minus walls and barriers (motion); floor minus walls (sight); doors cut both, and
    a window or glass overlapping a wall (set in it) opens the wall to sight.

    Raises :class:`FloorPlanError` when there is no floor or nothing of it is left.
    """
    groups: dict[str, list[BaseGeometry]] = {"floor": [], "sight": [], "motion": [], "door": [],
                                             "glazing": []}
    for role, geom in parts:
        if role == FLOOR:
            groups["floor"].append(geom)
        elif role in SIGHT_BLOCKING:
            groups["sight"].append(geom)
        elif role in MOTION_ONLY:
            groups["motion"].append(geom)
            if role in GLAZING:
                groups["glazing"].append(geom)
        elif role in PASSABLE:
            groups["door"].append(geom)
    if not groups["floor"]:
        raise FloorPlanError("no free-space polygon (every feature is an obstacle)", source)
    floor = shapely.union_all(groups["floor"])
    doors = shapely.union_all(groups["door"]) if groups["door"] else None
    barriers = _minus(shapely.union_all(groups["motion"]), doors) if groups["motion"] else None
    walls = _minus(shapely.union_all(groups["sight"]), doors) if groups["sight"] else None
    if walls is not None and groups["glazing"]:  # a window set in a wall is glass there
        walls = shapely.difference(walls, shapely.union_all(groups["glazing"]))
    sight = floor if walls is None else shapely.difference(floor, walls)
    motion = sight if barriers is None else shapely.difference(sight, barriers)
    motion_poly = polygonal(motion)
    if motion_poly is None:
        raise FloorPlanError("the obstacles cover all the free space", source)
    sight_poly = None if barriers is None else polygonal(sight)
    if sight_poly is not None and shapely.equals(sight_poly, motion_poly):
        sight_poly = None
    return Spaces(motion_poly, sight_poly)


def unit_walls(units: Sequence[BaseGeometry], openings: Sequence[BaseGeometry], width: float,
               reach: float, floor: Sequence[BaseGeometry] | None = None,
               ) -> list[tuple[str, BaseGeometry]]:
    """Walls ``width`` thick along the outlines of ``units`` where they are not the outline of
    the ``floor`` (by default the units' union, whose outline is a wall already), and doors
    cutting them within ``reach`` of each opening line (as wide as the opening is long).

    Real archives do not tile exactly, and each flaw used to seal rooms that a door joins:
    neighbours a few micrometres apart leave a hairline crack, which a door cannot cross because
    doors add no floor, so gaps narrower than ``width`` are closed (they add floor, and the
    boundaries either side of them become walls like any other); a door drawn across a wider
    gap (hand-digitised plans leave centimetres between rooms) bridges it: within the door's
    cut, gaps narrower than ``2 * reach`` are floor; where units overlap (stairs drawn inside a
    room, two rooms overlapping by a few centimetres), the smaller unit takes the overlap, so
    only its boundary divides them and no sliver between two walls floats apart.
    """
    floor = units if floor is None else floor
    if not units or len(floor) < 2:
        return []
    union = shapely.union_all(floor)
    closed = _closed(union, width / 2)
    doors = shapely.union_all([shapely.buffer(line, reach, cap_style="flat")
                               for line in openings]) if openings else None
    if doors is not None:  # a door bridges the gap it is drawn across
        closed = shapely.union(closed, shapely.intersection(_closed(union, reach), doors))
    taken: BaseGeometry | None = None
    boundaries = []
    for unit in sorted(units, key=lambda u: u.area):  # the smaller unit takes an overlap
        own = unit if taken is None else shapely.difference(unit, taken)
        boundaries.append(shapely.boundary(polygonal(own) or unit))
        taken = unit if taken is None else shapely.union(taken, unit)
    lines = shapely.union_all(boundaries)
    inner = shapely.difference(lines, shapely.buffer(closed.boundary, width * 1e-3))
    if inner.is_empty:
        return []
    out: list[tuple[str, BaseGeometry]] = [
        ("floor", closed), ("wall", shapely.buffer(inner, width / 2, quad_segs=2))]
    if doors is not None:
        out.append(("door", doors))
    return out


def _closed(geom: BaseGeometry, radius: float) -> BaseGeometry:
    """Morphological closing: fills gaps and holes narrower than ``2 * radius``; mitred joins
    keep the corners of wider shapes where they are."""
    grown = shapely.buffer(geom, radius, join_style="mitre", mitre_limit=10.0)
    return shapely.union(shapely.buffer(grown, -radius, join_style="mitre", mitre_limit=10.0),
                         geom)


def enclosed_region(walls: Sequence[BaseGeometry], gap: float = 0.0
                    ) -> Polygon | MultiPolygon | None:
    """The footprint walls enclose (the walls with their holes, the rooms, filled), or None
    when they enclose no area: the floor of a drawing that marks no boundary. Gaps between
    walls narrower than ``gap`` are closed first (drawings whose lines meet only on screen)."""
    union = polygonal(shapely.union_all(list(walls))) if walls else None
    if union is None:
        return None
    if gap > 0:
        union = polygonal(_closed(union, gap / 2)) or union
    shells = [Polygon(p.exterior) for p in getattr(union, "geoms", [union])]
    filled = shapely.union_all(shells)
    if shapely.difference(filled, union).area <= 0:
        return None
    return polygonal(filled)


def _minus(geom: BaseGeometry, cut: BaseGeometry | None) -> BaseGeometry:
    return geom if cut is None else shapely.difference(geom, cut)


def polygonal(geom: BaseGeometry) -> Polygon | MultiPolygon | None:
    """The polygonal part of an overlay result (drops stray lines and points), or None."""
    if isinstance(geom, Polygon | MultiPolygon):
        return None if geom.is_empty else shapely.normalize(geom)
    polys = [g for g in getattr(geom, "geoms", []) if isinstance(g, Polygon | MultiPolygon)]
    if not polys:
        return None
    return shapely.normalize(shapely.union_all(polys))
