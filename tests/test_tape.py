"""Recording user code on a tape: replayed, it builds exactly the SX graph the Scalar trace builds; what a tape
cannot hold is refused, and the transcription then traces with SX scalars, at the per-point optimum."""

from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np
import pytest

import pyrobocop
from pyrobocop import Radau
from pyrobocop.protocol import trace
from pyrobocop.protocol.tape import Recorder, Unrecordable
from pyrobocop.transcription.grouping import trace_point

from .test_build_paths import PER_POINT, TIGHT, Tracking, _assert_same_optimum


class Everything:
    """A look-up by the float time feeding most of what user code does with symbolic scalars."""

    def constraint(self, c, t, x, xdot, y, u, params):
        r = np.interp(float(t), [0.0, 1.0, 2.0], [0.0, 1.0, -0.5])
        v = np.array([x[0], x[1]])
        c[0] = -xdot[0] + np.sin(x[1]) * r + np.linalg.norm(v) - abs(u[0]) / (2 + x[0] ** 2) + y[0] * params[0, 0]
        c[1, 0] = (-xdot[1] + np.where(x[0] > r, np.fmax(u[0], r), -u[0]) + np.dot(v, v) ** 0.5 + 1 - x[1]
                   + np.arctan2(x[0], r + 1) + (-x[0]) % 3 + np.sum(v * np.array([1.0, r])))
        c[2] = r  # a row that is a looked-up number alone
        c[3] = (x[0] <= 0.5) + (2.0 ** x[1]) / np.float64(3) + np.int64(2) * u[0] + True

    def objective(self, t, x, xdot, y, u, params):
        r = 2.0 if t <= 1.0 else float(t)
        cost = np.exp(x[0] * r) + np.tanh(u[0]) ** 2 + np.square(x[1] - r) + np.sqrt(1 + u[0] ** 2) - r
        return cost if t <= 1.5 else cost + x[0] * x[1]


SIZES = (2, 2, 1, 1, 1)


def _symbols():
    return [ca.SX.sym(n, k) for n, k in zip(("x", "xdot", "y", "u", "p"), SIZES)]


@pytest.mark.parametrize("t", [0.0, 0.3, 1.0, 1.7, 2.5])
def test_a_replayed_tape_builds_the_same_sx_as_the_scalar_trace(t):
    user, sym = Everything(), _symbols()
    point = Recorder(user, SIZES, 4)(t)
    replayed = trace_point(ca.Function("point", sym, list(point.call(point.constants)(*sym))))
    traced = trace_point(ca.Function("point", sym, [trace.constraint_rows(user, t, *sym, 4),
                                                    trace.objective_term(user, t, *sym)]))
    assert replayed.key == traced.key
    np.testing.assert_array_equal(replayed.constants, traced.constants)


def test_tapes_of_two_times_differ_only_in_constants_where_the_code_does():
    record = Recorder(Everything(), SIZES, 4)
    a, b, c, d = record(0.3), record(0.6), record(1.2), record(1.7)
    assert a.key == b.key == c.key != d.key  # r = 2 or r = t: other constants; t > 1.5: another term
    assert not np.array_equal(a.constants, b.constants)
    # with the differing constants as symbols, the tape of 0.3 evaluates to the trace of 0.6
    data = ca.SX.sym("data", a.constants.size)
    sym = _symbols()
    fn = ca.Function("f", [*sym, data], list(a.call([data[i] for i in range(a.constants.size)])(*sym)))
    args = [np.linspace(0.2, 0.9, k) for k in SIZES]
    expected = ca.Function("g", sym, list(b.call(b.constants)(*sym)))(*args)
    for got, want in zip(fn(*args, b.constants), expected):
        np.testing.assert_allclose(np.asarray(got), np.asarray(want), rtol=1e-15)


class CallsCasadi(Tracking):
    def objective(self, t, x, xdot, y, u, params):
        return (ca.sin(x[0]) - np.interp(float(t), self.table_t, self.r)) ** 2 + 0.1 * u[0] ** 2


def test_unrecordable_code_is_traced_with_sx_scalars_at_the_per_point_optimum():
    a = pyrobocop.solve(CallsCasadi(T=20), Radau(2), **TIGHT)
    assert a.success and "; SX traces, 40 calls of user code for 40 points; " in a.stats.build_path
    assert "; not recordable: NotImplementedError: " in a.stats.build_path  # CasADi's "wrong type of arguments"
    b = pyrobocop.solve(CallsCasadi(T=20), Radau(2), tracing=PER_POINT, **TIGHT)
    _assert_same_optimum(a, b)


class KnowsItsTracer(Tracking):
    """Returns a different cost when its values are Scalars than when they are recorded: the check at sample points
    sees it (at point 0, where the recorded cost would be r² + ...)."""

    def objective(self, t, x, xdot, y, u, params):
        r = np.interp(float(t), self.table_t, self.r)
        weight = 1.0 if type(x[0]).__name__ == "Scalar" else 2.0
        return weight * (x[0] - r) ** 2 + 0.1 * u[0] ** 2


def test_a_recorded_trace_that_differs_from_the_sx_trace_is_not_used():
    a = pyrobocop.solve(KnowsItsTracer(T=20), **TIGHT)
    assert "the recorded trace differs from the SX trace at t = " in a.stats.build_path
    b = pyrobocop.solve(KnowsItsTracer(T=20), tracing=PER_POINT, **TIGHT)
    _assert_same_optimum(a, b)


class Odd:
    """One row, written as ``row(x)``; no cost."""

    def __init__(self, row):
        self.row, self.kept = row, []

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = self.row(x)
        self.kept.append(x[0] * 1.0)

    def objective(self, t, x, xdot, y, u, params):
        return 0.0


def test_tape_refuses_what_it_cannot_hold():
    user = Odd(lambda x: x[0])
    Recorder(user, SIZES, 1)(0.0)
    with pytest.raises(Unrecordable, match="outside the call of user code"):
        user.kept[0] + 1.0
    with pytest.raises(Unrecordable, match="operand of type complex"):
        Recorder(Odd(lambda x: 1j), SIZES, 1)(0.0)
    with pytest.raises(Unrecordable, match="operand of type SX"):
        Recorder(Odd(lambda x: x[0] + ca.SX.sym("s")), SIZES, 1)(0.0)
    with pytest.raises(Unrecordable, match="np.interp of a recorded value"):  # an interpolant call node
        Recorder(Odd(lambda x: np.interp(x[0], [0.0, 1.0], [2.0, 3.0])), SIZES, 1)(0.0)


def test_threads_record_their_own_tapes():
    times = np.linspace(0.0, 2.0, 1500)

    def record_all(_):
        record = Recorder(Everything(), SIZES, 4)
        return [(p.key, p.constants.tolist()) for p in map(record, times)]

    alone = record_all(0)
    with ThreadPoolExecutor(2) as pool:
        together = list(pool.map(record_all, range(2)))
    assert together[0] == alone and together[1] == alone
