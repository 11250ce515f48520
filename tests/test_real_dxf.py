"""A held-out real CAD plan: the Barcelona Pavilion (Mies van der Rohe, 1929) drawn in metres,
layers ``Walls``, ``Columns``, ``Crystal`` (glass), ``Doors``, ``Flooring`` (the travertine
grid), ``Furniture``. Measured against a reading of the file with ezdxf and shapely alone.

The reference floor is what the paving means: every cell that the line work of the paved
podium (flooring, walls, glass and columns together) closes, except the two pools, which are
its only cells over 40 m^2 (180 m^2 and 44 m^2, the basins of the plan). Walls and columns are
the regions their own line work closes; furniture the regions of its line work, circles and
arcs included; each glass line is a pane 10 cm thick (docs/formats.md: line work that closes
nothing); doors neither block nor add floor.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from conftest import plan_digest, skip_unless_pinned_versions

from roadmap_stealth import load_plan
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.testing.real_plans import pavilion_reference

PAVILION = Path(__file__).parent / "data" / "real" / "dxf" / "barcelona-pavilion-plan.dxf"
LAYERS = "Crystal:glass"  # the file's name for glass (its "Flooring" layer is floor by default)


@pytest.fixture(scope="module")
def reference():
    return pavilion_reference(PAVILION)


@pytest.fixture(scope="module")
def pavilion():
    return load_plan(PAVILION, layers=LAYERS)


def test_reference_is_what_the_drawing_shows(reference):
    assert reference["pools"] == pytest.approx([44.0, 180.0], abs=0.5)
    assert 600 < reference["floor"].area < 900


def test_free_area_within_half_a_percent(pavilion, reference):
    assert pavilion.units == "m" and pavilion.format == "dxf"
    assert pavilion.area == pytest.approx(reference["motion"].area, rel=5e-3)
    assert pavilion.sight is not None
    assert pavilion.sight.area == pytest.approx(reference["sight"].area, rel=5e-3)


def test_walls_stop_sight_and_glass_does_not(pavilion, reference):
    """Points 40 cm either side of every straight wall longer than 2 m, every metre along it,
    do not see each other; across the glass (10 cm panes) they do, though no one walks
    through it."""
    from roadmap_stealth.visibility import sees

    bare = FloorPlan(free=reference["floor"])  # the same floor with no walls
    checked = bare_seen = 0
    for wall in getattr(reference["walls"], "geoms", [reference["walls"]]):
        box = shapely.minimum_rotated_rectangle(wall)
        if wall.area < 0.9 * box.area:  # an L-shaped run: its middle is not on the wall
            continue
        corners = np.asarray(box.exterior.coords)[:4]
        sides = corners[1:] - corners[:-1]
        long_side = sides[np.argmax(np.hypot(*sides.T))]
        if np.hypot(*long_side) < 2.0:
            continue
        length = float(np.hypot(*long_side))
        normal = np.array([-long_side[1], long_side[0]]) / length
        centre = np.asarray(box.centroid.coords[0])
        for t in np.arange(-length / 2 + 0.5, length / 2 - 0.4, 1.0):  # every metre along it
            mid = centre + t * long_side / length
            p, q = tuple(mid + 0.4 * normal), tuple(mid - 0.4 * normal)
            if pavilion.contains(*p) and pavilion.contains(*q):
                checked += 1
                assert not sees(pavilion, p, q), (p, q)
                bare_seen += sees(bare, p, q)
    assert checked >= 10 and bare_seen == checked
    a, b = (30.4, 9.0), (29.6, 9.0)  # either side of the glass wall at x = 30.16
    assert not pavilion.contains(30.16, 9.0)  # the pane blocks motion
    assert pavilion.contains(*a) and pavilion.contains(*b) and sees(pavilion, a, b)


def test_the_reading_is_pinned(pavilion):
    """Free and sight geometry, notes and counts byte for byte as the reading by transformed
    copies of every block entity gave them (with and without the glass layer's rule)."""
    skip_unless_pinned_versions()
    assert plan_digest(pavilion) == "c2321e57f7a297f5"
    assert plan_digest(load_plan(PAVILION)) == "280e54c27f6252d1"
