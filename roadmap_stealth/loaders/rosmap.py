"""ROS map_server occupancy maps (``map.yaml`` + a PGM/PNG image) -> FloorPlan in map-frame metres.

The reading follows map_server (ROS 1 ``image_loader.cpp``; ROS 2 ``nav2_map_server``): a pixel's
grey value v (the mean of its colour channels; alpha is not averaged) gives the occupancy
p = (255 - v) / 255, or v / 255 with ``negate``; p > ``occupied_thresh`` is occupied,
p < ``free_thresh`` is free, anything between is unknown. ``mode: scale`` reads the same three
classes (its in-between values are partial occupancies, unknown for a yes/no plan);
``mode: raw`` takes v itself as the occupancy in percent (0..100, after ``negate``), with the
same thresholds on v / 100, and values above 100 unknown. Unknown pixels block motion and sight
unless ``unknown="free"``: an unexplored area may hold a wall, and a plan that assumes floor
there lets the guard see, and the agent walk, through it.

Image row 0 is the top; pixel (i, j) covers [ox + j r, ox + (j+1) r] x [oy + (h-1-i) r,
oy + (h-i) r], rotated by ``yaw`` about (ox, oy), so a robot's map-frame coordinates are the
plan's coordinates.
"""

from __future__ import annotations

import io
import math
import os
import re
import warnings
from pathlib import Path

import numpy as np
import yaml

from ..errors import FloorPlanError
from ..floorplan import FREE_CELL, OCCUPIED_CELL, UNKNOWN_CELL, FloorPlan, RasterMap
from .grid_text import plan_from_array
from .reading import read_input

#: Largest image accepted (width x height); 16 M pixels is a 200 m x 200 m map at 5 cm, and
#: loading one takes a few hundred MB of working memory.
MAX_RASTER_PIXELS = 16_000_000

MODES = ("trinary", "scale", "raw")
UNKNOWN_POLICIES = ("blocked", "free")

#: Thresholds map_saver writes, used (with a note) when the YAML does not give them.
DEFAULT_THRESHOLDS = {"occupied_thresh": 0.65, "free_thresh": 0.196}


def _as_float(value) -> float | None:
    """A finite number, also from text such as ``1e-3`` (a number to map_server's YAML parser,
    a string to YAML 1.1's), else None."""
    if isinstance(value, bool):
        return None
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            return None
    if not isinstance(value, int | float) or not math.isfinite(value):
        return None
    return float(value)


def _number(doc: dict, key: str, source: str) -> float:
    value = _as_float(doc[key])
    if value is None:
        raise FloorPlanError(f"'{key}' must be a finite number, got {doc[key]!r}", source)
    return value


def read_map_yaml(text: str, source: str) -> dict:
    """The validated settings of a map_server YAML: image, resolution, origin (x, y, yaw),
    negate, occupied_thresh, free_thresh, mode, plus ``notes`` about defaults used."""
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "malformed"
        raise FloorPlanError(f"not valid YAML{where}: {problem}", source) from None
    if not isinstance(doc, dict) or "image" not in doc:
        raise FloorPlanError("not a map_server map: no 'image:' key", source)
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise FloorPlanError(f"'image' must name an image file, got {image!r}", source)
    notes: list[str] = []
    for key in ("resolution", "origin"):
        if key not in doc:
            raise FloorPlanError(f"the map has no '{key}'", source)
    resolution = _number(doc, "resolution", source)
    if resolution <= 0:
        raise FloorPlanError(f"'resolution' must be positive, got {resolution:g}", source)
    origin = doc["origin"]
    if isinstance(origin, list) and len(origin) == 3:
        origin = [_as_float(v) for v in origin]
    if not isinstance(origin, list) or len(origin) != 3 or None in origin:
        raise FloorPlanError(f"'origin' must be [x, y, yaw] (three finite numbers), got "
                             f"{doc['origin']!r}", source)
    thresholds = {}
    for key, default in DEFAULT_THRESHOLDS.items():
        if key in doc:
            thresholds[key] = _number(doc, key, source)
            if not 0.0 <= thresholds[key] <= 1.0:
                raise FloorPlanError(f"'{key}' must lie in [0, 1], got {thresholds[key]:g}",
                                     source)
        else:
            thresholds[key] = default
            notes.append(f"no '{key}' in the YAML: map_saver's {default} used")
    if thresholds["free_thresh"] > thresholds["occupied_thresh"]:
        raise FloorPlanError(
            f"'free_thresh' {thresholds['free_thresh']:g} exceeds 'occupied_thresh' "
            f"{thresholds['occupied_thresh']:g}", source)
    negate = doc.get("negate", 0)
    if negate not in (0, 1) or (not isinstance(negate, bool | int)):
        raise FloorPlanError(f"'negate' must be 0 or 1, got {negate!r}", source)
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise FloorPlanError(f"'mode' must be one of {', '.join(MODES)}, got {mode!r}", source)
    return {"image": image, "resolution": resolution, "origin": tuple(float(v) for v in origin),
            "negate": bool(negate), "mode": mode, **thresholds, "notes": notes}


