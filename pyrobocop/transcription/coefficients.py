"""Collocation coefficients derived from their polynomials, never typed in.

For nodes ``tau_1..tau_K`` in (0, 1] and the augmented node set ``{0, tau_1..tau_K}``:

* ``D[j, k] = l_j'(tau_k)`` with ``l_j`` the Lagrange basis on the augmented set, so
  ``xdot(tau_k) = (1/h) sum_j x_j D[j, k]``;
* ``w[k] = int_0^1 m_k``, ``m_k`` the Lagrange basis on ``tau_1..tau_K`` (quadrature weights);
* ``end[j] = l_j(1)`` (continuity for schemes whose last node is not 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import legendre as npleg


@dataclass(frozen=True, eq=False)
class Coefficients:
    """Nodes ``tau`` (K,), derivative matrix ``D`` (K+1, K), weights ``w`` (K,), ``end`` (K+1,)."""

    tau: np.ndarray
    D: np.ndarray
    w: np.ndarray
    end: np.ndarray


def _polish(p: np.ndarray, roots: np.ndarray) -> np.ndarray:
    """A few Newton steps on the Legendre-series polynomial ``p`` (coefficients) to machine precision."""
    dp = npleg.legder(p)
    for _ in range(4):
        roots = roots - npleg.legval(roots, p) / npleg.legval(roots, dp)
    return roots


def gauss_legendre_nodes(K: int) -> np.ndarray:
    """Roots of P_K(2 tau - 1) on (0, 1), ascending."""
    p = np.zeros(K + 1)
    p[K] = 1.0
    x = _polish(p, np.sort(npleg.legroots(p)))
    return (x + 1.0) / 2.0


def radau_iia_nodes(K: int) -> np.ndarray:
    """Right Radau nodes on (0, 1]: roots of P_K(s) - P_{K-1}(s), s = 2 tau - 1, which include s = 1."""
    p = np.zeros(K + 1)
    p[K] = 1.0
    p[K - 1] = -1.0
    x = np.sort(np.real(npleg.legroots(p)))
    x[:-1] = _polish(p, x[:-1])
    x[-1] = 1.0
    return (x + 1.0) / 2.0


def _barycentric_weights(nodes: np.ndarray) -> np.ndarray:
    return np.array([1.0 / np.prod(xj - np.delete(nodes, j)) for j, xj in enumerate(nodes)])


def _lagrange_values(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Values ``L[i, j] = l_j(x_i)`` of the Lagrange basis on ``nodes`` (barycentric formula, stable)."""
    lam = _barycentric_weights(nodes)
    L = np.empty((x.size, nodes.size))
    for i, xi in enumerate(x):
        diff = xi - nodes
        hit = np.flatnonzero(diff == 0.0)
        if hit.size:
            L[i] = 0.0
            L[i, hit[0]] = 1.0
        else:
            terms = lam / diff
            L[i] = terms / terms.sum()
    return L


def _differentiation_matrix(nodes: np.ndarray) -> np.ndarray:
    """``M[i, j] = l_j'(x_i)`` at the nodes themselves (barycentric differentiation)."""
    lam = _barycentric_weights(nodes)
    diff = nodes[:, None] - nodes[None, :]
    np.fill_diagonal(diff, 1.0)
    M = (lam[None, :] / lam[:, None]) / diff
    np.fill_diagonal(M, 0.0)
    np.fill_diagonal(M, -M.sum(axis=1))
    return M


def coefficients_for(tau: np.ndarray) -> Coefficients:
    """Derivative matrix, quadrature weights and end values for collocation nodes ``tau``."""
    tau = np.asarray(tau, dtype=float)
    aug = np.concatenate(([0.0], tau))
    D = _differentiation_matrix(aug)[1:].T  # D[j, k] = l_j'(tau_k)
    end = _lagrange_values(aug, np.array([1.0]))[0]
    # m_k has degree K-1: Gauss-Legendre with K+1 points integrates it exactly.
    g, gw = npleg.leggauss(tau.size + 1)
    w = (gw / 2.0) @ _lagrange_values(tau, (g + 1.0) / 2.0)
    return Coefficients(tau=tau, D=D, w=w, end=end)
