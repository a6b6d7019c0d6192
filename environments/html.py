"""Self-contained replay pages: inline SVG and JavaScript, no external assets.

``gridworld_page`` replays value iteration (one frame per iteration) or Q-learning (one
frame per step, over episodes): values, Q-value triangles, policy arrows and the agent's
position, with a slider. ``crawler_page`` replays the robot's motion and shows the
learning curve. Each page reads ``#frame=K`` from its address, so a test (or a link)
can open it at a given frame. Every number drawn has an id (``v-X-Y`` for a value,
``q-X-Y-ACTION`` for a Q-value) so that what is shown can be checked.
"""

from __future__ import annotations

import html
import json

_STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em;color:#222}
#controls{margin:.8em 0}#controls input{width:32em;vertical-align:middle}
svg text{font-family:system-ui,sans-serif;pointer-events:none}
#caption{font-family:monospace;margin:.4em 0}
"""

# Colours from blue (low) through pale grey (0) to red (high), readable without
# telling red from green.
_COLOUR_JS = """
function colour(v, bound) {
  if (v === null || v === undefined) return '#ffffff';
  var t = Math.max(-1, Math.min(1, v / (bound || 1)));
  var lo = [59, 76, 192], mid = [221, 221, 221], hi = [180, 4, 38];
  var a = mid, b = t < 0 ? lo : hi, k = Math.abs(t);
  var c = [0, 1, 2].map(function (i) { return Math.round(a[i] + (b[i] - a[i]) * k); });
  return 'rgb(' + c.join(',') + ')';
}
function ink(v, bound) { return Math.abs((v || 0) / (bound || 1)) > 0.55 ? '#fff' : '#000'; }
function frameFromHash(count) {
  var m = /frame=(\\d+)/.exec(window.location.hash || '');
  return m ? Math.min(count - 1, parseInt(m[1], 10)) : 0;
}
"""

_GRID_JS = """
var D = JSON.parse(document.getElementById('data').textContent);
var S = 80, W = D.width, H = D.height, svg = document.getElementById('grid');
var NS = 'http://www.w3.org/2000/svg';
function el(name, attrs, parent) {
  var e = document.createElementNS(NS, name);
  for (var k in attrs) e.setAttribute(k, attrs[k]);
  (parent || svg).appendChild(e); return e;
}
svg.setAttribute('width', 2 * W * S + 40); svg.setAttribute('height', H * S + 10);
var arrows = {north: [0, -1], south: [0, 1], east: [1, 0], west: [-1, 0]};
var cells = {};
D.cells.forEach(function (c) {
  var x = c.x * S, y = (H - 1 - c.y) * S, key = c.x + '-' + c.y;
  if (c.kind === 'wall') {
    el('rect', {x: x, y: y, width: S, height: S, fill: '#444'});
    el('rect', {x: x + W * S + 40, y: y, width: S, height: S, fill: '#444'});
    return;
  }
  var cell = {};
  cell.rect = el('rect', {x: x, y: y, width: S, height: S, stroke: '#fff', fill: '#fff'});
  cell.value = el('text', {id: 'v-' + key, x: x + S / 2, y: y + S / 2 + 5,
                           'text-anchor': 'middle', 'font-size': 14});
  cell.arrow = el('text', {x: x + S / 2, y: y + 18, 'text-anchor': 'middle', 'font-size': 14});
  if (c.kind === 'start') el('text', {x: x + 4, y: y + 14, 'font-size': 11}).textContent = 'S';
  var ox = x + W * S + 40, cx = ox + S / 2, cy = y + S / 2;
  var tri = {north: [[ox, y], [ox + S, y]], south: [[ox, y + S], [ox + S, y + S]],
             east: [[ox + S, y], [ox + S, y + S]], west: [[ox, y], [ox, y + S]]};
  cell.q = {};
  (c.kind === 'exit' ? ['exit'] : ['north', 'west', 'south', 'east']).forEach(function (a) {
    var shape, tx, ty;
    if (a === 'exit') {
      shape = el('rect', {x: ox, y: y, width: S, height: S, stroke: '#fff'});
      tx = cx; ty = cy + 5;
    } else {
      var p = tri[a];
      shape = el('polygon', {points: p[0].join(',') + ' ' + p[1].join(',') + ' ' + cx + ',' + cy,
                             stroke: '#fff'});
      tx = cx + arrows[a][0] * S * 0.3; ty = cy + arrows[a][1] * S * 0.32 + 4;
    }
    var text = el('text', {id: 'q-' + key + '-' + a, x: tx, y: ty, 'text-anchor': 'middle',
                           'font-size': 11});
    cell.q[a] = {shape: shape, text: text};
  });
  cells[key] = cell;
});
var agent = el('circle', {r: 9, fill: '#f2b134', stroke: '#000', 'stroke-width': 2});
function fmt(v) { return (v === null || v === undefined) ? '' : v.toFixed(2); }
function show(k) {
  var f = D.frames[k];
  document.getElementById('frame').value = k;
  document.getElementById('caption').textContent = f.caption;
  Object.keys(cells).forEach(function (key) {
    var c = cells[key], v = f.values[key];
    c.rect.setAttribute('fill', colour(v, D.bound));
    c.value.setAttribute('fill', ink(v, D.bound));
    c.value.textContent = fmt(v);
    var a = f.policy[key];
    c.arrow.textContent = a && arrows[a] ? {north: '\\u2191', south: '\\u2193', east: '\\u2192',
                                            west: '\\u2190'}[a] : '';
    Object.keys(c.q).forEach(function (act) {
      var q = f.qvalues[key + '-' + act];
      c.q[act].shape.setAttribute('fill', colour(q, D.bound));
      c.q[act].text.setAttribute('fill', ink(q, D.bound));
      c.q[act].text.textContent = fmt(q);
    });
  });
  if (f.agent) {
    agent.setAttribute('cx', f.agent[0] * S + S / 2);
    agent.setAttribute('cy', (H - 1 - f.agent[1]) * S + S / 2 + 22);
    agent.setAttribute('visibility', 'visible');
  } else {
    agent.setAttribute('visibility', 'hidden');
  }
}
var slider = document.getElementById('frame');
slider.max = D.frames.length - 1;
slider.addEventListener('input', function () { show(parseInt(slider.value, 10)); });
show(frameFromHash(D.frames.length));
"""


def _page(title: str, body: str, data: dict, script: str) -> str:
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
        f"<h1>{html.escape(title)}</h1>{body}"
        f"<script type='application/json' id='data'>{payload}</script>"
        f"<script>{_COLOUR_JS}{script}</script></body></html>\n"
    )


def _key(state) -> str:
    return f"{state[0]}-{state[1]}"


def grid_frame(values: dict, qvalues: dict, policy: dict, caption: str, agent=None) -> dict:
    """One frame of a gridworld replay (tables keyed by state, and (state, action))."""
    return {
        "caption": caption,
        "values": {_key(s): float(v) for s, v in values.items() if isinstance(s, tuple)},
        "qvalues": {
            f"{_key(s)}-{a}": float(q) for (s, a), q in qvalues.items() if isinstance(s, tuple)
        },
        "policy": {_key(s): a for s, a in policy.items() if isinstance(s, tuple)},
        "agent": list(agent) if isinstance(agent, tuple) else None,
    }


def gridworld_page(gridworld, frames: list[dict], title: str, path: str) -> None:
    cells = []
    for x in range(gridworld.width):
        for y in range(gridworld.height):
            kind = gridworld.cell(x, y)
            name = {"#": "wall", "S": "start", "_": "open"}.get(kind, "exit")
            cells.append({"x": x, "y": y, "kind": name})
    numbers = [abs(v) for f in frames for table in ("values", "qvalues") for v in f[table].values()]
    data = {
        "width": gridworld.width,
        "height": gridworld.height,
        "cells": cells,
        "frames": frames,
        "bound": max(numbers, default=1.0) or 1.0,
    }
    body = (
        "<div id='controls'>frame <input type='range' id='frame' min='0' value='0'>"
        "</div><div id='caption'></div><svg id='grid'></svg>"
        "<p>Left: values, the greedy action above each; right: Q-values, one triangle "
        "per action. The yellow disc is the agent.</p>"
    )
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(_page(title, body, data, _GRID_JS))


_CRAWLER_JS = """
var D = JSON.parse(document.getElementById('data').textContent);
var svg = document.getElementById('robot'), NS = 'http://www.w3.org/2000/svg';
function el(name, attrs, parent) {
  var e = document.createElementNS(NS, name);
  for (var k in attrs) e.setAttribute(k, attrs[k]);
  (parent || svg).appendChild(e); return e;
}
var Wd = 640, Hd = 220, scale = 1.4, ground = 190;
svg.setAttribute('width', Wd); svg.setAttribute('height', Hd);
el('line', {x1: 0, y1: ground, x2: Wd, y2: ground, stroke: '#555', 'stroke-width': 3});
var marks = el('g', {});
var body = el('polygon', {fill: '#3b6fb6', stroke: '#000'});
var limbs = el('polyline', {fill: 'none', stroke: '#e08a1e', 'stroke-width': 6,
                            'stroke-linecap': 'round'});
