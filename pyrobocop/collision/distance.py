"""Numeric distance between two convex polytopes given by their vertices (2-D with z = 0, or 3-D).

The distance between conv(P) and conv(Q) is the distance from the origin to conv(D), D = {p_i - q_j}. That
minimum-norm point is found exactly (finite active-set method) through Lawson and Hanson's least-distance program:
``min ||x||  s.t.  d_ij . x >= 1`` is solved as the non-negative least-squares problem
``min_{u >= 0} || [D^T; 1^T] u - e_{n+1} ||`` (Lawson & Hanson, *Solving Least Squares Problems*, ch. 23); its
residual r gives ``x = -r[:n] / r[n]`` and the minimum-norm point of conv(D) is ``x / ||x||^2``; the weights
u / sum(u) on the differences give the convex-hull weights of the two closest points.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls


@dataclass(frozen=True)
class ClosestPoints:
    """Result of ``polytope_distance``: ``distance`` >= 0, closest points ``p`` in conv(V1) and ``q`` in conv(V2)
    with convex-hull weights ``w1`` (nv1,), ``w2`` (nv2,) (``p = V1 @ w1``, ``q = V2 @ w2``). ``overlap`` is True when
    the polytopes intersect (distance 0); then ``p``, ``q`` are the centroids and the weights uniform."""

    distance: float
    p: np.ndarray
    q: np.ndarray
    w1: np.ndarray
    w2: np.ndarray
    overlap: bool


def _as_vertices(V: np.ndarray, name: str) -> np.ndarray:
    V = np.asarray(V, dtype=float)
    if V.ndim != 2 or V.shape[1] < 1:
        raise ValueError(f"{name} must be a (dim, n_vertices) array of vertex columns; got shape {V.shape}")
    if not np.all(np.isfinite(V)):
        raise ValueError(f"{name} has NaN or inf entries")
    return V


def polytope_distance(V1: np.ndarray, V2: np.ndarray, *, overlap_tol: float = 1e-12) -> ClosestPoints:
    """Euclidean distance between conv(V1) and conv(V2); columns are vertices (any dimension, e.g. 3 x nv)."""
    V1, V2 = _as_vertices(V1, "V1"), _as_vertices(V2, "V2")
    if V1.shape[0] != V2.shape[0]:
        raise ValueError(f"V1 and V2 have different dimensions ({V1.shape[0]} and {V2.shape[0]})")
    n1, n2 = V1.shape[1], V2.shape[1]
    # Work relative to a common centre: the answer is translation invariant and the NNLS better scaled.
    centre = 0.5 * (V1.mean(axis=1) + V2.mean(axis=1))
    A, B = V1 - centre[:, None], V2 - centre[:, None]
    scale = max(float(np.abs(np.hstack([A, B])).max()), 1e-300)
    A, B = A / scale, B / scale
    D = (A[:, :, None] - B[:, None, :]).reshape(A.shape[0], n1 * n2)  # column i*n2 + j = a_i - b_j
    dim = D.shape[0]
    E = np.vstack([D, np.ones((1, D.shape[1]))])
    f = np.zeros(dim + 1)
    f[-1] = 1.0
    u, _ = nnls(E, f, maxiter=50 * E.shape[1])
    r = E @ u - f
    total = float(u.sum())
    if np.linalg.norm(r) <= overlap_tol or total <= 0.0 or -r[-1] <= overlap_tol:
        w1, w2 = np.full(n1, 1.0 / n1), np.full(n2, 1.0 / n2)
        return ClosestPoints(0.0, V1 @ w1, V2 @ w2, w1, w2, True)
    W = (u / total).reshape(n1, n2)
    w1, w2 = W.sum(axis=1), W.sum(axis=0)
    p, q = V1 @ w1, V2 @ w2
    return ClosestPoints(float(np.linalg.norm(p - q)), p, q, w1, w2, False)
