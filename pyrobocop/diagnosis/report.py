"""What a diagnosis reports: the relaxations the elastic solve needs, by group and where along the horizon, and the
minimal conflicting set; as text, as JSON-able data and as a figure."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .groups import Group


@dataclass(frozen=True)
class Relaxation:
    """One group the elastic solve relaxed: by ``amount`` (its largest slack, in ``unit``), over ``elements``
    (spans ``(first, last)``; empty for constraints of no element)."""

    group: Group
    amount: float
    elements: tuple[tuple[int, int], ...] = ()

    @property
    def label(self) -> str:
        unit = f" {self.group.unit}" if self.group.unit else ""
        where = ""
        if self.elements and self.group.kind not in ("final", "initial", "point", "boundary"):
            spans = ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in self.elements)
            several = len(self.elements) > 1 or self.elements[0][0] != self.elements[0][1]
            where = f", element{'s' if several else ''} {spans}"
        return f"{self.group.name}{where}: by {self.amount:.4g}{unit}"


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """The result of ``pyrobocop.diagnose``.

    ``feasible``: the elastic solve needed no slack above ``tolerance`` (then ``relaxations`` and ``conflicting`` are
    empty). Not feasible with ``conflicting`` empty: the elastic solve itself did not converge (``status``), so the
    constraints that are never relaxed may have no solution on their own. ``relaxations``: the groups the elastic solve
    (all groups relaxable, weighted L1) relaxed, largest first. ``conflicting``: a conflicting set of groups, minimal
    when ``minimal`` (no group can be left out and the rest stay infeasible). ``solves``: elastic solves made (the first
    included), ``wall_s`` their wall time. ``status``: IPOPT's status of the first elastic solve.
    ``times``/``slack``/``group_of``: each relaxable scalar constraint's time, slack and group index (for the figure);
    ``groups`` every group.
    """

    problem: str
    feasible: bool
    relaxations: tuple[Relaxation, ...]
    conflicting: tuple[Group, ...]
    minimal: bool
    solves: int
    wall_s: float
    status: str
    tolerance: float
    groups: tuple[Group, ...] = ()
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    slack: np.ndarray = field(default_factory=lambda: np.zeros(0))
    group_of: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    z: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def conflicting_names(self) -> tuple[str, ...]:
        return tuple(g.name for g in self.conflicting)

    def summary(self) -> str:
        """Lines for a terminal."""
        if self.feasible:
            return f"{self.problem}: feasible (an elastic solve needs no relaxation; {self.solves} solve)"
        if not self.conflicting:
            return (f"{self.problem}: the elastic solve did not converge ({self.status}): the constraints that are "
                    "never relaxed (the dynamics and the initial state by default) may have no solution on their "
                    "own; DiagnoseOptions(hard=()) relaxes them too")
        lines = [f"{self.problem}: infeasible; the elastic solve relaxes:"]
        lines += [f"  {r.label}" for r in self.relaxations]
        kind = "minimal conflicting set" if self.minimal else "conflicting set (not proven minimal)"
        lines.append(f"{kind} ({len(self.conflicting)} groups, {self.solves} solves, {self.wall_s:.2f} s):")
        lines += [f"  {g.name}" for g in self.conflicting]
        return "\n".join(lines)

    def report(self) -> dict[str, Any]:
        """JSON-able: what ``summary.json`` holds under ``report["diagnosis"]``."""
        return {
            "feasible": self.feasible, "minimal": self.minimal, "solves": self.solves, "wall_s": self.wall_s,
            "status": self.status, "tolerance": self.tolerance,
            "relaxations": [{"group": r.group.name, "kind": r.group.kind, "unit": r.group.unit,
                             "amount": float(r.amount), "elements": [list(e) for e in r.elements]}
                            for r in self.relaxations],
            "conflicting": [{"group": g.name, "kind": g.kind} for g in self.conflicting],
        }

    def figure(self):
        """A matplotlib ``Figure`` (Agg canvas): each relaxed group's slack along the horizon (time on the x axis;
        constraints of no time, such as parameter bounds, are left out)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        fig = Figure(figsize=(7.0, 3.2 + 0.25 * len(self.relaxations)))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
        index = {g: i for i, g in enumerate(self.groups)}
        for r in self.relaxations:
            sel = (self.group_of == index[r.group]) & np.isfinite(self.times)
            if not np.any(sel):
                continue
            t, s = self.times[sel], self.slack[sel]
            order = np.argsort(t, kind="stable")
            ts, worst = _max_by_time(t[order], s[order])
            unit = f" [{r.group.unit}]" if r.group.unit else ""
            ax.plot(ts, worst, marker="o", markersize=3, label=f"{r.group.name}{unit}")
        ax.set_xlabel("t")
        ax.set_ylabel("slack (relaxation needed)")
        ax.set_title(f"{self.problem}: where the constraints conflict")
        if self.relaxations:
            ax.legend(fontsize=7, loc="best")
        fig.tight_layout()
        return fig


def _max_by_time(t: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ts, inverse = np.unique(t, return_inverse=True)
    worst = np.zeros(ts.size)
    np.maximum.at(worst, inverse, s)
    return ts, worst


def spans(elements: Sequence[int]) -> tuple[tuple[int, int], ...]:
    """Sorted element indices as runs ``(first, last)``."""
    out: list[tuple[int, int]] = []
    for e in sorted({int(e) for e in elements if e >= 0}):
        if out and e == out[-1][1] + 1:
            out[-1] = (out[-1][0], e)
        else:
            out.append((e, e))
    return tuple(out)
