"""Convergence orders by log-log regression, and optimal control against analytic optima."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import pyrobocop
from pyrobocop import ExplicitEuler, Legendre, Radau

from .toys import DoubleIntegratorLQR, MinTimeDoubleIntegrator, ScalarODE

TIGHT = {"tol": 1e-13, "constr_viol_tol": 1e-13}


def _order(scheme, grids):
    errors = []
    for T in grids:
        problem = ScalarODE(T=T)
        sol = pyrobocop.solve(problem, scheme, ipopt_options=TIGHT)
        assert sol.success, sol.status
        errors.append(abs(sol.x[-1, 0] - problem.exact(1.0)))
    slope = np.polyfit(np.log(1.0 / np.asarray(grids)), np.log(errors), 1)[0]
    return slope, errors


@pytest.mark.parametrize(
    "scheme, expected, grids",
    [
        (ExplicitEuler(), 1, [40, 80, 160, 320]),
        (Radau(1), 1, [40, 80, 160, 320]),
        (Radau(2), 3, [4, 8, 16, 32]),
        (Radau(3), 5, [2, 4, 8, 16]),
        (Legendre(1), 2, [10, 20, 40, 80]),
        (Legendre(2), 4, [2, 4, 8, 16]),
        (Legendre(3), 6, [1, 2, 4, 8]),
    ],
    ids=repr,
)
def test_order_at_element_ends(scheme, expected, grids):
    """Radau IIA of degree K converges with order 2K-1 at element ends, Gauss-Legendre with 2K, Euler with 1."""
    slope, errors = _order(scheme, grids)
    # pre-asymptotic grids run slightly fast for the high orders; one order off is always caught
    assert expected - 0.2 <= slope <= expected + 0.4, (slope, errors)


def _riccati_cost(problem):
    A, B, Q, S, r = problem.A, problem.B, problem.Q, problem.S, problem.r

    def rhs(t, p):
        P = p.reshape(2, 2)
        return -(A.T @ P + P @ A - P @ B @ B.T @ P / r + Q).ravel()

    P0 = solve_ivp(rhs, (problem.tf, 0.0), S.ravel(), rtol=1e-12, atol=1e-12).y[:, -1].reshape(2, 2)
    return float(problem.x0 @ P0 @ problem.x0)


@pytest.mark.parametrize("scheme", [Radau(3), Legendre(2), Radau(5)], ids=repr)
def test_lqr_matches_riccati(scheme):
    problem = DoubleIntegratorLQR(T=20)
    sol = pyrobocop.solve(problem, scheme, ipopt_options={"tol": 1e-10})
    assert sol.success
    assert sol.objective == pytest.approx(_riccati_cost(problem), rel=1e-6)


def test_lqr_implicit_euler_converges_first_order_to_riccati():
    exact = _riccati_cost(DoubleIntegratorLQR())
    grids = [25, 50, 100, 200]
    errors = [abs(pyrobocop.solve(DoubleIntegratorLQR(T=T), ipopt_options={"tol": 1e-10}).objective - exact)
              for T in grids]
    slope = np.polyfit(np.log(1.0 / np.asarray(grids)), np.log(errors), 1)[0]
    assert slope == pytest.approx(1.0, abs=0.15), errors


def test_schemes_agree_on_the_lqr_control():
    sols = [pyrobocop.solve(DoubleIntegratorLQR(T=40), s, ipopt_options={"tol": 1e-10})
            for s in (Radau(3), Legendre(3), Radau(4))]
    for other in sols[1:]:
        np.testing.assert_allclose(other.x, sols[0].x, atol=1e-6)
        assert other.objective == pytest.approx(sols[0].objective, rel=1e-8)


def test_minimum_time_recipe_finds_the_bang_bang_time():
    """Rest-to-rest with |u| <= 1 over unit distance takes exactly 2 s; the final state is pinned."""
    sol = pyrobocop.solve(MinTimeDoubleIntegrator(T=40))
    assert sol.success
    assert sol.p[0] == pytest.approx(2.0, abs=0.03)
    np.testing.assert_allclose(sol.x[-1], [1.0, 0.0], atol=1e-8)
    assert sol.objective == pytest.approx(sol.p[0])
