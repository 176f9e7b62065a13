"""Figures of a planar-pushing solution, like the paper's: the slider and the pusher along the path (colour = time)
with the goal pose, the obstacles and their safety margin; the contact forces f_n, f_t with the friction cone and
ṗ_y showing sticking and slipping; an animated GIF.

The state is x = (x [m], y [m], θ [rad], s) with the pusher on the slider's left face (body −x) at the contact
coordinate s = p_y / half-side. Geometry comes in as arguments (``PushingScene``): this module knows no example.
matplotlib and Pillow are imported inside the functions; the core never imports this module.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .animation import DEFAULT_FRAMES, frame_indices, write_gif
from .axes import fold_offset
from .drawing import draw_obstacles, frame_axes, scene_axes, time_colourbar, time_colours
from .figure import new_figure, save_figure

DPI = 120
GIF_DPI = 80
GOAL_COLOUR = "tab:red"


@dataclass(frozen=True)
class PushingScene:
    """What a pushing figure draws besides the solution, in metres and radians.

    ``half_side`` of the square slider, ``pusher_radius``, friction coefficient ``mu`` (for the cone), ``goal`` pose
    (x, y, θ), static ``obstacles`` as vertex arrays (n, 2) named ``obstacle_names``, the collision ``margin``.
    """

    half_side: float
    pusher_radius: float
    mu: float
    goal: np.ndarray
    obstacles: tuple[np.ndarray, ...] = ()
    obstacle_names: tuple[str, ...] = ()
    margin: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "goal", np.asarray(self.goal, dtype=float).reshape(3))
        object.__setattr__(self, "obstacles", tuple(np.asarray(v, dtype=float).reshape(-1, 2) for v in self.obstacles))
        names = tuple(self.obstacle_names) or tuple(f"obstacle {i}" for i in range(len(self.obstacles)))
        if len(names) != len(self.obstacles):
            raise ValueError(f"{len(names)} obstacle names for {len(self.obstacles)} obstacles")
        object.__setattr__(self, "obstacle_names", names)


@dataclass(frozen=True)
class SliderShapes:
    """World coordinates of one drawn pose: the closed slider outline (5, 2), its body +x face (2, 2), the
    pusher's centre and its contact point (2,)."""

    outline: np.ndarray
    front: np.ndarray
    pusher: np.ndarray
    contact: np.ndarray


def slider_shapes(state: np.ndarray, half_side: float, pusher_radius: float) -> SliderShapes:
    """The slider at ``state = (x, y, θ[, s])`` rotated by +θ, the pusher on its left face at contact coordinate s
    (0 when the state has no fourth entry)."""
    a = half_side
    s = float(state[3]) if len(state) > 3 else 0.0
    c, sn = np.cos(state[2]), np.sin(state[2])
    R = np.array([[c, -sn], [sn, c]])
    body = np.array([[-a, -a], [a, -a], [a, a], [-a, a], [-a, -a], [a, -a], [a, a], [-a, s * a],
                     [-a - pusher_radius, s * a]])
    world = body @ R.T + np.asarray(state[:2], dtype=float)
    return SliderShapes(outline=world[:5], front=world[5:7], pusher=world[8], contact=world[7])


def _draw_pose(ax, shapes: SliderShapes, colour, radius: float, alpha: float = 1.0, ls: str = "-",
               pushing: bool = True) -> None:
    """One pose: the slider outline, its +x face thick, and the pusher, filled while it pushes (a normal force
    acts), a dotted ring while it only rests at the contact point."""
    from matplotlib.patches import Circle, Polygon

    ax.add_patch(Polygon(shapes.outline[:-1], closed=True, facecolor=colour, edgecolor=colour, alpha=alpha,
                         lw=1.2, ls=ls, fill=False, zorder=3))
    ax.plot(shapes.front[:, 0], shapes.front[:, 1], color=colour, lw=3.0, alpha=alpha, solid_capstyle="butt",
            zorder=3)
    if pushing:
        ax.add_patch(Circle(shapes.pusher, radius, facecolor=colour, edgecolor="k", lw=0.5, alpha=alpha, zorder=4))
    else:
        ax.add_patch(Circle(shapes.pusher, radius, fill=False, edgecolor=colour, lw=0.9, ls=":", alpha=alpha,
                            zorder=4))


def _draw_start(ax, state: np.ndarray, scene: PushingScene) -> None:
    """The start pose, filled light grey under everything else, so that a goal at the same place stays legible."""
    from matplotlib.patches import Polygon

    start = slider_shapes(state, scene.half_side, scene.pusher_radius)
    ax.add_patch(Polygon(start.outline[:-1], closed=True, facecolor="0.85", edgecolor="0.55", lw=0.8, zorder=1,
                         label=f"start ({state[0]:.3g} m, {state[1]:.3g} m, {state[2]:.3g} rad)"))
    ax.plot(start.front[:, 0], start.front[:, 1], color="0.55", lw=3.0, solid_capstyle="butt", zorder=1)