var label = document.getElementById('distance');
function show(k) {
  var f = D.frames[k], cx = f.x;
  function px(p) { return [(p[0] - cx) * scale + Wd / 2, ground - p[1] * scale]; }
  body.setAttribute('points', f.body.map(function (p) { return px(p).join(','); }).join(' '));
  limbs.setAttribute('points', f.limbs.map(function (p) { return px(p).join(','); }).join(' '));
  while (marks.firstChild) marks.removeChild(marks.firstChild);
  var first = Math.floor((cx - Wd / scale / 2) / 100) * 100;
  for (var m = first; m < cx + Wd / scale / 2; m += 100) {
    var x = (m - cx) * scale + Wd / 2;
    el('line', {x1: x, y1: ground, x2: x, y2: ground + 8, stroke: '#555'}, marks);
    el('text', {x: x + 2, y: ground + 22, 'font-size': 11}, marks).textContent = m;
  }
  label.textContent = (f.x - D.frames[0].x).toFixed(1);
  document.getElementById('action').textContent = f.action;
  document.getElementById('frame').value = k;
}
var curve = document.getElementById('curve');
if (D.curve.length) {
  var cw = 640, ch = 180, vs = D.curve.map(function (p) { return p.velocity; });
  var lo = Math.min(0, Math.min.apply(null, vs)), hi = Math.max(0.1, Math.max.apply(null, vs));
  var last = D.curve[D.curve.length - 1].step;
  curve.setAttribute('width', cw); curve.setAttribute('height', ch);
  var pts = D.curve.map(function (p) {
    var y = ch - 20 - (ch - 30) * (p.velocity - lo) / (hi - lo);
    return (40 + (cw - 50) * p.step / last) + ',' + y;
  }).join(' ');
  var zero = ch - 20 - (ch - 30) * (0 - lo) / (hi - lo);
  el('line', {x1: 40, y1: zero, x2: cw, y2: zero, stroke: '#999'}, curve);
  el('polyline', {points: pts, fill: 'none', stroke: '#3b6fb6', 'stroke-width': 2}, curve);
  el('text', {x: 40, y: 12, 'font-size': 11}, curve).textContent =
    'velocity (units per action) against training steps, up to ' + last;
}
var slider = document.getElementById('frame');
slider.max = D.frames.length - 1;
slider.addEventListener('input', function () { show(parseInt(slider.value, 10)); });
show(frameFromHash(D.frames.length));
"""


def nice_ticks(low: float, high: float, count: int = 5) -> list[float]:
    """Round numbers (1, 2 or 5 times a power of ten apart) from ``low`` to ``high``."""
    import math

    span = high - low
    if not span > 0:
        return [low]
    raw = span / count
    power = 10 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 5, 10) if m * power >= raw)
    first = math.ceil(low / step - 1e-9)
    ticks = []
    k = first
    while k * step <= high + step * 1e-9:
        ticks.append(round(k * step, 12))
        k += 1
    return ticks


def curve_svg(curve: list[dict], width: int = 640, height: int = 220) -> str:
    """The learning curve (velocity against training steps) as a static SVG, with numbered
    axes: tick labels have the class ``x-tick`` or ``y-tick``."""
    if not curve:
        return "<svg id='curve' width='0' height='0'></svg>"
    left, right, top, bottom = 56, 12, 24, 40
    steps = [point["step"] for point in curve]
    speeds = [point["velocity"] for point in curve]
    low, high = min(0.0, min(speeds)), max(0.1, max(speeds))
    last = max(steps) or 1

    def x(step):
        return left + (width - left - right) * step / last

    def y(value):
        return height - bottom - (height - bottom - top) * (value - low) / (high - low)

    parts = [
        f"<svg id='curve' width='{width}' height='{height}' font-size='11'>",
        f"<text x='{left}' y='14'>velocity (units per action) against training steps</text>",
        f"<line x1='{left}' y1='{top}' x2='{left}' y2='{height - bottom}' stroke='#555'/>",
        f"<line x1='{left}' y1='{height - bottom}' x2='{width - right}' "
        f"y2='{height - bottom}' stroke='#555'/>",
    ]
    for tick in nice_ticks(low, high):
        at = y(tick)
        parts.append(
            f"<line x1='{left - 4}' y1='{at:.1f}' x2='{left}' y2='{at:.1f}' stroke='#555'/>"
        )
        parts.append(
            f"<text class='y-tick' x='{left - 6}' y='{at + 4:.1f}' text-anchor='end'>"
            f"{tick:g}</text>"
        )
    for tick in nice_ticks(0, last):
        at = x(tick)
        bottom_y = height - bottom
        parts.append(
            f"<line x1='{at:.1f}' y1='{bottom_y}' x2='{at:.1f}' y2='{bottom_y + 4}' stroke='#555'/>"
        )
        parts.append(
            f"<text class='x-tick' x='{at:.1f}' y='{bottom_y + 16}' text-anchor='middle'>"
            f"{tick:g}</text>"
        )
    parts.append(
        f"<text x='{(left + width - right) / 2:.0f}' y='{height - 6}' text-anchor='middle'>"
        "training steps</text>"
    )
    if low < 0 < high:
        parts.append(
            f"<line x1='{left}' y1='{y(0):.1f}' x2='{width - right}' y2='{y(0):.1f}' "
            "stroke='#999' stroke-dasharray='3,3'/>"
        )
    points = " ".join(f"{x(s):.1f},{y(v):.1f}" for s, v in zip(steps, speeds))
    parts.append(f"<polyline points='{points}' fill='none' stroke='#3b6fb6' stroke-width='2'/>")
    parts.append("</svg>")
    return "".join(parts)


def crawler_page(frames: list[dict], curve: list[dict], title: str, path: str) -> None:
    """``frames``: ``{"x", "body": corners, "limbs": [shoulder, elbow, tip], "action"}``;
    ``curve``: ``{"step", "velocity"}`` points, drawn with numbered axes."""
    body = (
        "<div id='controls'>frame <input type='range' id='frame' min='0' value='0'> "
        "action <span id='action'></span>, distance <span id='distance'></span> units"
        "</div><svg id='robot'></svg><h2>Learning curve</h2>" + curve_svg(curve)
    )
    with open(path, "w", encoding="utf-8") as handle:
        handle.write(_page(title, body, {"frames": frames, "curve": curve}, _CRAWLER_JS))
