"""The hostile-input corpus (``tests/hostile/cases.toml``) through the command line, in-process.

Every case must fail the same way: exit code 2, one line on stderr naming the input and saying
what is wrong, no traceback, nothing on stdout, no output or temporary file left behind, and
(for XML tricks) nothing of the files the input points at. The Python API gives the same errors
as :class:`RoadmapStealthError` subclasses.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import shapely

from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError, GraphError, RoadmapStealthError
from roadmap_stealth.floorplan import FloorPlan
from roadmap_stealth.loaders import MAX_FILE_BYTES, bundled_map, load_plan, plan_from_svg

CORPUS = Path(__file__).parent / "hostile"
MANIFEST = tomllib.loads((CORPUS / "cases.toml").read_text())
CASES = MANIFEST["case"]
GRID = str(bundled_map("grid_10x10"))
OFFICE = str(bundled_map("office.geojson"))
OFFICE_DXF = str(bundled_map("office.dxf"))
REAL = str(Path(__file__).parent / "data" / "real")
NS = 'xmlns="http://www.w3.org/2000/svg"'


# ------------------------------------------------------------- inputs too big to keep in git


def _svg_many_numbers(path: Path) -> None:
    d = "M0,0 " + "L1,1 " * 250_000 + "Z"
    path.write_text(f'<svg {NS} viewBox="0 0 10 10"><path class="boundary" d="{d}"/></svg>')


def _geojson_many_positions(path: Path) -> None:
    ring = "[0,0]," * 450_000 + "[0,0]"
    path.write_text('{"type": "Polygon", "coordinates": [[' + ring + "]]}")


def _sparse_huge_file(path: Path) -> None:
    with open(path, "wb") as handle:  # sparse: no disk space used, 10^10 bytes declared
        handle.truncate(10**10)


def _grid_too_many_cells(path: Path) -> None:
    path.write_text(("." * 100_001 + "\n") * 10)


def _grid_too_many_corners(path: Path) -> None:
    board = np.indices((999, 999)).sum(axis=0) % 2 == 0
    path.write_text("\n".join("".join(".#"[int(v)] for v in row) for row in board) + "\n")


def _directory(path: Path) -> None:
    path.mkdir()


def _zip(path: Path, members: dict[str, bytes]) -> None:
    import zipfile

    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in members.items():
            archive.writestr(name, data)


def _zip_bomb(path: Path) -> None:  # ~70 KB on disk, 65 MB inflated
    _zip(path, {"manifest.json": b"{}", "unit.geojson": b" " * (65 * 1024 * 1024)})


def _zip_traversal(path: Path) -> None:
    _zip(path, {"manifest.json": b"{}", "../../../../tmp/unit.geojson": b"{}"})


def _zip_without_units(path: Path) -> None:
    _zip(path, {"venue/manifest.json": b'{"version": "1.0.0"}',
                "venue/level.geojson": b'{"type": "FeatureCollection", "features": []}'})


def _zip_absolute_name(path: Path) -> None:
    _zip(path, {"manifest.json": b"{}", "/etc/unit.geojson": b"{}"})


def _zip_too_many_members(path: Path) -> None:  # an archive bomb by count, not by size
    _zip(path, {"manifest.json": b"{}", **{f"m{k}.geojson": b"" for k in range(2001)}})


def _zip_encrypted_member(path: Path) -> None:
    """A member flagged encrypted (the ZipCrypto bit set in both of its headers; zipfile cannot
    write one, so the bytes are patched; its data is not really encrypted)."""
    _zip(path, {"manifest.json": b"{}",
                "unit.geojson": b'{"type": "FeatureCollection", "features": []}'})
    data = bytearray(path.read_bytes())
    for signature, flag_at in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8)):
        start = 0
        while (start := data.find(signature, start)) >= 0:
            data[start + flag_at] |= 0x1
            start += 4
    path.write_bytes(bytes(data))


def _zip_level_without_units(path: Path) -> None:
    level = (b'{"type": "FeatureCollection", "features": [{"type": "Feature", "id": "L1", '
             b'"feature_type": "level", "geometry": null, "properties": {"ordinal": 1}}]}')
    units = (b'{"type": "FeatureCollection", "features": [{"type": "Feature", "id": "U1", '
             b'"feature_type": "unit", "properties": {"level_id": "L0", "category": "room"}, '
             b'"geometry": {"type": "Polygon", "coordinates": [[[30.37, 60.0], [30.371, 60.0], '
             b'[30.371, 60.001], [30.37, 60.0]]]}}]}')
    _zip(path, {"manifest.json": b"{}", "level.geojson": level, "unit.geojson": units})


def _zip_bad_units(path: Path) -> None:
    _zip(path, {"manifest.json": b"{}", "unit.geojson": b'{"type": "FeatureCollection", '})


def _dxf_block_bomb(path: Path) -> None:  # 10 blocks deep, 10 inserts each: 10^10 entities
    import ezdxf

    doc = ezdxf.new("R2010", units=6)
    doc.blocks.new("B0").add_line((0, 0), (1, 0))
    for level in range(1, 10):
        block = doc.blocks.new(f"B{level}")
        for k in range(10):
            block.add_blockref(f"B{level - 1}", (k, 0))
    doc.modelspace().add_blockref("B9", (0, 0), dxfattribs={"layer": "wall"})
    doc.saveas(path)


def _dxf_lone_line(path: Path) -> None:
    import ezdxf

    doc = ezdxf.new("R2010", units=6)
    doc.modelspace().add_line((0, 0), (5, 5), dxfattribs={"layer": "wall"})
    doc.saveas(path)


MAKERS = {
    "svg_many_numbers": _svg_many_numbers,
    "geojson_many_positions": _geojson_many_positions,
    "sparse_huge_file": _sparse_huge_file,
    "grid_too_many_cells": _grid_too_many_cells,
    "grid_too_many_corners": _grid_too_many_corners,
    "directory": _directory,
    "dxf_block_bomb": _dxf_block_bomb,
    "dxf_lone_line": _dxf_lone_line,
    "zip_bomb": _zip_bomb,
    "zip_traversal": _zip_traversal,
    "zip_without_units": _zip_without_units,
    "zip_bad_units": _zip_bad_units,
    "zip_absolute_name": _zip_absolute_name,
    "zip_too_many_members": _zip_too_many_members,
    "zip_encrypted_member": _zip_encrypted_member,
    "zip_level_without_units": _zip_level_without_units,
    "nothing": lambda path: None,
}


def _case_input(case: dict, tmp_path: Path) -> Path:
    """The case's file: from the corpus folder, or made in ``tmp_path``."""
    if "make" in case:
        path = tmp_path / "inputs" / case["file"]
        path.parent.mkdir(exist_ok=True)
        MAKERS[case["make"]](path)
        return path
    return CORPUS / case["file"]


