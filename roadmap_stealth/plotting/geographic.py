"""Axes of pictures of geographic plans: metres for the geometry, the file's coordinates beside.

A plan read from longitude/latitude is drawn in its local metric frame (``frames.PlanFrame``),
so a picture is not stretched and lengths read off it are metres. To relate it to the file, the
primary axes say where their zero is ("metres east of 13.7229312° E") and secondary axes (top:
longitude, right: latitude) give the file's own coordinates along the lines through the frame's
centre. Across a building (a few hundred metres) those read off to within millimetres anywhere
in the picture: the frame's grid north is true north at its centre, and meridians converge by
about x * tan(lat) / R radians at x metres from it (1e-5 at 100 m).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.axes import Axes

from ..frames import GEOGRAPHIC_NAMES


def _degrees(value: float, positive: str, negative: str) -> str:
    return f"{abs(value):.7f}° {positive if value >= 0 else negative}"


def origin_text(frame: Any) -> tuple[str, str]:
    """(x label, y label) naming the frame's origin in the file's coordinates."""
    lon, lat = frame.centre
    if str(frame.crs).upper() in GEOGRAPHIC_NAMES:
        return (f"metres east of {_degrees(lon, 'E', 'W')}",
                f"metres north of {_degrees(lat, 'N', 'S')}")
    return (f"metres east of x = {lon:.3f} ({frame.crs})",
            f"metres north of y = {lat:.3f} ({frame.crs})")


def label_geographic_axes(ax: Axes, plan: Any) -> None:
    """Label ``ax`` (drawn in ``plan``'s local frame) with the frame's origin, and add top and
    right axes in the file's coordinates (longitude and latitude for a geographic file)."""
    frame = plan.frame
    xlabel, ylabel = origin_text(frame)
    ax.set_xlabel(xlabel, fontsize=7)
    ax.set_ylabel(ylabel, fontsize=7)
    geographic = str(frame.crs).upper() in GEOGRAPHIC_NAMES

    def x_to_file(x):
        x = np.asarray(x, dtype=float)
        return frame.to_file(np.column_stack([x.ravel(), np.zeros(x.size)]))[:, 0].reshape(
            x.shape)

    def file_to_x(lon):
        lon = np.asarray(lon, dtype=float)
        return frame.to_local(np.column_stack([lon.ravel(), np.full(lon.size, frame.centre[1])])
                              )[:, 0].reshape(lon.shape)

    def y_to_file(y):
        y = np.asarray(y, dtype=float)
        return frame.to_file(np.column_stack([np.zeros(y.size), y.ravel()]))[:, 1].reshape(
            y.shape)

    def file_to_y(lat):
        lat = np.asarray(lat, dtype=float)
        return frame.to_local(np.column_stack([np.full(lat.size, frame.centre[0]), lat.ravel()])
                              )[:, 1].reshape(lat.shape)

    top = ax.secondary_xaxis("top", functions=(x_to_file, file_to_x))
    right = ax.secondary_yaxis("right", functions=(y_to_file, file_to_y))
    for axis, name in ((top, "longitude (°)" if geographic else f"x ({frame.crs})"),
                       (right, "latitude (°)" if geographic else f"y ({frame.crs})")):
        axis.tick_params(labelsize=6)
        axis.set_xlabel(name, fontsize=7) if axis is top else axis.set_ylabel(name, fontsize=7)
    top.xaxis.get_major_formatter().set_useOffset(False)
    right.yaxis.get_major_formatter().set_useOffset(False)
