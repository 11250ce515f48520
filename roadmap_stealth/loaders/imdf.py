"""IMDF (Apple's Indoor Mapping Data Format) archives -> :class:`FloorPlan` of one level.

An IMDF archive is a folder holding ``manifest.json``, or a ``.zip`` of one, with one GeoJSON
file per feature type (``level.geojson``, ``unit.geojson``, ``opening.geojson``,
``fixture.geojson``, ...), always in longitude/latitude (RFC 7946). The floor of a level is the
union of its units; IMDF draws the boundaries between units without thickness, so they become
walls :data:`UNIT_WALL_WIDTH` thick, except where an opening (a door, a LineString on the
boundary) crosses them; fixtures are obstacles. Units of other levels are never merged in.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from shapely.geometry import LineString

from ..errors import FloorPlanError
from ..floorplan import FloorPlan
from .archive import MemberReader
from .geojson import (
    _features,
    _ring_positions,
    geojson_features,
    parse_geojson_text,
    plan_from_features,
)

#: Thickness given to the boundaries between units (metres). IMDF units tile a level with
#: shared edges; a thin wall keeps the plan's area that of the units to within a fraction of a
#: percent while sight and motion still stop there.
UNIT_WALL_WIDTH = 0.01

#: How far from an opening's line a unit wall is cut away (metres, each side), so a door drawn
#: a little off the boundary still opens it; the cut is as wide as the opening is long.
OPENING_REACH = 0.25


@dataclass(frozen=True)
class Level:
    id: str
    ordinal: float | None
    names: tuple[str, ...]
    building: str

    def label(self) -> str:
        short = self.names[0] if self.names else self.id
        return f"{short} (ordinal {self.ordinal:g}, id {self.id})" if self.ordinal is not None \
            else f"{short} (id {self.id})"


def is_imdf(reader: MemberReader) -> bool:
    return "manifest.json" in reader.names()


def plan_from_imdf(
    path: str, *, repair: bool = False, level: str | None = None, roles: str | None = None,
    name: str = "",
) -> FloorPlan:
    """Load one level of the IMDF archive (folder or zip) at ``path``.

    ``level`` selects by id, short name/name (any language) or ordinal; by default the ordinal-0
    level(s), else the lowest. Several levels matching (the same storey of several buildings)
    are combined; several levels in the archive are named in a note.
    """
    reader = MemberReader(path)
    try:
        if not is_imdf(reader):
            raise FloorPlanError("not an IMDF archive: no manifest.json", path)
        docs = {kind: _member(reader, kind, path)
                for kind in ("level", "unit", "opening", "fixture")}
    finally:
        reader.close()
    if docs["unit"] is None:
        raise FloorPlanError("the IMDF archive has no unit.geojson: no floor to load", path)
    levels = _levels(docs["level"], path)
    chosen, notes = select_levels(levels, level, path)
    ids = {lv.id for lv in chosen}
    features = []
    for kind in ("unit", "fixture"):
        if docs[kind] is None:
            continue
        for where, props, polys in geojson_features(docs[kind], path):
            if polys and (not ids or props.get("level_id") in ids):
                features.append((f"{kind}.geojson {where}", {**props, "feature_type": kind},
                                 polys))
    if not any(p["feature_type"] == "unit" for _, p, _ in features):
        which = ", ".join(lv.label() for lv in chosen) or "the archive"
        raise FloorPlanError(f"no units on level {which}", path)
    openings = _openings(docs["opening"], ids, path)
    return plan_from_features(
        features, path, repair=repair, name=name or (chosen[0].names[0] if chosen and
                                                      chosen[0].names else ""),
        named_crs="OGC:CRS84", roles=roles, notes=notes, fmt="imdf", openings=openings,
        wall_width=UNIT_WALL_WIDTH, opening_reach=OPENING_REACH,
    )


def _member(reader: MemberReader, kind: str, source: str) -> Any:
    data = reader.read(f"{kind}.geojson")
    if data is None:
        return None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FloorPlanError(f"{kind}.geojson is not UTF-8 text (bad byte at offset "
                             f"{exc.start})", source) from None
    try:
        return parse_geojson_text(text, source)
    except FloorPlanError as exc:  # name the member inside the archive
        raise FloorPlanError(f"{kind}.geojson: {exc.message}", source) from None


def _levels(doc: Any, source: str) -> list[Level]:
    if doc is None:
        return []
    out = []
    _features(doc, source)  # validates the document's structure
    for k, feat in enumerate(doc.get("features", [])):
        props = feat.get("properties") or {}
        ident = feat.get("id", f"features[{k}]")
        ordinal = props.get("ordinal")
        names: list[str] = []
        for key in ("short_name", "name"):
            value = props.get(key)
            if isinstance(value, dict):
                names.extend(str(v) for v in value.values() if v is not None)
            elif isinstance(value, str):
                names.append(value)
        out.append(Level(str(ident), float(ordinal) if isinstance(ordinal, int | float)
                         and not isinstance(ordinal, bool) else None,
                         tuple(dict.fromkeys(names)), str(props.get("building_ids", ""))))
    return out


def select_levels(levels: list[Level], wanted: str | None,
                  source: str) -> tuple[list[Level], list[str]]:
    """The levels ``wanted`` names (id, then name, then ordinal), or the default ones; notes."""
    notes = []
    if not levels:
        if wanted is not None:
            raise FloorPlanError(f"no level {wanted!r}: the archive has no level.geojson", source)
        return [], ["the IMDF archive has no level.geojson: every unit is loaded"]
    if wanted is None:
        ordinals = [lv.ordinal for lv in levels if lv.ordinal is not None]
        target = 0.0 if 0.0 in ordinals else (min(ordinals) if ordinals else None)
        chosen = [lv for lv in levels if lv.ordinal == target] or levels[:1]
    else:
        key = wanted.strip()
        chosen = [lv for lv in levels if lv.id == key]
        chosen = chosen or [lv for lv in levels if key.lower() in (n.lower() for n in lv.names)]
        if not chosen:
            try:
                number = float(key)
            except ValueError:
                number = None
            chosen = [lv for lv in levels if number is not None and lv.ordinal == number]
        if not chosen:
            raise FloorPlanError(f"no level {wanted!r}; the levels are "
                                 f"{'; '.join(lv.label() for lv in levels)}", source)
    if len(levels) > 1:
        notes.append(f"{len(levels)} levels: {'; '.join(lv.label() for lv in levels)}; loaded "
                     f"{' + '.join(lv.label() for lv in chosen)} (choose another with level=)")
    if len(chosen) > 1:
        notes.append(f"{len(chosen)} levels share that name or ordinal (one storey of several "
                     "buildings): their units are combined")
    return chosen, notes


def _openings(doc: Any, ids: set[str], source: str) -> list[LineString]:
    """The LineStrings of the openings on the chosen levels (other geometries are skipped)."""
    if doc is None:
        return []
    lines = []
    for where, props, geometry in _features(doc, source):
        if ids and props.get("level_id") not in ids:
            continue
        if isinstance(geometry, dict) and geometry.get("type") == "LineString":
            points = _ring_positions(geometry.get("coordinates"), f"opening.geojson {where}",
                                     source)
            if len(points) >= 2:
                lines.append(LineString(points))
    return lines
