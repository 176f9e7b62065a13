"""Animations of planar mechanisms (pendulums, carts, linkages, a quadrotor seen from the side): rods and bodies
drawn from the state at each frame, fixed scenery (rails, walls), and contact forces as arrows that appear only
while they act.

A ``Mechanism`` says how to draw one state; it knows nothing of the problem class, so an example describes its
own geometry in a few lines and this module draws every one the same way (blitting, ``animation.write_gif``).
Lengths are metres, the time axis the solution's physical time.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .animation import DEFAULT_FRAMES, frame_indices, write_gif
from .figure import new_figure

GIF_DPI = 80

#: ``state (n_d,) -> polylines`` (each (n, 2), world metres).
Shapes = Callable[[np.ndarray], Sequence[np.ndarray]]
#: ``state index (0..T) -> [(point (2,), force (2,)), ...]``: the contact forces acting at that instant, in N.
Forces = Callable[[int], Sequence[tuple[np.ndarray, np.ndarray]]]


@dataclass(frozen=True)
class Mechanism:
    """What an animation draws at each state.

    ``links``: the rods, open polylines drawn thick with a joint marker at every vertex. ``bodies``: closed outlines
    drawn filled (a cart, a quadrotor's frame). ``scenery``: fixed polylines with a label each (a rail, a wall).
    ``forces``: contact forces per state index, drawn as arrows ending at their point of action, scaled so that
    ``force_scale`` newtons are one metre, named ``force_label`` in the legend. ``limits``: the world box
    ``((x_lo, x_hi), (y_lo, y_hi))``; None fits every frame.
    """

    links: Shapes
    bodies: Shapes = field(default=lambda x: ())
    scenery: tuple[tuple[np.ndarray, str], ...] = ()
    forces: Forces | None = None
    force_scale: float = 1.0
    force_label: str = "contact force"
    limits: tuple[tuple[float, float], tuple[float, float]] | None = None


def _fit(mech: Mechanism, states: np.ndarray) -> tuple[tuple[float, float], tuple[float, float]]:
    if mech.limits is not None:
        return mech.limits
    pts = [p for x in states for shape in (*mech.links(x), *mech.bodies(x)) for p in np.asarray(shape)]
    pts += [p for line, _ in mech.scenery for p in np.asarray(line)]
    every = np.asarray(pts, dtype=float)
    lo, hi = every.min(axis=0), every.max(axis=0)
    pad = 0.08 * float(max((hi - lo).max(), 1e-3))
    return (lo[0] - pad, hi[0] + pad), (lo[1] - pad, hi[1] + pad)


def animate(solution: Any, mech: Mechanism, path: str | Path, max_frames: int = DEFAULT_FRAMES,
            title: str = "") -> Path:
    """An animated GIF of ``solution``'s states drawn by ``mech`` (at most ``max_frames`` frames, the physical time
    in the title). Returns the path written."""
    from matplotlib.patches import Polygon

    x = np.asarray(solution.x, dtype=float)
    t = np.asarray(solution.physical_times, dtype=float)
    frames = frame_indices(len(x), max_frames)
    (xlo, xhi), (ylo, yhi) = _fit(mech, x[frames])
    width = 4.8
    height = float(np.clip(width * (yhi - ylo) / max(xhi - xlo, 1e-9), 2.4, 6.0)) + 0.5
    fig = new_figure(figsize=(width, height), dpi=GIF_DPI, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for line, label in mech.scenery:
        line = np.asarray(line, dtype=float)
        ax.plot(line[:, 0], line[:, 1], color="0.45", lw=2.0, label=label, zorder=1)
    ax.set_xlim(xlo, xhi)
    ax.set_ylim(ylo, yhi)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("height [m]")
    ax.grid(True, alpha=0.3)
    first = x[frames[0]]
    links = [ax.plot(*np.asarray(link, dtype=float).T, "-o", color="tab:blue", lw=3.0, ms=4, mfc="white",
                     zorder=3)[0] for link in mech.links(first)]
    bodies = [ax.add_patch(Polygon(np.asarray(b, dtype=float), closed=True, facecolor="tab:blue", alpha=0.35,
                                   edgecolor="tab:blue", lw=1.5, zorder=2)) for b in mech.bodies(first)]
    n_forces = max((len(mech.forces(i)) for i in frames), default=0) if mech.forces is not None else 0
    arrows = [ax.plot([], [], color="firebrick", lw=2.0, zorder=4)[0] for _ in range(n_forces)]
    heads = [ax.plot([], [], "v", color="firebrick", ms=6, zorder=4)[0] for _ in range(n_forces)]
    if n_forces:
        ax.plot([], [], color="firebrick", lw=2.0, label=mech.force_label)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best", framealpha=0.85)
    clock = ax.set_title(" ", fontsize=10)

    def update(i: int) -> None:
        for artist, shape in zip(links, mech.links(x[i]), strict=True):
            artist.set_data(*np.asarray(shape, dtype=float).T)
        for artist, shape in zip(bodies, mech.bodies(x[i]), strict=True):
            artist.set_xy(np.asarray(shape, dtype=float))
        acting = list(mech.forces(i)) if mech.forces is not None else []
        for n, (arrow, head) in enumerate(zip(arrows, heads, strict=True)):
            if n < len(acting):
                point, force = (np.asarray(v, dtype=float) for v in acting[n])
                tail = point - force / mech.force_scale
                arrow.set_data([tail[0], point[0]], [tail[1], point[1]])
                head.set_data([point[0]], [point[1]])
                head.set_marker((3, 0, float(np.degrees(np.arctan2(force[1], force[0]))) - 90.0))
            else:
                arrow.set_data([], [])
                head.set_data([], [])
        clock.set_text(f"{title}{':  ' if title else ''}t = {t[i]:.2f} s")

    return write_gif(fig, [*links, *bodies, *arrows, *heads, clock], update, frames, path)


def pendulum(length: float, pivot: tuple[float, float] = (0.0, 0.0), angle: int = 0) -> Shapes:
    """A rod from ``pivot`` at angle ``x[angle]`` from hanging straight down (counter-clockwise positive)."""
    p = np.asarray(pivot, dtype=float)

    def links(x: np.ndarray) -> list[np.ndarray]:
        q = float(x[angle])
        return [np.array([p, p + length * np.array([np.sin(q), -np.cos(q)])])]

    return links


def chain(lengths: Sequence[float], angles: Sequence[int], relative: bool = True) -> Shapes:
    """Rods in series from the origin, each at ``x[angles[i]]`` from hanging down, relative to the previous rod
    (``relative``, a double pendulum's or an acrobot's joint angles) or absolute."""
    def links(x: np.ndarray) -> list[np.ndarray]:
        pts, q = [np.zeros(2)], 0.0
        for length, i in zip(lengths, angles, strict=True):
            q = q + float(x[i]) if relative else float(x[i])
            pts.append(pts[-1] + length * np.array([np.sin(q), -np.cos(q)]))
        return [np.array(pts)]

    return links


def box(centre: np.ndarray, half_width: float, half_height: float, angle: float = 0.0) -> np.ndarray:
    """The four corners of a rectangle centred at ``centre``, turned by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    corners = np.array([[-half_width, -half_height], [half_width, -half_height], [half_width, half_height],
                        [-half_width, half_height]])
    return corners @ np.array([[c, s], [-s, c]]) + np.asarray(centre, dtype=float)


