"""Build paths: grouped float-time traces and non-expanded element calls give the per-point path's optimum."""

import re

import casadi as ca
import numpy as np
import pytest

import pyrobocop
from pyrobocop import IncompatibleOptionsError, Legendre, Radau, Tracing
from pyrobocop.examples.mode_sequence import HybridPlanarPusher
from pyrobocop.nlp.problem import build_nlp
from pyrobocop.protocol.adapter import read_problem
from pyrobocop.protocol.scalar import Scalar, SymbolicNumberError
from pyrobocop.transcription.assemble import transcribe
from pyrobocop.transcription.paths import PathKind
from pyrobocop.transcription.probe import ProbeTime, trace_all

from .test_structured import assert_structured_matches_expanded
from .test_transcription import Switching
from .toys import DoubleIntegratorLQR

PER_POINT = Tracing(grouping=False)
TIGHT = {"ipopt_options": {"tol": 1e-10}}


class Tracking:
    """Track a measured signal looked up by time: min ∫ (x - r(t))² + 0.1 u² dt, x' = u + w(t), r and w from tables.

    ``float(t)`` and ``np.interp`` make the look-up impossible with a symbolic time; r = 0 exactly up to t = 1 (where
    CasADi drops ``x - 0``), so the grouped path sees two structures."""

    def __init__(self, T=30, times=None):
        self.T = T
        self.times = np.linspace(0.0, 3.0, T + 1) if times is None else times
        self.table_t = np.linspace(0.0, 3.0, 61)
        self.r = np.where(self.table_t <= 1.0, 0.0, np.sin(2.0 * (self.table_t - 1.0)))
        self.w = 0.3 * np.cos(5.0 * self.table_t)

    def get_info(self):
        return 1, 0, 1, 0, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        return np.array([-9.0, -np.inf, -2.0]), np.array([9.0, np.inf, 2.0])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), [], np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        r = np.interp(float(t), self.table_t, self.r)
        return (x[0] - r) ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + u[0] + np.interp(float(t), self.table_t, self.w)


class SwitchingLaw(Tracking):
    """The structure of the integrand changes with the looked-up value (|x - r| weighted where r is large)."""

    def objective(self, t, x, xdot, y, u, params):
        r = np.interp(float(t), self.table_t, self.r)
        if r > 0.5:
            return 3.0 * (x[0] - r) ** 2 + 0.1 * u[0] ** 2
        return (x[0] - r) ** 2 + 0.1 * u[0] ** 2


class SymbolicLookUp(Tracking):
    """The same look-ups by ``np.interp(t, ...)`` without ``float``: on the symbolic t, numpy's linear
    interpolation with constant ends becomes a CasADi interpolant."""

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - np.interp(t, self.table_t, self.r)) ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + u[0] + np.interp(t, self.table_t, self.w, left=-1.0)


def _solve_both(problem, scheme=None, tracing=Tracing()):
    a = pyrobocop.solve(problem, scheme, tracing=tracing, **TIGHT)
    b = pyrobocop.solve(problem, scheme, tracing=PER_POINT, **TIGHT)
    assert a.success and b.success
    assert b.stats.build_path.startswith("per-point")
    return a, b


def _assert_same_optimum(a, b, tol=1e-8):
    assert a.objective == pytest.approx(b.objective, rel=tol)
    for name in ("x", "u", "y", "p"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=tol * 10)


def test_mode_sequence_grouped_equals_per_point():
    a, b = _solve_both(HybridPlanarPusher(T=40, original=True))
    path = "grouped (2 structures, 0 data columns; recorded, 2 calls of user code for 40 points; needs a float t"
    assert a.stats.build_path.startswith(path)
    assert f"build path: {path}" in a.summary()
    assert not a.stats.symbolic_time
    _assert_same_optimum(a, b)


@pytest.mark.parametrize("scheme", [Radau(1), Radau(3), Legendre(2)], ids=repr)
@pytest.mark.parametrize("tracing, structures", [(Tracing(), 1), (Tracing(recording=False), 2)],
                         ids=["recorded", "SX traces"])
def test_data_look_up_grouped_equals_per_point(scheme, tracing, structures):
    a, b = _solve_both(Tracking(T=30), scheme, tracing)
    # a tape keeps x - r with r = 0 (one structure); the SX trace drops it (two)
    assert a.stats.build_path.startswith(f"grouped ({structures} structure")
    assert ("; recorded, " in a.stats.build_path) == tracing.recording
    _assert_same_optimum(a, b)