def _argv(case: dict, path: Path, out: Path) -> list[str]:
    template = case.get("command") or MANIFEST["commands"][case["kind"]]
    return [w.format(file=path, grid=GRID, tmp=out, office=OFFICE, office_dxf=OFFICE_DXF,
                     real=REAL) for w in template]


def run_cli(capsys, argv: list[str]) -> tuple[int, str, str]:
    """``main(argv)`` in-process: (exit code, stdout, stderr); argparse's exit counts too."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_corpus_covers_every_kind_of_hostile_input():
    files = {p.name for p in CORPUS.iterdir()} - {"cases.toml", "cli_heldout.toml"}
    listed = {c["file"] for c in CASES}
    assert files <= listed, f"corpus files without a case: {sorted(files - listed)}"
    assert not [c["file"] for c in CASES if "make" not in c and c["file"] not in files]
    assert len(CASES) >= 40
    bullets = " ".join(c["bullet"] for c in CASES)
    for topic in ("xml", "billion laughs", "external entity", "DTD", "json", "NaN", "Infinity",
                  "non-numeric", "wrong geometry type", "self-intersecting", "zero-area",
                  "empty plan", "ragged grid", "empty grid", "absurd size", "binary garbage",
                  "wrong encoding", "inside a wall", "outside the plan", "not numbers",
                  "T out of range", "P out of range", "graph: malformed",
                  "graph does not match the plan"):
        assert topic in bullets, topic


@pytest.mark.parametrize("case", CASES, ids=[f"{k:02d}-{c['file']}" for k, c in enumerate(CASES)])
def test_hostile_case_fails_cleanly(case, tmp_path, capsys):
    path = _case_input(case, tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    started = time.process_time()  # CPU seconds: a loaded machine stretches wall time only
    code, stdout, stderr = run_cli(capsys, _argv(case, path, out))
    seconds = time.process_time() - started
    lines = stderr.splitlines()
    assert code == 2, (code, stderr)
    assert "Traceback" not in stderr
    assert stdout == ""
    assert lines, "nothing on stderr"
    assert len(lines) == 1, stderr
    error = lines[0]
    if case.get("argparse"):  # refused by the option parser: "roadmap-stealth CMD: error: ..."
        assert error.startswith(f"roadmap-stealth {case['command'][0]}: error: argument "), error
    else:
        assert error.startswith("roadmap-stealth: error: "), error
    assert case["expect"] in error, error
    assert case.get("names", path.name) in error, error
    for secret in case.get("forbid", []):
        assert secret not in stdout + stderr
    assert sorted(os.listdir(out)) == [], "an output or temporary file was left behind"
    # refused without doing the work (the block bomb: after its first 100,000 entities, about
    # 5 CPU seconds), not after it: a hang or an exploded 10^10 entities would take hours
    assert seconds < 60, f"took {seconds:.1f} CPU seconds"


def test_the_python_api_raises_the_library_errors(tmp_path):
    """Loaders raise FloorPlanError (a RoadmapStealthError) naming the file, never print."""
    for case in CASES:
        if case.get("kind") != "plan" or "command" in case or case.get("make") == "nothing":
            continue
        path = _case_input(case, tmp_path)
        with pytest.raises(FloorPlanError) as info:
            load_plan(path)
        assert isinstance(info.value, RoadmapStealthError)
        expect = case.get("python_expect", case["expect"])  # the CLI says options instead
        assert info.value.source == str(path) and expect in str(info.value)
    from roadmap_stealth import graphio

    plan = load_plan(GRID)
    for case in CASES:
        if case.get("kind") in ("graph", "solve_graph"):
            with pytest.raises(GraphError, match=case["expect"].replace("(", r"\(")
                               .replace(")", r"\)")):
                graphio.read_graph(CORPUS / case["file"], plan=plan)


# ---------------------------------------------------------------- XML: entities and DTD tricks


def _secret_svg(tmp_path: Path, entity: str) -> Path:
    """An SVG whose wall's id is the entity: resolved, it would appear in the error message."""
    path = tmp_path / "leak.svg"
    path.write_text(f'<?xml version="1.0"?><!DOCTYPE svg [{entity}]><svg {NS} viewBox="0 0 9 9">'
                    '<rect class="boundary" width="9" height="9"/>'
                    '<polygon id="&s;" class="wall" points="0,0 1,0 2,0"/></svg>')
    return path


