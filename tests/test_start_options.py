"""The start rules (``pyrobocop/nlp/start.py``): IPOPT options that follow from measured properties of the start.
With plain defaults (``pyrobocop.solve(problem)``, no options) BDU subtask 1 and VBP example 6 reach the best known
optimum in no more iterations than the original PyRoboCOP (199 and 61; docs/reference/baselines.md); with the
rules off (``InitialPoint(adapt_options=False)``: IPOPT's own start) the optimum is the same in more iterations."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import pyrobocop as P
from pyrobocop._solve import build, with_warm_options
from pyrobocop.examples.bdu import BDUHook
from pyrobocop.examples.registry import get_example
from pyrobocop.examples.vbp import VBPExample
from pyrobocop.nlp.start import (
    CURVATURE_LIMIT,
    LEAST_SQUARES_PRIMAL,
    WARM_MONOTONE,
    ZERO_MULTIPLIERS,
    max_curvature,
    own_rows,
    own_rows_affine,
)

from .mpcc_problems import Biactive


class SmoothedDistance:
    """min ∫ (x − 1/2)² + u² dt, x' = u, x(0) = 0, with y = sqrt(x² + ε²) (the smoothed |x|) and y ≤ 1.
    At the guess x = 0 the row's second derivative in x is 1/ε (and 0 in every other direction)."""

    def __init__(self, eps: float, T: int = 10) -> None:
        self.eps, self.T = eps, T

    def get_info(self):
        return 1, 1, 1, 0, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-np.inf, -np.inf, -np.inf, -np.inf]), np.array([np.inf, np.inf, 1.0, np.inf])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.array([self.eps]), np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - 0.5) ** 2 + u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + u[0]
        c[1] = -y[0] + np.sqrt(x[0] ** 2 + self.eps ** 2)


@pytest.mark.parametrize("eps", [1e-8, 1e-2])
def test_extreme_curvature_at_the_start_zeroes_the_starting_multipliers(eps):
    sol = P.solve(SmoothedDistance(eps))
    sol.raise_for_status()
    start = sol.report["start_options"]
    assert start["max_curvature"] == pytest.approx(1.0 / eps, rel=1e-12)
    extreme = 1.0 / eps > CURVATURE_LIMIT
    assert start["ipopt_options"] == (dict(ZERO_MULTIPLIERS) if extreme else {})
    assert start["warm_options"] == (dict(WARM_MONOTONE) if extreme else {})
    assert start["affine_rows"] is False  # no complementarity pairs
    off = P.solve(SmoothedDistance(eps), initial_point=P.InitialPoint(adapt_options=False))
    assert "start_options" not in off.report
    assert off.objective == pytest.approx(sol.objective, rel=1e-7)
    np.testing.assert_allclose(np.ravel(sol.y), np.sqrt(sol.x[1:, 0] ** 2 + eps ** 2), atol=1e-8)  # Radau-1


def test_a_linear_complementarity_system_starts_from_the_least_squares_fit():
    sol = P.solve(VBPExample(6, T=100))
    sol.raise_for_status()
    assert sol.report["start_options"]["affine_rows"] is True
    assert sol.report["start_options"]["ipopt_options"] == dict(LEAST_SQUARES_PRIMAL)
    off = P.solve(VBPExample(6, T=100), initial_point=P.InitialPoint(adapt_options=False))
    assert off.objective == pytest.approx(sol.objective, rel=1e-7)
    # the user's ipopt_options override the rule: IPOPT's own start, the same iterates as with the rules off
    own = P.solve(VBPExample(6, T=100), ipopt_options={"least_square_init_primal": "no"})
    assert own.iterations == off.iterations


def test_the_least_squares_start_is_for_the_homotopy_only():
    """Biactive (a = b, 0 <= a ⊥ b) has affine rows; under the penalty the rule does not fire (measured: from the
    least-squares start a = b = 0 the penalty and the barrier link ended relaxed)."""
    sol = P.solve(Biactive(), complementarity=P.Penalty(weight=1e3))
    assert sol.report["start_options"]["affine_rows"] is True
    assert sol.report["start_options"]["ipopt_options"] == {}
    sol.raise_for_status()


