"""Every user-reachable protocol error names the method, the element, what was expected and what came back."""

import math

import casadi as ca
import numpy as np
import pytest

import pyrobocop
from pyrobocop import ProblemDefinitionError

from .toys import DoubleIntegratorLQR


class Broken(DoubleIntegratorLQR):
    """The LQR toy with one method replaced per test."""

    def __init__(self, **methods):
        super().__init__(T=4)
        for name, fn in methods.items():
            setattr(self, name, fn.__get__(self))


def _info(self, **changes):
    info = dict(n_d=2, n_a=0, n_u=1, n_p=0, n_cc=0, T=4, times=np.linspace(0, 1, 5))
    info.update(changes)
    return (*info.values(), 0, 0)


CASES = [
    (dict(get_info=lambda self: (2, 0, 1)), r"get_info\(\) returned 3 values; expected 9"),
    (dict(get_info=lambda self: _info(self, times=np.linspace(0, 1, 4))),
     r"get_info\(\) returned times of length 4; expected T\+1 = 5"),
    (dict(get_info=lambda self: _info(self, times=np.array([0, 0.3, 0.3, 0.6, 1.0]))),
     r"times that are not strictly increasing: times\[1\] = 0\.3 >= times\[2\] = 0\.3 \(element 1\)"),
    (dict(get_info=lambda self: _info(self, n_d=0)), r"get_info\(\) returned n_d = 0; expected an integer >= 1"),
    (dict(get_info=lambda self: _info(self, n_a=1, n_cc=1)), r"n_cc = 1 pairs but only n_a = 1"),
    (dict(bounds=lambda self, t: (np.zeros(4), np.ones(5))),
     r"bounds\(0\) returned lb of length 4; expected 2\*n_d \+ n_a \+ n_u = 5 in order \[x, xdot, y, u\] "
     r"\(element 0\)"),
    (dict(bounds=lambda self, t: (np.zeros(5), np.ones(5) * (-1 if t == 3 else 1))),
     r"bounds\(3\) \(element 3\): lower bound above upper bound for x\[0\]: lb = 0\.0 > ub = -1\.0"),
    (dict(initialpoint=lambda self, t: (np.zeros(3), np.zeros(2), [], np.zeros(1))),
     r"initialpoint\(0\) returned x0 of length 3; expected 2"),
    (dict(initialpoint=lambda self, t: (np.zeros(2), np.zeros(2), [], [np.nan])),
     r"initialpoint\(0\) returned u0 with NaN or inf"),
    (dict(initialcondition=lambda self: [1.0, 2.0, 3.0]),
     r"initialcondition\(\) returned x\(t0\) of length 3; expected 2"),
    (dict(bounds=lambda self, t: (np.full(5, -1.0), np.full(5, 1.0)), initialcondition=lambda self: [0.0, 2.0]),
     r"initialcondition\(\) returned x\[1\] = 2\.0, outside bounds\(0\) \[-1\.0, 1\.0\]"),
    (dict(bounds_finaltime=lambda self: (np.zeros(2), np.zeros(3))),
     r"bounds_finaltime\(\) returned ubxf of length 3; expected 2"),
    (dict(bounds=lambda self, t: (np.full(5, -1.0), np.full(5, 1.0)),
          bounds_finaltime=lambda self: (np.full(2, 2.0), np.full(2, 3.0))),
     r"the state x\[0\] at the end of element 3 must lie in bounds\(3\) \[-1\.0, 1\.0\] and in bounds_finaltime\(\) "
     r"\[2\.0, 3\.0\]: no value does"),
    (dict(get_info=lambda self: _info(self, n_p=1)),
     r"declares n_p = 1 parameters but the class has no bounds_params\(\)"),
    (dict(get_info=lambda self: _info(self, n_a=2, n_cc=1)),
     r"declares n_cc = 1 complementarity pairs but the class has no get_complementarity_info\(\)"),
]


