"""Levels of a multi-storey GeoJSON plan: which features lie on which storey, and the choice.

An OSM indoor export, or a GeoJSON that holds several floors of a building, tags each feature
with its storey: OSM's ``level=*`` (``0``, ``-1``, ``1;2`` for a feature on two levels, ``0-3``
for a stairwell spanning four), or a ``z_order``/``ordinal``/``level_id``/``floor`` property.
One storey is a plan; merging storeys would put the rooms of one floor over the corridors of
another. The choice follows IMDF's (``imdf.select_levels``): the level asked for, else level
0, else the lowest; several levels without a choice is a note listing them, an unknown level an
error listing them.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from ..errors import FloorPlanError

#: Property keys that name a feature's storey, in the order they are looked for.
LEVEL_KEYS = ("level", "z_order", "ordinal", "level_id", "floor")

#: Most levels one range (``-5-200``) may expand to: a storey count no building reaches.
MAX_RANGE_LEVELS = 200

_NUMBER = r"-?\d+(?:\.\d+)?"
_RANGE = re.compile(rf"^\s*({_NUMBER})\s*-\s*({_NUMBER})\s*$")


def level_key(props_list: Sequence[Mapping]) -> str | None:
    """The first of :data:`LEVEL_KEYS` that some feature has, or None."""
    for key in LEVEL_KEYS:
        if any(p.get(key) not in (None, "") for p in props_list):
            return key
    return None


def level_labels(value: Any) -> list[str]:
    """The levels a property value names, as labels: ``"1;2"`` -> ``["1", "2"]``, ``"0-3"`` ->
    ``["0", "1", "2", "3"]``, ``-1`` -> ``["-1"]``, ``"L2"`` -> ``["L2"]``; numbers are written
    without a trailing ``.0`` so ``1`` and ``"1.0"`` are one level."""
    if value is None or isinstance(value, bool):
        return []
    if isinstance(value, int | float):
        return [_number_label(float(value))] if math.isfinite(value) else []
    out: list[str] = []
    for item in str(value).split(";"):
        item = item.strip()
        if not item:
            continue
        number = _as_number(item)
        span = _RANGE.match(item) if number is None else None
        if number is not None:
            out.append(_number_label(number))
        elif span and float(span.group(1)) <= float(span.group(2)):
            low, high = float(span.group(1)), float(span.group(2))
            steps = int(math.floor(high - low + 1e-9))
            if steps >= MAX_RANGE_LEVELS:
                out.extend((_number_label(low), _number_label(high)))
                continue
            out.extend(_number_label(low + k) for k in range(steps + 1))
            if not math.isclose(low + steps, high):
                out.append(_number_label(high))
        else:
            out.append(item)
    return list(dict.fromkeys(out))


def _as_number(text: str) -> float | None:
    if not re.fullmatch(_NUMBER, text):
        return None
    return float(text)


def _number_label(value: float) -> str:
    return f"{value:g}" if value != int(value) else str(int(value))


def _sort_key(label: str) -> tuple[int, float, str]:
    number = _as_number(label)
    return (0, number, "") if number is not None else (1, 0.0, label)


def select_level(
    features: Sequence[tuple[str, dict, list]], wanted: str | None, source: str | None,
) -> tuple[list[tuple[str, dict, list]], list[str], str | None]:
    """The features on one level, notes, and the level loaded (None: the file has no levels).

    ``wanted`` is a level label (``"2"``, ``"-1"``, ``"1.0"``); by default level 0, else the
    lowest. Features without a level property lie on every level (building outlines, doors
    drawn once), said in a note when the file has several levels.
    """
    key = level_key([props for _, props, _ in features])
    if key is None:
        if wanted is not None:
            raise FloorPlanError(f"no level {wanted!r}: no feature has a level property "
                                 f"({', '.join(LEVEL_KEYS)})", source)
        return list(features), [], None
    on = [level_labels(props.get(key)) for _, props, _ in features]
    levels = sorted({label for labels in on for label in labels}, key=_sort_key)
    if not levels:  # values such as "" or true name no level
        return list(features), [f"no {key} value names a level: every feature is loaded"], None
    if wanted is None:
        chosen = "0" if "0" in levels else levels[0]
    else:
        text = str(wanted).strip()
        number = _as_number(text)
        chosen = _number_label(number) if number is not None else text
        if chosen not in levels:
            raise FloorPlanError(f"no level {wanted!r}; the levels ({key}) are "
                                 f"{', '.join(levels)}", source)
    kept = [f for f, labels in zip(features, on, strict=True) if not labels or chosen in labels]
    notes = []
    if len(levels) > 1:
        notes.append(f"{len(levels)} levels ({key}): {', '.join(levels)}; loaded level "
                     f"{chosen} (choose another with level=)")
        unlevelled = sum(1 for labels in on if not labels)
        if unlevelled:
            notes.append(f"{unlevelled} feature(s) without a {key} property are loaded on "
                         "every level")
    return kept, notes, chosen
