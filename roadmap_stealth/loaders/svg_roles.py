"""What the shapes of an SVG floor plan mean: markings matched as whole tokens, and readings
of drawings made by real tools (CubiCasa5k annotations, Inkscape line drawings).

Every element's marking is written as an attribute (``data-rs-role``) on the vetted tree before
svgelements sees it, which carries it down to the shapes a group or ``<use>`` draws, so the
nearest marking wins. Markings:

* ``data-role`` (any role of :data:`~roadmap_stealth.loaders.roles.ROLES`, plus
  ``boundary``/``outline``/``free`` for floor and ``obstacle``/``wall``);
* otherwise the **whole tokens** of ``id`` and ``class`` (split at spaces, ``-`` and ``_``,
  case ignored): ``boundary``/``outline`` are floor, ``wall(s)``/``obstacle(s)`` block,
  ``window(s)``, ``glass``, ``railing(s)`` block motion only, ``door(s)`` open walls. A class
  ``BoundaryPolygon`` is one token and marks nothing.

A **CubiCasa5k** drawing (a group of class ``Floorplan``) is read by its own classes: ``Space``
polygons are floor, ``Wall``, ``Column`` block, ``Window``, ``Railing``, ``Stairs`` block motion
only, ``Door`` opens the wall it sits in, ``FixedFurniture`` blocks motion (and sight when tall:
closets, housings); only the polygon that draws each such element counts (its own child, or
the child of its ``BoundaryPolygon`` group), never labels, dimension marks or door swings.
One ``Floor-N`` group is one storey: ``level`` picks it (default the first, with a note).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from ..errors import FloorPlanError

ROLE_ATTR = "data-rs-role"
SVG_NS = "{http://www.w3.org/2000/svg}"
SHAPES = frozenset({"path", "rect", "circle", "ellipse", "line", "polyline", "polygon"})

#: data-role values and their roles ("boundary" = floor, "obstacle" = blocks both).
DATA_ROLES = {"boundary": "boundary", "outline": "boundary", "free": "boundary",
              "floor": "boundary", "obstacle": "obstacle", "wall": "obstacle",
              "window": "window", "glass": "glass", "railing": "railing", "barrier": "barrier",
              "door": "door", "ignore": "ignore"}

#: id/class tokens and their roles.
TOKEN_ROLES = {"boundary": "boundary", "outline": "boundary", "wall": "obstacle",
               "walls": "obstacle", "obstacle": "obstacle", "obstacles": "obstacle",
               "window": "window", "windows": "window", "glass": "glass", "railing": "railing",
               "railings": "railing", "door": "door", "doors": "door"}

#: CubiCasa5k first class tokens and their roles.
CUBICASA_ROLES = {"Space": "boundary", "Wall": "obstacle", "Column": "obstacle",
                  "Window": "window", "Railing": "railing", "Stairs": "railing",
                  "Door": "door", "FixedFurniture": "barrier"}
#: CubiCasa5k furniture tall enough to block sight.
CUBICASA_TALL = frozenset({"Closet", "CoatCloset", "Housing", "Fireplace", "Chimney",
                           "WallCabinet", "Wardrobe"})

_SPLIT = re.compile(r"[\s_\-]+")


def tag(elem: ET.Element) -> str:
    return elem.tag.rpartition("}")[2]


def own_role(elem: ET.Element) -> str | None:
    """The role an element's own marking gives (``data-role`` first, then id/class tokens)."""
    data = (elem.get("data-role") or "").strip().lower()
    if data in DATA_ROLES:
        return DATA_ROLES[data]
    tokens = _SPLIT.split(f"{elem.get('id') or ''} {elem.get('class') or ''}".lower())
    for token in tokens:
        if token in TOKEN_ROLES:
            return TOKEN_ROLES[token]
    return None


def is_cubicasa(root: ET.Element) -> bool:
    return any("Floorplan" in (e.get("class") or "").split() for e in root.iter())


def stamp_roles(root: ET.Element, level: str | None = None,
                source: str | None = None) -> tuple[str, list[str]]:
    """Stamp every element's role on the tree; returns (the reading used, notes)."""
    if is_cubicasa(root):
        return "CubiCasa5k", _stamp_cubicasa(root, level, source)
    if level is not None:
        raise FloorPlanError("level applies to SVG drawings with Floor-N groups (CubiCasa5k) "
                             "only; this drawing has none", source)
    for elem in root.iter():
        role = own_role(elem)
        if role:
            elem.set(ROLE_ATTR, role)
        elif ROLE_ATTR in elem.attrib:
            del elem.attrib[ROLE_ATTR]
    return "markings", []


