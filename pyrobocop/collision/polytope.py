"""One pair of polytopes: the variables, rows and complementarity pairs that keep them ``margin`` apart.

A formulation is an object carrying its configuration (``MinimumDistance()``, ``SeparatingHyperplane()``). For a pair
with vertex matrices V1 (dim x nv1) and V2 (dim x nv2) it declares a ``PairBlock`` (names and bounds of the algebraic
variables it appends to y, of the free per-point variables it appends to u, its complementarity pairs and row count),
builds the rows symbolically and computes a consistent initial guess from the numeric vertices.

Both are exact: at a feasible point of either block the Euclidean distance between the two polytopes is at least
``margin`` (for ``MinimumDistance`` up to the complementarity relaxation in force).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .distance import ClosestPoints


@dataclass(frozen=True, eq=False)
class PairBlock:
    """What one pair adds per collocation point. Pair indices are local to ``y_names``; bounds use ``±inf``."""

    y_names: tuple[str, ...]
    y_lb: np.ndarray
    y_ub: np.ndarray
    u_names: tuple[str, ...]
    u_lb: np.ndarray
    u_ub: np.ndarray
    pairs: tuple[tuple[int, int], ...]  # (index of g1, index of g2) in y_names, both measured from the lower bound
    row_names: tuple[str, ...]

    @property
    def n_y(self) -> int:
        return len(self.y_names)

    @property
    def n_u(self) -> int:
        return len(self.u_names)

    @property
    def n_rows(self) -> int:
        return len(self.row_names)


def _sqrt(v):
    return ca.sqrt(v) if isinstance(v, (ca.SX, ca.MX)) else np.sqrt(v)


@dataclass(frozen=True)
class MinimumDistance:
    """The reference formulation (docs/reference/collision.md): KKT conditions of the distance QP, with complementarity.

    Variables (appended to y, in order): ``α1 (nv1), α2 (nv2), ν1 (nv1), ν2 (nv2), s, λ1, λ2``; α, ν, s ≥ 0, λ free.
    With ``w = V1 α1 − V2 α2``, the rows are::

        sqrt(w·w + ε) − sqrt(margin² + ε) − s = 0          (s ≥ 0  ⇔  ‖w‖ ≥ margin)
        V1[:, i]·w − ν1_i + λ1 = 0,   −V2[:, j]·w − ν2_j + λ2 = 0,   Σ α1 = 1,   Σ α2 = 1

    and the pairs ``α1_i ⊥ ν1_i``, ``α2_j ⊥ ν2_j``. These are the KKT conditions of ``min ½‖V1 α1 − V2 α2‖²`` over two
    simplices (λ for the sums, ν for α ≥ 0), so ‖w‖ is the polytope distance. ε (``smoothing``, the original's 1e-4)
    keeps the square root differentiable at w = 0; with margin 0.02 and ε = 1e-4 the first row is the original's
    ``sqrt(w·w + tol) − sqrt(5 tol) − s``.
    """

    smoothing: float = 1e-4

    def __post_init__(self) -> None:
        if not self.smoothing > 0:
            raise ValueError(f"MinimumDistance(smoothing={self.smoothing!r}): the smoothing must be > 0")

    @property
    def has_pairs(self) -> bool:
        return True

    def block(self, nv1: int, nv2: int, dim: int) -> PairBlock:
        names = ([f"alpha1[{i}]" for i in range(nv1)] + [f"alpha2[{j}]" for j in range(nv2)]
                 + [f"nu1[{i}]" for i in range(nv1)] + [f"nu2[{j}]" for j in range(nv2)] + ["s", "lambda1", "lambda2"])
        n = len(names)
        lb = np.zeros(n)
        ub = np.full(n, np.inf)
        lb[n - 2:] = -np.inf
        pairs = tuple((i, nv1 + nv2 + i) for i in range(nv1)) + tuple((nv1 + j, 2 * nv1 + nv2 + j) for j in range(nv2))
        rows = (("distance",) + tuple(f"stationarity alpha1[{i}]" for i in range(nv1))
                + tuple(f"stationarity alpha2[{j}]" for j in range(nv2)) + ("sum alpha1", "sum alpha2"))
        return PairBlock(tuple(names), lb, ub, (), np.zeros(0), np.zeros(0), pairs, rows)

    def rows(self, V1, V2, y, u, margin: float):
        """Rows of the block (a column), symbolic (SX) or numeric; ``y`` holds the block's variables."""
        nv1, nv2 = V1.shape[1], V2.shape[1]
        a1, a2 = y[0:nv1], y[nv1:nv1 + nv2]
        n1, n2 = y[nv1 + nv2:2 * nv1 + nv2], y[2 * nv1 + nv2:2 * nv1 + 2 * nv2]
        s, l1, l2 = y[2 * nv1 + 2 * nv2], y[2 * nv1 + 2 * nv2 + 1], y[2 * nv1 + 2 * nv2 + 2]
        w = V1 @ a1 - V2 @ a2
        eps = self.smoothing
        first = _sqrt(w.T @ w + eps) - float(np.sqrt(margin**2 + eps)) - s
        return _column([first, V1.T @ w - n1 + l1, -(V2.T @ w) - n2 + l2, _sum(a1) - 1.0, _sum(a2) - 1.0])

    def guess(self, V1: np.ndarray, V2: np.ndarray, closest: ClosestPoints, margin: float,
              dim: int) -> tuple[np.ndarray, np.ndarray]:
        """The exact KKT point of the distance QP at these vertices (α the closest points' weights)."""
        V1, V2 = V1[:dim], V2[:dim]
        w = closest.p - closest.q
        l1 = -float(np.min(V1.T @ w))
        l2 = float(np.max(V2.T @ w))
        n1 = np.maximum(V1.T @ w + l1, 0.0)
        n2 = np.maximum(-(V2.T @ w) + l2, 0.0)
        s = max(float(np.sqrt(w @ w + self.smoothing) - np.sqrt(margin**2 + self.smoothing)), 0.0)
        return np.concatenate([closest.w1, closest.w2, n1, n2, [s, l1, l2]]), np.zeros(0)


@dataclass(frozen=True)
class SeparatingHyperplane:
    """A separating hyperplane with a gap: no complementarity, no degenerate multipliers.

    dist(P1, P2) ≥ margin holds exactly when some unit-bounded normal a and offset b put P1 below and P2 above a
    slab of width margin (the dual of the distance QP)::

        a·V1[:, i] ≤ b − margin/2,   a·V2[:, j] ≥ b + margin/2,   a·a ≤ 1

    written as equalities with non-negative slacks ``σ1 (nv1), σ2 (nv2), σ0`` (appended to y) and with
    ``a (dim), b`` free per-point variables appended to u (the protocol ties the algebraic count to the row count,
    and a, b are not determined by rows). ``dim`` is 2 for planar problems (every vertex has z = 0), else 3.
    """

    @property
    def has_pairs(self) -> bool:
        return False

    def block(self, nv1: int, nv2: int, dim: int) -> PairBlock:
        y_names = tuple([f"sigma1[{i}]" for i in range(nv1)] + [f"sigma2[{j}]" for j in range(nv2)] + ["sigma0"])
        u_names = tuple([f"a[{k}]" for k in range(dim)] + ["b"])
        u_lb = np.concatenate([-np.ones(dim), [-np.inf]])
        u_ub = np.concatenate([np.ones(dim), [np.inf]])
        rows = (tuple(f"below vertex1[{i}]" for i in range(nv1)) + tuple(f"above vertex2[{j}]" for j in range(nv2))
                + ("unit normal",))
        n = len(y_names)
        return PairBlock(y_names, np.zeros(n), np.full(n, np.inf), u_names, u_lb, u_ub, (), rows)

    def rows(self, V1, V2, y, u, margin: float):
        nv1, nv2 = V1.shape[1], V2.shape[1]
        dim = u.shape[0] - 1
        a, b = u[0:dim], u[dim]
        s1, s2, s0 = y[0:nv1], y[nv1:nv1 + nv2], y[nv1 + nv2]
        A1, A2 = V1[0:dim, :], V2[0:dim, :]
        half = 0.5 * margin
        return _column([b - half - A1.T @ a - s1, A2.T @ a - b - half - s2, 1.0 - a.T @ a - s0])

    def guess(self, V1: np.ndarray, V2: np.ndarray, closest: ClosestPoints, margin: float,
              dim: int) -> tuple[np.ndarray, np.ndarray]:
        """Normal along the closest-point direction (centroids when they overlap), plane half-way."""
        d = closest.q - closest.p
        if closest.overlap or np.linalg.norm(d[:dim]) < 1e-12:
            d = V2.mean(axis=1) - V1.mean(axis=1)
        a = d[:dim] / max(np.linalg.norm(d[:dim]), 1e-12)
        b = 0.5 * (float(np.max(V1[:dim].T @ a)) + float(np.min(V2[:dim].T @ a)))
        s1 = np.maximum(b - 0.5 * margin - V1[:dim].T @ a, 0.0)
        s2 = np.maximum(V2[:dim].T @ a - b - 0.5 * margin, 0.0)
        return np.concatenate([s1, s2, [0.0]]), np.concatenate([a, [b]])


Formulation = MinimumDistance | SeparatingHyperplane


def _sum(v):
    return ca.sum1(v) if isinstance(v, (ca.SX, ca.MX)) else np.sum(v)


def _column(parts):
    if any(isinstance(p, (ca.SX, ca.MX)) for p in parts):
        return ca.vertcat(*[ca.reshape(ca.SX(p) if not isinstance(p, (ca.SX, ca.MX)) else p, -1, 1) for p in parts])
    return np.concatenate([np.atleast_1d(np.asarray(p, dtype=float)).ravel() for p in parts])
