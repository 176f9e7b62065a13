"""Assemble the whole transcribed problem from per-element functions.

Three build paths (``paths.py``; DEVELOPERS.md "Build paths"): user code traced once with a symbolic time and one
element function mapped over all elements; float-time traces grouped by structure (``grouping.py``), one element
function per group with the constants that differ between elements as per-element inputs; or every element
expanded separately (per-point). The symbolic-time trace is used only when it agrees with float-time traces at
sample elements. Mapped element functions are expanded into the SX graph unless they are larger than
``Tracing.inline_limit``: then they stay one function call per group.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cached_property

import casadi as ca
import numpy as np

from ..protocol import trace
from ..protocol.tape import Recorder
from ..protocol.spec import ProblemSpec
from .blocks import RowBlock, point_rows
from .element import PointFn, element_rows, point_times
from .extras import extra_blocks
from .grouping import PointTrace, Ungroupable, group, trace_point
from .layout import ElementVariables, Layout
from .paths import BuildPath, PathKind, Tracing
from .probe import ProbeTime, trace_all
from .runtime import RuntimeData, empty
from .schemes import Scheme

log = logging.getLogger(__name__)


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

    @cached_property
    def grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(times, h, collocation_times)``: the grid (T+1,), element lengths (T,) and collocation times (T, K),
        computed once (every Solution of this transcription unpacks on them; callers copy what they hand out)."""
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


def _point_fn(spec: ProblemSpec, runtime: RuntimeData, where: str = ""):
    user, n_rows = spec.user, spec.n_rows

    def point(t, x, xdot, y, u, p, w):
        with trace.bound_attributes(runtime.target, runtime.bind(w)):
            return (trace.constraint_rows(user, t, x, xdot, y, u, p, n_rows, where),
                    trace.objective_term(user, t, x, xdot, y, u, p, where))

    return point


def _symbols(spec: ProblemSpec, runtime: RuntimeData):
    return (ca.SX.sym("x", spec.n_d), ca.SX.sym("xdot", spec.n_d), ca.SX.sym("y", spec.n_a),
            ca.SX.sym("u", spec.n_u), ca.SX.sym("p", spec.n_p),
            ca.SX.sym("w", runtime.n_parameters + runtime.n_reference))


