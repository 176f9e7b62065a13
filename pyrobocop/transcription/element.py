"""One finite element: collocation states, derivatives from the collocation polynomial, DAE rows, quadrature.

``element_rows`` is written once for both tracing modes: with SX ``t0, h`` it builds the body of a CasADi
``Function`` that is ``map``-ped over all elements; with float ``t0, h`` it is applied per element, so user code
sees the exact float collocation time ``t0 + h * tau_k``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca

from .schemes import Scheme

PointFn = Callable[..., tuple[ca.SX, ca.SX]]  # (t, x, xdot, y, u, p, w) -> (residual rows, integrand)


@dataclass(frozen=True, eq=False)
class ElementRows:
    dae: ca.SX  # (n_rows*K,) index r + n_rows*k
    xdot: ca.SX  # (n_d*K,) index d + n_d*k
    continuity: ca.SX  # (n_d,) Legendre only, else (0,)
    cost: ca.SX  # 1x1: h * sum_k w_k L_k


def point_times(scheme: Scheme, t0, h) -> list:
    """The times at which user code is called for the K points of the element starting at ``t0`` (length ``h``)."""
    c = scheme.coefficients
    if scheme.explicit:
        return [t0] * scheme.degree
    return [t0 + h * float(c.tau[k]) for k in range(scheme.degree)]


def element_rows(scheme: Scheme, point: PointFn | Sequence[PointFn], t0, h, b0: ca.SX, s: ca.SX, y: ca.SX,
                 u: ca.SX, b1: ca.SX, p: ca.SX, data: ca.SX) -> ElementRows:
    """Rows of one element from its variables (see ``Layout``), the point function (or one per point k) and the
    runtime data of its points (``data[:, k]``: point k's w, see ``runtime.RuntimeData``)."""
    c = scheme.coefficients
    K, n_d = scheme.degree, b0.shape[0]
    S = ca.reshape(s, n_d, scheme.n_interior_states)
    X = ca.horzcat(S, b1) if scheme.shares_end_state else S  # states at the K collocation points
    Xdot = ca.mtimes(ca.horzcat(b0, X), ca.DM(c.D)) / h
    Y = ca.reshape(y, y.shape[0] // K if K else 0, K)
    U = ca.reshape(u, u.shape[0] // K if K else 0, K)
    points = list(point) if isinstance(point, Sequence) else [point] * K
    dae, cost = [], 0
    for k, tk in enumerate(point_times(scheme, t0, h)):
        xk = b0 if scheme.explicit else X[:, k]
        residual, integrand = points[k](tk, xk, Xdot[:, k], Y[:, k], U[:, k], p, data[:, k])
        dae.append(residual)
        cost = cost + float(c.w[k]) * integrand
    continuity = ca.SX(0, 1)
    if not scheme.shares_end_state:
        continuity = ca.mtimes(ca.horzcat(b0, X), ca.DM(c.end)) - b1
    return ElementRows(dae=ca.vertcat(*dae), xdot=ca.reshape(Xdot, -1, 1), continuity=continuity, cost=h * cost)