def pushing_mask(solution: Any, tol: float = 1e-4) -> np.ndarray:
    """Per state row (T+1): whether the pusher pushes over the element that starts there (f_n = u[0] above ``tol``
    times the largest normal force; the last row takes the last element's)."""
    fn = np.asarray(solution.u[:, -1, 0], dtype=float)
    on = fn > tol * max(float(np.abs(fn).max()), 1e-12)
    return np.append(on, on[-1])


def _draw_goal(ax, scene: PushingScene) -> None:
    goal = slider_shapes(scene.goal, scene.half_side, scene.pusher_radius)
    ax.plot(goal.outline[:, 0], goal.outline[:, 1], ls="--", color=GOAL_COLOUR, lw=1.3, zorder=5,
            label=f"goal ({scene.goal[0]:.3g} m, {scene.goal[1]:.3g} m, {scene.goal[2]:.3g} rad)")
    ax.plot(goal.front[:, 0], goal.front[:, 1], color=GOAL_COLOUR, lw=3.0, solid_capstyle="butt", zorder=5)
    ax.plot(*scene.goal[:2], marker="*", color=GOAL_COLOUR, ms=9, ls="none", zorder=5)


def _limits(x: np.ndarray, scene: PushingScene) -> tuple[np.ndarray, np.ndarray]:
    pts = [x[:, :2], scene.goal[None, :2], *scene.obstacles]
    every = np.vstack(pts)
    pad = 1.6 * scene.half_side + scene.pusher_radius + (scene.margin or 0.0)
    return every.min(axis=0) - pad, every.max(axis=0) + pad


def plot_path(solution: Any, scene: PushingScene, frames: int = 12,
              title: str | None = None):
    """The slider (thick edge: its body +x face) and the pusher at ``frames`` instants coloured by time, the path
    of the slider's centre, the goal pose and the obstacles with their margin. Returns the ``Figure``."""
    from matplotlib.lines import Line2D

    x = np.asarray(solution.x, dtype=float)
    t = np.asarray(solution.physical_times, dtype=float)
    cmap, norm = time_colours(t)
    fig = new_figure(figsize=(6.4, 6.0))
    ax, cax = scene_axes(fig)
    draw_obstacles(ax, scene.obstacles, scene.obstacle_names, scene.margin)
    _draw_start(ax, x[0], scene)
    ax.plot(x[:, 0], x[:, 1], color="0.35", lw=0.8, zorder=2, label="slider centre")
    pushing = pushing_mask(solution)
    for i in frame_indices(len(x), frames):
        _draw_pose(ax, slider_shapes(x[i], scene.half_side, scene.pusher_radius), cmap(norm(t[i])),
                   scene.pusher_radius, alpha=0.9, pushing=bool(pushing[i]))
    _draw_goal(ax, scene)
    handles, labels = ax.get_legend_handles_labels()
    handles += [Line2D([], [], color="0.2", lw=1.2), Line2D([], [], color="0.2", lw=3.0),
                Line2D([], [], ls="none", marker="o", mfc="0.2", mec="k", ms=5),
                Line2D([], [], ls="none", marker="o", mfc="none", mec="0.2", ms=5)]
    labels += ["slider", "slider's +x face (orientation)", f"pusher pushing (r = {1000 * scene.pusher_radius:g} mm)",
               "pusher, no normal force"]
    frame_axes(ax, *_limits(x, scene))
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncols=3, frameon=False)
    time_colourbar(fig, cax, cmap, norm)
    status = "" if solution.success else f" [FAILED: {solution.status.name}]"
    ax.set_title(title or f"Pushing sequence{status}", fontsize=10,
                 color="black" if solution.success else "firebrick")
    return fig


def _spans(ax, edges, mask, colour, label):
    """Shade the elements where ``mask`` holds, merged into runs."""
    first, t = True, 0
    while t < len(mask):
        if mask[t]:
            end = t
            while end + 1 < len(mask) and mask[end + 1]:
                end += 1
            ax.axvspan(edges[t], edges[end + 1], color=colour, alpha=0.15, lw=0, label=label if first else None)
            first = False
            t = end + 1
        else:
            t += 1


