"""Generic figures of a ``Solution``: states, controls and algebraic variables against time.

matplotlib is imported inside the functions, never at module import, so the core never depends on it. Figures are
built as ``matplotlib.figure.Figure`` objects and written with the Agg canvas: no pyplot state is created and the
backend of an interactive session is left alone.

What is drawn where (shapes as in ``Solution``):

* states: ``x`` (T+1, n_d) at the element boundaries ``times`` plus the *interior* collocation states
  ``x_points[t, k]`` at ``collocation_times[t, k]`` (points strictly inside an element; a collocation point at
  an element's end is the boundary value already drawn);
* controls ``u`` and algebraic variables ``y`` (T, K, n) exist only at the collocation points. With one point per
  element (Radau(1) = implicit Euler, explicit Euler, Legendre(1)) they are piecewise constant over each element
  and drawn as steps over ``times``; with K > 1 as a line through the points.

Variables are labelled with the problem's names and units (``Solution.label``); the time axis is physical time
(``Solution.physical_times``), so a minimum-time problem on a normalised grid is drawn in seconds. Columns the
package appended (collision avoidance, ``Solution.added``) go to their own figure, ``collision_variables.png``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .axes import fold_offset, legend_entries
from .figure import new_figure, save_figure
from .limits import Limits, PartBounds, near

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..results.solution import Solution

#: Above this many variables a figure overlays several variables per panel instead of one panel each.
MAX_PANELS = 12
#: Markers are drawn only while a series has at most this many points (beyond, they hide the line).
MAX_MARKERS = 80
#: A collision panel with more lines than this gets one legend entry per pair instead of one per line.
MAX_LEGEND_LINES = 8
DPI = 110

_KINDS = {"x": "states", "u": "controls", "y": "algebraic variables"}




def variable_labels(solution: Solution, labels: Mapping[str, Sequence[str]] | None = None) -> dict[str, list[str]]:
    """Labels for ``x``, ``u`` and ``y``: the given ones (e.g. ``{"x": ["θ [rad]", "ω [rad/s]"]}``), else the
    solution's names and units (``θ [rad]``, or ``x[0]`` for an unnamed variable)."""
    sizes = {"x": solution.x.shape[1], "u": solution.u.shape[2], "y": solution.y.shape[2]}
    labels = dict(labels or {})
    unknown = sorted(set(labels) - set(sizes))
    if unknown:
        raise ValueError(f"labels has keys {unknown}; expected some of 'x', 'u', 'y'")
    out = {}
    for key, n in sizes.items():
        given = list(labels.get(key, ()))
        if given and len(given) != n:
            raise ValueError(f"labels[{key!r}] has {len(given)} entries; the solution has {n} {_KINDS[key]}")
        out[key] = given or [solution.label(key, i) for i in range(n)]
    return out