@pytest.mark.parametrize("scheme", [Radau(1), Legendre(2)], ids=repr)
def test_np_interp_on_the_symbolic_time_stays_symbolic_with_the_per_point_optimum(scheme):
    a = pyrobocop.solve(SymbolicLookUp(T=30), scheme, **TIGHT)
    b = pyrobocop.solve(SymbolicLookUp(T=30), scheme, tracing=Tracing(symbolic_time=False, grouping=False), **TIGHT)
    assert a.stats.build_path == "symbolic-time" and b.stats.build_path.startswith("per-point")
    _assert_same_optimum(a, b)
    c = pyrobocop.solve(Tracking(T=30), scheme, **TIGHT)  # the same look-ups through float(t)
    _assert_same_optimum(a, c)


def test_np_interp_of_a_symbolic_value_is_numpys_everywhere():
    v = ca.SX.sym("v")
    table_t, table = np.array([0.0, 0.5, 2.0, 3.0]), np.array([1.0, -2.0, 0.25, 4.0])
    at = np.concatenate([np.linspace(-2.0, 5.0, 7001), table_t, [-1e300, 1e300]])
    for kwargs in ({}, {"left": -7.0, "right": 9.0}):
        expr = np.interp(Scalar(v), table_t, table, **kwargs)
        got = np.asarray(ca.Function("f", [v], [ca.SX(expr)]).map(at.size)(at)).ravel()
        np.testing.assert_allclose(got, np.interp(at, table_t, table, **kwargs), rtol=0, atol=1e-15)
    one = ca.Function("g", [v], [ca.SX(np.interp(Scalar(v), [1.0], [3.0], left=0.0))])
    assert [float(one(a)) for a in (0.5, 1.0, 1.5)] == [0.0, 3.0, 3.0]
    with pytest.raises(SymbolicNumberError):  # a period: numpy's own interp, which needs a number
        np.interp(Scalar(v), table_t, table, period=3.0)


def test_grouped_on_a_nonuniform_grid_equals_per_point():
    times = np.concatenate([np.linspace(0.0, 1.0, 11), np.linspace(1.0, 3.0, 31)[1:]])
    a, b = _solve_both(Tracking(T=40, times=times), Radau(2))
    _assert_same_optimum(a, b)


@pytest.mark.parametrize("problem, scheme", [(Switching(T=8), Radau(2)), (SwitchingLaw(T=6), Legendre(2)),
                                             (Tracking(T=5), Radau(3))], ids=lambda v: type(v).__name__)
def test_grouped_structured_derivatives_equal_the_expanded_ones(problem, scheme):
    tr = transcribe(read_problem(problem), scheme)
    assert tr.build_path.kind is PathKind.GROUPED and len(tr.element_maps) >= 1 + isinstance(problem, SwitchingLaw)
    assert_structured_matches_expanded(build_nlp(tr))


def test_recorded_data_columns_are_the_looked_up_values():
    problem = Tracking(T=30)
    tr = transcribe(read_problem(problem), Radau(1))
    assert str(tr.build_path).startswith("grouped (1 structure, 2 data columns; recorded, 30 calls of user code for "
                                         "30 points; needs a float t: ")
    (em,) = tr.element_maps
    t = em.theta[0] + em.theta[1]  # t0 + h: the point of implicit Euler
    np.testing.assert_array_equal(em.theta[2:], [np.interp(t, problem.table_t, problem.w),
                                                 np.interp(t, problem.table_t, problem.r)])


def test_data_columns_are_the_constants_that_change():
    problem = Tracking(T=30)
    tr = transcribe(read_problem(problem), Radau(1), Tracing(recording=False))
    assert str(tr.build_path).startswith("grouped (2 structures, 3 data columns; SX traces, 30 calls of user code "
                                         "for 30 points; needs a float t: ")
    assert str(tr.build_path).endswith("; Tracing(recording=False))")
    at_rest, tracking = sorted(tr.element_maps, key=lambda em: em.theta.shape[0])
    np.testing.assert_array_equal(at_rest.elements, np.arange(10))  # points t = 0.1 .. 1.0, where r = 0
    np.testing.assert_array_equal(tracking.elements, np.arange(10, 30))
    t = tracking.theta[0] + tracking.theta[1]  # t0 + h: the point of implicit Euler
    values = {tuple(np.round(row, 12)) for row in tracking.theta[2:]}
    assert values == {tuple(np.round(np.interp(t, problem.table_t, problem.r), 12)),
                      tuple(np.round(np.interp(t, problem.table_t, problem.w), 12))}