def test_external_entity_to_a_local_file_is_neither_read_nor_shown(tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP-SECRET-42")
    path = _secret_svg(tmp_path, f'<!ENTITY s SYSTEM "{secret.as_uri()}">')
    atime = os.stat(secret).st_atime_ns
    os.utime(secret, ns=(atime - 10**10, os.stat(secret).st_mtime_ns))
    before = os.stat(secret).st_atime_ns
    code, stdout, stderr = run_cli(capsys, ["visibility", str(path), "--at", "1,1"])
    assert code == 2 and "TOP-SECRET-42" not in stdout + stderr
    assert "leak.svg" in stderr and "DOCTYPE" in stderr
    with pytest.raises(FloorPlanError) as info:
        plan_from_svg(path.read_bytes(), str(path))
    assert "TOP-SECRET-42" not in str(info.value)
    assert os.stat(secret).st_atime_ns == before  # never opened


def test_the_leak_probe_would_show_an_expanded_entity(tmp_path):
    """The probe above can fail: a parser that expands entities puts the value in the label."""
    path = _secret_svg(tmp_path, '<!ENTITY s "TOP-SECRET-42">')
    root = ET.fromstring(path.read_bytes())  # the standard library expands internal entities
    assert any(e.get("id") == "TOP-SECRET-42" for e in root.iter())
    with pytest.raises(FloorPlanError) as info:
        plan_from_svg(path.read_bytes(), str(path))
    assert "TOP-SECRET-42" not in str(info.value)


def test_billion_laughs_fails_within_a_second():
    """Refused within a second of CPU time (each takes a few ms: an expansion would take minutes
    and gigabytes), and without waiting on anything (an external entity fetched, say): the wall
    clock bound is loose because a shared machine's load stretches it, not the CPU time."""
    for name in ("billion_laughs.svg", "quadratic_blowup.svg", "use_billion_laughs.svg",
                 "deep_nesting.svg", "big_circles.svg"):
        data = (CORPUS / name).read_bytes()
        wall, cpu = time.perf_counter(), time.process_time()
        with pytest.raises(FloorPlanError):
            plan_from_svg(data, name)
        assert time.process_time() - cpu < 1.0, name
        assert time.perf_counter() - wall < 30.0, name


def test_size_limits_are_checked_before_reading(tmp_path, capsys):
    """A file above the limit is refused from its size alone (a sparse 10 GB file here)."""
    path = tmp_path / "huge.geojson"
    with open(path, "wb") as handle:
        handle.truncate(MAX_FILE_BYTES + 1)
    started = time.perf_counter()
    code, _, stderr = run_cli(capsys, ["plot", str(path), "-o", str(tmp_path / "x.png")])
    assert code == 2 and "exceeds the limit" in stderr
    assert time.perf_counter() - started < 5
    assert not (tmp_path / "x.png").exists()


# ---------------------------------------------------------------- --repair


def test_repair_fixes_a_self_intersecting_ring_and_says_what_changed(capsys):
    path = CORPUS / "self_intersecting.geojson"
    code, stdout, stderr = run_cli(capsys, ["visibility", str(path), "--at", "2,5", "--json",
                                            "--repair"])
    assert code == 0
    assert "note:" in stderr and "repaired invalid geometry" in stderr
    assert "Self-intersection" in stderr and "area" in stderr
    area = json.loads(stdout)["results"][0]["area"]
    plan = load_plan(path, repair=True)
    assert plan.free.is_valid and abs(plan.area - 50.0) < 1e-9  # two triangles of 25
    assert 0 < area <= plan.area + 1e-9


# ---------------------------------------------------------------- a few through a real process


@pytest.mark.parametrize("name, args", [
    ("billion_laughs.svg", ["visibility", "{file}", "--at", "1,1"]),
    ("graph_edge_through_wall.json", ["plot", GRID, "--graph", "{file}", "-o", "{out}"]),
    ("binary_garbage.txt", ["graph", "{file}", "-o", "{out}"]),
])
def test_subprocess_exit_code_and_one_line(tmp_path, name, args):
    out = tmp_path / "out.png"
    argv = [a.format(file=CORPUS / name, out=out) for a in args]
    proc = subprocess.run([sys.executable, "-m", "roadmap_stealth", *argv], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and name in proc.stderr
    assert "Traceback" not in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_option_errors_are_one_line(capsys):
    code, _, stderr = run_cli(capsys, ["solve", GRID, "--agent", "a,b", "--guard", "1,1",
                                       "-T", "2", "-P", "1"])
    assert code == 2
    assert len(stderr.splitlines()) == 1 and "--agent" in stderr


@pytest.mark.parametrize("free", [None, "square", 7, shapely.Point(0, 0).buffer(1).boundary,
                                  shapely.Polygon()])
def test_floor_plans_refuse_what_is_not_free_space(free):
    with pytest.raises(FloorPlanError, match="free space|no free space"):
        FloorPlan(free=free, source="api")


@pytest.mark.parametrize("x, y", [("a", 1), (None, 1), (float("nan"), 1), (1, float("inf")),
                                  (2.5, 7.5), (-1, 0.5)])
def test_points_that_are_not_free_are_named(x, y):
    plan = load_plan(GRID)
    with pytest.raises(FloorPlanError, match="agent start") as info:
        plan.require_free(x, y, "agent start")
    assert GRID in str(info.value)
