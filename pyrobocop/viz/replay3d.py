"""A 3-D replay of boxes moving over time as one self-contained HTML page (no server, no network, no WebGL).

``write_replay_html(path, scene)`` writes the page: the data (every box's 8 corners at every frame, the static
boxes, a traced path and target points) as JSON, and a small renderer written here as an inline script that draws
on a 2-D canvas: flat-shaded faces sorted back to front (painter's algorithm: exact for disjoint convex boxes seen
from outside, which is what a robot among obstacles is, up to faces of touching link boxes), a floor grid, the
path and the targets. A slider picks the frame, "play" runs it in real time, dragging turns the view, the wheel
zooms. The address may choose the frame and the view: ``page.html#t=0.5`` (seconds; ``f=0.5`` a fraction of the
duration), ``&az=30&el=20`` (degrees). A 2-D canvas rather than WebGL so that the page shows in any browser,
including headless ones without a GPU.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..results.files import replacing
from ..results.text import terminal_text


@dataclass(frozen=True, eq=False)
class ReplayScene:
    """What the page shows. ``times`` (F,) [s]; ``boxes`` (F, B, 8, 3): moving boxes' corners per frame in the
    corner order of ``robots.urdf.Box.vertices`` (x, then y, then z sign, − before +); ``box_colors`` B CSS
    colours; ``static`` (S, 8, 3) fixed boxes with ``static_colors``; ``path`` (F, 3) a traced point (the tool);
    ``targets`` (k, 3); ``skeleton`` (F, J, 3) points joined by a line per frame (the joint origins)."""

    title: str
    times: np.ndarray
    boxes: np.ndarray
    box_colors: tuple[str, ...]
    static: np.ndarray
    static_colors: tuple[str, ...]
    path: np.ndarray | None = None
    targets: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    skeleton: np.ndarray | None = None
    static_names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        f = len(self.times)
        if self.boxes.shape[0] != f or self.boxes.shape[2:] != (8, 3):
            raise ValueError(f"ReplayScene: boxes has shape {self.boxes.shape}; expected ({f}, B, 8, 3)")
        if len(self.box_colors) != self.boxes.shape[1] or len(self.static_colors) != len(self.static):
            raise ValueError("ReplayScene: one colour per box and per static box")


def _rounded(a) -> list:
    return np.round(np.asarray(a, dtype=float), 5).tolist()


def scene_json(scene: ReplayScene) -> str:
    data = {"title": terminal_text(scene.title), "times": _rounded(scene.times), "boxes": _rounded(scene.boxes),
            "boxColors": list(scene.box_colors), "static": _rounded(scene.static),
            "staticColors": list(scene.static_colors), "staticNames": [terminal_text(n) for n in scene.static_names],
            "path": None if scene.path is None else _rounded(scene.path), "targets": _rounded(scene.targets),
            "skeleton": None if scene.skeleton is None else _rounded(scene.skeleton)}
    # "</" would end the script element early
    return json.dumps(data, separators=(",", ":")).replace("</", "<\\/")


def write_replay_html(path: str | Path, scene: ReplayScene) -> Path:
    """Write the page (see the module docstring) and return its path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    html = _PAGE.replace("__DATA__", scene_json(scene)).replace("__TITLE__", _escape(scene.title))
    with replacing(path) as handle:
        handle.write(html.encode("utf-8"))
    return path


def _escape(text: str) -> str:
    return terminal_text(text).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


