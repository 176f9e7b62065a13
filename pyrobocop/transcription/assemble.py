"""Assemble the whole transcribed problem from per-element functions.

Fast path: the user's ``constraint`` and ``objective`` are traced once with a symbolic time, the element function is
``map``-ped over all elements and expanded into one SX graph (build linear in T, one trace in Python). The fast path
is used only when it agrees with float-time traces at sample elements; otherwise (a branch on ``t``, a look-up by
time) every point is traced with its exact float time.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..protocol import trace
from ..protocol.spec import ProblemSpec
from .blocks import RowBlock, point_rows
from .element import element_rows
from .layout import ElementVariables, Layout
from .schemes import Scheme

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ElementMap:
    """The per-element structure behind the transcription's own rows (the fast path only).

    ``rows(v, theta)`` returns an element's rows ``[dae, xdot, continuity]`` and ``cost(v, theta)`` its quadrature,
    with ``v = [B_t, S_t, Y_t, U_t, B_{t+1}, p]`` and ``theta = [t0, h]``. ``var_index[i, t]`` is the position in z
    of entry i of v for element t; ``row_index[i, t]`` the position in g of row i of element t (-1: not a row, for
    xdot entries without finite bounds).
    """

    rows: ca.Function
    cost: ca.Function
    theta: np.ndarray
    var_index: np.ndarray
    row_index: np.ndarray


@dataclass(frozen=True, eq=False)
class Transcription:
    """The discretised problem in SX: decision vector ``z``, named row blocks and the objective."""

    spec: ProblemSpec
    scheme: Scheme
    layout: Layout
    z: ca.SX
    variables: ElementVariables
    blocks: tuple[RowBlock, ...]
    objective: ca.SX
    costs: ca.SX  # (1, T) quadrature of the integrand per element
    mayer: ca.SX
    element_map: ElementMap | None = None

    @property
    def symbolic_time(self) -> bool:
        """True when user code was traced once with a symbolic time (the mapped fast path)."""
        return self.element_map is not None


def _point_fn(spec: ProblemSpec, where: str = ""):
    user, n_rows = spec.user, spec.n_rows

    def point(t, x, xdot, y, u, p):
        return (trace.constraint_rows(user, t, x, xdot, y, u, p, n_rows, where),
                trace.objective_term(user, t, x, xdot, y, u, p, where))

    return point


def _symbols(spec: ProblemSpec):
    return (ca.SX.sym("x", spec.n_d), ca.SX.sym("xdot", spec.n_d), ca.SX.sym("y", spec.n_a),
            ca.SX.sym("u", spec.n_u), ca.SX.sym("p", spec.n_p))


def _traced_symbolically(spec: ProblemSpec) -> ca.Function | None:
    """One trace with symbolic t, or None when user code needs a float t (or disagrees with float traces)."""
    t = ca.SX.sym("t")
    x, xdot, y, u, p = _symbols(spec)
    try:
        c, L = _point_fn(spec)(t, x, xdot, y, u, p)
    except Exception as exc:  # noqa: BLE001 - any failure with symbolic t means "needs a float t"
        log.debug("symbolic-time trace failed (%s); tracing every point with its float time", exc)
        return None
    fn = ca.Function("point", [t, x, xdot, y, u, p], [c, L])
    rng = np.random.default_rng(0)
    T, tau = spec.T, np.asarray(spec.times)
    for elem in sorted({0, T // 2, T - 1}):
        for frac in (0.0, 0.5, 1.0):
            tk = float(tau[elem] + (tau[elem + 1] - tau[elem]) * frac)
            args = [rng.uniform(0.5, 1.5, v.shape[0]) for v in (x, xdot, y, u, p)]
            c_ref, L_ref = ca.Function("ref", [x, xdot, y, u, p], list(_point_fn(spec)(tk, x, xdot, y, u, p)))(*args)
            c_sym, L_sym = fn(tk, *args)
            ref = np.append(np.asarray(c_ref).ravel(), float(L_ref))
            sym = np.append(np.asarray(c_sym).ravel(), float(L_sym))
            if not np.allclose(ref, sym, rtol=1e-12, atol=1e-12, equal_nan=True):
                log.debug("symbolic-time trace disagrees with the float-time trace at t = %r", tk)
                return None
    return fn


def transcribe(spec: ProblemSpec, scheme: Scheme) -> Transcription:
    """Discretise ``spec`` with ``scheme`` into SX rows over the decision vector of ``Layout``."""
    layout = Layout(spec, scheme)
    z = ca.SX.sym("z", layout.n)
    v = layout.split(z)
    T = spec.T
    t0 = np.asarray(spec.times[:-1], dtype=float)
    h = np.diff(np.asarray(spec.times, dtype=float))
    point = _traced_symbolically(spec)

    theta = np.vstack([t0, h])
    if point is not None:
        ts, hs = ca.SX.sym("t0"), ca.SX.sym("h")
        b0, b1 = ca.SX.sym("b0", spec.n_d), ca.SX.sym("b1", spec.n_d)
        s_, y_, u_ = (ca.SX.sym(n, v_.shape[0]) for n, v_ in (("s", v.S), ("y", v.Y), ("u", v.U)))
        p_ = ca.SX.sym("p", spec.n_p)
        rows = element_rows(scheme, point, ts, hs, b0, s_, y_, u_, b1, p_)
        v_e, theta_e = ca.vertcat(b0, s_, y_, u_, b1, p_), ca.vertcat(ts, hs)
        rows_fn = ca.Function("element_rows", [v_e, theta_e], [ca.vertcat(rows.dae, rows.xdot, rows.continuity)])
        cost_fn = ca.Function("element_cost", [v_e, theta_e], [rows.cost])
        V = ca.vertcat(v.B[:, :-1], v.S, v.Y, v.U, v.B[:, 1:], ca.repmat(v.p, 1, T))
        R = rows_fn.map(T)(V, ca.DM(theta))
        cost = cost_fn.map(T)(V, ca.DM(theta))
        n_dae, n_xd = rows.dae.shape[0], rows.xdot.shape[0]
        dae, xdot, cont = R[:n_dae, :], R[n_dae: n_dae + n_xd, :], R[n_dae + n_xd:, :]
    else:
        per = []
        for t in range(T):
            per.append(element_rows(scheme, _point_fn(spec, f" (element {t})"), float(t0[t]), float(h[t]),
                                    v.B[:, t], v.S[:, t], v.Y[:, t], v.U[:, t], v.B[:, t + 1], v.p))
        dae = ca.horzcat(*[r.dae for r in per])
        xdot = ca.horzcat(*[r.xdot for r in per])
        cont = ca.horzcat(*[r.continuity for r in per])
        cost = ca.horzcat(*[r.cost for r in per])

    K = scheme.degree
    blocks = [point_rows("constraint", ca.vec(dae), spec.n_rows, K, T, lb=0.0, ub=0.0,
                         row_name=lambda r: f"row {r}")]
    # xdot is eliminated; its finite bounds become rows on the collocation derivative.
    lo = np.repeat(spec.lb[:T, None, spec.part("xdot")], K, axis=1).reshape(-1)
    hi = np.repeat(spec.ub[:T, None, spec.part("xdot")], K, axis=1).reshape(-1)
    xdot_block = point_rows("bounds (xdot)", ca.vec(xdot), spec.n_d, K, T, lb=lo, ub=hi,
                            row_name=spec.naming.rate_name)
    xdot_rows = np.isfinite(lo) | np.isfinite(hi)
    blocks.append(xdot_block.select(xdot_rows))
    if not scheme.shares_end_state:
        blocks.append(point_rows("continuity", ca.vec(cont), spec.n_d, 1, T, lb=0.0, ub=0.0,
                                 row_name=lambda d: spec.label("x", d), per_element=True))

    mayer = trace.mayer_term(spec.user, v.B[:, 0], v.B[:, T], v.p) if spec.has_mayer else ca.SX(0.0)
    element_map = None
    if point is not None:
        element_map = ElementMap(rows=rows_fn, cost=cost_fn, theta=theta, var_index=_var_index(layout),
                                 row_index=_row_index(spec.n_rows * K, xdot_rows.reshape(T, -1),
                                                      cont.shape[0], T))
    return Transcription(spec=spec, scheme=scheme, layout=layout, z=z, variables=v, blocks=tuple(blocks),
                         objective=ca.sum2(cost) + mayer, costs=cost, mayer=mayer, element_map=element_map)


def _var_index(layout: Layout) -> np.ndarray:
    """Position in z of each entry of an element's v = [B_t, S_t, Y_t, U_t, B_{t+1}, p], per element (column)."""
    spec, n_e = layout.spec, layout.n_e
    T, n_d = spec.T, spec.n_d
    starts = n_d + n_e * np.arange(T)
    b0 = np.hstack([np.arange(n_d)[:, None], starts[None, :-1] + layout.parts["B"].start + np.arange(n_d)[:, None]])
    block = starts[None, :] + np.arange(n_e)[:, None]
    p = np.repeat((layout.n - spec.n_p + np.arange(spec.n_p))[:, None], T, axis=1)
    return np.vstack([b0, block, p])


def _row_index(n_dae: int, xdot_rows: np.ndarray, n_cont: int, T: int) -> np.ndarray:
    """Position in g of each element row [dae, xdot, continuity]; -1 for xdot entries that are not rows."""
    dae = np.arange(T)[None, :] * n_dae + np.arange(n_dae)[:, None]
    m = n_dae * T
    xdot = np.full(xdot_rows.shape, -1)
    xdot[xdot_rows] = m + np.arange(int(xdot_rows.sum()))  # selected rows keep element-major order
    m += int(xdot_rows.sum())
    cont = m + np.arange(T)[None, :] * n_cont + np.arange(n_cont)[:, None]
    return np.vstack([dae, xdot.T, cont])
