"""Starting guesses: the rollout is the implicit-Euler simulation under the guessed controls, the continuation's
interpolation reproduces the collocation polynomials exactly, and the chain is ``solve`` whenever ``solve``
succeeds."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop import _solve
from pyrobocop.errors import IncompatibleOptionsError
from pyrobocop.search.guesses import (
    Coarse,
    interpolate,
    replaced_guess,
    rollout,
    solve_from,
    solve_guessed,
)


class Decay:
    """x' = -x + u, x(0) = 1, u guessed constant 0.5, x(1) = 0 required; min ∫ u²."""

    T = 10

    def get_info(self):
        return 1, 0, 1, 0, 0, self.T, np.linspace(0, 1, self.T + 1), 0, 0

    def bounds(self, t):
        return np.r_[-np.inf, -np.inf, -10.0], np.r_[np.inf, np.inf, 10.0]

    def bounds_finaltime(self):
        return np.zeros(1), np.zeros(1)

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), [], np.array([0.5])

    def initialcondition(self):
        return np.ones(1)

    def objective(self, t, x, xdot, y, u, p):
        return u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, p):
        c[0] = xdot[0] + x[0] - u[0]


class Ramp:
    """x' = u, x(0) = 0, min ∫ (u - t)²: u = t, x = t²/2, which Radau(2) represents exactly."""

    T = 12

    def get_info(self):
        return 1, 0, 1, 0, 0, self.T, np.linspace(0, 1.2, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(3, -np.inf), np.full(3, np.inf)

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), [], np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, p):
        return (u[0] - t) ** 2

    def constraint(self, c, t, x, xdot, y, u, p):
        c[0] = xdot[0] - u[0]


def test_the_rollout_is_the_implicit_euler_simulation_under_the_guessed_controls():
    built = _solve.build(Decay())
    layout = built.nlp.transcription.layout
    z = rollout(built, layout.guess())
    x = layout.unpack(z).x[:, 0]
    h, expected = 0.1, [1.0]
    for _ in range(10):  # (x_k - x_{k-1}) / h = -x_k + 0.5
        expected.append((expected[-1] + h * 0.5) / (1 + h))
    # the end state is clipped into bounds_finaltime (x(1) = 0), as IPOPT would move it; every other state is the
    # simulation's
    assert np.allclose(x[:-1], expected[:-1], atol=1e-9) and x[-1] == 0.0
    assert np.allclose(layout.unpack(z).u, 0.5)


def test_interpolation_reproduces_the_coarse_collocation_polynomials():
    scheme = pyrobocop.Radau(2)
    coarse = pyrobocop.solve(Coarse(Ramp(), 3), scheme)
    assert coarse.success and coarse.times.size == 5
    built = _solve.build(Ramp(), scheme)
    layout = built.nlp.transcription.layout
    z = interpolate(coarse, layout, scheme, np.asarray(layout.spec.times, float))
    tr = layout.unpack(z)
    _, _, colloc = built.nlp.transcription.grid
    assert np.allclose(tr.x[:, 0], layout.spec.times ** 2 / 2, atol=1e-8)
    assert np.allclose(tr.x_points[..., 0], colloc ** 2 / 2, atol=1e-8)
    assert np.allclose(tr.u[..., 0], colloc, atol=1e-8)


def test_every_strategy_reaches_the_optimum_of_a_convex_problem():
    exact = pyrobocop.solve(Decay())
    for guess in ("class", "linear", "rollout", "continuation"):
        sol = solve_from(replaced_guess(Decay(), "zeros"), guess)
        assert sol.success and sol.objective == pytest.approx(exact.objective, rel=1e-6), guess


def test_the_chain_is_solve_when_solve_succeeds():
    plain = pyrobocop.solve(Decay())
    chained = solve_guessed(Decay())
    assert chained.iterations == plain.iterations and chained.objective == plain.objective
    assert chained.report["guesses"] == [{"guess": "class", "status": "SOLVE_SUCCEEDED",
                                          "iterations": plain.iterations}]
    with pytest.raises(IncompatibleOptionsError, match="guesses="):
        solve_guessed(Decay(), guesses=("magic",))


def test_midpoints_replace_the_guess_by_the_bounds_midpoints():
    problem = replaced_guess(Decay(), "midpoints")
    x, _xdot, _y, u = problem.initialpoint(3)
    assert x.tolist() == [0.0] and u.tolist() == [0.0]  # x free: 0; u in [-10, 10]: 0
    with pytest.raises(IncompatibleOptionsError, match="how="):
        replaced_guess(Decay(), "ones")


def test_the_command_line_solves_from_a_named_guess(tmp_path):
    import json

    from pyrobocop.cli.main import main

    assert main(["solve", "pendulum", "--coarse", "--quiet", "--no-plots", "--guess", "auto", "--out",
                 str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["success"] and summary["report"]["guesses"][0]["guess"] == "class"
    assert main(["solve", "pendulum", "--guess", "linear", "--starts", "2", "--out", str(tmp_path / "x")]) == 2
