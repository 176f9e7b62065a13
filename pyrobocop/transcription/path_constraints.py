"""Path constraints ``lb <= h(t, x, xdot, y, u, p) <= ub`` at every collocation point, without slack variables.

The user's ``path_constraints`` is traced once with a symbolic time and ``map``-ped over all points (the fast path),
unless a branch on ``t`` needs the float time: then every point is traced with its own time. The rows are SX over
z and are differentiated with the other rows outside the element map.
"""

from __future__ import annotations

import logging

import casadi as ca
import numpy as np

from ..protocol import trace
from ..protocol.spec import ProblemSpec
from .blocks import RowBlock, point_rows
from .boundary import matched_bounds
from .points import PointValues

log = logging.getLogger(__name__)

METHOD = "path_constraints(t, x, xdot, y, u, params)"


def _call(spec: ProblemSpec, t, x, xdot, y, u, p) -> ca.SX:
    args = [trace.object_array(a) for a in (x, xdot, y, u, p)]
    return trace.values(spec.extensions.path, METHOD, t, *args)


def _symbolic(spec: ProblemSpec, pts: PointValues) -> ca.Function | None:
    """One trace with a symbolic t, if it agrees with float-time traces at three sample points."""
    syms = [ca.SX.sym(n, m) for n, m in (("x", spec.n_d), ("xdot", spec.n_d), ("y", spec.n_a), ("u", spec.n_u),
                                         ("p", spec.n_p))]
    t = ca.SX.sym("t")
    try:
        fn = ca.Function("path", [t, *syms], [_call(spec, t, *syms)])
    except Exception as exc:  # noqa: BLE001 - any failure with a symbolic t means "needs a float t"
        log.debug("path_constraints: symbolic-time trace failed (%s); tracing every point", exc)
        return None
    rng = np.random.default_rng(1)
    for tk in np.unique(pts.times.reshape(-1)[[0, pts.times.size // 2, -1]]):
        args = [rng.uniform(0.5, 1.5, s.shape[0]) for s in syms]
        ref = ca.Function("ref", syms, [_call(spec, float(tk), *syms)])(*args)
        if not np.allclose(np.asarray(ref).ravel(), np.asarray(fn(float(tk), *args)).ravel(), rtol=1e-12,
                           atol=1e-12, equal_nan=True):
            return None
    return fn


def path_rows(spec: ProblemSpec, pts: PointValues) -> list[RowBlock]:
    if spec.extensions.path is None:
        return []
    T, K = pts.times.shape
    P = ca.repmat(pts.p, 1, T * K)
    fn = _symbolic(spec, pts)
    if fn is not None:
        H = fn.map(T * K)(ca.DM(pts.times.reshape(1, -1)), pts.x, pts.xdot, pts.y, pts.u, P)
    else:
        H = ca.horzcat(*[_call(spec, float(pts.times.reshape(-1)[j]), pts.x[:, j], pts.xdot[:, j], pts.y[:, j],
                               pts.u[:, j], pts.p) for j in range(T * K)])
    lb, ub = matched_bounds(H[:, 0], *spec.extensions.path_bounds, METHOD, "bounds_path_constraints()")
    m = lb.size
    return [point_rows("path_constraints", ca.vec(H), m, K, T, lb=np.tile(lb, K * T), ub=np.tile(ub, K * T),
                       row_name=lambda i: f"row {i}")]
