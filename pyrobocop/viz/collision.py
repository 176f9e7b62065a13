"""Figures for problems with objects: the path with the obstacles (and their safety margin) and the moving polytopes
drawn at frames coloured by time, the distance of every pair against time, and an animated GIF.

Vertices come from the problem's own ``get_object_vertices`` at the solution's points (nothing is re-modelled here),
so a polytope turns the way the problem defines it. 3-D objects are drawn as their projection on the x–y plane.
Uses ``matplotlib.figure.Figure`` with the Agg canvas (no pyplot state) and Pillow for the GIF. Time is the
solution's physical time [s] (``Solution.physical_times``).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..collision.objects import ObjectSet
from ..collision.report import collision_distances, objects_of
from .animation import DEFAULT_FRAMES, frame_indices, write_gif
from .drawing import convex_outline, draw_obstacles, frame_axes, scene_axes, time_colourbar, time_colours
from .figure import new_figure as _figure
from .figure import save_figure

DPI = 110
GIF_DPI = 80


def save(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` (folders created, atomically) at the module's resolution and return the path."""
    return save_figure(fig, path, dpi=DPI, bbox_inches=None)


def _points(solution: Any, n_a: int, n_u: int):
    """(physical time, (x, xdot, y, u)) at t0 (with the first point's xdot, y, u) and at every collocation point."""
    T, K = solution.collocation_times.shape
    first = (solution.xdot[0, 0], solution.y[0, 0, :n_a], solution.u[0, 0, :n_u])
    out = [(float(solution.physical_times[0]), (solution.x[0], *first))]
    for t in range(T):
        for k in range(K):
            out.append((float(solution.physical_collocation_times[t, k]),
                        (solution.x_points[t, k], solution.xdot[t, k], solution.y[t, k, :n_a], solution.u[t, k, :n_u])))
    return out


class _Scene:
    """Numeric outlines (x–y) of every object at every point, split into static and dynamic objects."""

    def __init__(self, objects: ObjectSet, points) -> None:
        self.names = objects.names
        self.times = np.array([t for t, _ in points])
        self.static = [i for i in range(objects.n_objects) if not objects.dynamic[i]]
        self.dynamic = [i for i in range(objects.n_objects) if objects.dynamic[i]]
        self.fixed = {i: convex_outline(np.asarray(objects.numeric(i, *points[0][1]), dtype=float)[:2].T)
                      for i in self.static}
        self.moving = {i: [convex_outline(np.asarray(objects.numeric(i, *p), dtype=float)[:2].T) for _, p in points]
                       for i in self.dynamic}
        self.centres = {i: np.array([o[:-1].mean(axis=0) for o in self.moving[i]]) for i in self.dynamic}
        self.states = np.array([p[0] for _, p in points], dtype=float)
        self.sizes = {i: float(np.ptp(self.moving[i][0][:-1], axis=0).max()) for i in self.dynamic}

    def limits(self, margin: float | None) -> tuple[np.ndarray, np.ndarray]:
        every = np.vstack([*self.fixed.values(), *(o for i in self.dynamic for o in self.moving[i])])
        lo, hi = every.min(axis=0), every.max(axis=0)
        pad = 0.05 * max(float((hi - lo).max()), 1e-9) + (margin or 0.0)
        return lo - pad, hi + pad

    def draw_static(self, ax, margin: float | None, unit: str) -> None:
        draw_obstacles(ax, [self.fixed[i][:-1] for i in self.static], [self.names[i] for i in self.static],
                       margin, unit)


def _margin(solution: Any, margin: float | None) -> float | None:
    return solution.report.get("collision", {}).get("margin") if margin is None else margin


#: A function of the state (n_d,) giving a body's heading [rad] from the +x axis, counter-clockwise.
Heading = Callable[[np.ndarray], float]
#: A function of the state (n_d,) that is true while the body moves backwards along its heading.
Reversing = Callable[[np.ndarray], bool]


def plot_path(solution: Any, problem: Any, frames: int = 10, margin: float | None = None,
              unit: str = "m", title: str | None = None, heading: Heading | None = None,
              reversing: Reversing | None = None):
    """The path of every dynamic object's centre over the obstacles and their margin (default: the solve's), each
    dynamic polytope at ``frames`` instants coloured by time (with a colour bar), start ○ and end ☆. ``heading``
    adds an arrow from each drawn polytope's centre along its heading; ``reversing`` draws the stretches of the path
    driven backwards in red. Returns the ``Figure``."""
    from matplotlib.patches import Polygon

    objects, n_a, n_u = objects_of(problem, solution.x.shape[1])
    scene = _Scene(objects, _points(solution, n_a, n_u))
    margin = _margin(solution, margin)
    cmap, norm = time_colours(scene.times)
    fig = _figure(figsize=(6.4, 5.4))
    ax, cax = scene_axes(fig, legend_rows=0)
    scene.draw_static(ax, margin, unit)
    picks = frame_indices(len(scene.times), frames)
    for i in scene.dynamic:
        c = scene.centres[i]
        ax.plot(c[:, 0], c[:, 1], "-", color="0.3", lw=1.0, zorder=2, label=f"{scene.names[i]} centre")
        if reversing is not None:
            back = np.array([bool(reversing(x)) for x in scene.states])
            if back.any():  # NaN breaks the line between the stretches driven backwards
                ax.plot(*np.where(back[:, None], c, np.nan).T, "-", color="firebrick", lw=2.2, zorder=2,
                        label="driving backwards")
        for f in picks:
            colour = cmap(norm(scene.times[f]))
            ax.add_patch(Polygon(scene.moving[i][f][:-1], closed=True, fill=False, edgecolor=colour, lw=1.2,
                                 zorder=3))
            if heading is not None:
                angle, length = float(heading(scene.states[f])), 0.45 * scene.sizes[i]
                ax.annotate("", xy=c[f] + length * np.array([np.cos(angle), np.sin(angle)]), xytext=c[f],
                            arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.2}, zorder=4)
        ax.plot(*c[0], "o", color="0.2", ms=5, zorder=4)
        ax.plot(*c[-1], "*", color="0.2", ms=9, zorder=4)
    ax.plot([], [], "o", color="0.2", ls="none", label="start")
    ax.plot([], [], "*", color="0.2", ms=9, ls="none", label="end")
    if heading is not None:
        ax.plot([], [], ls="none", marker=r"$\rightarrow$", ms=10, color="0.2", label="heading")
    frame_axes(ax, *scene.limits(margin), unit)
    ax.legend(fontsize=7, loc="best", framealpha=0.85)
    time_colourbar(fig, cax, cmap, norm)
    status = "" if solution.success else f" [FAILED: {solution.status.name}]"
    ax.set_title(title or f"Path among the obstacles{status}", fontsize=10,
                 color="black" if solution.success else "firebrick")
    return fig


