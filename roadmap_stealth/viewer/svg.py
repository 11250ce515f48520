"""A scene drawn as one static SVG (pure text, no matplotlib): the notebook pictures.

Draws what the page draws at one step (the last by default): walls, motion-only obstacles, a
sweep's heat map, the roadmap, the seen region, each guard's region, the trails, detections and
the players; a caption line above. Every string is XML-escaped.
"""

from __future__ import annotations

from html import escape
from typing import Any

#: Largest width and height of the picture in pixels (the plan's aspect is kept).
WIDTH, HEIGHT = 640, 520


def scene_svg(scene: dict[str, Any], step: int | None = None, width: int = WIDTH) -> str:
    """The SVG text of ``scene`` after ``step`` (None: the last step)."""
    pts = scene["pts"]
    w, h = scene["size"]
    unit = max(w, h) / 700
    band = 28 * unit
    steps = scene["steps"]
    last = steps["count"] - 1 if steps else 0
    t = last if step is None else max(0, min(last, step))

    def xy(i: int) -> str:
        return f"{pts[2 * i]} {pts[2 * i + 1]}"

    def rings(rs: list[list[int]]) -> str:
        return "".join("M" + "L".join(xy(i) for i in ring) + "Z" for ring in rs)

    def region(i: int) -> str:
        return rings(scene["regions"][i]) if i >= 0 else ""

    out = [f'<rect x="0" y="0" width="{w}" height="{h}" fill="#3b3b3b"/>',
           f'<path d="{rings(scene["plan"]["free"])}" fill="#f7f5ef" fill-rule="evenodd"/>']
    if scene["plan"]["see_through"]:
        out.append(f'<path d="{rings(scene["plan"]["see_through"])}" fill="#5fa8d3" '
                   'fill-rule="evenodd"/>')
    if scene["sweep"]:
        for cell in scene["sweep"]["cells"]:
            stroke = f' stroke="#fff" stroke-width="{2.5 * unit}"' if cell["best"] else ""
            out.append(f'<path d="{region(cell["region"])}" fill="{cell["color"]}" '
                       f'fill-rule="evenodd"{stroke}/>')
    out += _roadmap(scene, xy, unit)
    agent = scene["agent"]
    seen = list(scene["base_seen"]) + (list(agent["regions"][: t + 1]) if agent else [])
    shown = [r for k, r in enumerate(seen) if r >= 0 and r not in seen[:k]]
    if shown:
        paths = "".join(f'<path d="{region(r)}" fill-rule="evenodd"/>' for r in shown)
        out.append(f'<g fill="{scene["colors"]["agent"]}" opacity="0.3">{paths}</g>')
    colors = scene["colors"]
    tracks = [(g, colors["guards"][k % len(colors["guards"])], "square")
              for k, g in enumerate(scene["guards"])]
    if agent:
        tracks.append((agent, colors["agent"], "circle"))
    for track, color, _ in tracks:
        k = min(t, len(track["path"]) - 1)
        if track is not agent and track["regions"][k] >= 0:
            out.append(f'<path d="{region(track["regions"][k])}" fill="{color}" '
                       'fill-opacity="0.16" fill-rule="evenodd"/>')
    for track, color, shape in tracks:
        k = min(t, len(track["path"]) - 1)
        line = " ".join(f"{pts[2 * i]},{pts[2 * i + 1]}" for i in track["path"][: k + 1])
        out.append(f'<polyline points="{line}" fill="none" stroke="{color}" '
                   f'stroke-width="{2 * unit}" stroke-linejoin="round"/>')
        out.append(_token(pts, track["path"][k], color, shape, unit, escape(track["name"])))
    if steps and agent:
        out += _detections(steps, agent, pts, t, unit)
    caption = escape(_caption(scene, t))
    width = min(width, round(HEIGHT * w / (h + band)))
    height = round(width * (h + band) / max(w, 1))
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
            f'viewBox="0 {-band:.0f} {w} {h + band:.0f}"><title>{escape(scene["title"])}'
            f'</title><rect x="0" y="{-band:.0f}" width="{w}" height="{band:.0f}" '
            f'fill="#fff"/><text x="{4 * unit:.0f}" y="{-band * 0.3:.0f}" '
            f'font-family="sans-serif" font-size="{band * 0.55:.0f}">{caption}</text>'
            + "".join(out) + "</svg>")


def _roadmap(scene: dict[str, Any], xy: Any, unit: float) -> list[str]:
    roadmap = scene["roadmap"]
    if not roadmap:
        return []
    nodes, edges = roadmap["nodes"], roadmap["edges"]
    lines = "".join(f"M{xy(nodes[edges[e]])}L{xy(nodes[edges[e + 1]])}"
                    for e in range(0, len(edges) - 1, 2))
    dots = "".join(f"M{xy(v)}l0 0" for v in nodes)
    size = (2 if len(nodes) > 2000 else 3.5) * unit
    return [f'<path d="{lines}" stroke="#4a78b0" stroke-opacity="0.55" '
            f'stroke-width="{0.7 * unit}" fill="none"/>',
            f'<path d="{dots}" stroke="#4a78b0" stroke-width="{size}" '
            'stroke-linecap="round"/>']


def _token(pts: list[int], i: int, color: str, shape: str, unit: float, name: str) -> str:
    x, y = pts[2 * i], pts[2 * i + 1]
    if shape == "circle":
        return (f'<circle cx="{x}" cy="{y}" r="{6 * unit}" fill="{color}" stroke="#000" '
                f'stroke-width="{unit}"><title>{name}</title></circle>')
    s = 5.5 * unit
    return (f'<rect x="{x - s}" y="{y - s}" width="{2 * s}" height="{2 * s}" fill="{color}" '
            f'stroke="#000" stroke-width="{unit}"><title>{name}</title></rect>')


def _detections(steps: dict[str, Any], agent: dict[str, Any], pts: list[int], t: int,
                unit: float) -> list[str]:
    out, s = [], 7 * unit
    for step, by in enumerate(steps["detected_by"][: t + 1]):
        if by:
            i = agent["path"][step]
            x, y = pts[2 * i], pts[2 * i + 1]
            out.append(f'<path d="M{x - s} {y - s}L{x + s} {y + s}M{x - s} {y + s}L{x + s} '
                       f'{y - s}" stroke="#000" stroke-width="{2.5 * unit}"/>')
    return out


def _caption(scene: dict[str, Any], t: int) -> str:
    steps = scene["steps"]
    parts = [scene["title"]]
    if steps:
        area, det, value = (steps[k][t] for k in ("area", "detections", "value"))
        if scene["kind"] != "plot":
            parts.append(f"step {t}: area {_short(area)}, {det} detections, "
                         f"value {_short(value)}")
        else:
            parts.append(f"{t + 1} viewpoints: area {_short(area)}")
    return " — ".join(parts)


def _short(v: float | None) -> str:
    return "unknown" if v is None else f"{v:.4g}"
