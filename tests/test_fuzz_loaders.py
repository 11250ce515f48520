"""Property-based fuzzing of every input reader: whatever the bytes, the answer is a valid plan
(or graph) or a library error naming the input — never another exception, a hang or a traceback.

The simple fuzzers come first (random bytes, flat GeoJSON and SVG shapes, truncated bundled
files; a few dozen examples each). The deeper ones follow -- nested ``<use>``/entity tricks,
extreme numbers, mutated real files, graph files and the CLI itself -- and each runs twice: a few
dozen examples in CI and thousands under ``@pytest.mark.slow``
(``pytest -m slow tests/test_fuzz_loaders.py``).
"""

from __future__ import annotations

import contextlib
import io
import json
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import networkx as nx
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from roadmap_stealth import graphio
from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError, GraphError, RoadmapStealthError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.loaders import bundled_map, load_plan, plan_from_ascii, plan_from_svg
from roadmap_stealth.loaders.geojson import parse_geojson_text, plan_from_geojson

CORPUS = Path(__file__).parent / "hostile"
GRID_PLAN = load_plan(bundled_map("grid_10x10"))
#: One input may take this long (CPU seconds) at most: far above any honest input of these
#: sizes, far below what an exponential blow-up or an endless loop would take.
HANG_SECONDS = 20.0


def fuzz_tests(strategy: st.SearchStrategy, check: Callable, ci: int = 60, long: int = 3000,
               found: tuple = ()):
    """A CI test (``ci`` examples) and a slow test (``long`` examples) of ``check(value)``;
    ``found``: inputs that once crashed a reader, always tried first."""

    def run(value) -> None:
        started = time.process_time()  # CPU seconds: load on a shared machine stretches wall time
        check(value)
        assert time.process_time() - started < HANG_SECONDS

    def make(examples: int):
        test = given(strategy)(run)
        for value in found:
            test = example(value)(test)
        return settings(max_examples=examples, deadline=None, database=None,
                        suppress_health_check=list(HealthCheck))(test)

    return make(ci), pytest.mark.slow(make(long))


def expect_plan_or_error(build: Callable[[], FloorPlan], source: str | None) -> None:
    try:
        plan = build()
    except FloorPlanError as exc:
        assert source is None or source in str(exc)
        assert "Traceback" not in str(exc) and "\n" not in str(exc)
        return
    assert isinstance(plan, FloorPlan) and plan.free.is_valid and plan.area > 0


# ------------------------------------------------------------------------------ simple fuzzers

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


flat_number = st.one_of(st.integers(-5, 5), st.floats(-5, 5), st.just(float("nan")), st.booleans(),
                   st.text(max_size=2))
flat_position = st.lists(flat_number, min_size=0, max_size=3)
flat_ring = st.lists(flat_position, min_size=0, max_size=6)
flat_geometry = st.fixed_dictionaries({
    "type": st.sampled_from(["Polygon", "MultiPolygon", "Point", "LineString", "Bogus"]),
    "coordinates": st.one_of(st.lists(flat_ring, max_size=3),
                             st.lists(st.lists(flat_ring, max_size=2), max_size=2), flat_number),
})
flat_feature = st.fixed_dictionaries({
    "type": st.sampled_from(["Feature", "feature"]),
    "properties": st.one_of(st.none(), st.fixed_dictionaries(
        {}, optional={"role": st.sampled_from(["wall", "free", "obstacle", "x", 3])})),
    "geometry": st.one_of(st.none(), flat_geometry),
})
flat_document = st.one_of(flat_geometry, flat_feature, st.fixed_dictionaries(
    {"type": st.just("FeatureCollection"), "features": st.lists(flat_feature, max_size=3)}))


@FUZZ
@given(flat_document)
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


# ------------------------------------------------------------------- numbers at the extremes

extreme_text = st.sampled_from(["0", "-0", "1e308", "-1e308", "1e309", "1e-320", "nan", "inf",
                                "-inf", "1" + "0" * 400, "0x10", "1_000", "", " ", "1e", "--1",
                                "٣", "1,5", "+.5", ".", "1e-7"])
coordinate_text = st.one_of(st.integers(-60, 60).map(str), extreme_text,
                            st.floats(allow_nan=True, allow_infinity=True).map(repr))