def cart_pole(positions: np.ndarray, length: float, *, position: int = 0, angle: int = 1,
              hanging_zero: bool = True, **extra: Any) -> Mechanism:
    """A cart on a rail (long enough for ``positions``, the cart's positions over the motion) with a pole of
    ``length``: the cart position is ``x[position]``, the pole angle ``x[angle]``, measured from hanging down
    (``hanging_zero``) or from upright, counter-clockwise. ``extra``: further ``Mechanism`` fields (walls, forces)."""
    def links(x: np.ndarray) -> list[np.ndarray]:
        q = float(x[angle])
        base = np.array([float(x[position]), 0.0])
        direction = np.array([np.sin(q), -np.cos(q)]) if hanging_zero else np.array([-np.sin(q), np.cos(q)])
        return [np.array([base, base + length * direction])]

    rail = np.array([[float(np.min(positions)) - 0.5 * length, -0.15 * length],
                     [float(np.max(positions)) + 0.5 * length, -0.15 * length]])
    scenery = ((rail, "rail"), *extra.pop("scenery", ()))
    half_width, half_height = 0.3 * length, 0.12 * length  # a cart in proportion to its pole
    return Mechanism(links=links, bodies=lambda x: [box((float(x[position]), 0.0), half_width, half_height)],
                     scenery=scenery, **extra)
