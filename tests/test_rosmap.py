"""ROS map_server maps: the map_server reading (thresholds, negate, modes, yaw, image kinds) on
synthetic maps whose answer is known cell by cell, and refusals of broken ones."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
import shapely.affinity
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from roadmap_stealth.cli import main
from roadmap_stealth.errors import FloorPlanError
from roadmap_stealth.floorplan import FREE_CELL, OCCUPIED_CELL, UNKNOWN_CELL
from roadmap_stealth.loaders import load_plan
from roadmap_stealth.planinfo import plan_info

# 3 x 4 image: 254 free, 0 occupied, 205 unknown (map_saver's three values)
PIXELS = np.array([[254, 254, 0, 205],
                   [254, 0, 254, 254],
                   [205, 254, 254, 254]], dtype=np.uint8)


def write_map(folder, pixels=PIXELS, *, image="m.pgm", yaml_extra="", origin="[0.0, 0.0, 0.0]",
              resolution=0.5, thresholds="occupied_thresh: 0.65\nfree_thresh: 0.196\n",
              negate=0, mode=None, image_bytes=None):
    folder.mkdir(parents=True, exist_ok=True)
    if image_bytes is not None:
        (folder / image).write_bytes(image_bytes)
    elif image is not None and pixels is not None:
        Image.fromarray(pixels).save(folder / image)
    text = (f"image: {image}\nresolution: {resolution}\norigin: {origin}\nnegate: {negate}\n"
            f"{thresholds}" + (f"mode: {mode}\n" if mode else "") + yaml_extra)
    path = folder / "map.yaml"
    path.write_text(text)
    return path


def expected_cells(pixels, negate=False, occ=0.65, free=0.196):
    v = pixels.astype(float)
    p = v / 255 if negate else (255 - v) / 255
    return np.where(p > occ, OCCUPIED_CELL, np.where(p < free, FREE_CELL, UNKNOWN_CELL))


def test_trinary_reading_and_map_frame_coordinates(tmp_path):
    plan = load_plan(write_map(tmp_path, origin="[-1.5, 2.0, 0.0]"))
    assert plan.format == "rosmap" and plan.units == "m"
    assert np.array_equal(plan.raster.cells, expected_cells(PIXELS))
    # pixel (i, j) covers [ox + j r, ox + (j+1) r] x [oy + (h-1-i) r, oy + (h-i) r]
    rr, cc = np.nonzero(PIXELS == 254)
    cells = shapely.union_all([shapely.box(-1.5 + j * 0.5, 2.0 + (2 - i) * 0.5,
                                           -1.5 + (j + 1) * 0.5, 2.0 + (3 - i) * 0.5)
                               for i, j in zip(rr, cc, strict=True)])
    assert plan.free.equals(cells)
    assert plan.area == pytest.approx(8 * 0.25, rel=1e-12)
    assert plan.contains(-1.25, 3.25) and not plan.contains(-0.75, 2.75)  # free / occupied


def test_unknown_cells_block_by_default_and_can_be_read_as_free(tmp_path):
    path = write_map(tmp_path)
    blocked = load_plan(path)
    free = load_plan(path, unknown="free")
    assert free.area - blocked.area == pytest.approx(2 * 0.25)
    assert any("2 unknown pixels" in note and "blocked" in note for note in blocked.notes)
    assert free.raster.unknown == "free"
    info = plan_info(blocked)
    assert info["grid"]["unknown_cells"] == 2 and info["grid"]["occupied_cells"] == 2


def test_negate_swaps_black_and_white(tmp_path):
    plan = load_plan(write_map(tmp_path, 255 - PIXELS, negate=1))
    assert np.array_equal(plan.raster.cells, expected_cells(PIXELS))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(0, 255), min_size=12, max_size=12), st.booleans(),
       st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_thresholds_are_strict_as_in_map_server(values, negate, a, b):
    import tempfile
    from pathlib import Path

    pixels = np.array(values, dtype=np.uint8).reshape(3, 4)
    free_t, occ_t = min(a, b), max(a, b)
    want = expected_cells(pixels, negate, occ_t, free_t)
    with tempfile.TemporaryDirectory() as folder:
        path = write_map(Path(folder), pixels, negate=int(negate),
                         thresholds=f"occupied_thresh: {occ_t!r}\nfree_thresh: {free_t!r}\n")
        if not (want == FREE_CELL).any():
            with pytest.raises(FloorPlanError, match="no free pixel"):
                load_plan(path)
            return
        plan = load_plan(path)
    assert np.array_equal(plan.raster.cells, want)
    assert plan.area == pytest.approx(0.25 * np.count_nonzero(want == FREE_CELL), rel=1e-12)


def test_scale_mode_reads_partial_occupancy_as_unknown(tmp_path):
    plan = load_plan(write_map(tmp_path, mode="scale"))
    assert np.array_equal(plan.raster.cells, expected_cells(PIXELS))


def test_raw_mode_reads_values_as_percent(tmp_path):
    raw = np.array([[0, 0, 100, 255], [0, 100, 0, 50], [255, 0, 0, 10]], dtype=np.uint8)
    plan = load_plan(write_map(tmp_path, raw, mode="raw"))
    want = np.array([[0, 0, 1, 2], [0, 1, 0, 2], [2, 0, 0, 0]])
    assert np.array_equal(plan.raster.cells, want)


def test_yaw_rotates_about_the_lower_left_pixel(tmp_path):
    flat = load_plan(write_map(tmp_path / "a", origin="[2.0, 3.0, 0.0]"))
    turned = load_plan(write_map(tmp_path / "b", origin="[2.0, 3.0, 0.7]"))
    ref = shapely.affinity.rotate(flat.free, 0.7, origin=(2.0, 3.0), use_radians=True)
    assert turned.free.symmetric_difference(ref).area < 1e-12
    assert turned.grid is None and turned.raster.yaw == 0.7
    assert turned.area == pytest.approx(flat.area, rel=1e-12)


def test_p2_p5_and_png_read_the_same(tmp_path):
    h, w = PIXELS.shape
    p2 = f"P2\n# plain\n{w} {h}\n255\n" + "\n".join(" ".join(map(str, r)) for r in PIXELS)
    p5 = f"P5\n{w} {h}\n255\n".encode() + PIXELS.tobytes()
    plans = [load_plan(write_map(tmp_path / "p2", image="m.pgm", image_bytes=p2.encode())),
             load_plan(write_map(tmp_path / "p5", image="m.pgm", image_bytes=p5)),
             load_plan(write_map(tmp_path / "png", image="m.png"))]
    for plan in plans[1:]:
        assert np.array_equal(plan.raster.cells, plans[0].raster.cells)
        assert plan.free.equals(plans[0].free)


def test_colour_image_uses_the_mean_of_its_channels(tmp_path):
    rgb = np.stack([PIXELS, PIXELS, PIXELS], axis=2)
    rgb[0, 0] = (255, 255, 0)  # mean 170: p = 0.333, unknown
    plan = load_plan(write_map(tmp_path, rgb, image="m.png"))
    want = expected_cells(PIXELS)
    want[0, 0] = UNKNOWN_CELL
    assert np.array_equal(plan.raster.cells, want)
    assert any("mean of its R, G, B" in note for note in plan.notes)


def test_missing_thresholds_use_map_saver_defaults_with_a_note(tmp_path):
    plan = load_plan(write_map(tmp_path, thresholds=""))
    assert np.array_equal(plan.raster.cells, expected_cells(PIXELS))
    assert sum("map_saver's" in note for note in plan.notes) == 2


BROKEN = {
    "16-bit PNG": (dict(image="m.png", image_bytes=None, pixels=None), "16-bit"),
    "missing image": (dict(image="absent.pgm", pixels=None), "absent.pgm"),
    "threshold above 1": (dict(thresholds="occupied_thresh: 1.5\nfree_thresh: 0.2\n"),
                          "occupied_thresh"),
    "negative threshold": (dict(thresholds="occupied_thresh: 0.6\nfree_thresh: -0.1\n"),
                           "free_thresh"),
    "free above occupied": (dict(thresholds="occupied_thresh: 0.3\nfree_thresh: 0.5\n"),
                            "exceeds"),
    "zero resolution": (dict(resolution=0), "resolution"),
    "two-number origin": (dict(origin="[1, 2]"), "origin"),
    "unknown mode": (dict(mode="ternary"), "mode"),
    "negate 2": (dict(negate=2), "negate"),
    "PGM header lies (too few bytes)": (
        dict(image_bytes=b"P5\n4 3\n255\n" + bytes(8)), "holds 8 bytes"),
    "PGM header lies (too many bytes)": (
        dict(image_bytes=b"P5\n4 2\n255\n" + PIXELS.tobytes()), "says 4 x 2"),
    "16-bit PGM": (dict(image_bytes=b"P5\n4 3\n65535\n" + bytes(24)), "16-bit"),
    "not an image": (dict(image_bytes=b"hello, I am text"), "cannot read the image"),
}


@pytest.mark.parametrize("case", BROKEN.values(), ids=BROKEN.keys())
def test_broken_maps_are_one_line_exit_2(tmp_path, capsys, case):
    options, expect = case
    if options.get("image") == "m.png" and options.get("pixels", 1) is None:
        Image.fromarray(PIXELS.astype(np.uint16) * 200).save(tmp_path / "m.png")
    path = write_map(tmp_path, **options)
    with pytest.raises(FloorPlanError, match=expect):
        load_plan(path)
    out = tmp_path / "out.png"
    assert main(["plot", str(path), "-o", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err.count("\n") == 1
    assert "map.yaml" in captured.err and expect.split()[0] in captured.err
    assert not out.exists()


@pytest.mark.parametrize("text,expect", [
    ("image: m.pgm\nresolution: [0.5\n", "not valid YAML at line"),
    ("- just\n- a list\n", "no 'image:' key"),
    ("image: m.pgm\norigin: [0, 0, 0]\n", "no 'resolution'"),
    ("image: ''\nresolution: 1\norigin: [0, 0, 0]\n", "'image' must name"),
])
def test_bad_yaml_headers(tmp_path, text, expect):
    (tmp_path / "map.yaml").write_text(text)
    with pytest.raises(FloorPlanError, match=expect):
        load_plan(tmp_path / "map.yaml")


def test_a_bare_image_points_to_its_yaml(tmp_path):
    Image.fromarray(PIXELS).save(tmp_path / "m.pgm")
    with pytest.raises(FloorPlanError, match="YAML"):
        load_plan(tmp_path / "m.pgm")


def test_unknown_option_is_for_occupancy_maps_only(capsys):
    from roadmap_stealth.loaders import bundled_map

    assert main(["info", str(bundled_map("grid_10x10")), "--unknown", "free"]) == 2
    assert "occupancy maps" in capsys.readouterr().err


def test_info_json_of_a_synthetic_map(tmp_path, capsys):
    import json

    path = write_map(tmp_path, origin="[-1.0, -2.0, 0.0]")
    assert main(["info", str(path), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["format"] == "rosmap" and doc["units"] == "m" and doc["crs"] is None
    assert doc["free_area"] == pytest.approx(2.0)
    assert doc["bounds"] == pytest.approx([-1.0, -2.0, 1.0, -0.5])
    assert doc["grid"]["cell_size"] == 0.5 and doc["grid"]["rows"] == 3
    assert math.isclose(doc["grid"]["free_cells"] * 0.25, doc["free_area"])