# --------------------------------------------------------------------------- SVG trees

IDS = ["a", "b", "c", "floor"]
ROLE_ATTRS = ['class="boundary"', 'class="wall"', 'data-role="obstacle"', 'data-role="free"',
              'fill="none"', 'class="outline"', ""]
LEAVES = [
    '<rect x="{0}" y="{1}" width="{2}" height="{3}" {r}/>',
    '<circle cx="{0}" cy="{1}" r="{2}" {r}/>',
    '<ellipse cx="{0}" cy="{1}" rx="{2}" ry="{3}" {r}/>',
    '<polygon points="{0},{1} {2},{3} {1},{0}" {r}/>',
    '<path d="M{0},{1} L{2},{3} A{2},{3} {0} 1 0 {1},{2} C{0},{1} {2},{3} {3},{0} Z" {r}/>',
    '<line x1="{0}" y1="{1}" x2="{2}" y2="{3}" stroke="black" stroke-width="{2}" {r}/>',
    '<use href="#{i}" x="{0}" y="{1}" {r}/>',
    '<use xlink:href="#{i}" transform="scale({2})"/>',
    '<text x="{0}">{t}</text>',
]


@st.composite
def svg_leaf(draw) -> str:
    nums = [draw(coordinate_text) for _ in range(4)]
    return draw(st.sampled_from(LEAVES)).format(
        *nums, r=draw(st.sampled_from(ROLE_ATTRS)), i=draw(st.sampled_from(IDS)),
        t=draw(st.sampled_from(["&amp;", "&lt;", "&s;", "&#x41;", "<![CDATA[x]]>", "é"])))


def svg_group(children: st.SearchStrategy) -> st.SearchStrategy:
    tag = st.sampled_from(["g", "defs", "symbol", "g"])
    return st.builds(
        lambda t, i, r, tr, kids: f'<{t} id="{i}" {r} transform="{tr}">{"".join(kids)}</{t}>',
        tag, st.sampled_from(IDS), st.sampled_from(ROLE_ATTRS),
        st.one_of(st.just(""), coordinate_text.map(lambda v: f"translate({v},1) rotate({v})")),
        st.lists(children, max_size=4))


PROLOGUES = ["", "", "", "", "", "", '<?xml version="1.0" encoding="utf-8"?>',
             '<?xml version="1.0" encoding="latin-1"?>',
             '<!DOCTYPE svg [<!ENTITY s "x">]>', '<!DOCTYPE svg SYSTEM "file:///etc/passwd">',
             '<!DOCTYPE svg [<!ENTITY % p SYSTEM "http://127.0.0.1:9/">%p;]>',
             "<!-- comment -->", "<?php echo 1; ?>", "\ufeff"]
svg_documents = st.builds(
    lambda pro, view, kids: (f'{pro}<svg xmlns="http://www.w3.org/2000/svg" '
                             f'xmlns:xlink="http://www.w3.org/1999/xlink" {view}>'
                             f'<rect class="boundary" width="60" height="60"/>{"".join(kids)}'
                             "</svg>").encode(),
    st.sampled_from(PROLOGUES),
    st.one_of(st.just('viewBox="0 0 60 60"'), st.just(""),
              coordinate_text.map(lambda v: f'viewBox="0 0 {v} 60" data-scale="{v}"')),
    st.lists(st.recursive(svg_leaf(), svg_group, max_leaves=12), max_size=5))


def check_svg(data: bytes) -> None:
    expect_plan_or_error(lambda: plan_from_svg(data, "fuzz.svg"), "fuzz.svg")


test_svg_trees, test_svg_trees_long = fuzz_tests(svg_documents, check_svg, found=(
    b'<?xml version="1.0" encoding="UUF-8"?><svg/>',
    b'<svg xmlns="http://www.w3.org/2000/svg"><polygon points="0,1e308 0,0 1e308,0" '
    b'class="boundary"/></svg>'))

# ------------------------------------------------------------------------------ GeoJSON

KEYS = ["type", "coordinates", "features", "geometry", "geometries", "properties", "role",
        "units", "name", "id"]
TYPES = ["Polygon", "MultiPolygon", "Feature", "FeatureCollection", "GeometryCollection",
         "Point", "LineString", None]