def plot_solution(solution: Solution, out_dir: str | Path,
                  labels: Mapping[str, Sequence[str]] | None = None, limits: Limits | None = None) -> list[Path]:
    """Write ``states.png``, ``controls.png`` (when the problem has controls), ``algebraic.png`` (when it has
    algebraic variables) and ``collision_variables.png`` (when the package appended collision-avoidance variables)
    into ``out_dir``.

    ``labels`` optionally overrides the names: a mapping with keys ``"x"``, ``"u"``, ``"y"``, each a sequence of
    one label per variable (units in the label, e.g. ``"θ [rad]"``). ``limits`` (``Limits.of(spec)``) adds the
    finite bounds of each variable near its values (dashed grey) and the final-state targets (a star at t_f, or a
    bar for a final interval). Returns the paths written, in that order.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    names = variable_labels(solution, labels)
    own = {"u": solution.u.shape[2] - int(solution.added.get("u", 0)),
           "y": solution.y.shape[2] - int(solution.added.get("y", 0))}
    paths = [_save(states_figure(solution, names["x"], limits), out_dir / "states.png")]
    if own["u"]:
        paths.append(_save(points_figure(solution, solution.u[:, :, : own["u"]], "controls", names["u"][: own["u"]],
                                         limits and limits.part("u")), out_dir / "controls.png"))
    if own["y"]:
        paths.append(_save(points_figure(solution, solution.y[:, :, : own["y"]], "algebraic variables",
                                         names["y"][: own["y"]], limits and limits.part("y")),
                           out_dir / "algebraic.png"))
    extra = np.concatenate([solution.y[:, :, own["y"]:], solution.u[:, :, own["u"]:]], axis=2)
    if extra.shape[2]:
        paths.append(_save(collision_figure(solution, extra, names["y"][own["y"]:] + names["u"][own["u"]:]),
                           out_dir / "collision_variables.png"))
    return paths


def states_figure(solution: Solution, labels: Sequence[str], limits: Limits | None = None) -> Figure:
    """One panel per state: boundary values and interior collocation values joined in time order; with ``limits``
    the bounds near the values and the final-state targets."""
    times = np.asarray(solution.physical_times, dtype=float)
    tc = np.asarray(solution.physical_collocation_times, dtype=float)
    h = np.diff(times)[:, None]
    tau = (tc - times[:-1, None]) / np.where(h == 0, 1.0, h)
    interior = (tau > 1e-9) & (tau < 1 - 1e-9)  # (T, K)
    t_in = tc[interior]
    x_in = solution.x_points[interior]  # (n_interior, n_d)
    t_all = np.concatenate([times, t_in])
    order = np.argsort(t_all, kind="stable")
    x_all = np.concatenate([solution.x, x_in])[order]
    t_all = t_all[order]
    markers = t_all.size <= MAX_MARKERS

    def draw(ax: Axes, i: int, label: str | None) -> None:
        (line,) = ax.plot(t_all, x_all[:, i], lw=1.5, label=label)
        if markers:
            ax.plot(times, solution.x[:, i], "o", ms=3, color=line.get_color(),
                    label="element boundaries" if label is None else None)
            if t_in.size:
                ax.plot(t_in, x_in[:, i], "o", ms=3, mfc="white", color=line.get_color(),
                        label="collocation points" if label is None else None)
        if limits is not None:
            bounds = limits.part("x")
            _draw_bounds(ax, times, bounds.lb[:-1, i], bounds.ub[:-1, i], x_all[:, i])
            _draw_target(ax, times[-1], limits.lb_final[i], limits.ub_final[i], x_all[:, i])

    return _grid_figure(solution, "states", labels, draw)


def points_figure(solution: Solution, values: np.ndarray, what: str, labels: Sequence[str],
                  bounds: PartBounds | None = None) -> Figure:
    """One panel per column of ``values`` (T, K, n), variables at the collocation points, against physical time;
    ``what`` names them in the title (``"controls"``); ``bounds`` are drawn where finite and near the values."""
    times = np.asarray(solution.physical_times, dtype=float)
    tc = np.asarray(solution.physical_collocation_times, dtype=float).ravel()
    T, K, n = values.shape
    flat = values.reshape(T * K, n)
    markers = flat.shape[0] <= MAX_MARKERS

    def draw(ax: Axes, i: int, label: str | None) -> None:
        color = _draw_points(ax, times, tc, values[:, :, i], label=label, lw=1.5)
        if markers:
            ax.plot(tc, flat[:, i], "o", ms=3, color=color, label="collocation points" if label is None else None)
        if bounds is not None:
            _draw_bounds(ax, times, bounds.lb[:-1, i], bounds.ub[:-1, i], flat[:, i])

    return _grid_figure(solution, f"{what} ({_points_note(K)})", labels, draw)


def collision_figure(solution: Solution, values: np.ndarray, labels: Sequence[str]) -> Figure:
    """The collision-avoidance variables the package appended, ``values`` (T, K, n) at the collocation points:
    one panel per kind of variable (the name after ``": "`` without its index, e.g. ``sigma1`` of
    ``"collision obstacle 0–slider: sigma1[2]"``), one line per pair of bodies and index, the colour naming the
    pair and the line style the index, with a legend beside the panel (past ``MAX_LEGEND_LINES`` lines in a
    panel, one entry per pair naming its index range: 4 pairs × 8 vertices do not fit beside a panel). A fixed
    layout in one column."""
    times = np.asarray(solution.physical_times, dtype=float)
    tc = np.asarray(solution.physical_collocation_times, dtype=float)
    kinds: dict[str, list[tuple[str, str, int]]] = {}
    pairs: dict[str, int] = {}
    for i, label in enumerate(labels):
        pair, _, var = label.removeprefix("collision ").rpartition(": ")
        kind, bracket, index = var.partition("[")
        kinds.setdefault(kind, []).append((pair, f"[{index}" if bracket else "", i))
        pairs.setdefault(pair, len(pairs))
    width, panel_h, left, right, top, bottom, gap = 9.0, 1.45, 0.85, 2.6, 0.8, 0.6, 0.45
    nrows = max(len(kinds), 1)
    height = top + bottom + nrows * panel_h + (nrows - 1) * gap
    fig = new_figure(figsize=(width, height), dpi=DPI)
    axes = fig.subplots(nrows, 1, sharex=True, squeeze=False, gridspec_kw={
        "left": left / width, "right": 1 - right / width, "top": 1 - top / height, "bottom": bottom / height,
        "hspace": gap / panel_h}).ravel()
    t0, tf = float(times[0]), float(times[-1])
    axes[0].set_xlim(t0 - 0.01 * (tf - t0), tf + 0.01 * (tf - t0))
    styles = ("-", "--", ":", "-.")
    for ax, (kind, members) in zip(axes, kinds.items()):
        seen: dict[str, int] = {}
        compact = len(members) > MAX_LEGEND_LINES
        for pair, index, i in members:
            j = seen[pair] = seen.get(pair, -1) + 1  # the line style restarts for every pair
            _draw_points(ax, times, tc.ravel(), values[:, :, i], label=f"{pair} {index}".strip() or kind,
                         lw=1.2, color=f"C{pairs[pair] % 10}", ls=styles[j % len(styles)])
        ax.set_title(kind, loc="left", fontsize=10)
        ax.grid(True, alpha=0.4)
        if compact:
            from matplotlib.lines import Line2D

            ranges: dict[str, list[str]] = {}
            for pair, index, _ in members:
                ranges.setdefault(pair, []).append(index)
            handles = [Line2D([], [], lw=1.2, color=f"C{pairs[pair] % 10}") for pair in ranges]
            names = [f"{pair} {idx[0]}–{idx[-1]}".strip() if len(idx) > 1 else f"{pair} {idx[0]}".strip()
                     for pair, idx in ranges.items()]
            ax.legend(handles, names, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False,
                      ncols=1 if len(names) <= MAX_LEGEND_LINES else 2, title="line style: index",
                      title_fontsize=7, alignment="left")
        else:
            ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    axes[-1].set_xlabel("time [s]")
    status = "" if solution.success else f"   [FAILED: {solution.status.name}]"
    fig.suptitle(f"Collision-avoidance variables added by pyrobocop ({_points_note(values.shape[1])}){status}",
                 fontsize=10,
                 color="black" if solution.success else "firebrick")
    return fig


def _draw_points(ax: Axes, times: np.ndarray, tc: np.ndarray, column: np.ndarray, **style: Any) -> Any:
    """Draw one variable given at the collocation points, ``column`` (T, K): steps over the elements when K = 1,
    else a line through the points. Returns the colour used."""
    if column.shape[1] == 1:
        return ax.stairs(column[:, 0], times, baseline=None, **style).get_edgecolor()
    (line,) = ax.plot(tc, column.ravel(), **style)
    return line.get_color()


def _draw_bounds(ax: Axes, times: np.ndarray, lb: np.ndarray, ub: np.ndarray, values: np.ndarray) -> None:
    """The per-element bounds ``lb``/``ub`` (T,) as dashed grey steps, each side only where it is near the values."""
    for bound in (lb, ub):
        if near(bound, values):
            ax.stairs(np.where(np.isfinite(bound), bound, np.nan), times, baseline=None, color="0.45", lw=0.9,
                      ls="--", label="bounds", zorder=1)


def _draw_target(ax: Axes, tf: float, lb: float, ub: float, values: np.ndarray) -> None:
    """The bound on the final state: a star at t_f when it is pinned, a bar over the interval when it is finite."""
    if np.isfinite(lb) and lb == ub:
        ax.plot([tf], [lb], "*", ms=10, color="firebrick", label="final target", zorder=4)
    elif np.isfinite(lb) and np.isfinite(ub) and near(np.array([lb, ub]), values):
        ax.plot([tf, tf], [lb, ub], color="firebrick", lw=3, alpha=0.6, solid_capstyle="butt",
                label="final-state bounds", zorder=4)


def _points_note(K: int) -> str:
    return "piecewise constant over each element" if K == 1 else f"{K} collocation points per element"


def _grid_figure(solution: Solution, what: str, labels: Sequence[str], draw: Any) -> Figure:
    """Panels in a grid sharing the time axis; beyond ``MAX_PANELS`` variables several share a panel."""
    n = len(labels)
    per_panel = max(1, math.ceil(n / MAX_PANELS))
    groups = [list(range(i, min(i + per_panel, n))) for i in range(0, n, per_panel)]
    panels = max(len(groups), 1)
    ncols = 1 if panels <= 3 else 2 if panels <= 8 else 3
    nrows = math.ceil(panels / ncols)
    width = {1: 8.0, 2: 11.0, 3: 13.5}[ncols]
    fig = new_figure(figsize=(width, 1.0 + 2.1 * nrows), dpi=DPI)
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False, gridspec_kw=_margins(width, 1.0 + 2.1 * nrows,
                                                                                       nrows, ncols)).ravel()
    for ax in axes[panels:]:
        ax.remove()
    t0, tf = float(solution.physical_times[0]), float(solution.physical_times[-1])
    pad = 0.01 * (tf - t0)
    axes[0].set_xlim(t0 - pad, tf + pad)  # shared: every panel spans the whole horizon
    for j, (ax, group) in enumerate(zip(axes, groups)):
        for i in group:
            draw(ax, i, labels[i] if per_panel > 1 else None)
        names = [labels[i] for i in group]
        ax.set_title(", ".join(names) if len(names) <= 2 else f"{names[0]} … {names[-1]}", loc="left", fontsize=10)
        ax.grid(True, alpha=0.4)
        fold_offset(ax)
        if per_panel > 1:
            ax.legend(fontsize=7, loc="best")
        if j + ncols >= panels:  # lowest panel of its column
            ax.set_xlabel("time [s]")
            ax.tick_params(labelbottom=True)
    if per_panel == 1 and n:
        handles, names = legend_entries(axes[:panels])
        if handles:
            fig.legend(handles, names, loc="lower center", ncols=len(handles), fontsize=8, frameon=False)
    status = "" if solution.success else f"   [FAILED: {solution.status.name}]"
    title = f"{what[:1].upper()}{what[1:]}{status}"
    fig.suptitle(title, fontsize=11, color="black" if solution.success else "firebrick")
    if not n:
        fig.text(0.5, 0.5, f"no {what}", ha="center")
    return fig


def _margins(width: float, height: float, nrows: int, ncols: int) -> dict[str, float]:
    """A fixed layout in inches (tick labels, panel titles, the suptitle and the legend row), as gridspec fractions:
    computing it is far cheaper than a layout engine, which draws the figure once more to measure it."""
    left, right, top, bottom, between_rows, between_cols = 0.85, 0.25, 0.6, 0.85, 0.55, 0.8
    panel_h = (height - top - bottom - between_rows * (nrows - 1)) / nrows
    panel_w = (width - left - right - between_cols * (ncols - 1)) / ncols
    return {"left": left / width, "right": 1 - right / width, "top": 1 - top / height, "bottom": bottom / height,
            "hspace": between_rows / panel_h, "wspace": between_cols / panel_w}


def _save(fig: Figure, path: Path) -> Path:
    return save_figure(fig, path, dpi="figure", bbox_inches=None)
