"""Figures of a planar-pushing solution, like the paper's: slider frames along the path with the pusher, the
contact forces f_n and f_t with the friction cone, ṗ_y showing sticking (zero) and slipping, and an animated GIF.

matplotlib (and pillow for the GIF) are imported inside the functions; the core never imports this module.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..examples.pushing import HALF_SIDE, MU, PUSHER_RADIUS
from ..results.text import figure_text
from .figure import canvas_image, new_figure, save_figure, save_gif


def _subplots(*args, **kwargs):
    """A figure on its own Agg canvas (no pyplot, no global backend change) and its axes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = new_figure(figsize=kwargs.pop("figsize", None))
    FigureCanvasAgg(fig)
    return fig, fig.subplots(*args, **kwargs)


def slider_corners(pose: np.ndarray, a: float = HALF_SIDE) -> np.ndarray:
    """World corners (5, 2) (closed) of the square slider at ``pose = (x, y, θ)``."""
    body = a * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    return body @ np.array([[c, s], [-s, c]]) + pose[:2]


def pusher_centre(state: np.ndarray, a: float = HALF_SIDE, r: float = PUSHER_RADIUS) -> np.ndarray:
    """World position of the pusher's centre touching the left face at the contact coordinate ``state[3]``."""
    c, s = np.cos(state[2]), np.sin(state[2])
    body = np.array([-a - r, state[3] * a])
    return state[:2] + np.array([[c, -s], [s, c]]) @ body


def _draw_frame(ax, state, colour, alpha=1.0, lw=1.2):
    corners = slider_corners(state)
    ax.plot(corners[:, 0], corners[:, 1], color=colour, alpha=alpha, lw=lw)
    p = pusher_centre(state)
    ax.add_patch(_circle(p, colour, alpha))


def _circle(p, colour, alpha):
    from matplotlib.patches import Circle

    return Circle(p, PUSHER_RADIUS, color=colour, alpha=alpha)


def plot_path(solution: Any, problem: Any, path: Path, frames: int = 12) -> Path:
    """Slider outlines and pusher along the path, start and goal highlighted."""
    x = solution.x
    fig, ax = _subplots(figsize=(6, 6))
    ax.plot(x[:, 0], x[:, 1], "k--", lw=0.8, label="slider centre")
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    idx = np.unique(np.linspace(0, len(x) - 1, frames).round().astype(int))
    for n, i in enumerate(idx):
        _draw_frame(ax, x[i], cmap(n / max(len(idx) - 1, 1)), alpha=0.8)
    goal = np.append(problem.goal, 0.0)
    corners = slider_corners(goal)
    ax.plot(corners[:, 0], corners[:, 1], "r:", lw=1.5, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{figure_text(solution.problem)}: pushing sequence (colour = time)")
    ax.legend(loc="best")
    fig.tight_layout()
    return save_figure(fig, path, dpi=120, bbox_inches=None)


def _element_values(solution: Any, values: np.ndarray):
    """(edges, per-element values) for stairs plots: K = 1 values hold over their element."""
    return np.asarray(solution.times, dtype=float), values[:, -1]


def _spans(ax, edges, mask, colour, label):
    """Shade the elements where ``mask`` holds, merged into runs."""
    first = True
    t = 0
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


def plot_contact(solution: Any, problem: Any, path: Path, tol: float = 1e-4) -> Path:
    """f_n, f_t with the friction cone ±μ f_n, and ṗ_y = ṗ⁺ − ṗ⁻: slipping (ṗ_y ≠ 0 under a normal force) shaded
    red, elements without normal force (the pusher slides freely along the face) grey; ṗ_y = 0 is sticking."""
    edges, fn = _element_values(solution, solution.u[..., 0])
    _, ft = _element_values(solution, solution.u[..., 1])
    _, rate = _element_values(solution, solution.y[..., 2] - solution.y[..., 3])
    fig, axes = _subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].stairs(fn, edges, color="C0", lw=1.5)
    axes[0].set_ylabel("f_n [N]")
    axes[1].stairs(ft, edges, color="C1", lw=1.5, label="f_t")
    axes[1].stairs(MU * fn, edges, color="k", ls=":", lw=0.8, label="±μ f_n")
    axes[1].stairs(-MU * fn, edges, color="k", ls=":", lw=0.8)
    axes[1].set_ylabel("f_t [N]")
    axes[1].legend(loc="best")
    axes[2].stairs(rate, edges, color="C2", lw=1.5)
    free = fn <= tol * MU
    _spans(axes[2], edges, (np.abs(rate) > tol) & ~free, "C3", "slipping")
    _spans(axes[2], edges, free, "0.5", "no normal force")
    axes[2].axhline(0.0, color="k", lw=0.5)
    axes[2].set_ylabel("ṗ_y [half-sides/s]")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(loc="best")
    axes[0].set_title(f"{figure_text(solution.problem)}: contact forces and slip (ṗ_y = 0: sticking)")
    fig.tight_layout()
    return save_figure(fig, path, dpi=120, bbox_inches=None)


def animate(solution: Any, problem: Any, path: Path, fps: int = 10, max_frames: int = 60) -> Path:
    """An animated GIF of the push (pillow writer), at most ``max_frames`` frames."""
    from matplotlib.patches import Circle

    x = solution.x
    idx = np.unique(np.linspace(0, len(x) - 1, min(max_frames, len(x))).round().astype(int))
    fig, ax = _subplots(figsize=(4, 4))
    pad = 3 * HALF_SIDE
    goal = np.append(problem.goal, 0.0)
    lo = np.minimum(x[:, :2].min(axis=0), goal[:2]) - pad
    hi = np.maximum(x[:, :2].max(axis=0), goal[:2]) + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    g = slider_corners(goal)
    ax.plot(g[:, 0], g[:, 1], "r:", lw=1.5)
    trail, = ax.plot([], [], "k--", lw=0.8)
    outline, = ax.plot([], [], color="C0", lw=2.0)
    pusher = ax.add_patch(Circle(pusher_centre(x[0]), PUSHER_RADIUS, color="C1"))
    title = ax.set_title("")

    def draw(i):
        trail.set_data(x[: i + 1, 0], x[: i + 1, 1])
        corners = slider_corners(x[i])
        outline.set_data(corners[:, 0], corners[:, 1])
        pusher.center = tuple(pusher_centre(x[i]))
        title.set_text(f"t = {solution.times[i]:.2f} s")
        return trail, outline, pusher, title

    fig.set_dpi(80)
    frames = []
    for i in idx:
        draw(i)
        fig.canvas.draw()
        frames.append(canvas_image(fig.canvas))
    return save_gif(frames, path, 1000 / fps)


def plot_pushing(solution: Any, problem: Any, out_dir: str | Path, gif: bool = True) -> list[Path]:
    """Write ``pushing_path.png``, ``pushing_contact.png`` and (``gif``) ``pushing.gif`` into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [plot_path(solution, problem, out / "pushing_path.png"),
             plot_contact(solution, problem, out / "pushing_contact.png")]
    if gif:
        paths.append(animate(solution, problem, out / "pushing.gif"))
    return paths