scalar = st.one_of(st.integers(-10, 10), st.integers(-10**400, 10**400), st.floats(),
                   st.sampled_from(TYPES), st.booleans(), st.none(), st.text(max_size=3))
json_values = st.recursive(
    scalar,
    lambda inner: st.one_of(st.lists(inner, max_size=6),
                            st.dictionaries(st.sampled_from(KEYS), inner, max_size=5)),
    max_leaves=60)
sane = st.integers(-20, 20)
number = st.one_of(sane, sane, sane, st.floats(-20, 20), st.floats(), scalar)
ring = st.builds(lambda pts, shut: pts + pts[:1] if shut else pts,
                 st.lists(st.lists(number, min_size=2, max_size=3), min_size=3, max_size=8),
                 st.booleans())
polygon = st.lists(ring, min_size=1, max_size=3)
geometry = st.one_of(
    st.builds(lambda c: {"type": "Polygon", "coordinates": c}, polygon),
    st.builds(lambda c: {"type": "MultiPolygon", "coordinates": c}, st.lists(polygon, max_size=3)),
    st.builds(lambda k, c: {"type": k, "coordinates": c}, st.sampled_from(TYPES), json_values))
feature = st.builds(lambda g, role: {"type": "Feature", "geometry": g,
                                     "properties": {"role": role}},
                    st.one_of(geometry, geometry, geometry, st.none()),
                    st.sampled_from(["free", "wall", "obstacle", "floor", "lava"]))
geojson_like = st.one_of(
    geometry, feature,
    st.builds(lambda fs: {"type": "FeatureCollection", "features": fs}, st.lists(feature,
                                                                               max_size=4)),
    st.builds(lambda gs: {"type": "GeometryCollection", "geometries": gs},
              st.lists(geometry, max_size=3)))
geojson_text = st.one_of(json_values, geojson_like, geojson_like).map(
    lambda doc: json.dumps(doc, allow_nan=True))


def check_geojson(text: str) -> None:
    def build() -> FloorPlan:
        return plan_from_geojson(parse_geojson_text(text, "fuzz.geojson"), "fuzz.geojson")

    expect_plan_or_error(build, "fuzz.geojson")
    try:
        plan = plan_from_geojson(parse_geojson_text(text, "fuzz.geojson"), "fuzz.geojson",
                                 repair=True)
    except FloorPlanError:
        return
    assert plan.free.is_valid and plan.area > 0


test_geojson_values, test_geojson_values_long = fuzz_tests(geojson_text, check_geojson, found=(
    '{"type": "Feature"}', '{"type": "Feature", "properties": {"role": []}, "geometry": null}',
    '{"type": "Polygon", "coordinates": [[[0, 0], [1' + "0" * 400 + ', 0], [1, 1], [0, 0]]]}'))

# ------------------------------------------------------------------------------ ASCII grids

grid_text = st.one_of(
    st.text(alphabet=st.sampled_from(list(".#X \t\r\n\x00\ufeff\u200bé中\u0301")), max_size=300),
    st.lists(st.text(alphabet=".#", min_size=1, max_size=40), min_size=1, max_size=40)
    .map("\n".join),
    st.text(max_size=200))


def check_grid(text: str) -> None:
    expect_plan_or_error(lambda: plan_from_ascii(text, "fuzz.txt"), "fuzz.txt")


test_grid_text, test_grid_text_long = fuzz_tests(grid_text, check_grid)

# ----------------------------------------------------------------- real files, mutated


def _seed_files() -> list[Path]:
    bundled = [bundled_map(n) for n in ("office.svg", "office.geojson", "grid_10x10.txt",
                                        "slanted.geojson")]
    small = [p for p in sorted(CORPUS.iterdir()) if p.suffix in (".svg", ".geojson", ".txt")
             and p.stat().st_size < 20_000]
    return bundled + small


SEEDS = _seed_files()
mutation = st.tuples(st.sampled_from(["flip", "insert", "delete", "repeat", "truncate"]),
                     st.floats(0, 1), st.binary(min_size=1, max_size=8), st.integers(1, 64))