def test_probe_reuses_traces_of_a_branch_and_traces_look_ups_every_time():
    calls = []

    def branch(t, i):
        calls.append(i)
        return "first" if t <= 1.0 else "second"

    out, stats = trace_all(np.linspace(0.0, 2.0, 21), branch)
    assert out == ["first"] * 11 + ["second"] * 10 and calls == [0, 11] and stats.branches == 2
    calls.clear()
    out, stats = trace_all(np.linspace(0.0, 2.0, 5), lambda t, i: calls.append(i) or np.interp(t, [0, 2], [0, 4]))
    assert stats.value_used and calls == [0, 0, 1, 2, 3, 4]  # point 0 probed, then traced with its float
    np.testing.assert_allclose(out, [0, 1, 2, 3, 4])


def test_probe_time_behaves_like_its_float():
    t = ProbeTime(0.25)
    assert (t < 1, 1.0 >= t, t == 0.25, t != 0.25) == (True, True, True, False)
    assert not t.used and len(t.comparisons) == 4
    assert (t * 4, 1 - t, float(t), np.sin(t), t.is_integer(), f"{t:.2f}") == (1.0, 0.75, 0.25, np.sin(0.25),
                                                                                  False, "0.25")
    assert t.used


def test_a_structure_that_changes_between_points_is_grouped_by_structure():
    a, b = _solve_both(SwitchingLaw(T=30), Radau(2))
    assert re.match(r"grouped \(([2-9]|\d\d+) structures, \d+ data columns; recorded", a.stats.build_path)
    _assert_same_optimum(a, b)


def test_too_many_structures_go_per_point():
    tr = transcribe(read_problem(SwitchingLaw(T=30)), Radau(1), Tracing(max_groups=1))
    assert tr.element_maps == ()
    assert str(tr.build_path).startswith("per-point (") and "2 recorded structures > Tracing.max_groups = 1" in str(
        tr.build_path)
    fallback = pyrobocop.solve(SwitchingLaw(T=30), Radau(1), tracing=Tracing(max_groups=1), **TIGHT)
    grouped = pyrobocop.solve(SwitchingLaw(T=30), Radau(1), **TIGHT)
    assert fallback.stats.build_path == str(tr.build_path) and grouped.stats.build_path.startswith("grouped (2 ")
    _assert_same_optimum(grouped, fallback)


class CallsAFunction(Switching):
    """A branch on t around a never-inlined CasADi Function: its call node cannot be rebuilt by the grouping."""

    _a = ca.SX.sym("a")
    square = ca.Function("square", [_a], [_a ** 2], {"never_inline": True})

    def objective(self, t, x, xdot, y, u, params):
        return self.square(x[0] - 1.0) + u[0] ** 2


def test_ungroupable_traces_go_per_point_with_the_same_optimum():
    sol = pyrobocop.solve(CallsAFunction(), **TIGHT)
    assert sol.success and "not groupable" in sol.stats.build_path
    ref = pyrobocop.solve(Switching(), **TIGHT)
    assert sol.objective == pytest.approx(ref.objective, rel=1e-10)


@pytest.mark.parametrize("problem, scheme", [(DoubleIntegratorLQR(T=12), Radau(2)), (Tracking(T=20), Radau(2))],
                         ids=lambda v: type(v).__name__)
def test_element_kept_as_a_call_gives_the_same_optimum(problem, scheme):
    calls = pyrobocop.solve(problem, scheme, tracing=Tracing(inline_limit=0, map_threads=2), **TIGHT)
    inlined = pyrobocop.solve(problem, scheme, **TIGHT)
    assert "element kept as a call" in calls.stats.build_path
    assert "kept as a call" not in inlined.stats.build_path
    _assert_same_optimum(calls, inlined, tol=1e-10)


def test_call_path_derivatives_equal_the_expanded_ones():
    tr = transcribe(read_problem(Tracking(T=5)), Radau(2), Tracing(inline_limit=0))
    assert not tr.build_path.inlined
    assert_structured_matches_expanded(build_nlp(tr))


@pytest.mark.parametrize("bad", [{"max_groups": 0}, {"inline_limit": -1}, {"map_threads": 0}])
def test_bad_tracing_options_are_refused(bad):
    with pytest.raises(IncompatibleOptionsError, match="Tracing needs"):
        Tracing(**bad)


def test_build_path_survives_save_and_load(tmp_path):
    sol = pyrobocop.solve(Switching())
    loaded = pyrobocop.Solution.load(sol.save(tmp_path / "switching"))
    assert loaded.stats.build_path == sol.stats.build_path
    assert sol.stats.build_path.startswith("grouped (1 structure, 1 data column; recorded, 2 calls")
