"""FATROP (and HPIPM's real-time iterations) on problems whose stage state x_k is one number (one differential
state, no global unknown): the VBP-1 linear complementarity system under its reformulations, and a scalar ODE.

The stage-wise layout once built the gap rows x_{k+1} - (C_k, p_k) from a sliced 1x1 expression, which gave two
rows per stage (the second forcing x_{k+1} = 0) while the bounds and FATROP's equality flags counted one; CasADi
refused the flags' length. These tests compare with IPOPT on the same NLP, so they would also catch rows that are
the right number but wrong."""

import casadi as ca
import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.examples.vbp import VBPExample
from pyrobocop.nlp.fatrop import WARM_STAGE_MU_INIT, FatropSolver
from pyrobocop.nlp.stagewise import stagewise
from tests.toys import ScalarODE

pytestmark = pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="this CasADi build has no FATROP plugin")

TIGHT = {"tol": 1e-10}


def test_a_scalar_stage_state_has_one_gap_row_per_stage():
    """g holds the NLP's rows plus one gap row per stage, as many as its bounds (and FATROP's flags); the gap rows
    vanish wherever the copies equal their originals, and the others evaluate to the NLP's rows."""
    nlp = P.compile(VBPExample(1, T=6), P.Radau(1)).nlp
    s = stagewise(nlp)
    assert s.nx == (1,) * 7
    assert s.g.shape[0] == s.lbg.size == s.ubg.size == len(s.equality) == nlp.g.shape[0] + s.N
    z = np.random.default_rng(1).normal(size=nlp.z.shape[0])
    g_w = np.asarray(ca.Function("g", [s.w, nlp.q], [s.g])(z[s.w_src], nlp.q_value)).ravel()
    g_z = np.asarray(ca.Function("g", [nlp.z, nlp.q], [nlp.g])(z, nlp.q_value)).ravel()
    gap = np.setdiff1d(np.arange(s.g.shape[0]), s.row_of)
    assert gap.size == s.N
    np.testing.assert_array_equal(g_w[gap], 0.0)
    np.testing.assert_allclose(g_w[s.row_of], g_z, rtol=1e-12, atol=1e-12)


def test_fatrop_solves_a_scalar_ode_as_ipopt_does():
    """The square collocation system of x' = -(x - sin t)^2 + cos t: FATROP's point is IPOPT's, within Radau-1's
    first-order error of the exact 1/(1+t) + sin t."""
    problem = ScalarODE(T=20)
    ipopt = P.compile(problem, P.Radau(1), ipopt_options=TIGHT).solve()
    fatrop = P.compile(problem, P.Radau(1), ipopt_options=TIGHT, solver=P.Fatrop()).solve()
    assert ipopt.success and fatrop.success, fatrop.status
    np.testing.assert_allclose(fatrop.z, ipopt.z, atol=1e-9)
    assert np.max(np.abs(fatrop.x[:, 0] - problem.exact(fatrop.times))) < 0.05


@pytest.mark.parametrize("complementarity, rtol", [
    (None, 1e-6),  # the default homotopy: each stops at its own delta once products <= complementarity_tol
    (P.PerPair(delta=1e-7), 1e-12),  # one fixed relaxation, active at the optimum: the same smooth NLP twice
    # exact: the optimum is complementary, with a biactive pair at which IPOPT's last iterate keeps v, w ~ 1e-11
    (P.Penalty(weight=10.0), 1e-8),
], ids=["homotopy", "per_pair", "penalty"])
def test_fatrop_matches_ipopt_on_vbp1(complementarity, rtol):
    """VBP-1 (x' = 3x + 3u - v/2, w = v - 2u, 0 <= v ⊥ w >= 0; one state) compiled with FATROP: the optimum of the
    IPOPT solve of the same problem, complementary to ``complementarity_tol`` (1e-6)."""
    problem = VBPExample(1, T=20)
    ipopt = P.compile(problem, P.Radau(1), complementarity=complementarity, ipopt_options=TIGHT).solve()
    fatrop = P.compile(problem, P.Radau(1), complementarity=complementarity, ipopt_options=TIGHT,
                       solver=P.Fatrop()).solve()
    assert ipopt.success and fatrop.success, fatrop.status
    assert fatrop.objective == pytest.approx(ipopt.objective, rel=rtol)
    assert fatrop.complementarity_residual <= 1e-6 and ipopt.complementarity_residual <= 1e-6
    if complementarity is not None:  # one NLP: one point (the homotopies stop at different deltas)
        np.testing.assert_allclose(fatrop.z, ipopt.z, atol=1e-6)
    if isinstance(complementarity, P.PerPair):  # the relaxation row is active: products at delta on both
        assert fatrop.complementarity_residual == pytest.approx(ipopt.complementarity_residual, rel=1e-9)
        assert fatrop.complementarity_residual > 0.5e-7


def test_hpipm_real_time_iterations_reach_ipopt_on_a_scalar_state():
    """HPIPM takes the same stage sizes: repeated single SQP steps on the scalar ODE end at IPOPT's point."""
    problem = ScalarODE(T=20)
    ipopt = P.compile(problem, P.Radau(1), ipopt_options=TIGHT).solve()
    compiled = P.compile(problem, P.Radau(1))
    guess = None
    for _ in range(6):
        guess = compiled.solve(initial_guess=guess, solver=P.RTI(qpsol="hpipm"))
    np.testing.assert_allclose(guess.z, ipopt.z, atol=1e-8)


