"""Every kind of page (solve, simulate, plot, sweep) in a real headless Chromium, offline.

Each page is made by the command line, opened from file://, played and stepped; the test reads
back the step counter and the number of seen-region polygons drawn, toggles the roadmap, moves
the slider, presses keys, takes a screenshot, and fails on any request that is not ``file:`` or
``data:``. The time to open each page is recorded (``viewer_open_seconds``) and printed in the
run's summary; nothing is asserted about it. Without Chromium the tests skip, unless the
environment variable CI is set: there they fail.
"""

from __future__ import annotations

import io
import os
import time
from pathlib import Path

import pytest
from browser import Browser, missing, outside_requests

from roadmap_stealth.loaders import bundled_map

OFFICE = str(bundled_map("office.geojson"))
GRID = str(bundled_map("paper_25x15.txt"))
WRLD = str(Path(__file__).parent / "data/real/wrld/westport-house-floor-1.geojson")

#: argv of each kind of page ({out}: the page, {dir}: a folder).
PAGES = {
    "solve": ["solve", GRID, "--agent", "12.5,8.5", "--guard", "3.5,3.5", "-T", "6", "-P", "3",
              "-o", "{out}"],
    # two guards with their own ranges (brute force solves teams)
    "solve-team": ["solve", GRID, "--agent", "2,2", "--guard", "25,15", "--guard", "6,4",
                   "-T", "3", "-P", "3", "--method", "bruteforce", "--no-policy",
                   "--guard-range", "5", "--guard-range", "8", "-o", "{out}"],
    "simulate": ["simulate", OFFICE, "--agent", "2,2", "--guard", "25,15", "--steps", "12",
                 "-H", "2", "-P", "5", "--planner", "mcts", "--iterations", "200",
                 "--guard-policy", "chase", "--seed", "0", "-o", "{out}"],
    "plot": ["plot", WRLD, "--graph", "medial-axis", "--at", "-2.9782987,56.4600599",
             "--at", "-2.97845,56.46012", "--at", "-2.97815,56.46022", "-o", "{out}"],
    "sweep": ["sweep", GRID, "--agent", "12.5,8.5", "-T", "3", "-P", "5", "--candidates", "12",
              "--workers", "1", "--no-progress", "-o", "{dir}"],
}


@pytest.fixture(scope="module")
def browser():
    reason = missing()
    if reason:
        if os.environ.get("CI"):
            pytest.fail(f"CI is set but the browser tests cannot run: {reason}")
        pytest.skip(reason)
    b = Browser()
    yield b
    b.close()


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    from roadmap_stealth.cli import main

    folder = tmp_path_factory.mktemp("pages")
    out = {}
    for kind, argv in PAGES.items():
        page = folder / f"{kind}.html"
        argv = [a.format(out=page, dir=folder / kind) for a in argv]
        assert main(argv) == 0, kind
        out[kind] = folder / kind / "sweep.html" if kind == "sweep" else page
    return out


def state(b: Browser) -> dict:
    return b.driver.execute_script("""
        var v = window.roadmapStealthViewer;
        return {step: v.step(), count: v.count,
                counter: document.getElementById('counter').textContent,
                seen: +document.getElementById('seen').getAttribute('data-shown'),
                roadmap: document.getElementById('roadmap').getAttribute('display'),
                area: document.getElementById('stat-area').textContent};""")


def not_blank(png: bytes) -> int:
    """How many distinct colours a screenshot has (a blank page has one or two)."""
    from PIL import Image

    return len(Image.open(io.BytesIO(png)).convert("RGB").getcolors(1 << 24) or [])


def screenshot_folder(tmp_path: Path) -> Path:
    """Where screenshots go: ``VIEWER_SCREENSHOTS`` if set (to look at them), else tmp."""
    folder = Path(os.environ.get("VIEWER_SCREENSHOTS") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)
    return folder


