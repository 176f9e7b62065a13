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


def _lagrange_coefficients(nodes: np.ndarray) -> list[np.ndarray]:
    """Power-series coefficients (highest first) of each Lagrange basis polynomial on ``nodes``."""
    basis = []
    for j, tj in enumerate(nodes):
        others = np.delete(nodes, j)
        basis.append(np.atleast_1d(np.poly(others)) / np.prod(tj - others))
    return basis


def coefficients_for(tau: np.ndarray) -> Coefficients:
    """Derivative matrix, quadrature weights and end values for collocation nodes ``tau``."""
    tau = np.asarray(tau, dtype=float)
    aug = np.concatenate(([0.0], tau))
    basis = _lagrange_coefficients(aug)
    D = np.array([np.polyval(np.polyder(b), tau) for b in basis])
    end = np.array([np.polyval(b, 1.0) for b in basis])
    w = np.array([np.polyval(np.polyint(m), 1.0) for m in _lagrange_coefficients(tau)])
    return Coefficients(tau=tau, D=D, w=w, end=end)
