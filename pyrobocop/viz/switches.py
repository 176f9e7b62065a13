"""The contact-mode figure: the active side of every complementarity pair per element over time, with the detected
switch times and the element boundaries (which move with FESD).

Uses ``matplotlib.figure.Figure`` directly (no pyplot); reads ``Solution.report["switches"]``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..results.switches import Switches
from .figure import new_figure

_SIDE_COLOURS = {1: "#4c72b0", 2: "#dd8452"}


def plot_contact_modes(solution: Any, names: Sequence[str] | None = None, title: str | None = None):
    """One row per pair: each element coloured by its active side (1: the first gap is zero, 2: the second), the
    switches as vertical lines (solid: exact element boundaries of FESD, dashed: interpolated on a fixed grid) and
    the element boundaries as ticks. ``names``: one label per pair (default ``pair i``)."""
    if "switches" not in solution.report:
        raise ValueError("plot_contact_modes: the solution has no switch report (a problem without complementarity "
                         "pairs, or a solve without diagnostics)")
    found = Switches.from_dict(solution.report["switches"])
    sides = found.element_sides
    n = sides.shape[1]
    names = [f"pair {i}" for i in range(n)] if names is None else list(names)
    if len(names) != n:
        raise ValueError(f"plot_contact_modes: {len(names)} names for {n} pairs")
    times = np.asarray(solution.physical_times, dtype=float)
    fig = new_figure(figsize=(7.0, 0.9 + 0.45 * n))
    ax = fig.add_subplot(1, 1, 1)
    for i in range(n):
        for side, colour in _SIDE_COLOURS.items():
            spans = [(times[t], times[t + 1] - times[t]) for t in np.flatnonzero(sides[:, i] == side)]
            ax.broken_barh(spans, (i - 0.35, 0.7), facecolors=colour, label=f"side {side}" if i == 0 else None)
    for s in found.switches:
        ax.vlines(float(np.interp(s.time, solution.times, times)), s.pair - 0.45, s.pair + 0.45, colors="k",
                  linestyles="-" if found.exact else "--", linewidth=1.2)
    ax.plot(times, np.full(times.shape, -0.6), "|", color="0.4", markersize=6)
    ax.set_yticks(range(n), names)
    ax.set_ylim(-0.8, n - 0.4)
    ax.set_xlim(times[0], times[-1])
    ax.set_xlabel("time [s]")
    ax.legend(loc="upper right", fontsize=7, ncol=2)
    ax.set_title(title or ("active sides, switches at element boundaries (FESD)" if found.exact
                           else "active sides, switches interpolated (fixed grid)"), fontsize=9)
    return fig