@pytest.mark.parametrize("kind", list(PAGES))
def test_page_opens_plays_and_responds_offline(browser, pages, kind, tmp_path,
                                               record_property):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
    from selenium.webdriver.support.ui import WebDriverWait

    started = time.perf_counter()
    browser.open(pages[kind])
    WebDriverWait(browser.driver, 10).until(
        lambda d: d.execute_script("return !!window.roadmapStealthViewer"))
    opened = time.perf_counter() - started
    loaded = browser.driver.execute_script(
        "var n = performance.getEntriesByType('navigation')[0]; return n.loadEventEnd;")
    record_property("viewer_open_seconds",
                    f"{kind}: {opened:.3f} s until ready, load event at {loaded / 1000:.3f} s")
    assert browser.errors() == []
    first = state(browser)
    assert first["count"] >= 3, first
    # play from the start: the counter and the drawn seen region advance
    browser.driver.find_element(By.ID, "first").click()
    start = state(browser)
    assert start["step"] == 0
    browser.driver.find_element(By.ID, "play").click()
    WebDriverWait(browser.driver, 10).until(lambda d: state(browser)["step"] >= 2)
    browser.driver.execute_script("window.roadmapStealthViewer.stop()")  # no race with the end
    played = state(browser)
    assert played["counter"] != start["counter"]
    assert played["seen"] > start["seen"], (start, played)
    # the same button pauses: pressed twice from the start (in one script, so that no tick of
    # the player falls between the presses), the counter stays put
    browser.driver.find_element(By.ID, "first").click()
    pressed = browser.driver.execute_script("""var b = document.getElementById('play');
        b.click(); var playing = b.getAttribute('aria-pressed'); b.click();
        return [playing, b.getAttribute('aria-pressed')];""")
    assert pressed == ["true", "false"]
    paused = state(browser)
    time.sleep(1.0)
    assert state(browser)["step"] == paused["step"] == 0
    # the slider
    browser.driver.execute_script("""var s = document.getElementById('slider');
        s.value = 1; s.dispatchEvent(new Event('input'));""")
    assert state(browser)["step"] == 1
    # keys: right arrow steps forward, r toggles the roadmap
    body = browser.driver.find_element(By.TAG_NAME, "body")
    body.send_keys(Keys.ARROW_RIGHT)
    assert state(browser)["step"] == 2
    assert state(browser)["roadmap"] == "inline"
    browser.driver.find_element(By.ID, "roadmap-toggle").click()
    assert state(browser)["roadmap"] == "none"
    body.send_keys("r")
    assert state(browser)["roadmap"] == "inline"
    # space plays and pauses (two key presses in one script, as above)
    assert browser.driver.execute_script("""var b = document.getElementById('play'), out = [];
        document.activeElement.blur();
        for (var k = 0; k < 2; k++) {
          document.body.dispatchEvent(new KeyboardEvent('keydown', {key: ' ', bubbles: true}));
          out.push(b.getAttribute('aria-pressed'));
        }
        return out;""") == ["true", "false"]
    png = browser.driver.get_screenshot_as_png()
    (screenshot_folder(tmp_path) / f"{kind}.png").write_bytes(png)
    assert not_blank(png) > 50
    assert outside_requests(browser.requests()) == []