def plot_distances(solution: Any, problem: Any, margin: float | None = None,
                   unit: str = "m", title: str | None = None):
    """Distance of every object pair at every collocation point against time, with the margin. Returns the Figure."""
    d = collision_distances(solution, problem)
    margin = _margin(solution, margin)
    t = np.asarray(solution.physical_collocation_times, dtype=float).ravel()
    fig = _figure(figsize=(6.4, 3.6))
    ax = fig.add_axes((0.12, 0.15, 0.84, 0.76))
    positive = d.distances[d.distances > 0]
    # a log axis shows a margin of millimetres next to distances of metres; contact (distance 0) sits on the floor
    floor = 0.3 * min([float(positive.min())] if positive.size else [1.0] + ([margin] if margin else []))
    if margin:
        floor = min(floor, 0.3 * margin)
    for p, label in enumerate(d.pairs):
        ax.plot(t, np.maximum(d.distances[:, :, p].ravel(), floor), "-", lw=1.2, label=label)
    if margin is not None:
        ax.axhline(margin, color="k", ls="--", lw=0.8, label=f"margin {margin:g} {unit}")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"distance [{unit}] (log scale)")
    ax.set_yscale("log")
    ax.set_ylim(bottom=floor)
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=7)
    ax.set_title(title or f"Distance of every pair of objects (smallest {d.min_distance:.3g} {unit})", fontsize=10)
    return fig


def animate(solution: Any, problem: Any, path: str | Path, max_frames: int = DEFAULT_FRAMES,
            margin: float | None = None, unit: str = "m") -> Path:
    """An animated GIF of the objects moving along the solution (at most ``max_frames`` frames), over the obstacles
    and their margin, axes in ``unit``, the time in the title."""
    from matplotlib.patches import Polygon

    objects, n_a, n_u = objects_of(problem, solution.x.shape[1])
    scene = _Scene(objects, _points(solution, n_a, n_u))
    margin = _margin(solution, margin)
    fig = _figure(figsize=(4.8, 4.4), dpi=GIF_DPI, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    scene.draw_static(ax, margin, unit)
    for i in scene.dynamic:
        ax.plot(scene.centres[i][:, 0], scene.centres[i][:, 1], color="0.8", lw=0.8, zorder=1)
    frame_axes(ax, *scene.limits(margin), unit)
    colours = [f"C{n % 10}" for n in range(len(scene.dynamic))]
    bodies = [ax.add_patch(Polygon(scene.moving[i][0][:-1], closed=True, facecolor=c, alpha=0.4, edgecolor=c,
                                   lw=1.5, zorder=3)) for i, c in zip(scene.dynamic, colours, strict=True)]
    trails = [ax.plot([], [], color=c, lw=1.0, zorder=2)[0] for c in colours]
    clock = ax.set_title(" ", fontsize=10)

    def update(f: int) -> None:
        for i, body, trail in zip(scene.dynamic, bodies, trails, strict=True):
            body.set_xy(scene.moving[i][f][:-1])
            trail.set_data(scene.centres[i][: f + 1, 0], scene.centres[i][: f + 1, 1])
        clock.set_text(f"t = {scene.times[f]:.2f} s")

    return write_gif(fig, [*bodies, *trails, clock], update, frame_indices(len(scene.times), max_frames), path)


def collision_plots(solution: Any, problem: Any, out_dir: str | Path, gif: bool = False,
                    heading: Heading | None = None, reversing: Reversing | None = None) -> list[Path]:
    """``collision_path.png``, ``collision_distances.png`` and (``gif``) ``collision.gif`` in ``out_dir``;
    ``heading`` and ``reversing`` as in ``plot_path``."""
    out = Path(out_dir)
    written = [save(plot_path(solution, problem, heading=heading, reversing=reversing), out / "collision_path.png"),
               save(plot_distances(solution, problem), out / "collision_distances.png")]
    if gif:
        written.append(animate(solution, problem, out / "collision.gif"))
    return written
