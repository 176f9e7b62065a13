"""The bounds a figure draws beside a solution: per-element bounds of each kind of variable and the final-state
targets, taken from the validated ``ProblemSpec`` (never from the user object again).

A bound is drawn only where it is finite and near the values (within the values' range again on either side): a
limit far away from the trajectory would squash the curve into a line, and the reader learns nothing from it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..protocol.spec import ProblemSpec


@dataclass(frozen=True)
class PartBounds:
    """Bounds of one kind of variable per element, ``lb``/``ub`` of shape (T+1, n) (row T: the final state)."""

    lb: np.ndarray
    ub: np.ndarray


@dataclass(frozen=True)
class Limits:
    """Per-element bounds of x, y and u, and the bounds on x(t_f), of one problem."""

    x: PartBounds
    y: PartBounds
    u: PartBounds
    lb_final: np.ndarray
    ub_final: np.ndarray

    @classmethod
    def of(cls, spec: ProblemSpec) -> Limits:
        def part(name: str) -> PartBounds:
            cols = spec.part(name)
            return PartBounds(np.asarray(spec.lb[:, cols], dtype=float), np.asarray(spec.ub[:, cols], dtype=float))

        return cls(part("x"), part("y"), part("u"), np.asarray(spec.lb_final, dtype=float),
                   np.asarray(spec.ub_final, dtype=float))

    def part(self, name: str) -> PartBounds:
        return {"x": self.x, "y": self.y, "u": self.u}[name]


def near(bound: np.ndarray, values: np.ndarray) -> bool:
    """Whether a finite ``bound`` (any entry) lies within the values' range widened by that range on each side."""
    finite = np.isfinite(bound)
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if not finite.any() or not v.size:
        return False
    lo, hi = float(v.min()), float(v.max())
    span = max(hi - lo, 1e-6 * max(abs(lo), abs(hi), 1.0))
    b = bound[finite]
    return bool(np.all((b >= lo - span) & (b <= hi + span)))