_PAGE = r"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>__TITLE__</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
html,body{margin:0;height:100%;background:#f4f4f2;font:14px sans-serif;color:#222;overflow:hidden}
#bar{position:absolute;left:0;right:0;bottom:0;padding:8px 12px;background:rgba(255,255,255,.9);display:flex;
gap:10px;align-items:center}#bar input[type=range]{flex:1}#title{position:absolute;left:12px;top:8px}
canvas{display:block;width:100%;height:100%;cursor:grab}
</style></head><body>
<canvas id="view"></canvas><div id="title"></div>
<div id="bar"><button id="play">play</button><input id="slider" type="range" min="0" value="0" step="1">
<span id="clock"></span></div>
<script>
"use strict";
const D = __DATA__;
const canvas = document.getElementById("view"), ctx = canvas.getContext("2d");
const slider = document.getElementById("slider"), clock = document.getElementById("clock");
document.getElementById("title").textContent = D.title;
const F = D.times.length, T0 = D.times[0], T1 = D.times[F - 1];
slider.max = F - 1;
// corner k = 4*ix + 2*iy + iz; faces as corner cycles
const FACES = [[0,1,3,2],[4,6,7,5],[0,4,5,1],[2,3,7,6],[0,2,6,4],[1,5,7,3]];
let az = 60 * Math.PI / 180, el = 22 * Math.PI / 180, zoom = 1, frame = 0, playing = false;
// view centre and size from every point of the scene
const pts = [];
D.static.forEach(b => b.forEach(p => pts.push(p)));
D.boxes.forEach(fr => fr.forEach(b => b.forEach(p => pts.push(p))));
const lo = [0,1,2].map(i => Math.min(...pts.map(p => p[i]))), hi = [0,1,2].map(i => Math.max(...pts.map(p => p[i])));
const centre = [0,1,2].map(i => (lo[i] + hi[i]) / 2);
const radius = Math.max(1e-3, Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]) / 2);
function readHash() {
  const h = new URLSearchParams(location.hash.slice(1) || location.search.slice(1));
  if (h.has("az")) az = parseFloat(h.get("az")) * Math.PI / 180;
  if (h.has("el")) el = parseFloat(h.get("el")) * Math.PI / 180;
  let t = null;
  if (h.has("t")) t = parseFloat(h.get("t"));
  if (h.has("f")) t = T0 + parseFloat(h.get("f")) * (T1 - T0);
  if (t !== null && isFinite(t)) {
    let best = 0;
    for (let k = 0; k < F; k++) if (Math.abs(D.times[k] - t) < Math.abs(D.times[best] - t)) best = k;
    frame = best;
  }
}
function camera(p) {  // world (z up) -> [screen x, screen y, depth]
  const x = p[0] - centre[0], y = p[1] - centre[1], z = p[2] - centre[2];
  const ca = Math.cos(az), sa = Math.sin(az), ce = Math.cos(el), se = Math.sin(el);
  const xr = ca * x + sa * y, yr = -sa * x + ca * y;        // turn about z
  // the viewer looks along f = (cos el, 0, -sin el) from above; up = (sin el, 0, cos el); right = f x up = -y
  const depth = ce * xr - se * z, up = se * xr + ce * z;
  const s = zoom * Math.min(canvas.width, canvas.height) / (2.4 * radius);
  const persp = 1 / (1 + 0.25 * depth / radius);
  return [canvas.width / 2 - s * yr * persp, canvas.height * 0.46 - s * up * persp, depth];
}
function shade(hex, n) {
  const light = [0.35, -0.45, 0.82], l = Math.hypot(...light);
  const k = 0.45 + 0.55 * Math.max(0, (n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / l);
  const c = parseInt(hex.slice(1), 16);
  const r = Math.round(((c >> 16) & 255) * k), g = Math.round(((c >> 8) & 255) * k), b = Math.round((c & 255) * k);
  return "rgb(" + r + "," + g + "," + b + ")";
}
function faces(box, color, out) {
  const m = [0,1,2].map(i => box.reduce((s, p) => s + p[i], 0) / 8);
  for (const f of FACES) {
    const a = box[f[0]], b = box[f[1]], c = box[f[2]];
    const u = [b[0]-a[0], b[1]-a[1], b[2]-a[2]], v = [c[0]-a[0], c[1]-a[1], c[2]-a[2]];
    let n = [u[1]*v[2]-u[2]*v[1], u[2]*v[0]-u[0]*v[2], u[0]*v[1]-u[1]*v[0]];
    const fc = [0,1,2].map(i => f.reduce((s, k) => s + box[k][i], 0) / 4);
    if (n[0]*(fc[0]-m[0]) + n[1]*(fc[1]-m[1]) + n[2]*(fc[2]-m[2]) < 0) n = n.map(x => -x);
    const len = Math.hypot(...n) || 1;
    const scr = f.map(k => camera(box[k]));
    out.push({scr: scr, depth: scr.reduce((s, p) => s + p[2], 0) / 4, fill: shade(color, n.map(x => x / len))});
  }
}
function line(points, style, width) {
  if (!points || points.length < 2) return;
  ctx.beginPath();
  points.forEach((p, k) => { const s = camera(p); if (k) ctx.lineTo(s[0], s[1]); else ctx.moveTo(s[0], s[1]); });
  ctx.strokeStyle = style; ctx.lineWidth = width; ctx.stroke();
}
function draw() {
  canvas.width = canvas.clientWidth * (window.devicePixelRatio || 1);
  canvas.height = canvas.clientHeight * (window.devicePixelRatio || 1);
  ctx.fillStyle = "#f4f4f2"; ctx.fillRect(0, 0, canvas.width, canvas.height);
  const g = Math.max(0.5, Math.ceil(radius * 1.5 * 10) / 10), step = g / 6;
  for (let k = -6; k <= 6; k++) {  // floor grid at z = 0
    line([[centre[0] + k * step, centre[1] - g, 0], [centre[0] + k * step, centre[1] + g, 0]], "#d0d0cc", 1);
    line([[centre[0] - g, centre[1] + k * step, 0], [centre[0] + g, centre[1] + k * step, 0]], "#d0d0cc", 1);
  }
  const polys = [];
  D.static.forEach((b, i) => faces(b, D.staticColors[i], polys));
  D.boxes[frame].forEach((b, i) => faces(b, D.boxColors[i], polys));
  polys.sort((a, b) => b.depth - a.depth);
  for (const p of polys) {
    ctx.beginPath();
    p.scr.forEach((s, k) => k ? ctx.lineTo(s[0], s[1]) : ctx.moveTo(s[0], s[1]));
    ctx.closePath(); ctx.fillStyle = p.fill; ctx.fill();
    ctx.strokeStyle = "rgba(0,0,0,0.35)"; ctx.lineWidth = 1; ctx.stroke();
  }
  if (D.skeleton) line(D.skeleton[frame], "#203060", 3);
  if (D.path) { line(D.path, "rgba(30,90,200,0.35)", 2); line(D.path.slice(0, frame + 1), "#1e5ac8", 3); }
  for (const t of D.targets) {
    const s = camera(t); ctx.beginPath(); ctx.arc(s[0], s[1], 7, 0, 2 * Math.PI);
    ctx.strokeStyle = "#c0282d"; ctx.lineWidth = 3; ctx.stroke();
  }
  slider.value = frame;
  clock.textContent = "t = " + D.times[frame].toFixed(3) + " s / " + T1.toFixed(3) + " s";
}
let started = null;
function tick(now) {
  if (!playing) return;
  if (started === null) started = now - 1000 * (D.times[frame] - T0);
  const t = T0 + (now - started) / 1000;
  while (frame < F - 1 && D.times[frame + 1] <= t) frame++;
  draw();
  if (frame >= F - 1) { playing = false; document.getElementById("play").textContent = "play"; return; }
  requestAnimationFrame(tick);
}
document.getElementById("play").onclick = () => {
  playing = !playing; started = null;
  if (playing && frame >= F - 1) frame = 0;
  document.getElementById("play").textContent = playing ? "pause" : "play";
  if (playing) requestAnimationFrame(tick);
};
slider.oninput = () => { frame = parseInt(slider.value); playing = false; draw(); };
let drag = null;
canvas.onmousedown = e => { drag = [e.clientX, e.clientY, az, el]; };
window.onmouseup = () => { drag = null; };
window.onmousemove = e => {
  if (!drag) return;
  az = drag[2] - (e.clientX - drag[0]) * 0.01;
  el = Math.max(-1.5, Math.min(1.5, drag[3] + (e.clientY - drag[1]) * 0.01)); draw();
};
canvas.onwheel = e => { e.preventDefault(); zoom *= Math.exp(-e.deltaY * 0.001); draw(); };
window.onresize = draw;
window.onhashchange = () => { readHash(); draw(); };
readHash(); draw();
</script></body></html>
"""
