"""The build path's plan: which traces of user code give the element functions (``paths.py``; DEVELOPERS.md
"Build paths").

``plan`` tries, in order: one trace with a symbolic time, checked against float-time traces at sample elements;
every point recorded on a tape (``protocol/tape.py``), checked exactly against SX traces, grouped by structure
(``grouping.py``); every point traced with SX scalars, grouped; and, when grouping is off or fails, the per-point
traces themselves. ``assemble.py`` turns the plan into rows.
"""

from __future__ import annotations

import itertools
import logging
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..protocol import trace
from ..protocol.hessian import remember
from ..protocol.scalar import SymbolicNumberError, SymbolicTruthError
from ..protocol.spec import ProblemSpec
from ..protocol.tape import Recorder, without_gc
from .element import PointFn, point_times
from .grouping import PointTrace, Ungroupable, group, trace_point
from .paths import BuildPath, PathKind, Tracing
from .probe import ProbeTime, trace_all
from .runtime import RuntimeData
from .schemes import Scheme

log = logging.getLogger(__name__)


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


def _sample_times(spec: ProblemSpec) -> list[float]:
    """The float times at which a symbolic-time trace is checked: both ends and the middle of three elements."""
    T, tau = spec.T, np.asarray(spec.times)
    return [float(tau[e] + (tau[e + 1] - tau[e]) * frac) for e in sorted({0, T // 2, T - 1}) for frac in (0, 0.5, 1)]


_CLOSE = {"rtol": 1e-10, "atol": 1e-10, "equal_nan": True}  # numpy's and CasADi's libm differ by an ulp or so


class _NotRecorded(Exception):
    """The recorded symbolic-time trace cannot be used; the ``Scalar`` trace decides (the message says why)."""


def _recorded_symbolically(spec: ProblemSpec, runtime: RuntimeData) -> tuple[ca.Function | None, str]:
    """User code called once on a tape with a symbolic t (``protocol/tape.py``) and the element function emitted in
    bulk; checked by evaluation (numpy on the tapes, CasADi on the element function) against float-time tapes where
    the code used t, against its own tape where it never looked at t (then user code is called once). Raises
    ``_NotRecorded`` where only the ``Scalar`` trace can tell."""
    if runtime.n_parameters + runtime.n_reference:
        raise _NotRecorded("runtime values declared")
    sizes = (spec.n_d, spec.n_d, spec.n_a, spec.n_u, spec.n_p)
    record = Recorder(spec.user, sizes, spec.n_rows, time=True)
    try:
        point = record(None)
    except (SymbolicTruthError, SymbolicNumberError) as exc:  # a branch or a number: as the Scalar trace says
        return None, f"needs a float t: {type(exc).__name__}"
    except Exception as exc:  # the Scalar trace redoes it and reports the user's own errors
        raise _NotRecorded(f"{type(exc).__name__}: {exc}") from exc
    tape = point.tape
    t = ca.SX.sym("t")
    x, xdot, y, u, p, w = _symbols(spec, runtime)
    out = tape.emit(ca.vertcat(x, xdot, y, u, p, t), point.constants)
    fn = ca.Function("point", [t, x, xdot, y, u, p, w], [out[:-1], out[-1]])
    n_in = tape.n_inputs
    rng = np.random.default_rng(0)
    args = rng.uniform(0.5, 1.5, (n_in - 1 + w.shape[0], 3))
    looked = tape.time_seen or tape.uses(n_in - 1)
    samples = _sample_times(spec)
    # user code that never looked at t gave the trace of every float time: its tape is the float-time tape
    checks = [(samples[0], tape)] if not looked else []
    for tk in samples if looked else []:
        try:
            checks.append((tk, record(tk).tape))
        except Exception as exc:  # the Scalar traces report it
            raise _NotRecorded(f"at t = {tk!r}: {type(exc).__name__}: {exc}") from exc
    for tk, reference in checks:
        inputs = np.vstack([args[:n_in - 1], np.full((1, args.shape[1]), tk)])
        ref = reference.evaluate(inputs[:reference.n_inputs])
        c_sym, L_sym = fn(tk, *_split(args, (*sizes, w.shape[0])))
        sym = np.vstack([np.asarray(c_sym).reshape(-1, args.shape[1]), np.asarray(L_sym).reshape(1, -1)])
        if not np.allclose(ref, sym, **_CLOSE):
            if reference is tape:
                raise _NotRecorded("the emitted trace differs from its tape")
            log.debug("symbolic-time trace disagrees with the float-time trace at t = %r", tk)
            return None, f"the symbolic-time trace disagrees with the float-time one at t = {tk!r}"
    remember(fn, tape, point.constants)  # its derivatives from the tape (nlp/structured.py)
    return fn, ""


def _split(args: np.ndarray, sizes: tuple[int, ...]) -> list[np.ndarray]:
    bounds = np.cumsum([0, *sizes])
    return [args[a:b] for a, b in itertools.pairwise(bounds)]


def _traced_symbolically(spec: ProblemSpec, runtime: RuntimeData, recording: bool = True
                         ) -> tuple[ca.Function | None, str]:
    """One trace with symbolic t, or (None, why) when user code needs a float t (or disagrees with float traces):
    recorded on a tape where possible (``recording``), else traced with ``Scalar``s."""
    if recording:
        try:
            with without_gc():  # the tape, its schedule and the emission keep every object they make
                return _recorded_symbolically(spec, runtime)
        except _NotRecorded as exc:
            log.debug("symbolic-time recording not used (%s); tracing with SX scalars", exc)
    return _scalar_symbolically(spec, runtime)


def _scalar_symbolically(spec: ProblemSpec, runtime: RuntimeData) -> tuple[ca.Function | None, str]:
    """One ``Scalar`` trace with symbolic t, checked against float-time ``Scalar`` traces at sample times."""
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
    samples = _sample_times(spec)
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
class Group:
    """Elements sharing one element function: ``calls(data)`` gives the K point functions for the data symbols."""

    elements: np.ndarray
    data: np.ndarray  # (n_data, n)
    calls: Callable[[ca.SX], list[PointFn]]


def ignore_t(call):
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


def plan(spec: ProblemSpec, runtime: RuntimeData, scheme: Scheme, tracing: Tracing, t0: np.ndarray,
          h: np.ndarray):
    """The build path and its groups (None on the per-point path), with the float traces when they were made."""
    T = spec.T
    reason = "Tracing(symbolic_time=False)"
    if tracing.symbolic_time:
        fn, reason = _traced_symbolically(spec, runtime, tracing.recording)
        if fn is not None:
            whole = Group(np.arange(T), np.zeros((0, T)), lambda data: [fn] * scheme.degree)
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
        structures: list[list[PointTrace]] = [
            [known[id(f)] if id(f) in known else known.setdefault(id(f), trace_point(f)) for f in points]
            for points in traces]
    except Ungroupable as exc:
        return BuildPath(PathKind.PER_POINT, f"{reason}; not groupable: {exc}"), None, traces
    groups = group(structures)
    if len(groups) > tracing.max_groups:
        return (BuildPath(PathKind.PER_POINT, f"{reason}; {len(groups)} structures > Tracing.max_groups = "
                          f"{tracing.max_groups}"), None, traces)
    return (*_grouped(groups, reason, f"SX traces, {calls}"), traces)


def _grouped(groups, reason: str, traces: str) -> tuple[BuildPath, list[Group]]:
    """The grouped path's record and its planned groups."""
    planned = [Group(g.elements, g.data, lambda data, g=g: [ignore_t(c) for c in g.point_calls(data)])
               for g in groups]
    n_data = sum(g.n_data for g in groups)
    log.debug("grouped float-time traces: %d structures, %d data columns (%s; %s)", len(groups), n_data, traces,
              reason)
    return BuildPath(PathKind.GROUPED, reason, n_groups=len(groups), n_data=n_data, traces=traces), planned
