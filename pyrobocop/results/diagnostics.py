"""Constraint and bound violations at an iterate, named in the problem's terms."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..nlp.problem import NLP


@dataclass(frozen=True)
class Violation:
    """One violated row or bound: ``label`` names method, element, point and index; ``amount`` > 0."""

    label: str
    amount: float

    def __str__(self) -> str:
        return f"{self.label}: violated by {self.amount:.3g}"


def _excess(value: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        out = np.maximum(np.maximum(lb - value, value - ub), 0.0)
    return np.where(np.isnan(value), np.inf, out)


def largest_violations(nlp: NLP, z: np.ndarray, g: np.ndarray, count: int = 5, tol: float = 1e-6,
                       bounds: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[Violation, ...]:
    """The ``count`` largest violations above ``tol`` among rows of g and bounds of z (``bounds``, default the
    NLP's own), largest first."""
    rows = _excess(g, nlp.lbg, nlp.ubg)
    bounds = _excess(z, *(bounds or (nlp.lbz, nlp.ubz)))
    found: list[Violation] = []
    for i in np.argsort(-rows)[:count]:
        if rows[i] > tol:
            found.append(Violation(nlp.row_label(int(i)), float(rows[i])))
    layout = nlp.transcription.layout
    for i in np.argsort(-bounds)[:count]:
        if bounds[i] > tol:
            found.append(Violation(f"bounds on {layout.label(int(i))}", float(bounds[i])))
    return tuple(sorted(found, key=lambda v: -v.amount)[:count])


def max_violation(nlp: NLP, z: np.ndarray, g: np.ndarray,
                  bounds: tuple[np.ndarray, np.ndarray] | None = None) -> float:
    """Largest violation over all rows and bounds (0.0 when feasible)."""
    parts = [_excess(g, nlp.lbg, nlp.ubg), _excess(z, *(bounds or (nlp.lbz, nlp.ubz)))]
    return float(max((p.max() for p in parts if p.size), default=0.0))
