"""Figures of a belt-drive-unit solution: the 3-D paths of the belt keypoints with the pulleys, and the belt's
force against its stretch.

matplotlib is imported inside the functions; the core never imports this module. Figures are built as
``matplotlib.figure.Figure`` objects and written with the Agg canvas (no pyplot state).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .animation import DEFAULT_FRAMES, frame_indices, write_gif
from .figure import new_figure as _figure
from .figure import save_figure

DPI = 120
#: colours of the gripped keypoint p1, the lower keypoint p2 (or the fixed anchor), the belt and the pulleys
P1_COLOUR, P2_COLOUR, BELT_COLOUR, PULLEY_COLOUR = "tab:orange", "tab:blue", "0.35", "tab:purple"


@dataclass(frozen=True)
class BeltScene:
    """What the belt figures draw, in metres (world frame, z up): the subtask ``title``; ``paths`` (label, (N, 3)
    points, colour) with the gripped keypoint first and the belt's other end second (a fixed end repeats one point);
    ``targets`` and marked ``points`` (label, (3,), colour); ``pulleys`` (label, centre) of ``pulley_radius``, drawn
    as circles in the x-z plane; keep-out ``ellipsoids`` (label, centre, semi-axes); the two coordinates of the
    motion ``plane`` for the side view. For the force figure: the belt's ``rest_length`` L0 [m] and ``stiffness``
    [N/m]; the belt's other end is the state's p2 = x[3:6] or the fixed ``anchor``; ``pulley_bottom`` (hook: the
    pulley's force y[1] on p2 is drawn against p2's distance to it) and ``force_floor`` (stretch: the belt force's
    lower bound y0*/2)."""

    title: str
    belt_label: str
    paths: tuple
    targets: tuple
    pulleys: tuple
    pulley_radius: float
    points: tuple
    ellipsoids: tuple
    plane: tuple[int, int]
    rest_length: float
    stiffness: float
    anchor: np.ndarray | None = None
    pulley_bottom: np.ndarray | None = None
    force_floor: float | None = None


def _circle_xz(centre: np.ndarray, r: float, n: int = 60) -> np.ndarray:
    a = np.linspace(0.0, 2 * np.pi, n)
    return np.stack([centre[0] + r * np.cos(a), np.full(n, centre[1]), centre[2] + r * np.sin(a)], axis=1)


def _ellipse(centre: np.ndarray, axes: np.ndarray, i: int, j: int, n: int = 80) -> np.ndarray:
    """The ellipsoid's cross-section through its centre in the (i, j) plane, as (n, 3) points."""
    a = np.linspace(0.0, 2 * np.pi, n)
    pts = np.repeat(centre[None, :], n, axis=0)
    pts[:, i] += axes[i] * np.cos(a)
    pts[:, j] += axes[j] * np.sin(a)
    return pts


def _draw(ax, scene: dict, dims: tuple[int, ...], frames: int) -> None:
    """Draw the scene on ``ax`` using coordinates ``dims`` (three for 3-D axes, two for a side view)."""
    def xs(p):
        p = np.atleast_2d(p)
        return [p[:, d] for d in dims]

    paths = scene.paths
    p1, p2 = paths[0][1], paths[1][1]
    idx = np.unique(np.linspace(0, len(p1) - 1, frames).round().astype(int))
    for n, i in enumerate(idx):
        ax.plot(*xs(np.stack([p1[i], p2[i]])), color=BELT_COLOUR, lw=1.0, alpha=0.35 + 0.5 * n / max(len(idx) - 1, 1),
                label=scene.belt_label if n == 0 else None)
    for label, target, colour in scene.targets:
        ax.plot(*xs(target), "o", mfc="none", mec=colour, ms=13, mew=2.0, label=label)
    for label, point, colour in scene.points:
        ax.plot(*xs(point), "s", color=colour, ms=6, label=label)
    for label, path, colour in paths:
        if np.ptp(path, axis=0).max() == 0.0:  # a fixed point (subtask 2's anchor) is drawn as a marker below
            continue
        ax.plot(*xs(path), color=colour, lw=2.0, label=label)
        ax.plot(*xs(path[0]), "o", color="tab:green", ms=6, mec="k", mew=0.5)
        ax.plot(*xs(path[-1]), "o", color="tab:red", ms=6, mec="k", mew=0.5)
    for n, (_label, centre) in enumerate(scene.pulleys):
        ring = _circle_xz(centre, scene.pulley_radius)
        ax.plot(*xs(ring), color=PULLEY_COLOUR, lw=2.0,
                label=f"pulleys (r = {100 * scene.pulley_radius:g} cm)" if n == 0 else None)
        ax.plot(*xs(centre), "+", color=PULLEY_COLOUR, ms=8)
    for label, centre, axes in scene.ellipsoids:
        i, j = scene.plane
        ax.plot(*xs(_ellipse(centre, axes, i, j)), color="0.5", ls="--", lw=1.0, label=label)
    # start / end markers once in the legend
    ax.plot([], [], "o", color="tab:green", mec="k", mew=0.5, label="start")
    ax.plot([], [], "o", color="tab:red", mec="k", mew=0.5, label="end")


