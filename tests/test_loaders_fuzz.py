"""Robustness: whatever bytes a plan file holds, loading gives a valid plan or FloorPlanError."""

from __future__ import annotations

import json

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.loaders import bundled_map, load_plan

FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


def load_bytes(tmp_path, name, data: bytes):
    path = tmp_path / name
    path.write_bytes(data)
    try:
        plan = load_plan(path)
    except FloorPlanError as exc:
        assert name in str(exc)
        return None
    assert isinstance(plan, FloorPlan) and plan.free.is_valid and plan.area > 0
    return plan


@FUZZ
@given(st.text(alphabet=".#X \t\r\n", max_size=80))
def test_ascii_text(tmp_path, text):
    load_bytes(tmp_path, "g.txt", text.encode())


@FUZZ
@given(st.binary(max_size=200))
def test_any_bytes_in_every_format(tmp_path, data):
    for name in ("g.txt", "p.geojson", "p.svg"):
        load_bytes(tmp_path, name, data)


number = st.one_of(st.integers(-5, 5), st.floats(-5, 5), st.just(float("nan")), st.booleans(),
                   st.text(max_size=2))
position = st.lists(number, min_size=0, max_size=3)
ring = st.lists(position, min_size=0, max_size=6)
geometry = st.fixed_dictionaries({
    "type": st.sampled_from(["Polygon", "MultiPolygon", "Point", "LineString", "Bogus"]),
    "coordinates": st.one_of(st.lists(ring, max_size=3), st.lists(st.lists(ring, max_size=2),
                                                                  max_size=2), number),
})
feature = st.fixed_dictionaries({
    "type": st.sampled_from(["Feature", "feature"]),
    "properties": st.one_of(st.none(), st.fixed_dictionaries(
        {}, optional={"role": st.sampled_from(["wall", "free", "obstacle", "x", 3])})),
    "geometry": st.one_of(st.none(), geometry),
})
document = st.one_of(geometry, feature, st.fixed_dictionaries(
    {"type": st.just("FeatureCollection"), "features": st.lists(feature, max_size=3)}))


@FUZZ
@given(document)
def test_random_geojson_structures(tmp_path, doc):
    load_bytes(tmp_path, "p.geojson", json.dumps(doc).encode())


SHAPES = [
    '<rect x="{a}" y="{b}" width="{c}" height="{d}" {role}/>',
    '<circle cx="{a}" cy="{b}" r="{c}" {role}/>',
    '<ellipse cx="{a}" cy="{b}" rx="{c}" ry="{d}" transform="rotate({a})" {role}/>',
    '<polygon points="{a},{b} {c},{d} {b},{a}" {role}/>',
    '<polyline points="{a},{b} {c},{d}" {role}/>',
    '<path d="M{a},{b} C{c},{d} {b},{a} {d},{c} Q{a},{a} {b},{b} A{c},{d} 0 1 0 {a},{d} z" '
    '{role} fill-rule="evenodd"/>',
    '<path d="M{a},{b} L{c}" {role}/>',
    '<g transform="scale({c},{d})"><rect width="{a}" height="{b}" {role}/></g>',
    '<use href="#s" x="{a}"/>',
    '<line x1="{a}" y1="{b}" x2="{c}" y2="{d}" stroke="black" stroke-width="{c}" {role}/>',
    '<polyline points="{a},{b} {c},{d} {d},{d}" fill="none" stroke="red" stroke-width="{d}" '
    'stroke-linejoin="round" stroke-linecap="square" {role}/>',
]
ROLES = ['class="boundary"', 'class="wall"', 'data-role="obstacle"', 'fill="none"', "",
         'id="s" class="outline"']
value = st.one_of(st.integers(-20, 40), st.sampled_from(["0", "-0", "1e400", "nan", "x", ""]))


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(SHAPES), st.sampled_from(ROLES), value, value, value,
                          value), max_size=5),
       st.sampled_from(['viewBox="0 0 40 40"', 'viewBox="0 0 0 5"', "", 'width="40mm"',
                        'viewBox="a b c d"', 'data-scale="0"']))
def test_random_svg_drawings(tmp_path, shapes, root):
    body = "".join(t.format(a=a, b=b, c=c, d=d, role=r) for t, r, a, b, c, d in shapes)
    data = f'<svg xmlns="http://www.w3.org/2000/svg" {root}>{body}</svg>'.encode()
    load_bytes(tmp_path, "p.svg", data)


@pytest.mark.parametrize("name", ["office.svg", "office.geojson", "paper_25x15.txt"])
def test_truncated_bundled_files(tmp_path, name):
    data = bundled_map(name).read_bytes()
    for cut in range(0, len(data), max(1, len(data) // 40)):
        load_bytes(tmp_path, name, data[:cut])
