"""Pictures of lon/lat plans: drawn in local metres, axes labelled so they relate to the file.

The secondary axes' longitude/latitude ticks are checked against geodesic distances
(``pyproj.Geod``) from the frame's centre, never against the frame's own inverse.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from pyproj import Geod

from roadmap_stealth import load_plan
from roadmap_stealth.cli import main
from roadmap_stealth.loaders import bundled_map
from roadmap_stealth.plotting import new_figure, plot_plan

REAL = Path(__file__).parent / "data" / "real"
WRLD = REAL / "wrld" / "westport-house-floor-6.geojson"  # west of Greenwich: longitudes < 0
APB = REAL / "osm" / "tud-apb.geojson"
GEOD = Geod(ellps="WGS84")


def _drawn(plan):
    fig, axes = new_figure(plan)
    ax = axes[0, 0]
    plot_plan(ax, plan)
    fig.canvas.draw()
    return fig, ax


@pytest.mark.parametrize("path, east, north", [(WRLD, "W", "N"), (APB, "E", "N")])
def test_axes_name_the_origin_in_degrees(path, east, north):
    plan = load_plan(path)
    _, ax = _drawn(plan)
    lon, lat = plan.frame.centre
    assert ax.get_xlabel() == f"metres east of {abs(lon):.7f}° {east}"
    assert ax.get_ylabel() == f"metres north of {abs(lat):.7f}° {north}"
    minx, miny, maxx, maxy = plan.frame.to_file([plan.free.bounds[:2], plan.free.bounds[2:]]
                                                ).ravel()
    assert minx < lon < maxx and miny < lat < maxy  # the origin is inside the plan


@pytest.mark.parametrize("path", [WRLD, APB])
def test_secondary_axes_give_longitude_and_latitude(path):
    plan = load_plan(path)
    _, ax = _drawn(plan)
    top, right = ax.child_axes
    assert top.get_xlabel() == "longitude (°)" and right.get_ylabel() == "latitude (°)"
    lon0, lat0 = plan.frame.centre
    checked = 0
    for tick in top.get_xticks():
        x = top._functions[1](tick)  # where the tick sits on the metre axis
        if not ax.get_xlim()[0] <= x <= ax.get_xlim()[1]:
            continue
        _, _, dist = GEOD.inv(lon0, lat0, tick, lat0)
        assert abs(x) == pytest.approx(dist, rel=1e-4, abs=1e-3)
        assert (x > 0) == (tick > lon0)
        checked += 1
    for tick in right.get_yticks():
        y = right._functions[1](tick)
        if not ax.get_ylim()[0] <= y <= ax.get_ylim()[1]:
            continue
        _, _, dist = GEOD.inv(lon0, lat0, lon0, tick)
        assert abs(y) == pytest.approx(dist, rel=1e-4, abs=1e-3)
        checked += 1
    assert checked >= 4
    labels = [t.get_text() for t in top.get_xticklabels()]
    assert all("e" not in t and "+" not in t for t in labels)  # plain degrees, no offset


def test_local_plans_keep_plain_axes():
    plan = load_plan(bundled_map("office"))
    _, ax = _drawn(plan)
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    assert not ax.child_axes


def test_cli_plot_of_a_geographic_plan(tmp_path):
    out = tmp_path / "apb.png"
    assert main(["plot", str(APB), "--level", "1", "--at", "13.72290,51.02545", "-o",
                 str(out)]) == 0
    assert out.stat().st_size > 10_000
