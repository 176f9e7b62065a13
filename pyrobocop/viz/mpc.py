"""Figures of a closed loop: states against the reference, controls, contact mode per step, solve-time histogram.

Uses ``matplotlib.figure.Figure`` directly (no pyplot, no global backend state); imported only when plotting.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .figure import new_figure, save_figure


def _unit(name: str) -> str:
    """The unit in a label's brackets (``"θ [rad]"`` → ``"rad"``), ``""`` for a unitless quantity."""
    inside = name.rpartition("[")[2]
    return inside.partition("]")[0] if "[" in name and "]" in inside else ""


def _pushes(loop: Any) -> np.ndarray:
    """Times of the samples at whose start the plant applied a disturbance."""
    kicks = [k for k, p in enumerate(loop.plant_steps) if p.kick is not None and np.any(p.kick)]
    return np.asarray(loop.times)[kicks]


def plot_closed_loop(loop: Any, *, state_names: Sequence[str], control_names: Sequence[str],
                     modes: Sequence[str] | None = None, reference: np.ndarray | None = None, title: str = ""):
    """The plant's states at the samples, one panel per unit (``reference`` (N+1, n_d) drawn black dashed above
    them, NaN where none), the applied controls (held over each sample), the contact mode of each step (``modes``,
    one label per step, a categorical colour each; without ``modes``: the steps that fell back to the previous
    plan) with fallback steps marked, and the histogram of the
    controller's per-step wall time. Pushes of the plant's disturbance are vertical dotted lines on every time axis.
    """
    t, states, controls = loop.times, loop.states, loop.controls
    groups: dict[str, list[int]] = {}
    for i, name in enumerate(state_names):
        groups.setdefault(_unit(name), []).append(i)
    rows = len(groups) + 1
    width, panel_h = 13.0, 1.9
    height = 0.9 + 0.55 + rows * panel_h + (rows - 1) * 0.3
    fig = new_figure(figsize=(width, height))
    top, bottom = 1 - 0.9 / height, 0.55 / height
    grid = fig.add_gridspec(rows, 1, left=0.8 / width, right=0.56, top=top, bottom=bottom, hspace=0.3 / panel_h)
    side = fig.add_gridspec(2, 1, left=0.72, right=1 - 0.25 / width, top=top, bottom=bottom, hspace=0.35)
    left = [fig.add_subplot(grid[r, 0]) for r in range(rows)]
    for ax in left[1:]:
        ax.sharex(left[0])
    pushes = _pushes(loop)
    for ax, (unit, members) in zip(left, groups.items()):
        for n, i in enumerate(members):
            ax.plot(t, states[:, i], lw=1.4, label=state_names[i])
            if reference is not None and np.isfinite(reference[:, i]).any():
                ax.plot(t, reference[:, i], "--", color="k", lw=1.0, zorder=5, label="reference" if n == 0 else None)
        ax.set_ylabel(f"[{unit}]" if unit else "(unitless)")
    for j, name in enumerate(control_names):
        left[-1].step(t[:-1], controls[:, j], where="post", lw=1.2, label=name)
    left[-1].set_ylabel(" / ".join(sorted({f"[{_unit(n)}]" if _unit(n) else "(unitless)" for n in control_names})))
    left[-1].set_title("applied controls", loc="left", fontsize=9)
    left[0].set_title("plant states at the samples", loc="left", fontsize=9)
    for ax in left:
        for k, when in enumerate(pushes):
            ax.axvline(when, color="firebrick", ls=":", lw=1.2, label="push" if k == 0 else None)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
        if ax is not left[-1]:
            ax.tick_params(labelbottom=False)
    left[-1].set_xlabel("time [s]")
    fig.align_ylabels(left)

    a_m = fig.add_subplot(side[0, 0], sharex=left[0])
    fallback = np.array([s.fallback for s in loop.steps])
    if modes is None:
        modes = ["fallback" if f else "solved" for f in fallback]
    labels = list(dict.fromkeys(sorted(set(modes))))
    level = np.array([labels.index(m) for m in modes])
    colours = [f"C{i % 10}" for i in range(len(labels))]
    for i, label in enumerate(labels):
        on = level == i
        a_m.scatter(t[:-1][on], level[on], s=12, color=colours[i], label=label)
    if fallback.any():
        a_m.scatter(t[:-1][fallback], level[fallback], s=40, facecolors="none", edgecolors="red",
                    label="fallback (previous plan)")
    for when in pushes:
        a_m.axvline(when, color="firebrick", ls=":", lw=1.2)
    a_m.set_yticks(range(len(labels)), labels)
    a_m.set_ylim(-0.5, len(labels) - 0.5)
    a_m.set(xlabel="time [s]")
    a_m.set_title("contact mode per step", loc="left", fontsize=9)
    a_m.grid(True, axis="x", alpha=0.3)

    a_h = fig.add_subplot(side[1, 0])
    ms = 1e3 * loop.wall_s
    timing = loop.timing()
    a_h.hist(ms, bins=30, color="0.5")
    for key, style in (("median_s", "-"), ("p95_s", "--")):
        a_h.axvline(1e3 * timing[key], color="k", ls=style, label=f"{key[:-2]} {1e3 * timing[key]:.1f} ms")
    a_h.set(xlabel="controller step wall time [ms]", ylabel="steps")
    a_h.set_title(f"per-step time (median {timing['median_iterations']:.0f} IPOPT iterations)", loc="left",
                  fontsize=9)
    a_h.legend(fontsize=8)
    if title:
        fig.suptitle(title, fontsize=11, y=1 - 0.25 / height)
    return fig


def plot_path(loop: Any, reference_xy: np.ndarray, title: str = ""):
    """The plane: the reference path and the plant's (x, y) at the samples, with the disturbance kicks marked."""
    fig = new_figure(figsize=(6.0, 5.0))
    ax = fig.subplots()
    ax.plot(reference_xy[:, 0], reference_xy[:, 1], "k--", lw=1.0, label="reference")
    ax.plot(loop.states[:, 0], loop.states[:, 1], label="closed loop")
    kicked = [k for k, p in enumerate(loop.plant_steps) if p.kick is not None and np.any(p.kick)]
    if kicked:
        ax.plot(loop.states[kicked, 0], loop.states[kicked, 1], "rv", label="push")
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title=title or "Path against the reference")
    ax.legend(fontsize=8)
    return fig


def write_closed_loop_figures(figures: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """Save ``{name: figure}`` as ``out_dir/name.png``."""
    return [save_figure(fig, Path(out_dir) / f"{name}.png") for name, fig in figures.items()]