def _check_netpbm_size(data: bytes, source: str) -> None:
    """Refuse a PGM whose header lies about its size (Pillow silently ignores extra pixels)."""
    if data[:2] not in (b"P2", b"P5"):
        return
    tokens = re.finditer(rb"#[^\n]*|(\S+)", data)
    header = []
    end = 0
    for match in tokens:
        if match.group(1) is None:
            continue
        header.append(match.group(1))
        end = match.end()
        if len(header) == 4:
            break
    if len(header) < 4:
        raise FloorPlanError("PGM header is incomplete (magic, width, height, maxval)", source)
    try:
        width, height, maxval = (int(v) for v in header[1:])
    except ValueError:
        raise FloorPlanError("PGM header has a non-numeric width, height or maxval",
                             source) from None
    if width < 1 or height < 1 or not 1 <= maxval <= 65535:
        raise FloorPlanError(f"PGM header says {width} x {height} pixels, maxval {maxval}",
                             source)
    if maxval > 255:
        raise FloorPlanError(f"16-bit PGM (maxval {maxval}); map_server maps are 8-bit",
                             source)
    if data[:2] == b"P5":
        pixels = len(data) - (end + 1)
        extra = data[end + 1 + width * height:]
        if pixels < width * height or extra.strip():
            raise FloorPlanError(
                f"PGM header says {width} x {height} = {width * height} pixels but the file "
                f"holds {max(pixels, 0)} bytes of pixel data", source)
    else:
        count = len(re.sub(rb"#[^\n]*", b"", data[end:]).split())
        if count != width * height:
            raise FloorPlanError(f"PGM header says {width} x {height} = {width * height} "
                                 f"pixels but the file holds {count} values", source)


def read_grey_image(data: bytes, source: str) -> tuple[np.ndarray, list[str]]:
    """The grey value (float64, row 0 = top) of each pixel of an 8-bit image, and notes."""
    from PIL import Image, UnidentifiedImageError

    _check_netpbm_size(data, source)
    notes: list[str] = []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            image = Image.open(io.BytesIO(data))
            width, height = image.size
            if width * height > MAX_RASTER_PIXELS:
                raise FloorPlanError(f"image of {width} x {height} pixels exceeds the limit of "
                                     f"{MAX_RASTER_PIXELS:,} pixels", source)
            image.load()
    except FloorPlanError:
        raise
    except UnidentifiedImageError:
        raise FloorPlanError("cannot read the image: not an image format Pillow knows (PGM, PNG, "
                             "...)", source) from None
    except (OSError, ValueError, SyntaxError, EOFError, Image.DecompressionBombError,
            Image.DecompressionBombWarning) as exc:
        raise FloorPlanError(f"cannot read the image: {exc}", source) from None
    mode = image.mode
    if mode.startswith(("I", "F")):
        raise FloorPlanError(f"{'16' if ';16' in mode or mode == 'I' else '32'}-bit image "
                             f"(Pillow mode {mode}); map_server maps are 8-bit grey or colour",
                             source)
    if mode in ("1", "P", "PA"):
        image = image.convert("RGBA" if "transparency" in image.info or mode == "PA" else "L")
        mode = image.mode
    if mode not in ("L", "LA", "RGB", "RGBA"):
        raise FloorPlanError(f"unsupported image mode {mode}; use an 8-bit grey or RGB image",
                             source)
    pixels = np.asarray(image, dtype=np.float64)
    if pixels.ndim == 2:
        return pixels, notes
    colour = pixels[..., :3] if mode.startswith("RGB") else pixels[..., :1]
    if mode.startswith("RGB"):
        notes.append("colour image: a pixel's grey value is the mean of its R, G, B channels")
    return colour.mean(axis=2), notes


