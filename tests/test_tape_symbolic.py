"""The symbolic-time trace recorded on a tape and built in bulk (protocol/tape.py, protocol/emit.py): the same
expressions as the ``Scalar`` trace (values and derivatives), user code called once when it never looks at t, the
float-time check where it does, errors that still name the user's line; CasADi values in ``constraint``."""

import itertools
import operator

import casadi as ca
import numpy as np
import pytest

import pyrobocop
from pyrobocop import ProblemDefinitionError, Radau, Tracing
from pyrobocop._solve import build
from pyrobocop.examples.elementwise_gp import ElementwiseGPMasses
from pyrobocop.examples.registry import all_examples
from pyrobocop.protocol import emit, schedule
from pyrobocop.protocol.tape import Recorder
from pyrobocop.transcription.grouping import trace_point

from .coarse import available
from .test_tape import SIZES, Everything, _symbols

SCALAR = Tracing(recording=False)


def _element_functions(nlp):
    maps = nlp.transcription.element_maps
    return [f for em in maps for f in (em.rows, em.cost)]


def _assert_same(a, b):
    """The same element functions: instruction lists and constants, values and Jacobians at a point."""
    fa, fb = _element_functions(a), _element_functions(b)
    assert len(fa) == len(fb) > 0
    for f, g in zip(fa, fb):
        assert f.n_instructions() == g.n_instructions()
        if f.n_instructions() < 20_000:
            assert trace_point(f).key == trace_point(g).key
        args = [np.linspace(0.1, 0.9, f.numel_in(i)) for i in range(f.n_in())]
        for got, want in zip(f(*args) if f.n_out() > 1 else [f(*args)], g(*args) if g.n_out() > 1 else [g(*args)]):
            np.testing.assert_array_equal(np.asarray(got), np.asarray(want))
        jf, jg = f.jacobian(), g.jacobian()
        outs = [np.linspace(0.1, 0.9, f.numel_out(i)) for i in range(f.n_out())]
        for got, want in zip(jf(*args, *outs), jg(*args, *outs)):
            np.testing.assert_allclose(np.asarray(ca.densify(got)), np.asarray(ca.densify(want)), rtol=1e-12,
                                       atol=1e-12)


SLOW_EXAMPLES = {"vbp7", "pushing_obstacles", "pushing_obstacles_mintime", "pushing_obstacles_paper_b",
                 "pushing_obstacles_paper_b_text", "car_two_obstacles", "vbp3", "vbp6"}
EXAMPLES = [pytest.param(name, marks=pytest.mark.slow) if name in SLOW_EXAMPLES else name
            for name, ex in all_examples().items() if ex.run is None and name != "learned_swingup"]


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_examples_build_the_same_expressions_as_the_scalar_trace(name):
    example = available(name)  # skipped, naming the extra, when it needs one not installed here
    kwargs = {k: v for k, v in example.solve_kwargs.items() if k in ("complementarity", "collision")}
    new = build(example.factory(), example.scheme, tracing=Tracing(), **kwargs).nlp
    old = build(example.factory(), example.scheme, tracing=SCALAR, **kwargs).nlp
    assert str(new.transcription.build_path) == str(old.transcription.build_path)
    _assert_same(new, old)


def test_the_elementwise_gp_model_has_the_scalar_traces_optimum_and_expressions():
    a = pyrobocop.solve(ElementwiseGPMasses(n_train=150, T=12), Radau(1), ipopt_options={"tol": 1e-10})
    b = pyrobocop.solve(ElementwiseGPMasses(n_train=150, T=12), Radau(1), tracing=SCALAR,
                        ipopt_options={"tol": 1e-10})
    assert a.success and b.success and a.stats.build_path.startswith("symbolic-time")
    assert abs(a.objective - b.objective) <= 1e-9 * max(1.0, abs(b.objective))
    np.testing.assert_allclose(a.x, b.x, atol=1e-9)
    # the element, recorded and built in bulk, is the Scalar trace's instruction list
    user = ElementwiseGPMasses(n_train=150, T=12)
    sym = [ca.SX.sym(n, k) for n, k in zip(("x", "xdot", "y", "u", "p"), (6, 6, 0, 3, 0))]
    point = Recorder(user, (6, 6, 0, 3, 0), 6)(0.0)
    from pyrobocop.protocol import trace

    recorded = trace_point(ca.Function("f", sym, list(point.call(point.constants)(*sym))))
    traced = trace_point(ca.Function("f", sym, [trace.constraint_rows(user, 0.0, *sym, 6),
                                                trace.objective_term(user, 0.0, *sym)]))
    assert recorded.key == traced.key and np.array_equal(recorded.constants, traced.constants)


