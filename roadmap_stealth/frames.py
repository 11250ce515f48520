"""Coordinate frames: the file's own coordinates <-> the local metric frame geometry lives in.

A floor plan drawn in longitude/latitude (geographic GeoJSON, IMDF) cannot be measured or
searched in degrees: a degree of longitude is shorter than a degree of latitude away from the
equator, so areas would be in square degrees and pictures stretched. Such a plan is projected
once, when it is loaded, to a **transverse Mercator** projection centred on the plan (pyproj,
WGS84 ellipsoid, scale 1 on the central meridian): it is conformal (no stretched pictures, angles
kept), its scale error grows as (d / 6371 km)^2 / 2 at a distance d from the centre (1e-8 at
1 km, so areas agree with geodesic ones far inside 0.1%), and it converts back to
longitude/latitude to within nanometres. Everything the user types and reads stays in the file's
own coordinates; :class:`PlanFrame` converts in both directions.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import shapely
from shapely.geometry.base import BaseGeometry

from .errors import FloorPlanError

#: Names (upper-cased) of longitude/latitude CRSs as GeoJSON files spell them.
GEOGRAPHIC_NAMES = frozenset({
    "OGC:CRS84", "CRS84", "URN:OGC:DEF:CRS:OGC:1.3:CRS84", "URN:OGC:DEF:CRS:OGC::CRS84",
    "EPSG:4326", "URN:OGC:DEF:CRS:EPSG::4326", "WGS84", "WGS 84",
})

#: Values of a ``crs`` override that mean "the coordinates are local; do not project".
LOCAL_NAMES = frozenset({"local", "none", "metric", ""})

#: An unannotated file whose coordinates all lie within lon/lat bounds and span less than this
#: many degrees (about 5 km) is taken to be RFC 7946 longitude/latitude.
GEOGRAPHIC_GUESS_SPAN = 0.05


@dataclass(frozen=True, eq=False)
class PlanFrame:
    """Maps the file's coordinates (``crs``) to a local metric frame and back.

    ``centre`` is the (lon, lat) the local frame is centred on; ``proj`` is the PROJ definition
    of the local frame.
    """

    crs: str
    centre: tuple[float, float]
    proj: str
    _forward: Any = field(repr=False)
    _inverse: Any = field(repr=False)

    def to_local(self, xy: Iterable) -> np.ndarray:
        """File coordinates (n, 2) -> local metres (n, 2)."""
        arr = np.asarray(xy, dtype=float).reshape(-1, 2)
        x, y = self._forward.transform(arr[:, 0], arr[:, 1])
        return np.column_stack([x, y])

    def to_file(self, xy: Iterable) -> np.ndarray:
        """Local metres (n, 2) -> file coordinates (n, 2)."""
        arr = np.asarray(xy, dtype=float).reshape(-1, 2)
        x, y = self._inverse.transform(arr[:, 0], arr[:, 1])
        return np.column_stack([x, y])

    def geometry_to_local(self, geom: BaseGeometry) -> BaseGeometry:
        return shapely.transform(geom, self.to_local)

    def geometry_to_file(self, geom: BaseGeometry) -> BaseGeometry:
        return shapely.transform(geom, self.to_file)

    def describe(self) -> str:
        """One line for notes and ``info``: which frame geometry is computed in."""
        lon, lat = self.centre
        return (f"{self.crs} projected to a local transverse Mercator frame in metres "
                f"centred on ({lon:.7f}, {lat:.7f})")

    def to_json(self) -> dict:
        return {"crs": self.crs, "local": "tmerc", "centre": list(self.centre), "proj": self.proj}


def make_frame(crs: str, coords: np.ndarray, source: str | None = None) -> PlanFrame:
    """The local frame for a plan whose file coordinates ``coords`` (n, 2) are in ``crs``."""
    from pyproj import CRS, Transformer
    from pyproj.exceptions import CRSError

    try:
        file_crs = CRS.from_user_input(_pyproj_name(crs))
    except CRSError:
        raise FloorPlanError(f"unknown coordinate reference system {crs!r}", source) from None
    to_geo = Transformer.from_crs(file_crs, "OGC:CRS84", always_xy=True)
    lon, lat = to_geo.transform(coords[:, 0], coords[:, 1])
    lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
    if not (np.isfinite(lon).all() and np.isfinite(lat).all()):
        raise FloorPlanError(f"coordinates cannot be converted from {crs}", source)
    lat_max, lon_max = float(np.abs(lat).max()), float(np.abs(lon).max())
    if lat_max > 90 or lon_max > 360:
        reach = f"latitude {lat_max:g}" if lat_max > 90 else f"longitude {lon_max:g}"
        raise FloorPlanError(f"the coordinates are not positions on the Earth in {crs} (they "
                             f"reach {reach} degrees); if they are plan units, read them as they "
                             "are (crs 'local')", source)
    centre = (float((lon.min() + lon.max()) / 2), float((lat.min() + lat.max()) / 2))
    proj = (f"+proj=tmerc +lat_0={centre[1]!r} +lon_0={centre[0]!r} +k=1 +x_0=0 +y_0=0 "
            "+datum=WGS84 +units=m +no_defs")
    try:
        local = CRS.from_proj4(proj)
    except CRSError:
        raise FloorPlanError(f"no local metric frame around {centre} in {crs}", source) from None
    return PlanFrame(
        crs=crs, centre=centre, proj=proj,
        _forward=Transformer.from_crs(file_crs, local, always_xy=True),
        _inverse=Transformer.from_crs(local, file_crs, always_xy=True),
    )


def _pyproj_name(crs: str) -> str:
    return "OGC:CRS84" if crs.upper() in GEOGRAPHIC_NAMES else crs


def geojson_crs_name(doc: Any) -> str | None:
    """The CRS a GeoJSON document names in its (pre-RFC 7946) ``crs`` member, if any."""
    if not isinstance(doc, dict):
        return None
    member = doc.get("crs")
    if not isinstance(member, dict):
        return None
    props = member.get("properties")
    name = props.get("name") if isinstance(props, dict) else None
    return name if isinstance(name, str) and name.strip() else None


def normalise_crs(name: str) -> str:
    """"OGC:CRS84" for every spelling of longitude/latitude; other names unchanged."""
    return "OGC:CRS84" if name.strip().upper() in GEOGRAPHIC_NAMES else name.strip()


def looks_geographic(coords: np.ndarray) -> bool:
    """True when unannotated coordinates are plausibly RFC 7946 longitude/latitude of a
    building: inside the lon/lat ranges and spanning less than :data:`GEOGRAPHIC_GUESS_SPAN`
    degrees (a metric plan of a building spans metres, not hundredths of a unit)."""
    if len(coords) == 0:
        return False
    lo, hi = coords.min(axis=0), coords.max(axis=0)
    in_range = lo[0] >= -180 and hi[0] <= 180 and lo[1] >= -90 and hi[1] <= 90
    span = hi - lo
    return bool(in_range and 0 < span.max() < GEOGRAPHIC_GUESS_SPAN and np.abs(lo).max() > 0.5)


def choose_crs(named: str | None, coords: np.ndarray, override: str | None,
               explicit_units: bool) -> tuple[str | None, str | None]:
    """(CRS of the file's coordinates or None for local, a note explaining a guess or None).

    ``override`` (the user's choice) wins; "local" keeps coordinates as they are. Otherwise the
    file's named CRS, else a guess from the coordinates (never when the file names its units).
    """
    if override is not None:
        if override.strip().lower() in LOCAL_NAMES:
            return None, None
        return normalise_crs(override), None
    if named is not None:
        return normalise_crs(named), None
    if not explicit_units and looks_geographic(coords):
        return "OGC:CRS84", ("the coordinates look like longitude/latitude (RFC 7946); they are "
                             "projected to metres (choose crs='local' to keep them as they are)")
    return None, None