def mutate(data: bytes, ops) -> bytes:
    for op, where, payload, size in ops:
        at = int(where * len(data))
        if op == "flip" and data:
            at = min(at, len(data) - 1)
            data = data[:at] + bytes([data[at] ^ payload[0]]) + data[at + 1:]
        elif op == "insert":
            data = data[:at] + payload + data[at:]
        elif op == "delete":
            data = data[:at] + data[at + size:]
        elif op == "repeat":
            data = data[:at] + data[at:at + size] * 8 + data[at:]
        else:
            data = data[:at]
    return data


mutated_files = st.tuples(st.sampled_from(SEEDS), st.lists(mutation, min_size=1, max_size=4))


def check_mutated(case) -> None:
    seed, ops = case
    data = mutate(seed.read_bytes(), ops)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"mutant{seed.suffix}"
        path.write_bytes(data)
        expect_plan_or_error(lambda: load_plan(path), path.name)


test_mutated_files, test_mutated_files_long = fuzz_tests(mutated_files, check_mutated)

# ------------------------------------------------------------------------------ graph files

position = st.one_of(st.tuples(st.floats(-1, 11), st.floats(-1, 11)).map(list),
                     st.lists(scalar, max_size=3), scalar)
node = st.fixed_dictionaries({"id": st.one_of(st.integers(0, 6), st.text(max_size=2))},
                             optional={"pos": position, "cell": json_values})
edge = st.fixed_dictionaries({}, optional={"source": st.integers(0, 6), "target": st.integers(0, 6),
                                           "weight": scalar})
graph_docs = st.one_of(
    st.fixed_dictionaries({"nodes": st.lists(node, max_size=6)},
                          optional={"edges": st.lists(edge, max_size=8),
                                    "links": st.lists(edge, max_size=8),
                                    "directed": st.booleans(), "multigraph": st.booleans(),
                                    "graph": json_values}),
    json_values)


def check_graph(doc) -> None:
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "fuzz.json"
        path.write_text(json.dumps(doc, allow_nan=True))
        for plan in (None, GRID_PLAN):
            try:
                graph = graphio.read_graph(path, plan=plan)
            except GraphError as exc:
                assert "fuzz.json" in str(exc)
                continue
            assert isinstance(graph, nx.Graph) and not graph.is_directed()
            assert list(graph.nodes) == list(range(graph.number_of_nodes()))
            if plan is not None:
                assert all(plan.contains(*graph.nodes[v]["pos"]) for v in graph)


test_graph_files, test_graph_files_long = fuzz_tests(graph_docs, check_graph, found=(
    {"nodes": [], "graph": None}, {"nodes": [], "graph": 0},
    {"nodes": [{"id": 0, "pos": [10**400, 0]}]}))

# ----------------------------------------------------------------------- the CLI end to end

cli_inputs = st.tuples(
    st.sampled_from([".svg", ".geojson", ".txt", ".json"]),
    st.one_of(st.binary(max_size=300), svg_documents, geojson_text.map(str.encode),
              grid_text.map(lambda t: t.encode("utf-8", "replace"))),
    st.sampled_from([["visibility", "{file}", "--at", "1,1"],
                     ["plot", "{file}", "-o", "{out}"],
                     ["visibility", "{file}", "--at", "1,1", "--repair", "--json"],
                     ["plot", str(bundled_map("grid_10x10")), "--graph", "{file}", "-o", "{out}"]]))


def check_cli(case) -> None:
    suffix, data, template = case
    if "--graph" in template:
        suffix = ".json"
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"input{suffix}"
        path.write_bytes(data)
        out = Path(folder) / "out" / "pic.png"
        out.parent.mkdir()
        argv = [w.format(file=path, out=out) for w in template]
        stdout, stderr = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                code = main(argv)
            except RoadmapStealthError as exc:  # pragma: no cover - main must catch these
                raise AssertionError(f"escaped main: {exc}") from exc
        err = stderr.getvalue()
        assert code in (0, 2), err
        assert "Traceback" not in err
        if code == 2:
            assert err.count("\n") == 1 and path.name in err
            assert stdout.getvalue() == "" and list(out.parent.iterdir()) == []
        elif "plot" in argv:
            assert [p.name for p in out.parent.iterdir()] == ["pic.png"]


test_cli_end_to_end, test_cli_end_to_end_long = fuzz_tests(cli_inputs, check_cli, ci=40,
                                                           long=1500)