def plot_contact(solution: Any, mu: float, tol: float = 1e-4,
                 title: str | None = None):
    """f_n, f_t with the friction cone ±μ f_n, and ṗ_y = ṗ⁺ − ṗ⁻ (control u = (f_n, f_t), y[2:4] = (ṗ⁺, ṗ⁻)), as
    steps over the elements (the values at each element's last point). Slipping (ṗ_y ≠ 0 under a normal force) is
    shaded red, elements without normal force grey; ṗ_y = 0 under a normal force is sticking. Returns the Figure."""
    edges = np.asarray(solution.physical_times, dtype=float)
    fn, ft = solution.u[:, -1, 0], solution.u[:, -1, 1]
    rate = solution.y[:, -1, 2] - solution.y[:, -1, 3]
    fig = new_figure(figsize=(7, 6.5))
    axes = fig.subplots(3, 1, sharex=True, gridspec_kw=dict(left=0.13, right=0.97, top=0.94, bottom=0.08,
                                                            hspace=0.12))
    axes[0].stairs(fn, edges, color="C0", lw=1.5, baseline=None)
    axes[0].set_ylabel("normal force f_n [N]")
    axes[1].stairs(ft, edges, color="C1", lw=1.5, baseline=None, label="f_t")
    axes[1].stairs(mu * fn, edges, color="k", ls=":", lw=0.8, baseline=None, label=f"±μ f_n (μ = {mu:g})")
    axes[1].stairs(-mu * fn, edges, color="k", ls=":", lw=0.8, baseline=None)
    axes[1].set_ylabel("tangential force f_t [N]")
    axes[1].legend(loc="best", fontsize=8)
    axes[2].stairs(rate, edges, color="C2", lw=1.5, baseline=None)
    free = fn <= tol * mu
    _spans(axes[2], edges, (np.abs(rate) > tol) & ~free, "C3", "slipping")
    _spans(axes[2], edges, free, "0.5", "no normal force")
    axes[2].axhline(0.0, color="k", lw=0.5)
    axes[2].set_ylabel("slip ṗ_y [half-sides/s]")
    axes[2].ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
    fold_offset(axes[2], into="ylabel")
    axes[2].set_xlabel("time [s]")
    if axes[2].get_legend_handles_labels()[0]:
        axes[2].legend(loc="best", fontsize=8)
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.6)
    fig.align_ylabels(axes)
    axes[0].set_title(title or "Contact forces and slip (ṗ_y = 0: sticking)", fontsize=10)
    return fig


def animate(solution: Any, scene: PushingScene, path: str | Path, max_frames: int = DEFAULT_FRAMES) -> Path:
    """An animated GIF of the push: slider, pusher and the path so far over the obstacles and the goal (at most
    ``max_frames`` frames, axes in metres, the time in the title)."""
    from matplotlib.patches import Circle, Polygon

    x = np.asarray(solution.x, dtype=float)
    t = np.asarray(solution.physical_times, dtype=float)
    fig = new_figure(figsize=(4.8, 4.8), dpi=GIF_DPI, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    draw_obstacles(ax, scene.obstacles, scene.obstacle_names, scene.margin)
    _draw_goal(ax, scene)
    ax.plot(x[:, 0], x[:, 1], color="0.8", lw=0.8, zorder=1)
    frame_axes(ax, *_limits(x, scene))
    first = slider_shapes(x[0], scene.half_side, scene.pusher_radius)
    trail, = ax.plot([], [], color="0.25", lw=1.0, zorder=2)
    slider = ax.add_patch(Polygon(first.outline[:-1], closed=True, facecolor="tab:blue", alpha=0.35,
                                  edgecolor="tab:blue", lw=1.5, zorder=3))
    front, = ax.plot(*first.front.T, color="tab:blue", lw=3.5, solid_capstyle="butt", zorder=3)
    pusher = ax.add_patch(Circle(first.pusher, scene.pusher_radius, facecolor="tab:orange", edgecolor="k", lw=0.5,
                                 zorder=4))
    clock = ax.set_title(" ", fontsize=10)
    pushing = pushing_mask(solution)

    def update(i: int) -> None:
        shapes = slider_shapes(x[i], scene.half_side, scene.pusher_radius)
        pusher.set_fill(bool(pushing[i]))
        trail.set_data(x[: i + 1, 0], x[: i + 1, 1])
        slider.set_xy(shapes.outline[:-1])
        front.set_data(shapes.front[:, 0], shapes.front[:, 1])
        pusher.set_center(shapes.pusher)
        clock.set_text(f"t = {t[i]:.2f} s")

    return write_gif(fig, [trail, slider, front, pusher, clock], update, frame_indices(len(x), max_frames), path)


def save(fig, path: Path) -> Path:
    """Write ``fig`` to ``path`` (folders created, atomically) at the module's resolution and return the path."""
    return save_figure(fig, path, dpi=DPI, bbox_inches=None)


def plot_pushing(solution: Any, scene: PushingScene, out_dir: str | Path, gif: bool = False) -> list[Path]:
    """Write ``pushing_path.png``, ``pushing_contact.png`` and (``gif``) ``pushing.gif`` into ``out_dir``."""
    out = Path(out_dir)
    paths = [save(plot_path(solution, scene), out / "pushing_path.png"),
             save(plot_contact(solution, scene.mu), out / "pushing_contact.png")]
    if gif:
        paths.append(animate(solution, scene, out / "pushing.gif"))
    return paths
