"""Eliminating xdot and the duplicated start states changes nothing in the optimum of the original's NLP."""

import pytest

import pyrobocop
from pyrobocop import Radau
from pyrobocop.examples.cartpole import CartPoleSwingUp
from pyrobocop.examples.pendulum import PendulumSwingUp

from .original_layout import solve_original_layout


@pytest.mark.parametrize("problem, scheme", [
    (PendulumSwingUp(T=40), Radau(1)),
    (PendulumSwingUp(T=20), Radau(2)),
    (CartPoleSwingUp(T=20), Radau(3)),  # finite xdot bounds: rows in pyrobocop, variable bounds in the original
], ids=["pendulum-radau1", "pendulum-radau2", "cartpole-radau3"])
def test_same_optimum_as_the_original_layout(problem, scheme):
    reference, status = solve_original_layout(problem, scheme)
    assert status == "Solve_Succeeded"
    sol = pyrobocop.solve(problem, scheme, ipopt_options={"tol": 1e-8})
    assert sol.success
    assert sol.objective == pytest.approx(reference, rel=1e-6)