def test_nonlinear_rows_keep_ipopts_start():
    from pyrobocop.examples.pushing import PlanarPushing

    start = P.solve(PlanarPushing(T=20)).report["start_options"]
    assert start["affine_rows"] is False
    assert start["max_curvature"] < CURVATURE_LIMIT
    assert start["ipopt_options"] == {} and start["warm_options"] == {}


def test_the_rules_warm_options_sit_beneath_a_homotopys_own():
    warm = {"mu_strategy": "monotone", "mu_init": 1e-5}
    assert with_warm_options(P.Homotopy(), warm).warm_options == warm
    mine = P.Homotopy(warm_options={"mu_init": 1e-4})
    assert dict(with_warm_options(mine, warm).warm_options) == {"mu_strategy": "monotone", "mu_init": 1e-4}
    assert with_warm_options(P.Homotopy(), {}) == P.Homotopy()
    penalty = P.Penalty(weight=1e3)
    assert with_warm_options(penalty, warm) is penalty


def test_adapt_options_must_be_a_bool():
    with pytest.raises(P.IncompatibleOptionsError, match=r"InitialPoint\(adapt_options='no'\): expected True"):
        P.InitialPoint(adapt_options="no")


@pytest.mark.slow
@pytest.mark.parametrize("name, objective, iterations", [
    ("bdu_hook", 74.44284, 199),  # the original: 199 iterations to 78.03 (p2 left 2.2 cm above the pulley bottom)
    ("vbp6", 0.4581903, 61),  # the original: 61 iterations to 0.4583421 (its relaxation delta 1e-4)
])
def test_full_grid_optimum_within_the_original_iterations_with_plain_defaults(name, objective, iterations):
    example = get_example(name)
    assert not example.ipopt_options and not example.solve_kwargs  # nothing registered: the package's defaults
    sol = P.solve(example.factory())
    sol.raise_for_status()
    assert sol.complementarity_residual <= 1e-6
    assert sol.objective == pytest.approx(objective, rel=1e-6)
    assert sol.iterations <= iterations
    off = P.solve(example.factory(), initial_point=P.InitialPoint(adapt_options=False))
    off.raise_for_status()
    assert off.objective == pytest.approx(sol.objective, rel=1e-6)
    assert off.iterations > sol.iterations


def test_a_compiled_problems_cold_solve_applies_the_rules_as_solve_does():
    direct = P.solve(VBPExample(6, T=100))
    compiled = P.compile(VBPExample(6, T=100))
    again = compiled.solve()
    assert again.report["start_options"] == direct.report["start_options"]
    assert again.iterations == direct.iterations
    assert again.objective == pytest.approx(direct.objective, rel=1e-10)
    off = P.compile(VBPExample(6, T=100), initial_point=P.InitialPoint(adapt_options=False))
    assert off.start_options is None and "start_options" not in off.solve().report


@pytest.mark.parametrize("factory", [lambda: BDUHook(T=10), lambda: VBPExample(6, T=20),
                                     lambda: SmoothedDistance(1e-8)], ids=["bdu_hook", "vbp6", "smoothed distance"])
def test_the_measured_properties_agree_with_the_expanded_graph(factory):
    """max_curvature and own_rows_affine read the per-element derivatives; the SX graph of all rows says the same."""
    nlp = build(factory()).nlp
    assert nlp.structure is not None
    z = np.clip(nlp.z0, nlp.lbz, nlp.ubz)
    hess = ca.Function("h", [nlp.z, nlp.q], [ca.hessian(ca.sum1(nlp.g), nlp.z)[0]])(z, nlp.q_value)
    assert max_curvature(nlp, z) == pytest.approx(float(np.max(np.abs(hess.nonzeros()))), rel=1e-12)
    jac = ca.jacobian(nlp.g[: own_rows(nlp)], nlp.z)
    assert own_rows_affine(nlp) == (not ca.depends_on(jac, nlp.z))
