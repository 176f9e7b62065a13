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
