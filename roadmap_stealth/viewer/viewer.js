// The roadmap-stealth viewer: draws one scene (embedded as JSON) as SVG and plays it step by
// step. Self-contained: no library, no font, nothing fetched. Every string from the scene is set
// with textContent or as an attribute value, never parsed as markup.
(function () {
  "use strict";
  var S = JSON.parse(document.getElementById("scene-data").textContent);
  var NS = "http://www.w3.org/2000/svg";
  var P = S.pts;
  var W = S.size[0], H = S.size[1];
  var unit = Math.max(W, H) / 700;  // about one screen pixel, in scene units
  var steps = S.steps ? S.steps.count : 0;
  var last = Math.max(steps - 1, 0);
  var t = last;
  var timer = null;

  function $(id) { return document.getElementById(id); }
  function el(tag, attrs, parent) {
    var e = document.createElementNS(NS, tag);
    for (var k in attrs) { if (Object.prototype.hasOwnProperty.call(attrs, k)) e.setAttribute(k, attrs[k]); }
    if (parent) parent.appendChild(e);
    return e;
  }
  function text(node, value) { node.textContent = value; return node; }
  function xy(i) { return P[2 * i] + " " + P[2 * i + 1]; }
  function ringsPath(rings) {
    var d = "";
    for (var r = 0; r < rings.length; r++) {
      var ring = rings[r];
      d += "M" + xy(ring[0]);
      for (var k = 1; k < ring.length; k++) d += "L" + xy(ring[k]);
      d += "Z";
    }
    return d;
  }
  var regionPaths = [];
  function regionPath(i) {
    if (i < 0) return "";
    if (regionPaths[i] === undefined) regionPaths[i] = ringsPath(S.regions[i]);
    return regionPaths[i];
  }
  function fmt(v) {
    if (v === null || v === undefined) return "unknown";
    return (Math.abs(v) >= 1e5 || Math.abs(v) < 1e-3 && v !== 0) ? v.toExponential(4) : String(+v.toFixed(3));
  }

  // ----- the drawing ---------------------------------------------------------------------
  var svg = $("view");
  svg.setAttribute("viewBox", "0 0 " + W + " " + H);
  el("rect", {x: 0, y: 0, width: W, height: H, fill: "#3b3b3b"}, svg);
  el("path", {d: ringsPath(S.plan.free), fill: "#f7f5ef", "fill-rule": "evenodd",
              stroke: "#3b3b3b", "stroke-width": 0.8, "vector-effect": "non-scaling-stroke"}, svg);
  if (S.plan.see_through) {
    el("path", {d: ringsPath(S.plan.see_through), fill: "#5fa8d3", "fill-rule": "evenodd",
                id: "see-through"}, svg);
  }
  var heat = el("g", {id: "heat"}, svg);
  // the overlays let the pointer through to the heat map's cells below
  var roadmap = el("g", {id: "roadmap", "pointer-events": "none"}, svg);
  var seen = el("g", {id: "seen", fill: S.colors.agent, opacity: 0.3, "pointer-events": "none"}, svg);
  var guardLayer = el("g", {id: "guard-regions", opacity: 0.16, "pointer-events": "none"}, svg);
  var trails = el("g", {id: "trails", fill: "none", "stroke-width": 2.2 * unit, "pointer-events": "none",
                        "stroke-linejoin": "round", "stroke-linecap": "round"}, svg);
  var routes = el("g", {id: "routes", fill: "none", "stroke-width": 1.4 * unit,
                        "stroke-dasharray": (2 * unit) + " " + (3 * unit), "pointer-events": "none"}, svg);
  var marks = el("g", {id: "detections", stroke: "#000", "stroke-width": 2.5 * unit, fill: "none"}, svg);
  var chases = el("g", {id: "chases", "pointer-events": "none"}, svg);
  var tokens = el("g", {id: "players"}, svg);

  function guardColor(k) { return S.colors.guards[k % S.colors.guards.length]; }

  if (S.roadmap) {
    var rm = S.roadmap, nodes = rm.nodes, d = "";
    for (var e = 0; e + 1 < rm.edges.length; e += 2) {
      d += "M" + xy(nodes[rm.edges[e]]) + "L" + xy(nodes[rm.edges[e + 1]]);
    }
    el("path", {d: d, stroke: "#4a78b0", "stroke-opacity": 0.55, "stroke-width": 0.7,
                "vector-effect": "non-scaling-stroke", fill: "none"}, roadmap);
    var dots = "";
    for (var n = 0; n < nodes.length; n++) dots += "M" + xy(nodes[n]) + "l0 0";
    el("path", {d: dots, stroke: "#4a78b0", "stroke-width": nodes.length > 2000 ? 2 : 3.5,
                "stroke-linecap": "round", "vector-effect": "non-scaling-stroke"}, roadmap);
  }

  // the seen region: one path per region, shown from the step its node is first visited (the
  // group's opacity makes overlaps one flat colour: the union)
  var seenPaths = [];
  function addSeen(region, from) {
    if (region < 0) return;
    for (var k = 0; k < seenPaths.length; k++) if (seenPaths[k].region === region) return;
    var p = el("path", {d: regionPath(region), "fill-rule": "evenodd"}, seen);
    seenPaths.push({region: region, from: from, node: p});
  }
  S.base_seen.forEach(function (r) { addSeen(r, 0); });
  if (S.agent) S.agent.regions.forEach(function (r, k) { addSeen(r, k); });

  var players = [];
  function addPlayer(track, color, shape, k) {
    // viewpoints of a plot are not a walk: no trail between them
    var trail = el("polyline", {stroke: S.kind === "plot" ? "none" : color, "data-player": track.name}, trails);
    var token = shape === "circle"
      ? el("circle", {r: 6 * unit, fill: color, stroke: "#000", "stroke-width": unit}, tokens)
      : el("rect", {width: 11 * unit, height: 11 * unit, fill: color, stroke: "#000",
                    "stroke-width": unit}, tokens);
    var region = null;
    if (k !== null) region = el("path", {fill: color, "fill-rule": "evenodd", "data-guard": k}, guardLayer);
    text(el("title", {}, token), track.name);
    players.push({track: track, trail: trail, token: token, region: region, shape: shape});
  }
  S.guards.forEach(function (g, k) { addPlayer(g, guardColor(k), "square", k); });
  // a patrolling guard's cyclic route, dotted; an alert guard's chase target, a star joined
  // to the guard by a dashed line (shown at the steps it chases)
  var chaseMarks = [];
  S.guards.forEach(function (g, k) {
    if (g.route) {
      var pts = g.route.concat([g.route[0]]).map(function (i) { return P[2 * i] + "," + P[2 * i + 1]; });
      el("polyline", {points: pts.join(" "), stroke: guardColor(k), "data-guard": k}, routes);
    }
    if (g.chase) {
      var line = el("line", {stroke: guardColor(k), "stroke-width": 1.6 * unit,
                             "stroke-dasharray": (4 * unit) + " " + (3 * unit), "data-guard": k}, chases);
      var star = el("path", {fill: guardColor(k), stroke: "#000", "stroke-width": 0.8 * unit,
                             "fill-opacity": 0.8,
                             "data-guard": k}, chases);
      text(el("title", {}, star), g.name + " chases the agent to where it last detected it");
      chaseMarks.push({guard: g, line: line, star: star});
    }
  });
  function starPath(x, y, r) {
    var d = "";
    for (var k = 0; k < 10; k++) {
      var a = Math.PI / 2 + k * Math.PI / 5, q = k % 2 ? r * 0.45 : r;
      d += (k ? "L" : "M") + (x + q * Math.cos(a)) + " " + (y - q * Math.sin(a));
    }
    return d + "Z";
  }
  if (S.agent) addPlayer(S.agent, S.colors.agent, "circle", null);

  var detectionMarks = [];
  if (S.steps && S.agent) {
    S.steps.detected_by.forEach(function (by, step) {
      if (!by.length) return;
      var i = S.agent.path[step], x = P[2 * i], y = P[2 * i + 1], s = 7 * unit;
      var m = el("path", {d: "M" + (x - s) + " " + (y - s) + "L" + (x + s) + " " + (y + s) +
                             "M" + (x - s) + " " + (y + s) + "L" + (x + s) + " " + (y - s),
                          "data-step": step}, marks);
      var who = by.map(function (g) { return S.guards[g] ? S.guards[g].name : "guard"; });
      text(el("title", {}, m), "detected at step " + step + " by " + who.join(", "));
      var label = text(el("text", {x: x + s * 1.2, y: y - s * 1.2, "font-size": 11 * unit,
                                   "font-family": "sans-serif", fill: "#000", stroke: "none"}, marks),
                       "t=" + step);
      detectionMarks.push({step: step, node: m, label: label});
    });
  }

  // ----- the sweep's heat map --------------------------------------------------------------
  var tip = $("tip");
  if (S.sweep) {
    S.sweep.cells.forEach(function (c, k) {
      var p = el("path", {d: regionPath(c.region), fill: c.color, "fill-rule": "evenodd",
                          "data-cell": k, stroke: c.best ? "#fff" : "none",
                          "stroke-width": c.best ? 2.5 : 0, "vector-effect": "non-scaling-stroke"}, heat);
      p.addEventListener("mousemove", function (ev) { showCell(c, ev); });
      p.addEventListener("mouseleave", function () { tip.hidden = true; });
    });
    if (S.sweep.fixed.at !== null) {
      var f = S.sweep.fixed.at;
      var star = el("circle", {cx: P[2 * f], cy: P[2 * f + 1], r: 8 * unit, stroke: "#000",
                               "stroke-width": unit, fill: S.sweep.fixed.player === "agent" ? S.colors.agent : guardColor(0)}, heat);
      text(el("title", {}, star), "fixed " + S.sweep.fixed.player + " (node " + S.sweep.fixed.node + ")");
    }
    (S.sweep.marks || []).forEach(function (m) {
      var x = P[2 * m.at], y = P[2 * m.at + 1], s = 6 * unit;
      var d = m.kind === "post"
        ? "M" + x + " " + (y - s) + "L" + (x + s) + " " + y + "L" + x + " " + (y + s) + "L" + (x - s) + " " + y + "Z"
        : "M" + (x - s) + " " + (y - s) + "H" + (x + s) + "V" + (y + s) + "H" + (x - s) + "Z";
      var shape = el("path", {d: d, stroke: "#000", "stroke-width": unit,
                              fill: m.kind === "post" ? "#ff9f1c" : guardColor(m.k)}, heat);
      text(el("title", {}, shape), m.title);
      text(el("text", {x: x + s * 1.2, y: y - s * 1.2, "font-size": 11 * unit, "font-family": "sans-serif",
                       fill: "#000", stroke: "none"}, heat), (m.kind === "post" ? "" : "G") + (m.k + 1));
    });
  }
  function showCell(c, ev) {
    text(tip, (S.sweep.vary === "guard" ? "guard post" : "agent start") + " node " + c.node +
         ": value " + fmt(c.value) + " (area " + fmt(c.area) + ", " + fmt(c.detections) +
         " detections" + (c.optimal ? "" : ", not proven optimal") + ")" + (c.best ? " — best" : ""));
    tip.hidden = false;
    tip.style.left = (ev.clientX + 14) + "px";
    tip.style.top = (ev.clientY + 10) + "px";
  }

  // ----- one step ----------------------------------------------------------------------------
  function pointsUpTo(path, step) {
    var out = [];
    for (var k = 0; k <= step && k < path.length; k++) out.push(P[2 * path[k]] + "," + P[2 * path[k] + 1]);
    return out.join(" ");
  }
  function show(step) {
    t = Math.max(0, Math.min(last, step));
    var shown = 0;
    seenPaths.forEach(function (s) {
      var on = s.from <= t;
      s.node.setAttribute("display", on ? "inline" : "none");
      if (on) shown++;
    });
    seen.setAttribute("data-shown", shown);
    players.forEach(function (p) {
      var path = p.track.path, k = Math.min(t, path.length - 1), i = path[k];
      p.trail.setAttribute("points", pointsUpTo(path, k));
      var x = P[2 * i], y = P[2 * i + 1];
      if (p.shape === "circle") { p.token.setAttribute("cx", x); p.token.setAttribute("cy", y); }
      else { p.token.setAttribute("x", x - 5.5 * unit); p.token.setAttribute("y", y - 5.5 * unit); }
      if (p.region) p.region.setAttribute("d", regionPath(p.track.regions[k]));
    });
    chaseMarks.forEach(function (c) {
      var at = c.guard.chase[Math.min(t, c.guard.chase.length - 1)];
      var on = at !== null && at !== undefined;
      c.line.setAttribute("display", on ? "inline" : "none");
      c.star.setAttribute("display", on ? "inline" : "none");
      if (!on) return;
      var path = c.guard.path, i = path[Math.min(t, path.length - 1)];
      var x = P[2 * at], y = P[2 * at + 1];
      c.line.setAttribute("x1", P[2 * i]); c.line.setAttribute("y1", P[2 * i + 1]);
      c.line.setAttribute("x2", x); c.line.setAttribute("y2", y);
      c.star.setAttribute("d", starPath(x, y, 12 * unit));
    });
    detectionMarks.forEach(function (m) {
      var on = m.step <= t ? "inline" : "none";
      m.node.setAttribute("display", on); m.label.setAttribute("display", on);
    });
    $("slider").value = t;
    text($("counter"), !steps ? "no steps" : S.kind === "plot"
      ? "viewpoint " + (t + 1) + " / " + steps : "step " + t + " / " + last);
    if (S.steps) {
      text($("stat-area"), fmt(S.steps.area[t]));
      text($("stat-detections"), String(S.steps.detections[t]));
      text($("stat-value"), fmt(S.steps.value[t]));
      var by = S.steps.detected_by[t].map(function (g) { return S.guards[g] ? S.guards[g].name : "guard"; });
      text($("stat-now"), by.length ? "detected by " + by.join(", ") : "not detected");
    }
  }
  function play() {
    if (timer !== null) { stop(); return; }
    if (t >= last) show(0);
    timer = setInterval(function () { if (t >= last) stop(); else show(t + 1); }, 350);
    text($("play"), "Pause"); $("play").setAttribute("aria-pressed", "true");
  }
  function stop() {
    if (timer !== null) clearInterval(timer);
    timer = null;
    text($("play"), "Play"); $("play").setAttribute("aria-pressed", "false");
  }
  function toggleRoadmap(on) {
    roadmap.setAttribute("display", on ? "inline" : "none");
    $("roadmap-toggle").checked = on;
  }

  // ----- panels and controls -----------------------------------------------------------------
  document.title = S.title;
  text($("title"), S.title);
  text($("subtitle"), [S.plan_name, S.kind].filter(Boolean).join(" · "));
  var summary = $("summary");
  S.summary.forEach(function (row) {
    text(el0("dt", summary), row[0]); text(el0("dd", summary), row[1]);
  });
  function el0(tag, parent) { var e = document.createElement(tag); parent.appendChild(e); return e; }
  var legend = $("legend");
  function legendRow(color, label) {
    var li = el0("li", legend), sw = el0("span", li);
    sw.className = "swatch"; sw.style.background = color;
    text(el0("span", li), label);
  }
  if (S.agent) legendRow(S.colors.agent, S.agent.name + " (seen region shaded)");
  S.guards.forEach(function (g, k) { legendRow(guardColor(k), g.name + " (visibility region at this step)"); });
  S.guards.forEach(function (g, k) { if (g.route) legendRow(guardColor(k), g.name + " route (dotted)"); });
  S.guards.forEach(function (g, k) {
    if (g.chase) legendRow(guardColor(k), "★ " + g.name + " chase target: where it last detected the agent (dashed to the guard)");
  });
  if (S.plan.see_through) legendRow("#5fa8d3", "blocks motion only (windows, glass, railings)");
  if (detectionMarks.length) legendRow("#000", "× t=k: detected at step k (where and when)");
  if (S.sweep) {
    var bar = $("heat-legend");
    bar.hidden = false;
    var ramp = S.sweep.cells.slice().sort(function (a, b) { return a.value - b.value; });
    bar.querySelector(".bar").style.background = ramp.length
      ? "linear-gradient(to right," + ramp.map(function (c) { return c.color; }).join(",") + ")" : "none";
    text(bar.querySelector(".low"), fmt(S.sweep.low));
    text(bar.querySelector(".high"), fmt(S.sweep.high));
  }
  var notes = $("notes");
  S.notes.forEach(function (n) { text(el0("li", notes), n); });

  var slider = $("slider");
  slider.max = last;
  slider.disabled = steps < 2;
  slider.addEventListener("input", function () { stop(); show(+slider.value); });
  $("play").addEventListener("click", play);
  $("back").addEventListener("click", function () { stop(); show(t - 1); });
  $("forward").addEventListener("click", function () { stop(); show(t + 1); });
  $("first").addEventListener("click", function () { stop(); show(0); });
  $("last").addEventListener("click", function () { stop(); show(last); });
  $("roadmap-toggle").addEventListener("change", function (ev) { toggleRoadmap(ev.target.checked); });
  if (!S.roadmap) $("roadmap-control").hidden = true;
  if (!S.steps) $("stats").hidden = true;
  if (!S.summary.length) $("result").hidden = true;
  if (S.kind === "plot") {
    Array.prototype.forEach.call(document.querySelectorAll("#stats .game"), function (e) { e.hidden = true; });
  }
  document.addEventListener("keydown", function (ev) {
    if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
    var onSlider = ev.target === slider, key = ev.key;
    // a focused button or checkbox keeps its own space/enter (no double toggle)
    var tag = ev.target && ev.target.tagName;
    if ((key === " " || key === "Enter") && (tag === "BUTTON" || tag === "INPUT") && !onSlider) return;
    if (key === " " || key === "k") { play(); ev.preventDefault(); }
    else if ((key === "ArrowRight" || key === "l") && !onSlider) { stop(); show(t + 1); ev.preventDefault(); }
    else if ((key === "ArrowLeft" || key === "j") && !onSlider) { stop(); show(t - 1); ev.preventDefault(); }
    else if (key === "Home" && !onSlider) { stop(); show(0); }
    else if (key === "End" && !onSlider) { stop(); show(last); }
    else if (key === "r") { toggleRoadmap(roadmap.getAttribute("display") === "none"); }
  });

  // ----- the cursor: plan coordinates, and longitude/latitude on geographic plans ------------
  var cursor = $("cursor"), q = S.quantum, ox = S.origin[0], oy = S.origin[1], fit = S.lonlat;
  function poly(coeffs, u, v) {
    var s = 0;
    for (var k = 0; k < fit.terms.length; k++) s += coeffs[k] * Math.pow(u, fit.terms[k][0]) * Math.pow(v, fit.terms[k][1]);
    return s;
  }
  svg.addEventListener("mousemove", function (ev) {
    var m = svg.getScreenCTM();
    if (!m) return;
    var pt = svg.createSVGPoint(); pt.x = ev.clientX; pt.y = ev.clientY;
    var p = pt.matrixTransform(m.inverse());
    var x = ox + p.x * q, y = oy - p.y * q;
    var out = "x " + x.toFixed(2) + ", y " + y.toFixed(2) + (S.units ? " " + S.units : "");
    if (fit) {
      var u = (x - fit.centre[0]) / fit.half, v = (y - fit.centre[1]) / fit.half;
      out = "lon " + poly(fit.lon, u, v).toFixed(7) + ", lat " + poly(fit.lat, u, v).toFixed(7) + "  (" + out + ")";
    }
    text(cursor, out);
  });
  svg.addEventListener("mouseleave", function () { text(cursor, ""); });

  toggleRoadmap(true);
  show(S.kind === "plot" ? last : 0);
  window.roadmapStealthViewer = {show: show, play: play, stop: stop, step: function () { return t; },
                                 count: steps, scene: S};
})();
