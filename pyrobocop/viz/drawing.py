"""Drawing pieces shared by the planar scene figures (pushing, objects): convex outlines, obstacles with their safety
margin and label, and time as colour with its colour bar.

matplotlib is imported inside the functions; the core never imports this module.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

OBSTACLE_FACE, OBSTACLE_EDGE, MARGIN_EDGE = "0.78", "0.3", "0.45"
TIME_COLOURMAP = "viridis"


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def convex_outline(points: np.ndarray) -> np.ndarray:
    """Closed outline (m+1, 2) of the convex hull of ``points`` (n, 2), counter-clockwise, whatever their order."""
    P = np.asarray(points, dtype=float).reshape(-1, 2)
    P = P[np.lexsort((P[:, 1], P[:, 0]))]
    if len(P) >= 3:
        def half(seq):
            hull: list[np.ndarray] = []
            for p in seq:
                while len(hull) >= 2 and _cross(hull[-1] - hull[-2], p - hull[-2]) <= 0:
                    hull.pop()
                hull.append(p)
            return hull
        P = np.array(half(P)[:-1] + half(P[::-1])[:-1])
    return np.vstack([P, P[:1]])


def margin_outline(vertices: np.ndarray, margin: float, samples: int = 16) -> np.ndarray:
    """Closed outline of the set of points within ``margin`` of the polygon with ``vertices`` (n, 2): the polygon
    grown by a disc (rounded corners, ``samples`` points per vertex)."""
    angles = np.linspace(0.0, 2 * np.pi, samples, endpoint=False)
    disc = margin * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return convex_outline((np.asarray(vertices, dtype=float)[:, None, :] + disc[None, :, :]).reshape(-1, 2))


def draw_obstacles(ax, obstacles: Sequence[np.ndarray], names: Sequence[str], margin: float | None,
                   unit: str = "m") -> None:
    """Static obstacles (vertex arrays (n, 2)) filled grey, each labelled inside, with the safety margin dashed
    around it when ``margin`` > 0. One legend entry for the obstacles and one for the margin."""
    from matplotlib.patches import Polygon

    for n, (V, name) in enumerate(zip(obstacles, names, strict=True)):
        outline = convex_outline(V)
        ax.add_patch(Polygon(outline[:-1], closed=True, facecolor=OBSTACLE_FACE, edgecolor=OBSTACLE_EDGE, lw=1.0,
                             zorder=1, label="obstacles" if n == 0 else None))
        if margin:
            grown = margin_outline(outline[:-1], margin)
            ax.plot(grown[:, 0], grown[:, 1], ls="--", color=MARGIN_EDGE, lw=0.8, zorder=1,
                    label=f"safety margin {margin:g} {unit}" if n == 0 else None)
        centre = outline[:-1].mean(axis=0)
        ax.text(centre[0], centre[1], name.replace(" ", "\n"), ha="center", va="center", fontsize=7, color="0.15",
                zorder=2)


def time_colours(times: np.ndarray):
    """(colour map, normalisation) mapping ``times`` [s] onto the time colour map."""
    from matplotlib import colormaps
    from matplotlib.colors import Normalize

    times = np.asarray(times, dtype=float)
    return colormaps[TIME_COLOURMAP], Normalize(float(times.min()), float(max(times.max(), times.min() + 1e-12)))


def scene_axes(fig, legend_rows: int = 2):
    """(axes, colour-bar axes) at fixed places: a layout engine would draw the figure once more to measure it. The
    scene axes keep equal scales by adjusting their data limits; ``legend_rows`` leaves room for a legend below."""
    bottom = 0.1 + 0.035 * legend_rows
    ax = fig.add_axes((0.12, bottom, 0.7, 0.93 - bottom))
    return ax, fig.add_axes((0.86, bottom, 0.03, 0.93 - bottom))


def equal_limits(ax, lo, hi) -> None:
    """Axis limits covering [lo, hi] (x, y) with equal scales that fill the axes box: the shorter range is
    widened about its centre to the box's proportions."""
    fig_w, fig_h = ax.figure.get_size_inches()
    box = ax.get_position()
    ratio = (box.height * fig_h) / (box.width * fig_w)  # height / width of the box
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    centre, span = (lo + hi) / 2, hi - lo
    span = np.maximum(span, [span[1] / ratio, span[0] * ratio])
    ax.set_xlim(centre[0] - span[0] / 2, centre[0] + span[0] / 2)
    ax.set_ylim(centre[1] - span[1] / 2, centre[1] + span[1] / 2)
    ax.set_aspect("equal", adjustable="box")


def frame_axes(ax, lo, hi, unit: str = "m") -> None:
    """A scene's axes: ``equal_limits`` over [lo, hi], x/y labels in ``unit`` and a light grid."""
    equal_limits(ax, lo, hi)
    ax.set_xlabel(f"x [{unit}]")
    ax.set_ylabel(f"y [{unit}]")
    ax.grid(True, lw=0.3, alpha=0.6)


def time_colourbar(fig, cax, cmap, norm, label: str = "time [s]"):
    """A colour bar in ``cax`` saying that colour means time."""
    from matplotlib.cm import ScalarMappable

    bar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), cax=cax)
    bar.set_label(label)
    return bar