def _stamp_cubicasa(root: ET.Element, level: str | None, source: str | None) -> list[str]:
    floors = [e for e in root.iter() if "Floorplan" in (e.get("class") or "").split()]
    names = [_floor_name(e, k) for k, e in enumerate(floors, start=1)]
    if level is None:
        chosen = 0
    else:
        wanted = level.strip().lower().removeprefix("floor-")
        matches = [k for k, n in enumerate(names) if n.lower().removeprefix("floor-") == wanted]
        if not matches:
            raise FloorPlanError(f"no level {level!r}; the drawing's floors are "
                                 f"{', '.join(names)}", source)
        chosen = matches[0]
    notes = ["read as a CubiCasa5k drawing: Space polygons are floor; Wall, Window, Door, "
             "Railing, Stairs, Column and FixedFurniture by class"]
    if len(floors) > 1:
        notes.append(f"{len(floors)} floors ({', '.join(names)}); loaded {names[chosen]} "
                     "(choose another with level=)")
    parents = {child: parent for parent in root.iter() for child in parent}
    shown = floors[chosen]
    while shown is not None:  # the viewer hides the other storeys; show the chosen one
        shown.attrib.pop("display", None)
        style = re.sub(r"display\s*:\s*none\s*;?", "", shown.get("style") or "")
        if style.strip():
            shown.set("style", style)
        else:
            shown.attrib.pop("style", None)
        shown = parents.get(shown)
    for elem in root.iter():
        elem.set(ROLE_ATTR, "ignore")  # labels, dimension marks, other floors: nothing
    for elem in floors[chosen].iter():
        classes = (elem.get("class") or "").split()
        role = CUBICASA_ROLES.get(classes[0]) if classes else None
        if role is None:
            continue
        if role == "barrier" and CUBICASA_TALL & set(classes):
            role = "obstacle"
        for shape in _drawing_shapes(elem):
            shape.set(ROLE_ATTR, role)
    return notes


def _drawing_shapes(elem: ET.Element) -> list[ET.Element]:
    """The shapes that draw a CubiCasa element: its own shape children, or those of its
    ``BoundaryPolygon`` child group."""
    own = [c for c in elem if tag(c) in SHAPES]
    if own:
        return own
    for child in elem:
        if "BoundaryPolygon" in (child.get("class") or "").split():
            return [c for c in child if tag(c) in SHAPES]
    return []


def _floor_name(elem: ET.Element, k: int) -> str:
    for token in (elem.get("class") or "").split() + [elem.get("id") or ""]:
        if token.lower().startswith("floor-"):
            return token
    return f"Floor-{k}"


_METRES = re.compile(r"(\d+(?:[.,]\d+)?)\s*m\s*[x\u00d7]\s*(\d+(?:[.,]\d+)?)\s*m\b")


def cubicasa_scale(root: ET.Element) -> tuple[float, str] | None:
    """Metres per drawing unit read from a CubiCasa drawing's own room labels ("3.22 m x
    3.35 m" beside each Space): the median ratio of labelled size to the size of the room's
    polygon, or None when no room is labelled. CubiCasa drawings carry no scale otherwise."""
    if not is_cubicasa(root):
        return None
    ratios = []
    for space in root.iter():
        classes = (space.get("class") or "").split()
        if not classes or classes[0] != "Space":
            continue
        shapes = [c for c in space if tag(c) == "polygon"]
        text = " ".join(t.text or "" for t in space.iter() if tag(t) == "text")
        found = _METRES.search(text)
        if not shapes or found is None:
            continue
        try:
            nums = [float(v) for v in re.split(r"[\s,]+", shapes[0].get("points", "").strip())]
        except ValueError:
            continue
        xs, ys = nums[0::2], nums[1::2]
        if len(xs) < 3 or len(xs) != len(ys):
            continue
        width, height = max(xs) - min(xs), max(ys) - min(ys)
        w_m, h_m = (float(v.replace(",", ".")) for v in found.groups())
        ratios += [m / u for m, u in ((w_m, width), (h_m, height)) if u > 0 and m > 0]
    if not ratios:
        return None
    ratios.sort()
    scale = ratios[len(ratios) // 2]
    return scale, (f"scale read from {len(ratios) // 2} room dimension label(s): 1 drawing unit "
                   f"= {scale:.4g} m (give scale= to override)")