def classify_pixels(grey: np.ndarray, settings: dict) -> np.ndarray:
    """map_server's three-way reading of grey values: FREE_CELL, OCCUPIED_CELL, UNKNOWN_CELL."""
    value = 255.0 - grey if settings["negate"] else grey
    if settings["mode"] == "raw":
        occupancy = value / 100.0
        known = value <= 100.0
    else:
        occupancy = (255.0 - value) / 255.0
        known = np.ones(value.shape, dtype=bool)
    cells = np.full(grey.shape, UNKNOWN_CELL, dtype=np.uint8)
    cells[known & (occupancy > settings["occupied_thresh"])] = OCCUPIED_CELL
    cells[known & (occupancy < settings["free_thresh"])] = FREE_CELL
    return cells


def plan_from_ros_map(
    yaml_text: str, source: str, *, unknown: str = "blocked", name: str = "",
    read_image=None,
) -> FloorPlan:
    """A plan in map-frame metres from a map_server YAML (its image found relative to it).

    ``unknown`` says how unknown pixels are read: "blocked" (default, the safe reading) or
    "free". ``read_image(path) -> bytes`` reads the image (default: the loaders' file reader).
    """
    if unknown not in UNKNOWN_POLICIES:
        raise FloorPlanError(f"unknown cells must be read as one of {UNKNOWN_POLICIES}, got "
                             f"{unknown!r}", source)
    settings = read_map_yaml(yaml_text, source)
    image_path = os.path.join(os.path.dirname(source) or ".", settings["image"])
    if read_image is None:
        def read_image(path: str) -> bytes:
            return read_input(path, FloorPlanError, "image file")
    try:
        data = read_image(image_path)
    except FloorPlanError as exc:
        raise FloorPlanError(f"image {settings['image']!r}: {exc.message} ({image_path})",
                             source) from None
    try:
        grey, notes = read_grey_image(data, image_path)
    except FloorPlanError as exc:
        raise FloorPlanError(f"image {settings['image']!r}: {exc.message}", source) from None
    cells = classify_pixels(grey, settings)
    cells.flags.writeable = False
    counts = {k: int(np.count_nonzero(cells == k)) for k in (FREE_CELL, UNKNOWN_CELL)}
    r = settings["resolution"]
    notes = settings["notes"] + notes
    if counts[UNKNOWN_CELL]:
        notes.append(f"{counts[UNKNOWN_CELL]} unknown pixels "
                     f"({counts[UNKNOWN_CELL] * r * r:.6g} m^2) read as {unknown}")
    free = cells == FREE_CELL
    if unknown == "free":
        free |= cells == UNKNOWN_CELL
    if not free.any():
        raise FloorPlanError(f"the map has no free pixel (thresholds: free below "
                             f"{settings['free_thresh']:g}, occupied above "
                             f"{settings['occupied_thresh']:g})", source)
    ox, oy, yaw = settings["origin"]
    raster = RasterMap(
        cells=cells, resolution=r, origin=(ox, oy), yaw=yaw, unknown=unknown,
        settings={k: settings[k] for k in ("mode", "negate", "occupied_thresh", "free_thresh",
                                           "image")})
    return plan_from_array(
        free, r, (ox, oy), name=name or Path(source).stem, source=source, units="m",
        format="rosmap", max_cells=MAX_RASTER_PIXELS, notes=tuple(notes), raster=raster)
