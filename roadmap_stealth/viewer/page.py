"""The interactive page: one self-contained HTML file per scene.

Script, styles and geometry are inline; a Content-Security-Policy forbids fetching anything, so
the page works offline and cannot leak. The scene goes in as JSON inside a
``<script type="application/json">`` element, with ``<``, ``>``, ``&`` and U+2028/U+2029 escaped:
no file name or note can close the element or start markup, and the script reads it with
``JSON.parse`` and writes every string with ``textContent``.
"""

from __future__ import annotations

import json
import os
from importlib import resources
from typing import Any

from ..atomic import atomic_write

#: Allows only what is inline: nothing is fetched, not even a favicon.
CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
       "img-src data:; base-uri 'none'; form-action 'none'")

_BODY = """<header><h1 id="title"></h1><div id="subtitle"></div></header>
<main>
<div id="drawing">
<svg id="view" xmlns="http://www.w3.org/2000/svg" role="img" aria-label="floor plan"></svg>
<div class="controls">
<button id="first" title="first step (Home)">|&lt;</button>
<button id="back" title="step back (left arrow)">&lt;</button>
<button id="play" aria-pressed="false" title="play / pause (space)">Play</button>
<button id="forward" title="step forward (right arrow)">&gt;</button>
<button id="last" title="last step (End)">&gt;|</button>
<input id="slider" type="range" min="0" max="0" value="0" aria-label="step">
<span id="counter"></span>
<label id="roadmap-control"><input id="roadmap-toggle" type="checkbox" checked> roadmap (r)</label>
</div>
<div id="cursor"></div>
<div class="keys">keys: space play/pause, left/right step, Home/End, r roadmap</div>
</div>
<aside>
<section id="stats"><h2>At this step</h2><dl>
<dt>area seen</dt><dd id="stat-area"></dd>
<dt class="game">detections</dt><dd class="game" id="stat-detections"></dd>
<dt class="game">value</dt><dd class="game" id="stat-value"></dd>
<dt class="game">now</dt><dd class="game" id="stat-now"></dd></dl></section>
<section id="result"><h2>Result</h2><dl id="summary"></dl></section>
<section id="heat-legend" hidden><h2>Value per candidate</h2><div class="bar"></div>
<div class="ends"><span class="low"></span><span class="high"></span></div></section>
<section><h2>Legend</h2><ul id="legend"></ul></section>
<section><h2>Notes</h2><ul id="notes"></ul></section>
</aside>
</main>
<div id="tip" hidden></div>
"""

_ESCAPES = {"<": "\\u003c", ">": "\\u003e", "&": "\\u0026", "\u2028": "\\u2028",
            "\u2029": "\\u2029"}


def embed_json(data: Any) -> str:
    """``data`` as compact JSON safe inside a ``<script>`` element (see the module's note);
    non-finite numbers are refused, since JSON has none."""
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"), allow_nan=False)
    return "".join(_ESCAPES.get(ch, ch) for ch in text) if any(
        ch in text for ch in _ESCAPES) else text


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


def page_html(scene: dict[str, Any]) -> str:
    """The whole page of ``scene``, as text."""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
            f"<meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
            "<title>roadmap-stealth viewer</title>\n"
            f"<style>\n{_asset('viewer.css')}</style>\n</head><body>\n{_BODY}"
            f"<script type=\"application/json\" id=\"scene-data\">{embed_json(scene)}</script>\n"
            f"<script>\n{_asset('viewer.js')}</script>\n</body></html>\n")


def write_page(path: str | os.PathLike[str], scene: dict[str, Any]) -> str:
    """Write the page of ``scene`` to ``path`` atomically; returns the path."""
    with atomic_write(path, encoding="utf-8", newline="\n") as fh:
        fh.write(page_html(scene))
    return os.fspath(path)
