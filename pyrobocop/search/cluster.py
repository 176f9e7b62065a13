"""Distinct local optima among the converged starts: the same objective and the same trajectory.

Two solutions are the same optimum when their objectives agree to ``objective_tol`` (relative to ``1 + |f|``) and
the root-mean-square distance of their state and control trajectories, each variable scaled by its range over all
solutions, is at most ``distance_tol``. The solutions are visited by objective (then start index) and each joins
the first optimum it matches, so the clustering is deterministic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Optimum:
    """One distinct local optimum: its ``objective`` (that of its best start), the ``starts`` that reached it
    (indices, best first) and ``count`` = len(starts)."""

    objective: float
    starts: tuple[int, ...]

    @property
    def count(self) -> int:
        return len(self.starts)


def cluster(indices: Sequence[int], objectives: Sequence[float], trajectories: Sequence[np.ndarray],
            objective_tol: float, distance_tol: float) -> tuple[Optimum, ...]:
    """Cluster the starts ``indices`` with their objectives and flattened (time, variable) trajectories
    (each (N, n_var)); returns the optima, best first."""
    if not len(indices):
        return ()
    stack = np.stack([np.asarray(t, float) for t in trajectories])  # (n, N, n_var)
    span = stack.max(axis=(0, 1)) - stack.min(axis=(0, 1))
    scale = np.where(span > 0, span, 1.0)
    order = sorted(range(len(indices)), key=lambda i: (objectives[i], indices[i]))
    reps: list[int] = []
    members: list[list[int]] = []
    for i in order:
        for c, r in enumerate(reps):
            same_f = abs(objectives[i] - objectives[r]) <= objective_tol * (1.0 + abs(objectives[r]))
            dist = float(np.sqrt(np.mean(((stack[i] - stack[r]) / scale) ** 2)))
            if same_f and dist <= distance_tol:
                members[c].append(indices[i])
                break
        else:
            reps.append(i)
            members.append([indices[i]])
    return tuple(Optimum(objective=float(objectives[r]), starts=tuple(m)) for r, m in zip(reps, members,
                                                                                            strict=True))