class Counting(ElementwiseGPMasses):
    """Counts the calls of ``constraint``; ``use_t``: the rows also hold ``1e-3 sin(t)``."""

    def __init__(self, use_t=False, **kwargs):
        super().__init__(**kwargs)
        self.calls, self.use_t = 0, use_t

    def constraint(self, c, t, x, xdot, y, u, params):
        self.calls += 1
        super().constraint(c, t, x, xdot, y, u, params)
        if self.use_t:
            c[3] = c[3] + 1e-3 * np.sin(t)


def test_user_code_that_never_looks_at_t_is_called_once():
    user = Counting(n_train=20, T=10)
    build(user, Radau(1))
    assert user.calls == 1
    old = Counting(n_train=20, T=10)
    build(old, Radau(1), tracing=SCALAR)
    assert old.calls == 3  # the Scalar trace, a probe and a float-time reference


def test_code_using_t_is_checked_at_float_times_on_tapes():
    user = Counting(use_t=True, n_train=20, T=10)
    new = build(user, Radau(1)).nlp
    assert user.calls == 1 + 9 and str(new.transcription.build_path) == "symbolic-time"
    _assert_same(new, build(Counting(use_t=True, n_train=20, T=10), Radau(1), tracing=SCALAR).nlp)


class TypeOfT(ElementwiseGPMasses):
    """Uses t one way when it is a float and another when it is not: only a float-time call shows it."""

    def objective(self, t, x, xdot, y, u, params):
        weight = 1.0 if isinstance(t, float) else 1.0 + 0.0 * t
        return weight * (u[0] ** 2 + u[1] ** 2 + u[2] ** 2) + (0.0 if isinstance(t, float) else 0.5 * u[0] ** 2)


def test_a_symbolic_trace_that_disagrees_with_the_float_time_tapes_is_not_used():
    nlp = build(TypeOfT(n_train=20, T=10), Radau(1)).nlp
    assert "the symbolic-time trace disagrees with the float-time one" in str(nlp.transcription.build_path)


class MathOnAState(ElementwiseGPMasses):
    def objective(self, t, x, xdot, y, u, params):
        import math

        return math.sin(u[0]) ** 2  # needs a number: named


class BranchOnAState(ElementwiseGPMasses):
    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 if u[0] > 0 else -u[0]


class RaisesItself(ElementwiseGPMasses):
    def objective(self, t, x, xdot, y, u, params):
        raise KeyError("the user's own error")


def test_errors_still_name_the_method_and_the_users_line():
    with pytest.raises(ProblemDefinitionError, match=r"objective.*test_tape_symbolic.py:\d+"):
        build(MathOnAState(n_train=5, T=4), Radau(1))
    with pytest.raises(ProblemDefinitionError, match=r"objective.*if_else.*test_tape_symbolic.py:\d+"):
        build(BranchOnAState(n_train=5, T=4), Radau(1))
    with pytest.raises(KeyError, match="the user's own error"):
        build(RaisesItself(n_train=5, T=4), Radau(1))


SYMBOLS = [ca.SX.sym("a"), ca.SX.sym("b")]
OPERANDS = [*SYMBOLS, SYMBOLS[0] * SYMBOLS[1], 0.0, 1.0, -1.0, 2.0, 0.5, -3.0]


@pytest.mark.parametrize("fn", list(emit._BINARY_CODES), ids=lambda f: getattr(f, "__name__", str(f)))
def test_casadi_operation_codes_build_what_the_functions_build(fn):
    for a, b in itertools.product(OPERANDS, OPERANDS):
        if isinstance(a, float) and isinstance(b, float):
            continue
        assert str(emit._apply(fn, [ca.SX(a), ca.SX(b)])) == str(fn(a, b))


@pytest.mark.parametrize("fn", list(emit._UNARY_CODES), ids=lambda f: getattr(f, "__name__", str(f)))
def test_casadi_unary_codes_build_what_the_functions_build(fn):
    for a in [*OPERANDS[:3], ca.SX(0.0), ca.SX(1.0), -SYMBOLS[0]]:
        assert str(emit._apply(fn, [a])) == str(fn(a))