def fatrop_options_built(compiled) -> list[dict]:
    """The options of every FATROP solver the compiled problem built, in the order built (cold stage first)."""
    return [dict(solver.fatrop_options) for solver, _ in compiled._solvers.values() if isinstance(solver, FatropSolver)]


def test_the_homotopys_warm_stages_under_fatrop_get_fatrops_warm_options():
    """FATROP gets the previous stage's primal point only, so its warm stages start the barrier at
    ``WARM_STAGE_MU_INIT`` (1e-4), not at IPOPT's primal-dual warm 1e-6, with the warm bound pushes (1e-9) and the
    relaxation rows' ``constr_viol_tol``; the cold stage keeps FATROP's own start. A homotopy's ``warm_options``
    override the default, and the user's ``ipopt_options`` override both, as they do under IPOPT."""
    assert WARM_STAGE_MU_INIT == 1e-4
    problem = VBPExample(1, T=20)
    compiled = P.compile(problem, P.Radau(1), solver=P.Fatrop())
    assert compiled.solve().success
    cold, warm = fatrop_options_built(compiled)
    assert cold == {"print_level": 0, "tol": 1e-6, "constr_viol_tol": 1e-7}
    assert warm == {**cold, "mu_init": 1e-4, "bound_push": 1e-9, "bound_frac": 1e-9}
    # the stages were solved with these: IPOPT's warm options do not reach FATROP, and its own are unchanged
    ipopt = P.compile(problem, P.Radau(1))
    assert ipopt.solve().success
    assert [s.options.get("mu_init") for s, _ in ipopt._solvers.values()] == [None, 1e-6]

    compiled = P.compile(problem, P.Radau(1), complementarity=P.Homotopy(warm_options={"mu_init": 1e-3}),
                         solver=P.Fatrop())
    assert compiled.solve().success
    assert fatrop_options_built(compiled)[1]["mu_init"] == 1e-3
    compiled = P.compile(problem, P.Radau(1), complementarity=P.Homotopy(warm_options={"mu_init": 1e-3}),
                         solver=P.Fatrop(), ipopt_options={"mu_init": 1e-2, "warm_start_bound_push": 1e-6})
    assert compiled.solve().success
    cold, warm = fatrop_options_built(compiled)
    assert cold["mu_init"] == warm["mu_init"] == 1e-2 and warm["bound_push"] == 1e-6
    # a solver choice given per solve: the warm stages take that solver's defaults
    compiled = P.compile(problem, P.Radau(1))
    assert compiled.solve(solver=P.Fatrop()).success
    assert fatrop_options_built(compiled)[1]["mu_init"] == 1e-4


def test_fatrops_warm_stages_converge_without_a_cold_retry_to_ipopts_objective():
    """VBP-1 at T = 200 under the default homotopy with FATROP: every stage converges warm (each delta solved once,
    no failed warm start retried cold), the warm stages together take fewer iterations than twice the cold first
    stage (a warm start from the neighbouring delta's point is worth it; with the warm mu_init 1e-6 the second stage
    alone took 220), and the optimum is IPOPT's to 1e-6, complementary to ``complementarity_tol``."""
    problem = VBPExample(1, T=200)
    ipopt = P.compile(problem, P.Radau(1)).solve()
    fatrop = P.compile(problem, P.Radau(1), solver=P.Fatrop()).solve()
    assert ipopt.success and fatrop.success, fatrop.status
    history = fatrop.stats.history
    solves = np.unique(history["solve"])
    deltas = [float(history["delta"][history["solve"] == k][0]) for k in solves]
    assert deltas == list(P.Homotopy().deltas[: len(deltas)]) and len(deltas) >= 2
    iterations = [int(np.sum(history["solve"] == k)) - 1 for k in solves]
    assert sum(iterations) == fatrop.iterations
    assert sum(iterations[1:]) < 2 * iterations[0], iterations
    assert fatrop.objective == pytest.approx(ipopt.objective, rel=1e-6)
    assert fatrop.complementarity_residual <= 1e-6


def test_the_homotopys_polish_runs_under_fatrop():
    """One loose delta (1e-2): the last stage leaves products near 1e-2, so the homotopy polishes (fixes the
    identified active sides and solves the rest warm). The polish's MUMPS option (no threshold pivoting) is IPOPT's
    linear solver's, which FATROP does not use: it is dropped, not refused, and FATROP's polished optimum is IPOPT's,
    exactly complementary."""
    problem, homotopy = VBPExample(1, T=20), P.Homotopy(deltas=(1e-2,))
    ipopt = P.compile(problem, P.Radau(1), complementarity=homotopy).solve()
    fatrop = P.compile(problem, P.Radau(1), complementarity=homotopy, solver=P.Fatrop()).solve()
    assert ipopt.success and fatrop.success, fatrop.status
    assert len(np.unique(fatrop.stats.history["solve"])) == 2  # the relaxed stage and the polish
    assert fatrop.complementarity_residual == ipopt.complementarity_residual == 0.0
    assert fatrop.objective == pytest.approx(ipopt.objective, rel=1e-6)
