"""Figures for mode sequences: slider frames with the active face marked, inputs per mode in physical time, and
the animated sequence.

Uses ``matplotlib.figure.Figure`` directly (no pyplot, no global backend state); imported only when plotting.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..modes.results import ModeSequenceSolution
from .animation import DEFAULT_FRAMES, frame_indices, write_gif
from .axes import fold_offset
from .figure import new_figure as _figure


def _colors(n: int) -> list:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return [cmap(i % 10) for i in range(n)]


def _rotate(theta: float, pts: np.ndarray) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    return pts @ np.array([[c, s], [-s, c]])  # rows are points: R(θ) p for each row p


def plot_slider_frames(msol: ModeSequenceSolution, faces: Sequence[int], half_side: float,
                       contact_points: np.ndarray, inward_normals: np.ndarray, pusher_radius: float = 0.005,
                       frames_per_mode: int = 6, title: str | None = None):
    """The square slider at ``frames_per_mode`` instants of each mode, coloured by mode, its active face drawn
    thick with the pusher beside it, over the path of the slider's centre. ``faces[m]`` is the face index of mode m
    (rows of ``contact_points`` / ``inward_normals``, body frame). Rotation by +θ (the physical one)."""
    if len(faces) != len(msol.modes):
        raise ValueError(f"{len(faces)} faces for a sequence of {len(msol.modes)} modes; give one face per mode")
    fig = _figure(figsize=(6.4, 6.0))
    ax = fig.add_subplot(1, 1, 1)
    colors = _colors(len(msol.modes))
    corners = half_side * np.array([[-1, -1], [-1, 1], [1, 1], [1, -1], [-1, -1]], dtype=float)
    for mode, face, color in zip(msol.modes, faces, colors, strict=True):
        ax.plot(mode.x[:, 0], mode.x[:, 1], "-", color=color, lw=1.5,
                label=f"mode {mode.position + 1}: {mode.name} ({mode.duration:.3g} s)")
        picks = np.unique(np.linspace(0, len(mode.x) - 1, frames_per_mode).round().astype(int))
        n = np.asarray(inward_normals[face], dtype=float)
        p = np.asarray(contact_points[face], dtype=float)
        tangent = np.array([-n[1], n[0]])
        edge = np.vstack([p - half_side * tangent, p + half_side * tangent])
        pusher = p - (pusher_radius + 1e-4) * n
        for k, i in enumerate(picks):
            x, y, th = mode.x[i]
            alpha = 0.25 + 0.75 * (k + 1) / len(picks)
            sq = _rotate(th, corners) + (x, y)
            ax.plot(sq[:, 0], sq[:, 1], "-", color=color, lw=0.8, alpha=alpha)
            ed = _rotate(th, edge) + (x, y)
            ax.plot(ed[:, 0], ed[:, 1], "-", color=color, lw=3.0, alpha=alpha)
            pc = _rotate(th, pusher[None, :])[0] + (x, y)
            ax.add_patch(_circle(pc, pusher_radius, color, alpha))
    x0, xf = msol.x[0], msol.x[-1]
    ax.plot([x0[0]], [x0[1]], "ko", ms=4, label="start")
    ax.plot([xf[0]], [xf[1]], "k*", ms=8, label="goal")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"{' → '.join(msol.mode_names)}: total {msol.total_time:.3g} s")
    return fig


def _circle(center, radius, color, alpha):
    from matplotlib.patches import Circle

    return Circle(tuple(center), radius, color=color, alpha=alpha)


def plot_mode_inputs(msol: ModeSequenceSolution, labels: Sequence[str] | None = None, title: str | None = None):
    """Each control against physical time, coloured by mode, with the switch times marked."""
    n_u = max(m.u.shape[2] for m in msol.modes)
    labels = list(labels) if labels is not None else [f"u[{i}]" for i in range(n_u)]
    fig = _figure(figsize=(7.0, 2.2 * max(n_u, 1) + 0.6), layout="constrained")
    axes = list(fig.subplots(max(n_u, 1), 1, sharex=True, squeeze=False)[:, 0])
    colors = _colors(len(msol.modes))
    for i, ax in enumerate(axes):
        for mode, color in zip(msol.modes, colors, strict=False):
            if i >= mode.u.shape[2]:
                continue
            t = mode.collocation_times.reshape(-1)
            ax.step(t, mode.u[:, :, i].reshape(-1), where="pre", color=color,
                    label=f"mode {mode.position + 1}: {mode.name}")
        for ts in msol.switch_times[1:-1]:
            ax.axvline(ts, color="k", ls="--", lw=0.8)
        ax.set_ylabel(labels[i] if i < len(labels) else f"u[{i}]")
        ax.grid(True, alpha=0.3)
        ax.ticklabel_format(axis="y", useOffset=False)  # a nearly constant input must not get an offset like 1e−11
        fold_offset(ax, into="ylabel")
    axes[0].legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title or "inputs per mode (" + ", ".join(f"{d:.3g} s" for d in msol.durations) + ")")
    return fig


def animate_sequence(msol: ModeSequenceSolution, faces: Sequence[int], half_side: float,
                     contact_points: np.ndarray, inward_normals: np.ndarray, path: str | Path,
                     pusher_radius: float = 0.005, max_frames: int = DEFAULT_FRAMES) -> Path:
    """An animated GIF of a pushing mode sequence in physical time: the slider, its active face thick and the pusher
    on it, coloured by mode, the path so far, the start and the goal; the title names the mode and the time."""
    from matplotlib.patches import Circle, Polygon

    x, t = np.asarray(msol.x, dtype=float), np.asarray(msol.times, dtype=float)
    colors = _colors(len(msol.modes))
    mode_of = np.clip(np.searchsorted(msol.switch_times[1:-1], t, side="right"), 0, len(msol.modes) - 1)
    corners = half_side * np.array([[-1, -1], [-1, 1], [1, 1], [1, -1]], dtype=float)
    fig = _figure(figsize=(4.8, 4.8), dpi=80, layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    ax.plot(x[:, 0], x[:, 1], color="0.85", lw=0.8, zorder=1)
    ax.plot([x[0, 0]], [x[0, 1]], "ko", ms=4, label="start")
    ax.plot([x[-1, 0]], [x[-1, 1]], "k*", ms=8, label="goal")
    for mode, color in zip(msol.modes, colors, strict=True):
        ax.plot([], [], color=color, lw=3.0, label=f"mode {mode.position + 1}: {mode.name} face")
    pad = 2.5 * half_side
    ax.set_xlim(x[:, 0].min() - pad, x[:, 0].max() + pad)
    ax.set_ylim(x[:, 1].min() - pad, x[:, 1].max() + pad)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="x [m]", ylabel="y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")
    trail, = ax.plot([], [], color="0.3", lw=1.0, zorder=2)
    slider = ax.add_patch(Polygon(corners, closed=True, alpha=0.35, lw=1.5, zorder=3))
    face, = ax.plot([], [], lw=3.5, solid_capstyle="butt", zorder=3)
    pusher = ax.add_patch(Circle((0.0, 0.0), pusher_radius, edgecolor="k", lw=0.5, zorder=4))
    clock = ax.set_title(" ", fontsize=10)

    def update(i: int) -> None:
        m = int(mode_of[i])
        n = np.asarray(inward_normals[faces[m]], dtype=float)
        p = np.asarray(contact_points[faces[m]], dtype=float)
        tangent = np.array([-n[1], n[0]])
        centre, th = x[i, :2], x[i, 2]
        slider.set_xy(_rotate(th, corners) + centre)
        slider.set_facecolor(colors[m])
        slider.set_edgecolor(colors[m])
        edge = _rotate(th, np.vstack([p - half_side * tangent, p + half_side * tangent])) + centre
        face.set_data(edge[:, 0], edge[:, 1])
        face.set_color(colors[m])
        pusher.set_center(_rotate(th, (p - (pusher_radius + 1e-4) * n)[None, :])[0] + centre)
        pusher.set_facecolor(colors[m])
        trail.set_data(x[: i + 1, 0], x[: i + 1, 1])
        clock.set_text(f"mode {m + 1} ({msol.modes[m].name} face):  t = {t[i]:.2f} s")

    return write_gif(fig, [trail, slider, face, pusher, clock], update, frame_indices(len(x), max_frames), path)
