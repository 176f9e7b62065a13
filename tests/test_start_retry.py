"""The start rules (nlp/start.py) never make a feasible problem fail: a solve that fails with their options is
solved again with IPOPT's plain start, in ``solve`` and in a compiled problem's cold solves, and the report says so."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P


class SplitUnity:
    """x' = u on [0, 1] (one Radau-1 element), x(0) = x0, min (x(1) − 1)² + 0.1 u², and y0 + y1 = 1 with
    0 ≤ y0 ⊥ y1 ≥ 0 (feasible: one of them is 1). Optimum u = (1 − x0)/1.1, objective (1 − x0)²/11.

    The rows are affine and violated at the guess y = (0, 0), so the least-squares start rule fires; from its
    start IPOPT ends at y = (0.5, 0.5), INFEASIBLE_PROBLEM_DETECTED (measured), while the plain start solves it."""

    def get_info(self):
        return 1, 2, 1, 0, 1, 1, np.array([0.0, 1.0]), 0, 0

    def bounds(self, t):
        return np.array([-5.0, -np.inf, 0.0, 0.0, -1.0]), np.array([5.0, np.inf, np.inf, np.inf, 1.0])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.zeros(2), np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - 1.0) ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + u[0]
        c[1] = y[0] + y[1] - 1.0

    def get_complementarity_info(self):
        return np.array([0]), np.array([0]), np.array([1]), np.array([0])


def _check(sol, x0=0.0):
    assert sol.success, sol.status
    assert sol.objective == pytest.approx((1 - x0) ** 2 / 11, rel=1e-6)
    y = sol.y[0, 0]
    assert y.sum() == pytest.approx(1.0, abs=1e-8) and y.min() < 1e-6
    retry = sol.report["start_options"]["plain_retry"]
    assert retry["adapted_status"] == "INFEASIBLE_PROBLEM_DETECTED" and retry["adapted_iterations"] > 0
    assert retry["status"] == "SOLVE_SUCCEEDED" and retry["kept"] == "plain"
    assert sol.report["start_options"]["ipopt_options"] == {"least_square_init_primal": "yes"}


def test_solve_retries_a_failed_adapted_start_with_the_plain_one():
    _check(P.solve(SplitUnity()))
    plain = P.solve(SplitUnity(), initial_point=P.InitialPoint(adapt_options=False))
    assert plain.success and "start_options" not in plain.report


def test_a_compiled_cold_solve_retries_too():
    compiled = P.compile(SplitUnity())
    _check(compiled.solve())
    _check(compiled.resolve().to_solution())


def test_budgets_are_not_retried():
    sol = P.solve(SplitUnity(), ipopt_options={"max_iter": 2})
    assert sol.status is P.Status.MAXIMUM_ITERATIONS_EXCEEDED and "plain_retry" not in sol.report["start_options"]
