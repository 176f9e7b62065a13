"""Assemble the whole transcribed problem from per-element functions.

``plan.py`` decides how user code is traced (one of the three build paths of ``paths.py``; DEVELOPERS.md "Build
paths"); here the plan becomes rows: one element map per group of elements sharing an element function (the
symbolic-time path is one group), or every element expanded separately (per-point). Mapped element functions are
expanded into the SX graph unless they are larger than ``Tracing.inline_limit``: then they stay one function call
per group.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property, partial
from typing import Any

import casadi as ca
import numpy as np

from ..errors import IncompatibleOptionsError
from ..protocol import trace
from ..protocol.hessian import recorded
from ..protocol.spec import ProblemSpec
from .blocks import RowBlock, point_rows
from .element import element_rows
from .extras import extra_blocks
from .fesd import FESD
from .layout import ElementVariables, Layout
from .paths import BuildPath, PathKind, Tracing
from .plan import ignore_t, plan
from .runtime import RuntimeData, empty
from .schemes import Scheme

log = logging.getLogger(__name__)


@dataclass(frozen=True, eq=False)
class ElementSplit:
    """An element function written as its collocation around placeholders of its points' outputs: ``rows`` and
    ``cost`` as ``ElementMap.rows``/``cost`` with point k's outputs (rows, then integrand) the symbols ``f[k]``,
    whose values are the point function at ``w[k]`` (its inputs ``(x, xdot, y, u, p, t)``, expressions of ``v``
    and ``theta``). ``points[k]``: the point function (``protocol.hessian.recorded`` gives its tape, for
    ``nlp/structured.py``'s derivatives)."""

    v: ca.SX
    theta: ca.SX
    rows: ca.SX
    cost: ca.SX
    f: tuple[ca.SX, ...]
    w: tuple[ca.SX, ...]
    points: tuple[ca.Function, ...]


def _split(points: list, element: Callable[[list], Any], v_e: ca.SX, theta_e: ca.SX
           ) -> ElementSplit | None:
    """The element's ``ElementSplit`` when every point function was emitted from a tape, else None."""
    if not points or not all(isinstance(p, ca.Function) and recorded(p) is not None for p in points):
        return None
    f: list[ca.SX] = []
    w: list[ca.SX] = []

    def placeholder(k: int) -> Callable[..., tuple[ca.SX, ca.SX]]:
        def call(t, x, xdot, y, u, p, data):
            n_rows = points[k].sparsity_out(0).nnz()
            f.append(ca.SX.sym(f"f{k}", n_rows + 1))
            w.append(ca.vertcat(x, xdot, y, u, p, t))
            return f[-1][:n_rows], f[-1][n_rows]

        return call

    rows = element([placeholder(k) for k in range(len(points))])
    return ElementSplit(v=v_e, theta=theta_e, rows=ca.vertcat(rows.dae, rows.xdot, rows.continuity), cost=rows.cost,
                        f=tuple(f), w=tuple(w), points=tuple(points))


@dataclass(frozen=True, eq=False)
class ElementMap:
    """One element function and the elements it is mapped over (the symbolic-time and grouped paths).

    ``rows(v, theta)`` returns an element's rows ``[dae, xdot, continuity]`` and ``cost(v, theta)`` its quadrature,
    with ``v = [B_t, S_t, Y_t, U_t, B_{t+1}, p]``. ``theta`` (n_theta, n) holds the numeric per-element inputs,
    one column per element of ``elements``: row 0 is t0, row 1 is h, rows 2.. the group's data columns (constants
    of the user's code that differ between its elements, ``grouping.ElementGroup.data``). Below these numeric rows
    ``rows``/``cost`` take the runtime rows of the runtime NLP parameters r (``element_theta``; none without
    declared runtime values). ``var_index[i, j]`` is the position in z of entry i of v for element
    ``elements[j]``; ``row_index[i, j]`` the position in g of its row i (-1: not a row, for xdot entries without
    finite bounds). ``threads``: threads for the element's maps.
    """

    rows: ca.Function
    cost: ca.Function
    theta: np.ndarray
    elements: np.ndarray
    var_index: np.ndarray
    row_index: np.ndarray
    threads: int = 1
    #: the element around its points' outputs (``ElementSplit``; None where a point is not a recorded tape), made
    #: when called
    split: Callable[[], ElementSplit | None] | None = None

    def map(self, fn: ca.Function) -> ca.Function:
        """``fn`` (a function of one element) mapped over this map's elements."""
        n = int(self.elements.size)
        return fn.map(n, "thread", self.threads) if self.threads > 1 else fn.map(n)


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
    element_maps: tuple[ElementMap, ...] = ()  # empty on the per-point path
    build_path: BuildPath = BuildPath(PathKind.SYMBOLIC_TIME)
    #: rows of the optional methods (boundary, path, point, control rows): SX over z outside the element maps
    extra_blocks: tuple[RowBlock, ...] = ()
    runtime: RuntimeData | None = None  # declared runtime values (transcription/runtime.py)
    fesd: FESD | None = None  # element lengths are variables (transcription/fesd.py)

    @cached_property
    def grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(times, h, collocation_times)``: the nominal grid (T+1,), element lengths (T,) and collocation times
        (T, K), computed once (every Solution of this transcription unpacks on them; callers copy what they hand
        out)."""
        times = np.array(self.spec.times, dtype=float)
        h = np.diff(times)
        return times, h, times[:-1, None] + h[:, None] * self.scheme.coefficients.tau[None, :]

    @property
    def symbolic_time(self) -> bool:
        """True when user code was traced once with a symbolic time (the mapped fast path)."""
        return self.build_path.kind is PathKind.SYMBOLIC_TIME


def element_theta(runtime: RuntimeData, em: ElementMap, q_runtime):
    """The whole theta input of ``em``'s functions: its numeric rows, then the runtime rows of its elements from the
    runtime NLP parameters ``q_runtime`` (SX or MX)."""
    rows = runtime.element_inputs(q_runtime)
    if em.elements.size != runtime.T:
        rows = rows[:, em.elements.tolist()]
    return ca.vertcat(ca.DM(em.theta), rows)


def _apply(fn: ca.Function, em: ElementMap, V: ca.SX, theta: ca.SX, inline: bool) -> ca.SX:
    """``fn`` mapped over the map's elements on their columns of V: expanded into SX, or one call node."""
    cols = V[:, em.elements.tolist()] if em.elements.size != V.shape[1] else V
    mapped = em.map(fn)
    if not inline:
        v_mx, th_mx = ca.MX.sym("v", cols.shape[0], cols.shape[1]), ca.MX.sym("theta", *theta.shape)
        mapped = ca.Function(f"{fn.name()}_call", [v_mx, th_mx], [mapped(v_mx, th_mx)], {"never_inline": True})
    return mapped(cols, theta)


def transcribe(spec: ProblemSpec, scheme: Scheme, tracing: Tracing | None = None,
               runtime: RuntimeData | None = None, fesd: FESD | None = None) -> Transcription:
    """Discretise ``spec`` with ``scheme`` into SX rows over the decision vector of ``Layout``; ``runtime``
    declares attributes of the user's object traced as NLP parameters (``runtime.py``); ``fesd``: the element
    lengths are variables (``fesd.py``; the rows that make them move are added by ``complementarity/cross.py``)."""
    tracing = Tracing() if tracing is None else tracing
    runtime = empty(spec.user, spec.T, scheme.degree) if runtime is None else runtime
    layout = Layout(spec, scheme, fesd)
    z = ca.SX.sym("z", layout.n)
    v = layout.split(z)
    T = spec.T
    t0 = np.asarray(spec.times[:-1], dtype=float)
    h = np.diff(np.asarray(spec.times, dtype=float))
    path, groups, traces = plan(spec, runtime, scheme, tracing, t0, h)
    if fesd is not None:
        _check_fesd(spec, scheme, path, groups)
    K = scheme.degree
    n_w = runtime.n_parameters + K * runtime.n_reference  # runtime rows of an element's theta

    maps: list[tuple[ElementMap, bool]] = []
    if groups is not None:
        ts, hs = ca.SX.sym("t0"), ca.SX.sym("h")
        b0, b1 = ca.SX.sym("b0", spec.n_d), ca.SX.sym("b1", spec.n_d)
        s_, y_, u_ = (ca.SX.sym(n, v_.shape[0]) for n, v_ in (("s", v.S), ("y", v.Y), ("u", v.U)))
        p_ = ca.SX.sym("p", spec.n_p)
        # with FESD the element's length is a variable, the last entry of its block (``layout.py``)
        h_ = ca.SX.sym("h_var") if fesd is not None else None
        v_e = ca.vertcat(b0, s_, y_, u_, b1, *([h_] if fesd is not None else []), p_)
        V = ca.vertcat(v.B[:, :-1], v.S, v.Y, v.U, v.B[:, 1:], *([v.H] if fesd is not None else []),
                       ca.repmat(v.p, 1, T))
        Rs, costs = [], []
        ws = ca.SX.sym("w", n_w)
        for g in groups:
            data = ca.SX.sym("data", g.data.shape[0])
            calls = g.calls(data)

            def element(points):
                return element_rows(scheme, points, ts, hs if h_ is None else h_, b0, s_, y_, u_, b1, p_,
                                    runtime.element_point_data(ws))

            rows = element(calls)
            theta_e = ca.vertcat(ts, hs, data, ws)
            rows_fn = ca.Function("element_rows", [v_e, theta_e], [ca.vertcat(rows.dae, rows.xdot, rows.continuity)])
            cost_fn = ca.Function("element_cost", [v_e, theta_e], [rows.cost])
            inline = rows_fn.n_instructions() + cost_fn.n_instructions() <= tracing.inline_limit
            em = ElementMap(rows=rows_fn, cost=cost_fn, theta=np.vstack([t0[g.elements], h[g.elements], g.data]),
                            elements=g.elements, var_index=np.zeros((0, 0)), row_index=np.zeros((0, 0)),
                            threads=tracing.map_threads, split=partial(_split, list(calls), element, v_e, theta_e))
            theta = element_theta(runtime, em, runtime.q)
            Rs.append(_apply(rows_fn, em, V, theta, inline))
            costs.append(_apply(cost_fn, em, V, theta, inline))
            maps.append((em, inline))
        order = np.argsort(np.concatenate([g.elements for g in groups]), kind="stable").tolist()
        R = ca.horzcat(*Rs)[:, order] if len(groups) > 1 else Rs[0]
        cost = ca.horzcat(*costs)[:, order] if len(groups) > 1 else costs[0]
        n_dae, n_xd = rows.dae.shape[0], rows.xdot.shape[0]
        dae, xdot, cont = R[:n_dae, :], R[n_dae: n_dae + n_xd, :], R[n_dae + n_xd:, :]
        path = replace(path, inlined=all(i for _, i in maps))
    else:
        per = []
        data = runtime.point_data()
        for t in range(T):
            per.append(element_rows(scheme, [ignore_t(f) for f in traces[t]], float(t0[t]), float(h[t]),
                                    v.B[:, t], v.S[:, t], v.Y[:, t], v.U[:, t], v.B[:, t + 1], v.p,
                                    data[:, t * K: (t + 1) * K]))
        dae = ca.horzcat(*[r.dae for r in per])
        xdot = ca.horzcat(*[r.xdot for r in per])
        cont = ca.horzcat(*[r.continuity for r in per])
        cost = ca.horzcat(*[r.cost for r in per])
    log.debug("build path: %s", path)

    blocks = [point_rows("constraint", ca.vec(dae), spec.n_rows, K, T, lb=0.0, ub=0.0,
                         row_name=lambda r: spec.naming.row_name(r, spec.n_rows))]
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

    # the terminal cost and the optional methods' rows see the runtime parameters (references: their last point)
    with trace.bound_attributes(runtime.target, runtime.bind(runtime.mayer_data())):
        mayer = trace.mayer_term(spec.user, v.B[:, 0], v.B[:, T], v.p, spec.extensions.conventions.flat_mayer) \
            if spec.has_mayer else ca.SX(0.0)
        extra = extra_blocks(spec, scheme, v)
    element_maps = ()
    if maps:
        var_index = _var_index(layout)
        row_index = _row_index(spec.n_rows * K, xdot_rows.reshape(T, -1), cont.shape[0], T)
        element_maps = tuple(replace(em, var_index=var_index[:, em.elements], row_index=row_index[:, em.elements])
                             for em, _ in maps)
    return Transcription(spec=spec, scheme=scheme, layout=layout, z=z, variables=v, blocks=tuple(blocks),
                         objective=ca.sum2(cost) + mayer, costs=cost, mayer=mayer, element_maps=element_maps,
                         build_path=path, extra_blocks=extra, runtime=runtime, fesd=fesd)


def _check_fesd(spec: ProblemSpec, scheme: Scheme, path: BuildPath, groups) -> None:
    """FESD moves the element boundaries, so the time user code sees is not known before the solve: only user code
    traced once with a symbolic time that it does not depend on qualifies, and only collocation schemes whose
    last point is the element's end (Radau IIA), where the cross-complementarity of neighbouring elements meets."""
    if not scheme.shares_end_state or scheme.explicit:
        raise IncompatibleOptionsError(
            f"FESD needs Radau(K) (its last collocation point is the element's end, where switches are detected); "
            f"got {scheme!r}")
    if path.kind is not PathKind.SYMBOLIC_TIME:
        raise IncompatibleOptionsError(
            f"FESD: {spec.name}'s constraint/objective need a float time t ({path.reason}); with FESD the element "
            "boundaries are variables, so the problem must not depend on t (make time a state: tdot = 1)")
    fn = groups[0].calls(ca.SX(0, 1))[0]
    args = [ca.SX.sym(f"a{i}", fn.size1_in(i), fn.size2_in(i)) for i in range(fn.n_in())]
    if any(ca.depends_on(out, args[0]) for out in fn.call(args)):
        raise IncompatibleOptionsError(
            f"FESD: {spec.name}'s constraint/objective depend on the time t; with FESD the element boundaries are "
            "variables, so the problem must not depend on t (make time a state: tdot = 1)")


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
