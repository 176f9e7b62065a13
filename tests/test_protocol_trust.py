"""A class that says something the solver does not see must fail loudly, never solve a different problem.

Unwritten residual rows, optional methods the reader would skip (instance attributes, static methods), names one
typo away from the protocol, and options that would make the status meaningless.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pyrobocop
from pyrobocop import IncompatibleOptionsError, ProblemDefinitionError

from .mpcc_problems import Scholtes3
from .toys import DoubleIntegratorLQR, MinTimeDoubleIntegrator


class Lqr(DoubleIntegratorLQR):
    def __init__(self):
        super().__init__(T=4)


# ---- unwritten residual rows ----------------------------------------------------------------------------------
class ForgetsARow(Lqr):
    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]  # row 1 (x2' = u) forgotten: the solver would see 0 = 0


class RebindsC(Lqr):
    def constraint(self, c, t, x, xdot, y, u, params):
        c = np.array([-xdot[0] + x[1], -xdot[1] + u[0]])  # noqa: F841 - rebinding a local name, the bug under test


def test_forgotten_residual_row_is_an_error_naming_the_rows():
    with pytest.raises(ProblemDefinitionError, match=r"constraint.* left residual row\(s\) \[1\] of 2 unwritten"):
        pyrobocop.solve(ForgetsARow())


def test_rebinding_c_is_an_error_naming_every_row():
    with pytest.raises(ProblemDefinitionError, match=r"constraint.* left residual row\(s\) \[0, 1\] of 2 unwritten"
                                                     r".*in place"):
        pyrobocop.solve(RebindsC())


def test_the_error_names_the_element_when_tracing_per_element():
    class ForgetsLate(Lqr):
        def constraint(self, c, t, x, xdot, y, u, params):
            c[0] = -xdot[0] + x[1]
            if t < 0.7:  # a branch on the float time: traced per element
                c[1] = -xdot[1] + u[0]

    with pytest.raises(ProblemDefinitionError, match=r"constraint \(element 1\) left residual row\(s\) \[1\]"):
        pyrobocop.solve(ForgetsLate())


def test_an_explicit_zero_row_is_still_accepted():
    class ZeroRow(Lqr):
        def get_info(self):
            return 2, 1, 1, 0, 0, self.T, np.linspace(0.0, self.tf, self.T + 1), 0, 0

        def bounds(self, t):
            return np.full(6, -1e30), np.full(6, 1e30)

        def initialpoint(self, t):
            return np.zeros(2), np.zeros(2), np.zeros(1), np.zeros(1)

        def constraint(self, c, t, x, xdot, y, u, params):
            c[0] = -xdot[0] + x[1]
            c[1] = -xdot[1] + u[0]
            c[2] = y[0] - 0.0 * x[0]

    assert pyrobocop.solve(ZeroRow()).success


# ---- optional methods in any callable form --------------------------------------------------------------------
def _final(self=None):
    return np.array([1.0, 0.0]), np.array([1.0, 0.0])


class FinalAsAttribute(MinTimeDoubleIntegrator):
    bounds_finaltime = None  # replaced per instance below

    def __init__(self):
        super().__init__(T=20)
        self.bounds_finaltime = _final  # a plain function stored on the instance


class FinalAsStatic(MinTimeDoubleIntegrator):
    bounds_finaltime = staticmethod(_final)

    def __init__(self):
        super().__init__(T=20)


@pytest.mark.parametrize("cls", [FinalAsAttribute, FinalAsStatic])
def test_optional_methods_as_attributes_or_static_methods_are_honoured(cls):
    """Without the final condition the optimum is t_f at its lower bound; with it, t_f = 2 (bang-bang)."""
    sol = pyrobocop.solve(cls())
    assert sol.success, sol.status
    assert sol.x[-1] == pytest.approx([1.0, 0.0], abs=1e-6)
    assert sol.p[0] == pytest.approx(2.0, rel=2e-2)


@pytest.mark.parametrize("typo, meant", [("bound_finaltime", "bounds_finaltime"),
                                         ("objective_meyer", "objective_mayer"),
                                         ("initialpoint_param", "initialpoint_params"),
                                         ("get_complementarity_infos", "get_complementarity_info")])
def test_a_method_named_close_to_a_protocol_name_warns_naming_both(typo, meant):
    cls = type("Typo", (Lqr,), {typo: lambda self, *a: None})
    with pytest.warns(UserWarning, match=rf"Typo\.{typo}\(\) is not a protocol method; did you mean {meant}\(\)"):
        pyrobocop.solve(cls())


def test_helper_methods_far_from_protocol_names_do_not_warn(recwarn):
    cls = type("Helpers", (Lqr,), {"dynamics": lambda self: None, "plot": lambda self: None,
                                   "_bound_finaltime": lambda self: None})
    pyrobocop.solve(cls())
    assert not [w for w in recwarn if "protocol method" in str(w.message)]


# ---- options ----------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [math.nan, math.inf, -1e-6, "1e-6", None, True])
def test_complementarity_tol_must_be_a_finite_number_at_least_zero(value):
    with pytest.raises(IncompatibleOptionsError, match=r"complementarity_tol"):
        pyrobocop.solve(Scholtes3(), complementarity_tol=value)


@pytest.mark.parametrize("key, value", [("tol", math.nan), ("tol", -1.0), ("max_iter", math.inf),
                                        ("constr_viol_tol", math.nan), ("tolx", 1e-3), ("mu_strategy", "fast")])
def test_ipopt_options_that_ipopt_rejects_or_misuses_are_named(key, value):
    with pytest.raises(IncompatibleOptionsError, match=rf"{key}"):
        pyrobocop.solve(Lqr(), ipopt_options={key: value})


def test_ipopt_options_must_be_a_mapping():
    with pytest.raises(IncompatibleOptionsError, match=r"ipopt_options must be a mapping"):
        pyrobocop.solve(Lqr(), ipopt_options=[("tol", 1e-8)])


# ---- smaller input gaps -----------------------------------------------------------------------------------------
def _info_with_T(T):
    return lambda self: (2, 0, 1, 0, 0, T, np.linspace(0.0, 2.0, 5), 0, 0)


@pytest.mark.parametrize("methods, message", [
    (dict(get_info=_info_with_T(None)), r"get_info\(\) returned T = None \(NoneType\); expected an integer"),
    (dict(get_info=_info_with_T("20")), r"get_info\(\) returned T = '20' \(str\); expected an integer"),
    (dict(get_info=_info_with_T(4.5)), r"get_info\(\) returned T = 4\.5 \(float\); expected an integer"),
    (dict(bounds_finaltime=lambda self: None),
     r"bounds_finaltime\(\) returned NoneType; expected a pair \(lbxf, ubxf\)"),
    (dict(bounds=lambda self, t: (np.zeros(5),)), r"bounds\(0\) returned 1 values; expected a pair \(lb, ub\)"),
])
def test_returned_values_of_the_wrong_kind_are_named(methods, message):
    class Patched(Lqr):
        pass

    for name, fn in methods.items():
        setattr(Patched, name, fn)
    with pytest.raises(ProblemDefinitionError, match=message):
        pyrobocop.solve(Patched())


def test_numpy_integer_sizes_are_accepted():
    class NumpyT(Lqr):
        def get_info(self):
            return np.int64(2), 0, 1, 0, 0, np.int32(4), np.linspace(0.0, 2.0, 5), 0, 0

    assert pyrobocop.solve(NumpyT()).success


def test_complementarity_info_returning_none_is_named():
    class NoInfo(Scholtes3):
        def get_complementarity_info(self):
            return None

    with pytest.raises(ProblemDefinitionError, match=r"get_complementarity_info\(\) returned NoneType; expected 4 "
                                                     r"arrays \(cc_var1, cc_bnd1, cc_var2, cc_bnd2\)"):
        pyrobocop.solve(NoInfo())


def test_nan_in_the_parameter_guess_is_named():
    class NanGuess(MinTimeDoubleIntegrator):
        def initialpoint_params(self):
            return np.array([np.nan])

    with pytest.raises(ProblemDefinitionError, match=r"initialpoint_params\(\) returned p0 with NaN or inf: \[nan\]"):
        pyrobocop.solve(NanGuess(T=10))


def test_collision_rows_are_named_by_object_pair_and_point():
    from pyrobocop._solve import build

    from .test_collision import SlidingSquare

    built = build(SlidingSquare(T=3))
    labels = [built.nlp.row_label(i) for i in range(built.nlp.g.shape[0])]
    collision = [lab for lab in labels if "collision" in lab]
    assert collision, labels
    assert collision[0].startswith("constraint collision object 0–object 1: ")
    assert collision[0].endswith("@ element 0, point 1")
    assert not [lab for lab in labels if lab.startswith("constraint row ") and int(lab.split()[2]) >= 3]