def test_emission_and_numpy_evaluation_of_a_tape_agree_with_the_scalar_trace():
    user, sym = Everything(), _symbols()
    tape = Recorder(user, SIZES, 4)(0.7).tape
    args = np.random.default_rng(1).uniform(0.5, 1.5, (sum(SIZES), 4))
    emitted = ca.Function("f", sym, [tape.emit(ca.vertcat(*sym), tape.constants)])
    bounds = np.cumsum([0, *SIZES])
    for j in range(args.shape[1]):
        got = np.asarray(emitted(*[args[a:b, j] for a, b in itertools.pairwise(bounds)])).ravel()
        np.testing.assert_allclose(tape.evaluate(args[:, j:j + 1])[:, 0], got, rtol=1e-13)
    assert len(tape.schedule.groups) < len(tape.ops)  # grouped: fewer SX calls than operations


def test_a_short_tape_emitted_in_order_is_the_scheduled_emission():
    from pyrobocop.protocol.tape import BULK_STEP, SHORT_TAPE, constant_column

    user, sym = Everything(), _symbols()
    tape = Recorder(user, SIZES, 4)(0.7).tape
    inputs, constants = ca.vertcat(*sym), constant_column(tape.constants)
    scheduled = emit.emit(tape.schedule, inputs, constants, tape.outputs)
    in_order = emit.emit_in_order(tape.n_inputs, tape.ops, inputs, constants, tape.outputs)
    f, g = ca.Function("f", sym, [scheduled]), ca.Function("g", sym, [in_order])
    assert trace_point(f).key == trace_point(g).key and f.n_instructions() == g.n_instructions()
    assert str(tape.emit(inputs, tape.constants)) == str(in_order if tape.in_order else scheduled)
    assert tape.in_order == (len(tape.ops) <= SHORT_TAPE or len(tape.schedule.steps) * BULK_STEP > len(tape.ops))


def test_a_chain_longer_than_a_group_is_emitted_node_by_node():
    tape_user = type("Chain", (), {
        "constraint": lambda self, c, t, x, xdot, y, u, params: c.__setitem__(0, np.dot(np.exp(x[0] * np.arange(
            40.0)), np.arange(40.0))),
        "objective": lambda self, t, x, xdot, y, u, params: 0.0})()
    sym = _symbols()
    point = Recorder(tape_user, SIZES, 1)(0.0)
    from pyrobocop.protocol import trace

    recorded = trace_point(ca.Function("f", sym, list(point.call(point.constants)(*sym))))
    traced = trace_point(ca.Function("f", sym, [trace.constraint_rows(tape_user, 0.0, *sym, 1),
                                                trace.objective_term(tape_user, 0.0, *sym)]))
    assert recorded.key == traced.key


# issue 19, items 16 and 17: CasADi values in constraint, in-place operations into slices of object arrays
_q, _qd, _qdd = ca.SX.sym("q", 2), ca.SX.sym("qd", 2), ca.SX.sym("qdd", 2)
RNEA = ca.Function("rnea", [_q, _qd, _qdd], [ca.vertcat(2.0 * _qdd[0] + 0.1 * _qd[0] + 9.81 * ca.sin(_q[0]),
                                                        _qdd[1] + 0.2 * _qd[1] + _q[1])])


class TwoJoints:
    """q̈ from inverse dynamics ``RNEA(q, q̇, q̈) = u`` (a casadi.Function), written in one of several ways."""

    def __init__(self, way):
        self.way = way

    def get_info(self):
        return 4, 0, 2, 0, 0, 20, np.linspace(0.0, 2.0, 21), 0, 0

    def bounds(self, t):
        return (np.r_[np.full(4, -10.0), np.full(4, -np.inf), np.full(2, -20.0)],
                np.r_[np.full(4, 10.0), np.full(4, np.inf), np.full(2, 20.0)])

    def bounds_finaltime(self):
        final = np.array([1.0, 0.5, 0.0, 0.0])
        return final, final

    def initialpoint(self, t):
        return np.zeros(4), np.zeros(4), np.zeros(0), np.zeros(2)

    def initialcondition(self):
        return np.zeros(4)

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        q, qd = x[0:2], x[2:4]
        if self.way == "elementwise":
            c[0:2, 0] = -xdot[0:2] + qd
            c[2] = 2.0 * xdot[2] + 0.1 * qd[0] + 9.81 * np.sin(q[0]) - u[0]
            c[3] = xdot[3] + 0.2 * qd[1] + q[1] - u[1]
        elif self.way == "slice":
            c[0:2, 0] = -xdot[0:2] + qd
            c[2:4] = RNEA(q, qd, xdot[2:4]) - u
        elif self.way == "flat slice":
            c[0:2, 0] = -xdot[0:2] + qd
            c[2:4, 0] = RNEA(q, qd, xdot[2:4]) - u
        elif self.way == "returned SX":
            return ca.vertcat(ca.vertcat(*(-xdot[0:2] + qd)), RNEA(q, qd, xdot[2:4]) - ca.vertcat(*u))
        elif self.way == "returned list":
            r = RNEA(q, qd, xdot[2:4]) - ca.vertcat(*u)
            return [-xdot[0] + qd[0], -xdot[1] + qd[1], r]
        elif self.way == "returned MX":
            return ca.MX(ca.DM([0.0, 0.0, 0.0, 0.0]))


