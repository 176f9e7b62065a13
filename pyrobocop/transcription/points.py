"""Every collocation point's time, x, xdot, y and u as SX over z, for rows stated per point outside the elements.

Columns are ordered element-major (column ``t*K + k`` is point k of element t), so that ``ca.vec`` of an (n, T*K)
matrix of per-point values has the order of ``point_rows``: index fastest, then point, then element. xdot is the
derivative of the collocation polynomial, as in the element rows; for explicit Euler the point is the element's
start (its state is B_t).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .layout import ElementVariables
from .schemes import Scheme


@dataclass(frozen=True, eq=False)
class PointValues:
    times: np.ndarray  # (T, K) the float time of each point (the nominal grid's with FESD)
    x: ca.SX  # (n_d, T*K)
    xdot: ca.SX
    y: ca.SX
    u: ca.SX
    p: ca.SX  # (n_p,)

    def column(self, t: int, k: int) -> int:
        return t * self.times.shape[1] + k

    def at(self, t: int, k: int) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX]:
        j = self.column(t, k)
        return self.x[:, j], self.xdot[:, j], self.y[:, j], self.u[:, j]

    def nearest(self, time: float) -> tuple[int, int]:
        """(element, point) of the collocation point nearest ``time``; ties go to the later point."""
        flat = self.times.reshape(-1)
        d = np.abs(flat - time)
        j = int(np.flatnonzero(d <= d.min() + 1e-12 * max(1.0, abs(time)))[-1])
        return divmod(j, self.times.shape[1])


def _per_point(M: ca.SX, n: int, K: int, T: int) -> ca.SX:
    """(n*K, T) element columns -> (n, T*K) point columns, element-major."""
    return ca.reshape(M, n, K * T) if n else ca.SX(0, K * T)


def point_values(scheme: Scheme, times: np.ndarray, v: ElementVariables, n_d: int) -> PointValues:
    """The per-point values of the variables ``v`` on the grid ``times`` (T+1)."""
    c = scheme.coefficients
    K = scheme.degree
    T = len(times) - 1
    t0, h = np.asarray(times[:-1], dtype=float), np.diff(np.asarray(times, dtype=float))
    B0, B1 = v.B[:, :-1], v.B[:, 1:]
    states = [v.S[k * n_d:(k + 1) * n_d, :] for k in range(scheme.n_interior_states)]
    if scheme.shares_end_state:
        states.append(B1)
    aug = [B0, *states]  # the polynomial's nodes [start, points]
    inv_h = ca.DM(1.0 / h).T if v.H is None else 1.0 / v.H  # FESD: the lengths are variables
    rates = [sum((float(c.D[j, k]) * aug[j] for j in range(K + 1) if c.D[j, k] != 0), ca.SX.zeros(n_d, T))
             * ca.repmat(inv_h, n_d, 1) for k in range(K)]
    if scheme.explicit:
        X, tk = B0, t0[:, None]
    else:
        X, tk = ca.vertcat(*states), t0[:, None] + h[:, None] * np.asarray(c.tau)[None, :]
    n_a = v.Y.shape[0] // K
    n_u = v.U.shape[0] // K
    return PointValues(times=tk, x=_per_point(X, n_d, K, T), xdot=_per_point(ca.vertcat(*rates), n_d, K, T),
                       y=_per_point(v.Y, n_a, K, T), u=_per_point(v.U, n_u, K, T), p=v.p)