def plot_keypoints(solution: Any, scene: BeltScene, path: Path, frames: int = 12) -> Path:
    """3-D keypoint paths with the pulleys (left) and the side view in the plane of motion (right)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.ticker import MaxNLocator

    fig = _figure(figsize=(13, 6))
    FigureCanvasAgg(fig)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    _draw(ax3, scene, (0, 1, 2), frames)
    names = ("x [m]", "y [m]", "z [m]")
    ax3.set_xlabel(names[0])
    ax3.set_ylabel(names[1])
    ax3.set_zlabel(names[2], labelpad=8)
    for axis in (ax3.xaxis, ax3.yaxis, ax3.zaxis):
        axis.set_major_locator(MaxNLocator(4))
    pts = np.concatenate([p for _, p, _ in scene.paths] + [np.atleast_2d(t) for _, t, _ in scene.targets]
                         + [_circle_xz(c, scene.pulley_radius) for _, c in scene.pulleys])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    mid, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 0.05) * 1.05
    ax3.set_xlim(mid[0] - half, mid[0] + half)
    ax3.set_ylim(mid[1] - half, mid[1] + half)
    ax3.set_zlim(mid[2] - half, mid[2] + half)
    ax3.set_box_aspect((1, 1, 1))
    ax3.view_init(elev=18, azim=-60 if scene.plane == (1, 2) else -75)
    ax3.set_title("3-D keypoint paths")

    i, j = scene.plane
    ax2 = fig.add_subplot(1, 2, 2)
    _draw(ax2, scene, (i, j), frames)
    ax2.set_xlabel(names[i])
    ax2.set_ylabel(names[j])
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.grid(True, lw=0.3)
    ax2.set_title(f"side view ({'xyz'[i]}-{'xyz'[j]} plane)")
    ax2.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize=8, frameon=False)
    status = "" if solution.success else f" — {solution.status.name}"
    fig.suptitle(f"{scene.title[:1].upper()}{scene.title[1:]}{status}", fontsize=11,
                 color="black" if solution.success else "firebrick")
    fig.subplots_adjust(left=0.0, right=0.8, bottom=0.1, top=0.88, wspace=0.25)
    return save_figure(fig, path, dpi=DPI, bbox_inches=None)


def plot_belt(solution: Any, scene: BeltScene, path: Path) -> Path:
    """Belt force against belt stretch ‖p1 − p2‖ − L0 per element (a force only while the belt is taut); for the
    hook also the pulley's force on p2 against p2's distance to the pulley bottom (a force only at pb)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    hook = scene.pulley_bottom is not None
    edges = np.asarray(solution.times, dtype=float)
    pts = np.asarray(solution.x_points, dtype=float)[:, -1, :]  # the state at each element's last point
    y = np.asarray(solution.y, dtype=float)[:, -1, :]
    other = pts[:, 3:6] if scene.anchor is None else np.repeat(scene.anchor[None, :], len(pts), axis=0)
    stretch = np.linalg.norm(pts[:, 0:3] - other, axis=1) - scene.rest_length
    fig = _figure(figsize=(7.5, 7 if hook else 5))
    FigureCanvasAgg(fig)
    ax = fig.subplots(3 if hook else 2, 1, sharex=True)
    ax[0].stairs(y[:, 0], edges, baseline=None, color="C0", lw=1.5, label="belt force y0")
    ax[0].stairs(np.clip(stretch, 0, None) * scene.stiffness, edges, baseline=None, color="k", ls=":", lw=1.0,
                 label="k·max(stretch, 0)")
    if scene.force_floor is not None:
        ax[0].axhline(scene.force_floor, color="0.5", lw=0.8, ls="--", label="floor y0*/2")
    ax[0].set_ylabel("force [N]")
    ax[0].legend(loc="best", fontsize=8)
    ax[1].stairs(1e3 * stretch, edges, baseline=None, color="C1", lw=1.5)
    ax[1].axhline(0.0, color="k", lw=0.5)
    ax[1].set_ylabel(f"‖p1 − {'p2' if hook else 'pc'}‖ − L0 [mm]")
    if hook:
        distance = np.linalg.norm(pts[:, 3:6] - scene.pulley_bottom, axis=1)
        ax[2].stairs(y[:, 1], edges, baseline=None, color="C4", lw=1.5, label="pulley force y1 on p2")
        on = distance <= 1e-6
        if on.any():
            first = int(np.argmax(on))
            ax[2].axvspan(edges[first], edges[-1], color="C4", alpha=0.12, lw=0,
                          label=f"p2 at pb (‖p2 − pb‖ ≤ 1 µm) from t = {edges[first]:.2f} s")
        ax[2].set_ylabel("force [N]")
        ax[2].legend(loc="best", fontsize=8)
        title = "belt force ⊥ slack, pulley force ⊥ distance to pb"
    else:
        title = "belt force above its floor y0*/2 only when taut"
    ax[-1].set_xlabel("t [s]")
    ax[0].set_title(f"{title[:1].upper()}{title[1:]}", fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, dpi=DPI, bbox_inches=None)