@pytest.mark.parametrize("way", ["slice", "flat slice", "returned SX", "returned list"])
def test_constraint_may_write_or_return_casadi_columns_and_call_casadi_functions(way):
    a = pyrobocop.solve(TwoJoints(way), ipopt_options={"tol": 1e-10})
    b = pyrobocop.solve(TwoJoints("elementwise"), ipopt_options={"tol": 1e-10})
    assert a.success and b.success
    assert abs(a.objective - b.objective) <= 1e-9 * abs(b.objective)
    np.testing.assert_allclose(a.x, b.x, atol=1e-8)


def test_a_returned_mx_of_numbers_is_its_numbers_and_one_of_symbols_is_named():
    from pyrobocop.protocol.trace import flat_entries

    assert flat_entries(TwoJoints("returned MX").constraint(None, 0.0, *[np.zeros(4)] * 2, [], np.zeros(2), [])) \
        == [0.0] * 4
    with pytest.raises(TypeError, match="MX symbols"):
        flat_entries(ca.MX.sym("m", 2))


class InPlace:
    """The original's manipulator form: ``n = -(C q̇ + G)`` as a (2, 1) object array, then ``n[1] += u[0]``."""

    def __init__(self, in_place):
        self.in_place = in_place

    get_info, bounds, initialpoint, initialcondition = (TwoJoints.get_info, TwoJoints.bounds,
                                                        TwoJoints.initialpoint, TwoJoints.initialcondition)
    bounds_finaltime = TwoJoints.bounds_finaltime

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        q, qdot = x[0:2].reshape(2, 1), x[2:4].reshape(2, 1)
        C = np.array([[0.1 * qdot[1, 0], 0.0], [0.0, 0.2]], dtype=object)
        G = np.array([[np.sin(q[0, 0])], [0.5 * q[1, 0]]], dtype=object)
        n = -(np.matmul(C, qdot) + G)
        if self.in_place:
            n[1] += u[0]
            n[0, 0] *= 1.0
            n[0] -= -u[1]
        else:
            n[1] = n[1] + u[0]
            n[0] = n[0] + u[1]
        r = np.matmul(np.array([[2.0, 0.1], [0.1, 1.0]]), xdot[2:4].reshape(2, 1)) - n
        c[0:2, 0] = -xdot[0:2] + x[2:4]
        c[2:4] = r


def test_in_place_operations_into_slices_of_object_arrays_work():
    a = pyrobocop.solve(InPlace(True), ipopt_options={"tol": 1e-10})
    b = pyrobocop.solve(InPlace(False), ipopt_options={"tol": 1e-10})
    assert a.success and a.objective == b.objective


def test_an_in_place_operation_into_a_float_array_is_named():
    class IntoFloats(InPlace):
        def constraint(self, c, t, x, xdot, y, u, params):
            v = np.zeros(1)
            v += u[0]
            c[:, 0] = 0.0

    with pytest.raises(ProblemDefinitionError, match=r"constraint.* at .*test_tape_symbolic.py:\d+.*object arrays"):
        build(IntoFloats(True), Radau(1))


def test_operator_table_is_complete():
    """Every function a tape can hold has a numpy equivalent for the check of an emission."""
    from pyrobocop.protocol.scalar import _FUNCTIONS, OPERATORS, UNARY_OPERATORS

    fns = {fn for fn, _ in OPERATORS.values()} | set(UNARY_OPERATORS.values()) | set(_FUNCTIONS.values())
    missing = [f for f in fns if f not in schedule._NUMPY and getattr(f, "__name__", "") != "<lambda>"]
    assert missing == [] and operator.pos in schedule._NUMPY
