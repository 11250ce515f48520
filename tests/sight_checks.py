"""A check shared by the real-plan tests: lines of sight never cross the file's own walls."""

from __future__ import annotations

import numpy as np
import shapely
from shapely.geometry import LineString

from roadmap_stealth.visibility import sees


def assert_sight_stops_at(plan, walls, *, seed: int, pairs: int, depth: float) -> int:
    """Random pairs of free points (seeded): a segment running more than ``depth`` through
    ``walls`` (the reference's walls, in the plan's frame) is never a line of sight. Returns
    how many segments crossed a wall, so a caller can insist the check checked something."""
    rng = np.random.default_rng(seed)
    minx, miny, maxx, maxy = plan.bounds
    pts = rng.uniform((minx, miny), (maxx, maxy), size=(20 * pairs, 2))
    pts = pts[shapely.contains_xy(plan.free, pts[:, 0], pts[:, 1])][:2 * pairs]
    crossed = 0
    for p, q in zip(pts[0::2], pts[1::2], strict=False):
        if LineString([p, q]).intersection(walls).length > depth:
            crossed += 1
            assert not sees(plan, tuple(p), tuple(q)), (p, q)
    return crossed
