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
    symbolic_time: bool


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

    if point is not None:
        ts, hs = ca.SX.sym("t0"), ca.SX.sym("h")
        b0, b1 = ca.SX.sym("b0", spec.n_d), ca.SX.sym("b1", spec.n_d)
        s_, y_, u_ = (ca.SX.sym(n, v_.shape[0]) for n, v_ in (("s", v.S), ("y", v.Y), ("u", v.U)))
        p_ = ca.SX.sym("p", spec.n_p)
        rows = element_rows(scheme, lambda *a: point(*a), ts, hs, b0, s_, y_, u_, b1, p_)
        elem = ca.Function("element", [ts, hs, b0, s_, y_, u_, b1, p_],
                           [rows.dae, rows.xdot, rows.continuity, rows.cost])
        dae, xdot, cont, cost = elem.map(T)(ca.DM(t0).T, ca.DM(h).T, v.B[:, :-1], v.S, v.Y, v.U, v.B[:, 1:],
                                            ca.repmat(v.p, 1, T))
    else:
        per = []
        for t in range(T):
            where = f" (element {t})"
            col = lambda M: M[:, t]  # noqa: E731
            per.append(element_rows(scheme, _point_fn(spec, where), float(t0[t]), float(h[t]), col(v.B),
                                    col(v.S), col(v.Y), col(v.U), v.B[:, t + 1], v.p))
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
                            row_name=lambda d: f"xdot[{d}]")
    blocks.append(xdot_block.select(np.isfinite(lo) | np.isfinite(hi)))
    if not scheme.shares_end_state:
        blocks.append(point_rows("continuity", ca.vec(cont), spec.n_d, 1, T, lb=0.0, ub=0.0,
                                 row_name=lambda d: f"x[{d}]", per_element=True))

    mayer = trace.mayer_term(spec.user, v.B[:, 0], v.B[:, T], v.p) if spec.has_mayer else ca.SX(0.0)
    return Transcription(spec=spec, scheme=scheme, layout=layout, z=z, variables=v, blocks=tuple(blocks),
                         objective=ca.sum2(cost) + mayer, costs=cost, mayer=mayer, symbolic_time=point is not None)
