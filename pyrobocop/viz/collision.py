"""Figures for problems with objects: the path with the obstacles and the moving polytopes drawn at frames, the
distance of every pair against time, and an animated GIF.

Vertices come from the problem's own ``get_object_vertices`` at the solution's points (nothing is re-modelled here),
so a polytope turns the way the problem defines it. 3-D objects are drawn as their projection on the x–y plane.
Uses ``matplotlib.figure.Figure`` with the Agg canvas (no pyplot state) and Pillow for the GIF.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..collision.objects import ObjectSet
from ..collision.report import collision_distances, objects_of
from ..results.text import figure_text
from .figure import canvas_image, save_figure, save_gif
from .figure import new_figure as _figure

DPI = 110




def _points(solution: Any, n_a: int, n_u: int) -> list[tuple[float, tuple[np.ndarray, ...]]]:
    """(time, (x, xdot, y, u)) at t0 (with the first point's xdot, y, u) and at every collocation point."""
    T, K = solution.collocation_times.shape
    first = (solution.xdot[0, 0], solution.y[0, 0, :n_a], solution.u[0, 0, :n_u])
    out = [(float(solution.physical_times[0]), (solution.x[0], *first))]
    for t in range(T):
        for k in range(K):
            out.append((float(solution.physical_collocation_times[t, k]),
                        (solution.x_points[t, k], solution.xdot[t, k], solution.y[t, k, :n_a], solution.u[t, k, :n_u])))
    return out


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _outline(V: np.ndarray) -> np.ndarray:
    """Closed outline (m+1, 2) of the x–y convex hull of vertex columns V (3, nv), whatever the vertex order."""
    P = np.asarray(V, dtype=float)[:2].T
    P = P[np.lexsort((P[:, 1], P[:, 0]))]
    if len(P) >= 3:
        def half(points):
            hull: list[np.ndarray] = []
            for p in points:
                while len(hull) >= 2 and _cross(hull[-1] - hull[-2], p - hull[-2]) <= 0:
                    hull.pop()
                hull.append(p)
            return hull
        lower, upper = half(P), half(P[::-1])
        P = np.array(lower[:-1] + upper[:-1])
    return np.vstack([P, P[:1]])


def _draw_scene(ax, objects: ObjectSet, points, frames: list[int], colors, adjustable: str = "datalim") -> None:
    from matplotlib.patches import Polygon

    static = [i for i in range(objects.n_objects) if not objects.dynamic[i]]
    dynamic = [i for i in range(objects.n_objects) if objects.dynamic[i]]
    for i in static:
        V = objects.numeric(i, *points[0][1])
        ax.add_patch(Polygon(_outline(V)[:-1], closed=True, facecolor="0.75", edgecolor="0.3", lw=1.0,
                             label="obstacles" if i == static[0] else None))
        c = np.asarray(V, dtype=float)[:2].mean(axis=1)
        ax.annotate(objects.names[i], c, ha="center", va="center", fontsize=7, color="0.2")
    for n, i in enumerate(dynamic):
        color = colors[n % len(colors)]
        centres = np.array([np.asarray(objects.numeric(i, *p), dtype=float)[:2].mean(axis=1) for _, p in points])
        ax.plot(centres[:, 0], centres[:, 1], "-", color=color, lw=1.2, label=f"{objects.names[i]} (centre)")
        for j, f in enumerate(frames):
            out = _outline(objects.numeric(i, *points[f][1]))
            shade = 1.0 if len(frames) == 1 else 0.25 + 0.75 * j / (len(frames) - 1)
            ax.plot(out[:, 0], out[:, 1], "-", color=color, lw=1.0, alpha=shade)
            if len(frames) == 1:
                ax.fill(out[:, 0], out[:, 1], color=color, alpha=0.3)
        ax.plot(*centres[0], "o", color=color, ms=4)
        ax.plot(*centres[-1], "*", color=color, ms=8)
    ax.set_aspect("equal", adjustable=adjustable)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.grid(True, lw=0.3)


def _colors():
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i) for i in range(10)]


def plot_path(solution: Any, problem: Any, frames: int = 10, title: str | None = None):
    """The path of every dynamic object's centre with the obstacles, and each dynamic polytope at ``frames``
    instants (lighter = earlier). Returns the ``Figure``."""
    objects, n_a, n_u = objects_of(problem, solution.x.shape[1])
    points = _points(solution, n_a, n_u)
    picks = sorted(set(np.linspace(0, len(points) - 1, max(frames, 2)).round().astype(int).tolist()))
    fig = _figure(figsize=(6.4, 5.6))
    ax = fig.add_subplot(1, 1, 1)
    _draw_scene(ax, objects, points, picks, _colors())
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title or f"{figure_text(solution.problem)}: path and obstacles", fontsize=9)
    return fig


def plot_distances(solution: Any, problem: Any, margin: float | None = None, title: str | None = None):
    """Distance of every object pair at every collocation point against time, with the margin. Returns the Figure."""
    d = collision_distances(solution, problem)
    if margin is None:
        margin = solution.report.get("collision", {}).get("margin")
    fig = _figure(figsize=(6.4, 3.6))
    ax = fig.add_subplot(1, 1, 1)
    t = d.times.ravel()
    for p, label in enumerate(d.pairs):
        ax.plot(t, d.distances[:, :, p].ravel(), "-", lw=1.2, label=label)
    if margin is not None:
        ax.axhline(margin, color="k", ls="--", lw=0.8, label=f"margin {margin:g}")
    ax.set_xlabel("t (as the problem declares its grid)")
    ax.set_ylabel("distance")
    ax.set_yscale("symlog", linthresh=max(margin or 0.0, 1e-3))
    ax.set_ylim(bottom=0.0)
    ax.grid(True, lw=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title or f"{figure_text(solution.problem)}: distances (min {d.min_distance:.4g})", fontsize=9)
    return fig


def animate(solution: Any, problem: Any, path: str | Path, max_frames: int = 60, duration_s: float = 4.0) -> Path:
    """An animated GIF of the objects moving along the solution (at most ``max_frames`` frames)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    objects, n_a, n_u = objects_of(problem, solution.x.shape[1])
    points = _points(solution, n_a, n_u)
    picks = sorted(set(np.linspace(0, len(points) - 1, min(max_frames, len(points))).round().astype(int).tolist()))
    # Fixed axis limits over the whole motion.
    every = np.hstack([np.asarray(objects.numeric(i, *p), dtype=float)[:2]
                       for _, p in points for i in range(objects.n_objects)])
    lo, hi = every.min(axis=1), every.max(axis=1)
    pad = 0.05 * max(float((hi - lo).max()), 1e-9)
    colors = _colors()
    images = []
    fig = _figure(figsize=(4.8, 4.2))
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    for f in picks:
        ax.clear()
        _draw_scene(ax, objects, points[: f + 1], [f], colors, adjustable="box")
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_title(f"t = {points[f][0]:.3g} s", fontsize=9)
        canvas.draw()
        images.append(canvas_image(canvas))
    return save_gif(images, path, 1000 * duration_s / len(images))


def collision_plots(solution: Any, problem: Any, out_dir: str | Path, gif: bool = True) -> list[Path]:
    """``collision_path.png``, ``collision_distances.png`` and (``gif``) ``collision.gif`` in ``out_dir``."""
    out = Path(out_dir)
    written = [save_figure(plot_path(solution, problem), out / "collision_path.png", dpi=DPI),
               save_figure(plot_distances(solution, problem), out / "collision_distances.png", dpi=DPI)]
    if gif:
        written.append(animate(solution, problem, out / "collision.gif"))
    return written