@pytest.mark.parametrize("methods, message", CASES)
def test_bad_definitions_raise_named_errors(methods, message):
    with pytest.raises(ProblemDefinitionError, match=message):
        pyrobocop.solve(Broken(**methods))


def _constraint_writing(expr):
    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]
        c[1] = expr(x, xdot, u)

    return constraint


def test_branch_on_a_symbolic_value_names_the_method_and_if_else():
    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + (u[0] if x[0] > 0 else -u[0])

    with pytest.raises(ProblemDefinitionError, match=r"constraint \(element 0\): .*casadi\.if_else"):
        pyrobocop.solve(Broken(constraint=constraint))


def test_math_module_on_a_symbolic_value_names_the_method_and_line():
    constraint = _constraint_writing(lambda x, xdot, u: -xdot[1] + math.sin(x[0]))
    with pytest.raises(ProblemDefinitionError, match=r"constraint \(element 0\) at .*test_protocol_errors\.py:\d+: "
                                                     r"the symbolic value .* has no number.*np\.sin"):
        pyrobocop.solve(Broken(constraint=constraint))


def test_assignment_into_a_float_array_is_caught():
    def constraint(self, c, t, x, xdot, y, u, params):
        v = np.zeros(2)
        v[0] = x[1]  # a bare SX would silently become NaN here
        c[0] = -xdot[0] + v[0]
        c[1] = -xdot[1] + u[0]

    with pytest.raises(ProblemDefinitionError, match=r"constraint \(element 0\) at .*:\d+: .*assignments into float"):
        pyrobocop.solve(Broken(constraint=constraint))


def test_a_bare_casadi_nan_is_still_caught_at_the_initial_point():
    constraint = _constraint_writing(lambda x, xdot, u: -xdot[1] + math.sin(ca.SX(x[0])))
    with pytest.raises(ProblemDefinitionError,
                       match=r"constraint row 1 @ element 0, point 1 is nan at the initial point"):
        pyrobocop.solve(Broken(constraint=constraint))


def test_nan_objective_names_the_element():
    def objective(self, t, x, xdot, y, u, params):
        return np.sqrt(-1.0 - x[0] ** 2)

    with pytest.raises(ProblemDefinitionError, match=r"objective \(element 0\) is nan at the initial point"):
        pyrobocop.solve(Broken(objective=objective))


def test_inf_in_mayer_is_reported():
    with pytest.raises(ProblemDefinitionError, match=r"objective_mayer is inf at the initial point"):
        pyrobocop.solve(Broken(objective_mayer=lambda self, x0, xf, p: 1.0 / (xf[0, 0] * 0.0)))


def test_wrong_number_of_returned_residuals():
    def constraint(self, t, x, xdot, y, u, params):
        return [x[1] - xdot[0]]

    with pytest.raises(ProblemDefinitionError,
                       match=r"constraint \(element 0\) returned 1 residuals .* expected n_d \+ n_a - n_cc = 2"):
        pyrobocop.solve(Broken(constraint=lambda self, c, *a: constraint(self, *a)))


def test_non_scalar_objective():
    with pytest.raises(ProblemDefinitionError, match=r"objective.*has shape \(2,\); expected a scalar"):
        pyrobocop.solve(Broken(objective=lambda self, t, x, xdot, y, u, p: np.array([x[0], x[1]])))


def test_missing_required_method():
    class NoConstraint:
        def get_info(self):
            return 1, 0, 1, 0, 0, 2, [0, 1, 2], 0, 0

    with pytest.raises(ProblemDefinitionError,
                       match=r"NoConstraint lacks the required method\(s\) bounds, initialpoint"):
        pyrobocop.solve(NoConstraint())


def test_scheme_must_be_an_object():
    # text is the command line's spelling of a scheme (tests/test_scheme_text.py); anything else is refused by name
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match=r"scheme must be Radau\(K\), Legendre\(K\) or "
                       r"ExplicitEuler\(\) \(or text such as 'radau:3'\); got int 3"):
        pyrobocop.solve(Broken(), 3)
