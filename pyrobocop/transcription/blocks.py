"""Named blocks of constraint rows ``lb <= g(z) <= ub``, each row labelled by element, point and index."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True, eq=False)
class RowBlock:
    """Rows ``lb <= expr <= ub``; ``element``, ``point`` (1-based, 0 = per element) and ``index`` name each row."""

    name: str
    expr: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    element: np.ndarray
    point: np.ndarray
    index: np.ndarray
    row_name: Callable[[int], str]

    def __len__(self) -> int:
        return self.expr.shape[0]

    def select(self, mask: np.ndarray) -> RowBlock:
        idx = np.flatnonzero(mask)
        return RowBlock(self.name, self.expr[idx.tolist()] if idx.size else ca.SX(0, 1), self.lb[idx], self.ub[idx],
                        self.element[idx], self.point[idx], self.index[idx], self.row_name)

    def label(self, i: int) -> str:
        where = f"element {self.element[i]}" + (f", point {self.point[i]}" if self.point[i] else "")
        return f"{self.name} {self.row_name(int(self.index[i]))} @ {where}"


def point_rows(name: str, expr: ca.SX, n: int, K: int, T: int, lb, ub,
               row_name: Callable[[int], str], per_element: bool = False) -> RowBlock:
    """A block of ``n`` rows per point and K points per element (``per_element``: n rows per element, K = 1),
    T elements, ordered index fastest, then point, then element."""
    size = n * K * T
    index = np.tile(np.arange(n), K * T)
    point = np.zeros(size, int) if per_element else np.tile(np.repeat(np.arange(1, K + 1), n), T)
    element = np.repeat(np.arange(T), n * K)
    return RowBlock(name, expr, np.broadcast_to(np.asarray(lb, float), (size,)).copy(),
                    np.broadcast_to(np.asarray(ub, float), (size,)).copy(), element, point, index, row_name)
