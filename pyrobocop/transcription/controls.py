"""Control parameterisations as linear rows on the control variables (no branch on t, no extra variables).

* piecewise constant on a coarser grid: within each interval of ``elements_per_interval`` elements every point's
  control equals the interval's first one;
* continuity: the control's collocation polynomial (through its K points, degree K-1) at the end of element t
  equals the next element's at its start; rate continuity: the same for the polynomials' time derivatives.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import IncompatibleOptionsError
from ..protocol.spec import ProblemSpec
from .blocks import RowBlock, point_rows
from .points import PointValues


def _lagrange(tau: np.ndarray, at: float) -> tuple[np.ndarray, np.ndarray]:
    """Values and derivatives at ``at`` of the Lagrange basis polynomials through ``tau``."""
    K = tau.size
    value, slope = np.zeros(K), np.zeros(K)
    for j in range(K):
        others = np.delete(tau, j)
        poly = np.poly(others) / np.prod(tau[j] - others) if K > 1 else np.array([1.0])
        value[j] = np.polyval(poly, at)
        slope[j] = np.polyval(np.polyder(poly), at) if K > 1 else 0.0
    return value, slope


def control_rows(spec: ProblemSpec, pts: PointValues, tau: np.ndarray, explicit: bool) -> list[RowBlock]:
    grid = spec.extensions.controls
    if grid is None:
        return []
    T, K = pts.times.shape
    U = pts.u  # (n_u, T*K), column t*K + k
    blocks: list[RowBlock] = []
    if grid.piecewise_constant:
        idx = list(grid.piecewise_constant)
        n = grid.elements_per_interval
        cols = np.arange(T * K)
        first = (cols // K // n) * n * K  # the first point of each point's interval
        keep = cols != first  # the interval's first point is its free value
        rows = U[idx, cols.tolist()] - U[idx, first.tolist()]
        block = point_rows("piecewise-constant control", ca.vec(rows), len(idx), K, T, lb=0.0, ub=0.0,
                           row_name=lambda i: spec.label("u", idx[i]))
        blocks.append(block.select(np.repeat(keep, len(idx))))
    for what, indices, use_rate in (("continuous control", grid.continuous, False),
                                    ("rate-continuous control", grid.rate_continuous, True)):
        if not indices:
            continue
        if K < 2 or explicit:
            raise IncompatibleOptionsError(
                f"get_control_parameterisation(): {what} needs a scheme with K >= 2 collocation points per element "
                f"(with {K} point a control is constant over each element); use Radau(K) or Legendre(K), K >= 2")
        idx = list(indices)
        v_end, d_end = _lagrange(np.asarray(tau, float), 1.0)
        v_start, d_start = _lagrange(np.asarray(tau, float), 0.0)
        h = np.diff(np.asarray(spec.times, dtype=float))
        a, b = (d_end, d_start) if use_rate else (v_end, v_start)
        rows = []
        for t in range(T - 1):
            left = sum(float(a[k]) * U[idx, t * K + k] for k in range(K))
            right = sum(float(b[k]) * U[idx, (t + 1) * K + k] for k in range(K))
            rows.append(left / h[t] - right / h[t + 1] if use_rate else left - right)
        blocks.append(point_rows(what, ca.vertcat(*rows), len(idx), 1, T - 1, lb=0.0, ub=0.0,
                                 row_name=lambda i, idx=idx: spec.label("u", idx[i]), per_element=True))
    return blocks