def _traced_symbolically(spec: ProblemSpec, runtime: RuntimeData) -> tuple[ca.Function | None, str]:
    """One trace with symbolic t, or (None, why) when user code needs a float t (or disagrees with float traces)."""
    t = ca.SX.sym("t")
    x, xdot, y, u, p, w = _symbols(spec, runtime)
    try:
        c, L = _point_fn(spec, runtime)(t, x, xdot, y, u, p, w)
    except Exception as exc:  # noqa: BLE001 - any failure with symbolic t means "needs a float t"
        log.debug("symbolic-time trace failed (%s); tracing every point with its float time", exc)
        # the tracing error's cause says what user code did (SymbolicTruthError: a branch, SymbolicNumberError: a
        # number from t, e.g. float(t)); the error itself is a ProblemDefinitionError naming the method
        return None, f"needs a float t: {type(exc.__cause__ or exc).__name__}"
    fn = ca.Function("point", [t, x, xdot, y, u, p, w], [c, L])
    rng = np.random.default_rng(0)
    T, tau = spec.T, np.asarray(spec.times)
    samples = [float(tau[e] + (tau[e + 1] - tau[e]) * frac) for e in sorted({0, T // 2, T - 1}) for frac in (0, 0.5, 1)]
    if not ca.depends_on(ca.vertcat(c, L), t):
        # user code that does not look at a probe time at all gives one float trace for every time: one sample
        # suffices (a large learned model costs a trace per sample)
        probe = ProbeTime(samples[0])
        try:
            _point_fn(spec, runtime)(probe, x, xdot, y, u, p, w)
        except Exception:  # noqa: BLE001 - the float-time samples below report it
            probe.used = True
        if not probe.used and not probe.comparisons:
            samples = samples[:1]
    for tk in samples:
        args = [rng.uniform(0.5, 1.5, v.shape[0]) for v in (x, xdot, y, u, p, w)]
        c_ref, L_ref = ca.Function("ref", [x, xdot, y, u, p, w],
                                   list(_point_fn(spec, runtime)(tk, x, xdot, y, u, p, w)))(*args)
        c_sym, L_sym = fn(tk, *args)
        ref = np.append(np.asarray(c_ref).ravel(), float(L_ref))
        sym = np.append(np.asarray(c_sym).ravel(), float(L_sym))
        if not np.allclose(ref, sym, rtol=1e-12, atol=1e-12, equal_nan=True):
            log.debug("symbolic-time trace disagrees with the float-time trace at t = %r", tk)
            return None, f"the symbolic-time trace disagrees with the float-time one at t = {tk!r}"
    return fn, ""


@dataclass(frozen=True, eq=False)
class _Group:
    """Elements sharing one element function: ``calls(data)`` gives the K point functions for the data symbols."""

    elements: np.ndarray
    data: np.ndarray  # (n_data, n)
    calls: Callable[[ca.SX], list[PointFn]]


def _ignore_t(call):
    return lambda t, *args: call(*args)


def _times(spec: ProblemSpec, scheme: Scheme, t0: np.ndarray, h: np.ndarray) -> list[float]:
    """The collocation times of every point, element by element."""
    return [tk for t in range(spec.T) for tk in point_times(scheme, float(t0[t]), float(h[t]))]


def _float_traces(spec: ProblemSpec, scheme: Scheme, times: list[float], traced: Callable) -> tuple[list, str]:
    """``traced(t, i)`` at every point (``traces[t][k]``: point k of element t) and how many calls of user code
    that took: points whose branches on t agree share one trace (``probe.py``)."""
    K = scheme.degree
    flat, stats = trace_all(times, traced)
    log.debug("float-time traces: %d calls of user code for %d points (%d branches%s)", stats.calls, len(times),
              stats.branches, ", t used as a value" if stats.value_used else "")
    calls = f"{stats.calls} call{'s' * (stats.calls != 1)} of user code for {len(times)} points"
    return [flat[t * K: (t + 1) * K] for t in range(spec.T)], calls


def _sx_tracer(spec: ProblemSpec, runtime: RuntimeData, K: int) -> Callable[[object, int], ca.Function]:
    """``traced(t, i)``: point i traced with ``Scalar``s at time t, a Function of the shared symbols."""
    sym = _symbols(spec, runtime)

    def traced(tk, i):
        point = _point_fn(spec, runtime, f" (element {i // K})")
        return ca.Function("point", list(sym), list(point(tk, *sym)))

    return traced


def _recorded(spec: ProblemSpec, runtime: RuntimeData, scheme: Scheme, times: list[float]):
    """Every point recorded on a tape (``protocol/tape.py``), checked at up to 5 points against the SX trace,
    with the count of user calls; or (None, why not)."""
    if runtime.n_parameters + runtime.n_reference:
        return None, "runtime values declared"
    K = scheme.degree
    record = Recorder(spec.user, (spec.n_d, spec.n_d, spec.n_a, spec.n_u, spec.n_p), spec.n_rows)
    try:
        traces, calls = _float_traces(spec, scheme, times, lambda tk, i: record(tk))
    except Exception as exc:  # noqa: BLE001 - the SX traces redo every point and raise the user's own errors
        log.debug("recording user code failed (%s: %s); tracing with SX scalars", type(exc).__name__, exc)
        first = (str(exc).strip().splitlines() or [""])[0]
        return None, f"not recordable: {type(exc).__name__}: {first[:80]}"
    # a replayed tape builds the same SX as the Scalar trace (same functions on the same operands): checked
    # exactly (instruction lists and constants) at the ends, the middle and two random points, or at every
    # distinct tape when there are at most 5 (a branch that only compared t: one tape per branch)
    traced, sym = _sx_tracer(spec, runtime, K), _symbols(spec, runtime)
    n = len(times)
    first: dict[int, int] = {}
    for i in range(n):
        first.setdefault(id(traces[i // K][i % K]), i)
    samples = sorted({0, n // 2, n - 1, *np.random.default_rng(0).integers(0, n, 2).tolist()})
    for i in (first.values() if len(first) <= 5 else samples):
        point = traces[i // K][i % K]
        try:
            replayed = trace_point(ca.Function("point", list(sym), list(point.call(point.constants)(*sym))))
            reference = trace_point(traced(times[i], i))
        except Ungroupable as exc:
            return None, f"not recordable: {exc}"
        if replayed.key != reference.key or not np.array_equal(replayed.constants, reference.constants,
                                                               equal_nan=True):
            log.debug("the recorded trace differs from the SX trace at t = %r", times[i])
            return None, f"the recorded trace differs from the SX trace at t = {times[i]!r}"
    return traces, calls


def _plan(spec: ProblemSpec, runtime: RuntimeData, scheme: Scheme, tracing: Tracing, t0: np.ndarray,
          h: np.ndarray):
    """The build path and its groups (None on the per-point path), with the float traces when they were made."""
    T = spec.T
    reason = "Tracing(symbolic_time=False)"
    if tracing.symbolic_time:
        fn, reason = _traced_symbolically(spec, runtime)
        if fn is not None:
            whole = _Group(np.arange(T), np.zeros((0, T)), lambda data: [fn] * scheme.degree)
            return BuildPath(PathKind.SYMBOLIC_TIME, n_groups=1), [whole], None
    times = _times(spec, scheme, t0, h)
    not_recorded = "Tracing(recording=False)"
    if tracing.grouping and tracing.recording:
        recorded, calls = _recorded(spec, runtime, scheme, times)
        if recorded is not None:
            groups = group(recorded)
            if len(groups) <= tracing.max_groups:
                return (*_grouped(groups, reason, f"recorded, {calls}"), None)
            not_recorded = f"{len(groups)} recorded structures > Tracing.max_groups = {tracing.max_groups}"
        else:
            not_recorded = calls
    traces, calls = _float_traces(spec, scheme, times, _sx_tracer(spec, runtime, scheme.degree))
    if tracing.grouping:
        reason = f"{reason}; {not_recorded}"
    if not tracing.grouping:
        return BuildPath(PathKind.PER_POINT, f"{reason}; Tracing(grouping=False)"), None, traces
    try:
        known: dict[int, PointTrace] = {}  # one structure analysis per distinct trace
        structures: list[list[PointTrace]] = [[known[id(f)] if id(f) in known else known.setdefault(id(f), trace_point(f))
                                               for f in points] for points in traces]
    except Ungroupable as exc:
        return BuildPath(PathKind.PER_POINT, f"{reason}; not groupable: {exc}"), None, traces
    groups = group(structures)
    if len(groups) > tracing.max_groups:
        return (BuildPath(PathKind.PER_POINT, f"{reason}; {len(groups)} structures > Tracing.max_groups = "
                          f"{tracing.max_groups}"), None, traces)
    return (*_grouped(groups, reason, f"SX traces, {calls}"), traces)


def _grouped(groups, reason: str, traces: str) -> tuple[BuildPath, list[_Group]]:
    """The grouped path's record and its planned groups."""
    planned = [_Group(g.elements, g.data, lambda data, g=g: [_ignore_t(c) for c in g.point_calls(data)])
               for g in groups]
    n_data = sum(g.n_data for g in groups)
    log.debug("grouped float-time traces: %d structures, %d data columns (%s; %s)", len(groups), n_data, traces,
              reason)
    return BuildPath(PathKind.GROUPED, reason, n_groups=len(groups), n_data=n_data, traces=traces), planned


def _apply(fn: ca.Function, em: ElementMap, V: ca.SX, theta: ca.SX, inline: bool) -> ca.SX:
    """``fn`` mapped over the map's elements on their columns of V: expanded into SX, or one call node."""
    cols = V[:, em.elements.tolist()] if em.elements.size != V.shape[1] else V
    mapped = em.map(fn)
    if not inline:
        v_mx, th_mx = ca.MX.sym("v", cols.shape[0], cols.shape[1]), ca.MX.sym("theta", *theta.shape)
        mapped = ca.Function(f"{fn.name()}_call", [v_mx, th_mx], [mapped(v_mx, th_mx)], {"never_inline": True})
    return mapped(cols, theta)


def transcribe(spec: ProblemSpec, scheme: Scheme, tracing: Tracing | None = None,
               runtime: RuntimeData | None = None) -> Transcription:
    """Discretise ``spec`` with ``scheme`` into SX rows over the decision vector of ``Layout``; ``runtime``
    declares attributes of the user's object traced as NLP parameters (``runtime.py``)."""
    tracing = Tracing() if tracing is None else tracing
    runtime = empty(spec.user, spec.T, scheme.degree) if runtime is None else runtime
    layout = Layout(spec, scheme)
    z = ca.SX.sym("z", layout.n)
    v = layout.split(z)
    T = spec.T
    t0 = np.asarray(spec.times[:-1], dtype=float)
    h = np.diff(np.asarray(spec.times, dtype=float))
    path, groups, traces = _plan(spec, runtime, scheme, tracing, t0, h)
    K = scheme.degree
    n_w = runtime.n_parameters + K * runtime.n_reference  # runtime rows of an element's theta

    maps: list[tuple[ElementMap, bool]] = []
    if groups is not None:
        ts, hs = ca.SX.sym("t0"), ca.SX.sym("h")
        b0, b1 = ca.SX.sym("b0", spec.n_d), ca.SX.sym("b1", spec.n_d)
        s_, y_, u_ = (ca.SX.sym(n, v_.shape[0]) for n, v_ in (("s", v.S), ("y", v.Y), ("u", v.U)))
        p_ = ca.SX.sym("p", spec.n_p)
        v_e = ca.vertcat(b0, s_, y_, u_, b1, p_)
        V = ca.vertcat(v.B[:, :-1], v.S, v.Y, v.U, v.B[:, 1:], ca.repmat(v.p, 1, T))
        Rs, costs = [], []
        ws = ca.SX.sym("w", n_w)
        for g in groups:
            data = ca.SX.sym("data", g.data.shape[0])
            rows = element_rows(scheme, g.calls(data), ts, hs, b0, s_, y_, u_, b1, p_, runtime.element_point_data(ws))
            theta_e = ca.vertcat(ts, hs, data, ws)
            rows_fn = ca.Function("element_rows", [v_e, theta_e], [ca.vertcat(rows.dae, rows.xdot, rows.continuity)])
            cost_fn = ca.Function("element_cost", [v_e, theta_e], [rows.cost])
            inline = rows_fn.n_instructions() + cost_fn.n_instructions() <= tracing.inline_limit
            em = ElementMap(rows=rows_fn, cost=cost_fn, theta=np.vstack([t0[g.elements], h[g.elements], g.data]),
                            elements=g.elements, var_index=np.zeros((0, 0)), row_index=np.zeros((0, 0)),
                            threads=tracing.map_threads)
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
            per.append(element_rows(scheme, [_ignore_t(f) for f in traces[t]], float(t0[t]), float(h[t]),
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
                         build_path=path, extra_blocks=extra, runtime=runtime)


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
