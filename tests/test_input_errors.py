"""Input that NumPy would convert silently into another number is named instead: the argument or method, the
element, what was expected and what came."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.estimation.data import Measurements
from pyrobocop.estimation.problem import Parameter
from pyrobocop.mpc import MPCController, MPCOptions
from tests.toys import Cart


@pytest.fixture(scope="module")
def cart():
    return P.compile(Cart(T=10), references={"ref": 0.0})


def test_a_complex_initial_state_is_named(cart):
    with pytest.raises(P.ProblemDefinitionError, match=r"x0\[0\] is the complex number \(0\.1\+0\.2j\) \(its "
                                                       r"imaginary part would be dropped\); expected a real number"):
        cart.solve(x0=[0.1 + 0.2j, 0.0])
    with pytest.raises(P.ProblemDefinitionError, match=r"MPCController.step: measured_state\[1\] is the complex"):
        MPCController(cart, MPCOptions(prepare_solvers=False)).step(np.array([0.0, 1j]), 0.0)

    class ComplexStart(Cart):
        def initialcondition(self):
            return np.array([0.0, 0.5 + 1e-3j])

    with pytest.raises(P.ProblemDefinitionError, match=r"initialcondition\(\): x\(t0\)\[1\] is the complex number"):
        P.solve(ComplexStart(T=4))


def test_estimation_outputs_must_be_state_indices():
    with pytest.raises(P.ProblemDefinitionError, match=r"outputs\[0\] is float 0\.7; expected a state index"):
        Measurements(times=[0.0, 1.0], values=[[1.0], [2.0]], outputs=[0.7])
    assert Measurements(times=[0.0, 1.0], values=[[1.0], [2.0]], outputs=[1.0]).outputs == (1,)  # a whole number


def test_parameter_bounds_must_be_numbers():
    with pytest.raises(P.ProblemDefinitionError, match=r"Parameter 'L': lower is str '0\.1'; expected a real number"):
        Parameter("L", "0.1", "5", "1")
    with pytest.raises(P.ProblemDefinitionError, match=r"Parameter 'L': guess is complex \(1\+1j\)"):
        Parameter("L", 0.1, 5.0, 1 + 1j)


def test_a_nan_initial_guess_is_named_before_ipopt(cart):
    sol = P.solve(Cart(T=10))
    z = sol.z.copy()
    z[5] = np.nan
    with pytest.raises(P.IncompatibleOptionsError,
                       match=r"initial_guess\.z\[5\] is nan \(u\[0\] @ element 1, point 1; 1 entries.*must be finite"):
        P.solve(Cart(T=10), initial_guess=dataclasses.replace(sol, z=z))
    lam_g = sol.lam_g.copy()
    lam_g[3] = np.inf
    with pytest.raises(P.IncompatibleOptionsError, match=r"initial_guess\.lam_g\[3\] is inf \(constraint row"):
        cart.solve(initial_guess=P.WarmStart(z=sol.z, lam_z=sol.lam_z, lam_g=lam_g))


def test_a_reference_function_returning_none_is_named(cart):
    controller = MPCController(cart, MPCOptions(prepare_solvers=False), references={"ref": lambda times: None})
    with pytest.raises(P.ProblemDefinitionError, match=r"the reference function 'ref' returned None for the horizon "
                                                       r"from t = 0\.0"):
        controller.step([0.0, 0.0], 0.0)
    with pytest.raises(P.ProblemDefinitionError, match=r"references\['ref'\] is None; expected a real number"):
        cart.solve(references={"ref": None})
    with pytest.raises(P.ProblemDefinitionError, match=r"references\['ref'\]\[0, 1\] is the string 'x'"):
        cart.solve(references={"ref": [[0.0, "x"]] * 10})


def test_a_declared_default_of_another_shape_than_its_attribute_is_named():
    with pytest.raises(P.ProblemDefinitionError, match=r"references\['ref'\]: the default has shape \(2,\) but "
                                                       r"Cart\.ref has shape \(\)"):
        P.compile(Cart(T=4), references={"ref": [0.0, 0.0]})
    with pytest.raises(P.ProblemDefinitionError, match=r"parameters\['m'\]: the default has shape \(1,\) but "
                                                       r"Cart\.m has shape \(\)"):
        P.compile(Cart(T=4), parameters={"m": [2.0]})