def test_a_team_solve_shows_every_guard_and_its_region(browser, pages):
    """Each guard of a team: its token at its node of the step, its trail, its visibility
    region of that step, a legend row; the step's detection names the guards that see."""
    browser.open(pages["solve-team"])
    scene = browser.driver.execute_script("return window.roadmapStealthViewer.scene")
    assert [g["name"] for g in scene["guards"]] == ["guard 1", "guard 2"]
    for step in range(scene["steps"]["count"]):
        drawn = browser.driver.execute_script(f"""
            window.roadmapStealthViewer.show({step});
            var regions = document.querySelectorAll('#guard-regions path');
            var out = {{regions: [], trails: [], now:
                        document.getElementById('stat-now').textContent}};
            regions.forEach(function (r) {{ out.regions.push(r.getAttribute('d')); }});
            document.querySelectorAll('#trails polyline').forEach(function (p) {{
              out.trails.push([p.getAttribute('data-player'), p.getAttribute('points')]); }});
            return out;""")
        for k, guard in enumerate(scene["guards"]):
            region = guard["regions"][step]
            assert region >= 0 and drawn["regions"][k], (step, k)
            trail = dict(drawn["trails"])[guard["name"]].split()
            assert len(trail) == step + 1  # its path so far, one point per step
        by = [scene["guards"][g]["name"] for g in scene["steps"]["detected_by"][step]]
        assert drawn["now"] == ("detected by " + ", ".join(by) if by else "not detected")
    # the two guards' regions differ (their own positions and ranges)
    assert scene["guards"][0]["regions"] != scene["guards"][1]["regions"]
    legend = browser.driver.find_element("id", "legend").text
    assert "guard 1 (visibility region" in legend and "guard 2 (visibility region" in legend
    assert browser.errors() == [] and outside_requests(browser.requests()) == []


def test_the_request_check_catches_a_fetch(browser, tmp_path):
    """The check above can fail: a page that asks the network for something is caught."""
    page = tmp_path / "leaky.html"
    page.write_text("<!DOCTYPE html><img src='http://127.0.0.1:9/x.png'>"
                    "<script>fetch('http://127.0.0.1:9/y').catch(function () {});</script>")
    browser.open(page)
    time.sleep(0.5)
    leaked = outside_requests(browser.requests())
    assert any("127.0.0.1:9" in u for u in leaked), leaked


def test_a_hostile_plan_name_is_shown_as_text(browser, tmp_path):
    from dataclasses import replace

    from roadmap_stealth import load_plan
    from roadmap_stealth.viewer import plan_scene, write_page

    hostile = "</script><script>document.title='owned'</script><img src=x onerror=alert(1)>"
    plan = replace(load_plan(OFFICE), name=hostile, notes=(hostile,))
    page = write_page(tmp_path / f"{'x' * 3}.html", plan_scene(plan))
    browser.open(page)
    assert browser.driver.title == hostile
    assert browser.driver.execute_script("return document.scripts.length") == 2
    assert browser.driver.execute_script(
        "return document.querySelectorAll('img').length") == 0
    assert browser.errors() == []


def test_cursor_shows_lonlat_and_sweep_cells_their_value(browser, pages):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    browser.open(pages["plot"])  # a geographic plan
    ActionChains(browser.driver).move_to_element(
        browser.driver.find_element(By.ID, "view")).perform()
    text = browser.driver.find_element(By.ID, "cursor").text
    assert text.startswith("lon -2.978") and "lat 56.460" in text, text
    browser.open(pages["sweep"])
    view = browser.driver.find_element(By.ID, "view")
    # the pointer on the first candidate's own point (inside its cell), as offsets from the
    # drawing's centre
    dx, dy = browser.driver.execute_script("""
        var S = window.roadmapStealthViewer.scene, v = document.getElementById('view');
        var i = S.sweep.cells[0].at, p = v.createSVGPoint();
        p.x = S.pts[2 * i]; p.y = S.pts[2 * i + 1];
        var c = p.matrixTransform(v.getScreenCTM()), r = v.getBoundingClientRect();
        return [c.x - (r.left + r.width / 2), c.y - (r.top + r.height / 2)];""")
    ActionChains(browser.driver).move_to_element_with_offset(view, int(dx), int(dy)).perform()
    tip = browser.driver.find_element(By.ID, "tip")
    assert tip.is_displayed() and "value" in tip.text, tip.text
    assert outside_requests(browser.requests()) == []


def test_a_missing_browser_is_named(monkeypatch, tmp_path):
    """Without Chromium the reason names what to install (the fixture above skips with it, or
    fails with it when CI is set)."""
    import browser as module

    monkeypatch.setattr(module, "CHROMIUM", str(tmp_path / "chromium"))
    reason = module.missing()
    assert reason and "chromium" in reason and "apt-get install" in reason
