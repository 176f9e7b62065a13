"""The homotopy on delta: warm starts of a second solver, stopping at complementarity_tol, biactive corners,
stage logging and the cold retry of a failed warm solve."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.nlp.status import Status

from .mpcc_problems import FORMULATIONS, BiactiveCorner, LCPControl, Scholtes3


def test_homotopy_warm_starts_a_second_solver_and_records_delta():
    from pyrobocop.examples.pushing import PlanarPushing

    sol = P.solve(PlanarPushing(T=20), complementarity=P.Homotopy(deltas=(1e-2, 1e-4, 1e-6, 1e-8)))
    assert sol.success
    h = sol.stats.history
    assert sol.stats.solves == len(np.unique(h["solve"])) >= 2
    assert set(np.unique(h["delta"])) <= {1e-2, 1e-4, 1e-6, 1e-8}
    assert np.all(np.diff(h["delta"]) <= 0)
    per_solve = np.bincount(h["solve"].astype(int))
    assert per_solve[1:].max() < per_solve[0]  # warm starts are cheap
    assert sol.complementarity_residual <= 1e-6


def test_homotopy_stops_once_products_are_below_the_tolerance():
    """Scholtes3 from (1, 0.2): the relaxed solution has b = delta, active, so the products are the deltas: with
    complementarity_tol 1e-3 the second solve (1e-4) is the last. LCPControl's relaxation is inactive (relaxing only
    raises its objective): one solve suffices."""
    deltas = (1e-2, 1e-4, 1e-6, 1e-8)
    sol = P.solve(Scholtes3(), complementarity=P.Homotopy(deltas=deltas), complementarity_tol=1e-3)
    assert sol.success and sol.stats.solves == 2
    assert sol.complementarity_residual == pytest.approx(1e-4, rel=1e-2)
    sol = P.solve(Scholtes3(), complementarity=P.Homotopy(deltas=deltas, polish=False), complementarity_tol=1e-9)
    assert sol.stats.solves == 4  # every delta, and products of 1e-8 are honestly reported above 1e-9
    assert sol.status is Status.COMPLEMENTARITY_VIOLATED
    # the polish fixes b = 0 (the smaller gap) and solves the smooth rest: the exact MPCC solution (1, 0)
    sol = P.solve(Scholtes3(), complementarity=P.Homotopy(deltas=deltas), complementarity_tol=1e-9)
    assert sol.success and sol.stats.solves == 5
    assert sol.complementarity_residual == 0.0
    assert sol.y[0, 0] == pytest.approx(Scholtes3.solution, abs=1e-7)  # IPOPT's tol on a gradient a - 1
    assert sol.objective == pytest.approx(Scholtes3.f_star, abs=1e-12)
    sol = P.solve(LCPControl(), complementarity=P.Homotopy(deltas=deltas))
    assert sol.success and sol.stats.solves == 1
    assert sol.complementarity_residual < 1e-6


BIACTIVE_CASES = [
    dict(n=3, upper=(False, False), T=10, scheme=P.Radau(1)),
    dict(n=1, upper=(False, False), T=10, scheme=P.Radau(1)),
    dict(n=3, upper=(True, False), T=5, scheme=P.Radau(3)),
    dict(n=2, upper=(False, True), guess=0.3, T=10, scheme=P.Radau(2)),
    dict(n=2, upper=(True, True), T=8, scheme=P.Legendre(2)),
]


@pytest.mark.parametrize("case", BIACTIVE_CASES, ids=lambda c: f"{c['n']}pairs-upper{c['upper']}-{c['scheme']!r}")
@pytest.mark.parametrize("name", ["default", "homotopy per pair"])
def test_homotopy_solves_biactive_pairs_to_the_default_tolerance(case, name):
    """Degenerate corners (both gaps zero, zero multipliers): the first, loosely relaxed solve stops with products
    of 5e-6 to 3e-5 (below the next delta); the homotopy must go on until they are below complementarity_tol."""
    case = dict(case)
    scheme = case.pop("scheme")
    problem = BiactiveCorner(**case)
    sol = P.solve(problem, scheme, complementarity=FORMULATIONS[name])
    assert sol.success, sol.status
    assert sol.stats.solves >= 2
    assert sol.complementarity_residual <= 1e-6
    g1, g2 = problem.gaps(sol.y)
    assert np.all(g1 >= -1e-7) and np.all(g2 >= -1e-7)
    assert np.max(np.minimum(g1, g2)) <= 1e-3  # sqrt(1e-6): one side of every pair at its bound
    assert sol.objective == pytest.approx(0.0, abs=1e-5)


def test_homotopy_logs_each_stage_and_a_summary(caplog):
    with caplog.at_level("INFO", logger="pyrobocop"):
        sol = P.solve(Scholtes3(), complementarity=P.Homotopy())
    stages = [r.getMessage() for r in caplog.records if "homotopy stage" in r.getMessage()]
    assert len(stages) == sol.stats.solves
    assert stages[0].startswith("homotopy stage 1/4: delta = 0.01, ")
    assert "largest product 0.01" in stages[0]
    summary = [r.getMessage() for r in caplog.records if r.getMessage().startswith("homotopy: ")]
    assert summary == [summary[0]] and f"{sol.stats.solves} solve(s), {sol.iterations} iterations" in summary[0]
    assert "<= complementarity_tol 1e-06" in summary[0]


def test_homotopy_retries_a_failed_warm_solve_cold():
    sol = P.solve(Scholtes3(), complementarity=P.Homotopy(deltas=(1e-2, 1e-8), warm_options={"max_iter": 0}))
    assert sol.success and sol.stats.solves == 3  # cold, failed warm, cold retry
    np.testing.assert_allclose(sol.y[0, 0], Scholtes3.solution, atol=1e-6)


def test_homotopy_primal_dual_warm_start_from_initial_guess():
    first = P.solve(LCPControl(), complementarity=P.Homotopy())
    again = P.solve(LCPControl(), complementarity=P.Homotopy(), initial_guess=first)
    assert again.success and again.iterations <= first.iterations
