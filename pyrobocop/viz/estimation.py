"""Figures for parameter estimation: observed against estimated states, and Monte Carlo error box plots.

Uses ``matplotlib.figure.Figure`` directly (no pyplot, no global backend state); imported only when plotting.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .figure import new_figure as _figure


def _stacked(n: int, panel_h: float = 1.7, width: float = 9.0):
    """A figure of ``n`` panels in one column sharing the time axis, laid out in inches: the title and a legend row
    above the panels (never over the data), the time label below."""
    top, bottom, left, right, gap = 0.8, 0.55, 0.95, 0.2, 0.22
    height = top + bottom + n * panel_h + (n - 1) * gap
    fig = _figure(figsize=(width, height))
    axes = fig.subplots(n, 1, sharex=True, squeeze=False, gridspec_kw={
        "left": left / width, "right": 1 - right / width, "top": 1 - top / height, "bottom": bottom / height,
        "hspace": gap / panel_h})[:, 0]
    return fig, axes, 1 - 0.62 / height


def _legend_and_title(fig, axes, legend_y: float, title: str | None) -> None:
    from .axes import legend_entries

    handles, labels = legend_entries(axes)
    fig.legend(handles, labels, loc="center", bbox_to_anchor=(0.5, legend_y), ncols=len(labels), fontsize=8,
               frameon=False)
    if title:
        fig.suptitle(title, fontsize=10, y=1 - 0.06 / fig.get_figheight() * 2)


def plot_fit(solution: Any, times: np.ndarray, observed: np.ndarray, names: Sequence[str] | None = None,
             title: str | None = None):
    """One panel per state: the observations ``observed`` (T+1, n_d) at ``times`` as dots, the estimated
    trajectory ``solution.x`` as a line; a last panel with the algebraic variables ``solution.y`` (wall forces)."""
    times, observed = np.asarray(times, dtype=float), np.asarray(observed, dtype=float)
    x = np.asarray(solution.x)
    if observed.shape != x.shape or times.shape != (x.shape[0],):
        raise ValueError(f"observed {observed.shape} and times {times.shape} must match the solution's states "
                         f"{x.shape}")
    n = x.shape[1]
    names = list(names) if names is not None else [f"x[{i}]" for i in range(n)]
    n_y = min(2, solution.y.shape[2]) if solution.y.size else 0
    fig, axes, legend_y = _stacked(n + (n_y > 0))
    for i in range(n):
        ax = axes[i]
        ax.plot(times, observed[:, i], ".", ms=3, color="0.45", label="observed")
        ax.plot(times, x[:, i], "-", lw=1.4, color="tab:blue", label="estimate")
        ax.set_ylabel(names[i])
        ax.grid(alpha=0.3)
    if n_y:
        ax = axes[-1]
        t_end = np.asarray(solution.collocation_times)[:, -1]
        for j, color in zip(range(n_y), ("tab:red", "tab:green"), strict=False):
            ax.step(t_end, solution.y[:, -1, j], where="pre", color=color, lw=1.2, label=f"wall force λ{j + 1}")
        ax.set_ylabel("wall force [N]")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    fig.align_ylabels(axes)
    _legend_and_title(fig, axes, legend_y, title)
    return fig


def plot_study(errors: dict, noise_levels: Sequence[float], n_sets: int,
               param_names: Sequence[str] = ("m_p", "k1", "k2"), title: str | None = None,
               set_labels: Sequence[str] | None = None):
    """Box plots of the relative estimation error [%] (log scale), one panel per parameter; on the x-axis the
    parameter sets, within each set one box per noise level (the paper's figure).

    ``errors[(set_index, noise_std)]`` is an (N, n_params) array of relative errors |p̂ − p|/p; ``set_labels``
    name the sets on the x-axis (default "set 1", "set 2", ...).
    """
    from matplotlib import colormaps

    colors = [colormaps["viridis"](v) for v in np.linspace(0.1, 0.85, len(noise_levels))]
    fig = _figure(figsize=(9.0, 2.6 * len(param_names)))
    axes = fig.subplots(len(param_names), 1, sharex=True, squeeze=False)[:, 0]
    width = 0.8 / len(noise_levels)
    for k, (ax, name) in enumerate(zip(axes, param_names, strict=True)):
        for j, (s, color) in enumerate(zip(noise_levels, colors, strict=True)):
            data, pos = [], []
            for i in range(n_sets):
                e = np.asarray(errors.get((i, s), np.zeros((0, len(param_names)))), dtype=float)
                if e.size:
                    data.append(np.maximum(100 * e[:, k], 1e-6))
                    pos.append(i + 1 + (j - (len(noise_levels) - 1) / 2) * width)
            if data:
                box = ax.boxplot(data, positions=pos, widths=0.9 * width, patch_artist=True, manage_ticks=False,
                                 flierprops={"markersize": 2}, medianprops={"color": "black"})
                for patch in box["boxes"]:
                    patch.set_facecolor(color)
                ax.plot([], [], "s", color=color, label=f"σ = {s:g}")
        ax.set_yscale("log")
        ax.set_ylabel(f"{name}: |p̂ − p| / p [%]")
        ax.grid(alpha=0.3, which="both", axis="y")
        if k == 0 and ax.get_legend_handles_labels()[0]:  # no estimate at all: no legend (and no warning)
            ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.02), fontsize=8, ncol=len(noise_levels),
                      frameon=False, title="noise std on every state", title_fontsize=8)
    axes[-1].set_xticks(range(1, n_sets + 1))
    axes[-1].set_xticklabels(list(set_labels) if set_labels is not None else [f"set {i + 1}" for i in range(n_sets)])
    if title:
        fig.suptitle(title, fontsize=10)
    return fig


def plot_outputs(times: np.ndarray, modelled: np.ndarray, sample_times: np.ndarray, measured: np.ndarray,
                 names: Sequence[str], title: str | None = None):
    """One panel per measured output: the samples ``measured`` (N, n_y) at ``sample_times`` as dots, the estimated
    model's outputs ``modelled`` (M, n_y) at ``times`` as a line."""
    modelled, measured = np.atleast_2d(np.asarray(modelled, dtype=float)), np.asarray(measured, dtype=float)
    fig, axes, legend_y = _stacked(len(names), panel_h=2.0)
    for i, (ax, name) in enumerate(zip(axes, names, strict=True)):
        ax.plot(sample_times, measured[:, i], ".", ms=3, color="0.45", label="measured")
        ax.plot(times, modelled[:, i], "-", lw=1.4, color="tab:blue", label="estimated model")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time [s]")
    _legend_and_title(fig, axes, legend_y, title)
    return fig