def animate(solution: Any, scene: BeltScene, path: str | Path, max_frames: int = DEFAULT_FRAMES) -> Path:
    """An animated GIF of the belt in the plane of motion: the pulleys, the targets, the belt between its two ends
    (solid dark while taut, i.e. while its force y[0] acts; dashed grey while slack) and the paths so far."""
    i, j = scene.plane
    p1, p2 = scene.paths[0][1], scene.paths[1][1]
    force = np.asarray(solution.y[:, -1, 0], dtype=float)
    taut = np.append(force, force[-1]) > 1e-6 * max(float(np.abs(force).max()), 1e-12)
    t = np.asarray(solution.physical_times, dtype=float)
    fig = _figure(figsize=(5.2, 4.6), dpi=80, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for n, (_, centre) in enumerate(scene.pulleys):
        ring = _circle_xz(centre, scene.pulley_radius)
        ax.plot(ring[:, i], ring[:, j], color=PULLEY_COLOUR, lw=2.0, label="pulleys" if n == 0 else None)
    for label, target, colour in scene.targets:
        ax.plot([target[i]], [target[j]], "o", mfc="none", mec=colour, ms=12, mew=2.0, label=label)
    every = np.concatenate([p1, p2] + [_circle_xz(c, scene.pulley_radius) for _, c in scene.pulleys])
    lo, hi = every[:, [i, j]].min(axis=0), every[:, [i, j]].max(axis=0)
    pad = 0.08 * float(max((hi - lo).max(), 1e-3))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel=f"{'xyz'[i]} [m]", ylabel=f"{'xyz'[j]} [m]")
    ax.grid(True, lw=0.3)
    ax.plot([], [], color=BELT_COLOUR, lw=2.0, label="belt, taut")
    ax.plot([], [], color="0.6", lw=1.5, ls="--", label="belt, slack")
    ax.legend(fontsize=7, loc="center", framealpha=0.85)  # the middle of the plane stays clear of the belt
    trail1, = ax.plot([], [], color=P1_COLOUR, lw=1.0)
    trail2, = ax.plot([], [], color=P2_COLOUR, lw=1.0)
    belt, = ax.plot([], [], lw=2.0)
    ends, = ax.plot([], [], "o", color="k", ms=5)
    clock = ax.set_title(" ", fontsize=10)

    def update(k: int) -> None:
        trail1.set_data(p1[: k + 1, i], p1[: k + 1, j])
        trail2.set_data(p2[: k + 1, i], p2[: k + 1, j])
        belt.set_data([p1[k, i], p2[k, i]], [p1[k, j], p2[k, j]])
        belt.set_color(BELT_COLOUR if taut[k] else "0.6")
        belt.set_linestyle("-" if taut[k] else "--")
        ends.set_data([p1[k, i], p2[k, i]], [p1[k, j], p2[k, j]])
        clock.set_text(f"{scene.title}:  t = {t[k]:.2f} s")

    return write_gif(fig, [trail1, trail2, belt, ends, clock], update, frame_indices(len(p1), max_frames), path)


def bdu_plots(solution: Any, scene: BeltScene, out_dir: str | Path, gif: bool = False) -> list[Path]:
    """``keypoints.png`` (3-D paths and side view), ``belt.png`` (force and stretch) and (``gif``) ``belt.gif`` in
    ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = [plot_keypoints(solution, scene, out / "keypoints.png"), plot_belt(solution, scene, out / "belt.png")]
    if gif:
        written.append(animate(solution, scene, out / "belt.gif"))
    return written
