"""Figures of a closed loop: states against the reference, controls, contact mode per step, solve-time histogram.

Uses ``matplotlib.figure.Figure`` directly (no pyplot, no global backend state); imported only when plotting.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .figure import new_figure, save_figure


def plot_closed_loop(loop: Any, *, state_names: Sequence[str], control_names: Sequence[str],
                     modes: Sequence[str], reference: np.ndarray | None = None, title: str = ""):
    """Four panels: the plant's states at the samples (``reference`` (N+1, n_d) dashed, NaN where none), the
    applied controls (held over each sample), the contact mode of each step (``modes``, one label per step) with
    fallback steps marked, and the histogram of the controller's per-step wall time."""
    t, states, controls = loop.times, loop.states, loop.controls
    fig = new_figure(figsize=(12.0, 8.0))
    (a_x, a_u), (a_m, a_h) = fig.subplots(2, 2)
    for i, name in enumerate(state_names):
        line, = a_x.plot(t, states[:, i], label=name)
        if reference is not None and np.isfinite(reference[:, i]).any():
            a_x.plot(t, reference[:, i], "--", color=line.get_color(), lw=1.0)
    a_x.set(xlabel="t [s]", title="states (dashed: reference)")
    a_x.legend(fontsize=8)
    for j, name in enumerate(control_names):
        a_u.step(t[:-1], controls[:, j], where="post", label=name)
    a_u.set(xlabel="t [s]", title="applied controls")
    a_u.legend(fontsize=8)
    labels = sorted(set(modes))
    level = np.array([labels.index(m) for m in modes])
    a_m.scatter(t[:-1], level, s=10, c=level, cmap="viridis")
    fallback = np.array([s.fallback for s in loop.steps])
    if fallback.any():
        a_m.scatter(t[:-1][fallback], level[fallback], s=40, facecolors="none", edgecolors="red",
                    label="fallback (previous plan)")
        a_m.legend(fontsize=8)
    a_m.set_yticks(range(len(labels)), labels)
    a_m.set(xlabel="t [s]", title="contact mode per step")
    ms = 1e3 * loop.wall_s
    timing = loop.timing()
    a_h.hist(ms, bins=30, color="0.5")
    for key, style in (("median_s", "-"), ("p95_s", "--")):
        a_h.axvline(1e3 * timing[key], color="k", ls=style, label=f"{key[:-2]} {1e3 * timing[key]:.1f} ms")
    a_h.set(xlabel="controller step wall time [ms]", ylabel="steps",
            title=f"per-step time (median {timing['median_iterations']:.0f} IPOPT iterations)")
    a_h.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    return fig


def plot_path(loop: Any, reference_xy: np.ndarray, title: str = ""):
    """The plane: the reference path and the plant's (x, y) at the samples, with the disturbance kicks marked."""
    fig = new_figure(figsize=(6.0, 5.0))
    ax = fig.subplots()
    ax.plot(reference_xy[:, 0], reference_xy[:, 1], "k--", lw=1.0, label="reference")
    ax.plot(loop.states[:, 0], loop.states[:, 1], label="closed loop")
    kicked = [k for k, p in enumerate(loop.plant_steps) if np.any(p.kick)]
    if kicked:
        ax.plot(loop.states[kicked, 0], loop.states[kicked, 1], "rv", label="push")
    ax.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", title=title or "path")
    ax.legend(fontsize=8)
    return fig


def write_closed_loop_figures(figures: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """Save ``{name: figure}`` as ``out_dir/name.png``."""
    return [save_figure(fig, Path(out_dir) / f"{name}.png") for name, fig in figures.items()]
