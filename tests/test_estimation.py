"""Cart-pole with soft walls: the LCS simulator, the estimation problem and the Monte Carlo study
(docs/examples/estimation.md)."""

import numpy as np
import pytest

import pyrobocop
from pyrobocop.examples import cartpole_softwalls as cs
from pyrobocop.examples import cartpole_softwalls_study as mc
from pyrobocop.examples import lcs_cartpole as lcs
from pyrobocop.examples.registry import get_example

SETS = [cs.NOMINAL, *map(tuple, mc.sample_parameter_sets(4, seed=0))]


@pytest.mark.parametrize("params", SETS)
@pytest.mark.parametrize("T", [100, 200])
def test_simulator_solves_every_lcp_exactly_and_touches_both_walls(params, T):
    traj = lcs.simulate(params, T=T)
    lam, gap = traj.lam, traj.gap
    sys = lcs.lcs_matrices(*params)
    # the gaps recomputed from the stored states: w = E x_{n+1} + F λ_{n+1} + c
    w = traj.x[1:] @ sys.E.T + lam @ sys.F.T + sys.c
    np.testing.assert_allclose(w, gap, atol=1e-15, rtol=0)
    assert lam.min() >= 0.0
    assert w.min() >= -1e-12
    assert np.abs(np.minimum(lam, w)).max() <= 1e-12
    assert np.abs(lam * w).max() <= 1e-12
    assert np.all(traj.contact_fraction > 0.05), traj.contact_fraction  # both walls push for a while
    assert np.abs(traj.x[:, 0]).max() < 0.3  # the feedback keeps the cart near the origin


def test_feedback_gains_are_the_documented_lqr_and_stabilise_the_sampling_ranges():
    from scipy.linalg import solve_continuous_are

    sys = lcs.lcs_matrices(*cs.NOMINAL)
    P = solve_continuous_are(sys.A, sys.B[:, None], np.diag([10.0, 1, 1, 1]), np.eye(1))
    np.testing.assert_allclose(lcs.FEEDBACK_GAINS, sys.B @ P, rtol=5e-3)
    K = np.asarray(lcs.FEEDBACK_GAINS)
    for m_p in np.linspace(*mc.SAMPLING_RANGES[0], 7):
        s = lcs.lcs_matrices(m_p, 10.0, 10.0)
        assert np.linalg.eigvals(s.A - np.outer(s.B, K)).real.max() < 0  # contact-free closed loop


def test_solve_lcp_matches_the_complementarity_conditions_and_rejects_non_p_matrices():
    rng = np.random.default_rng(1)
    for _ in range(200):
        R = rng.normal(size=(2, 2))
        Q, q = R @ R.T + 0.1 * np.eye(2), rng.normal(size=2)
        lam, w = lcs.solve_lcp(Q, q)
        assert lam.min() >= 0 and w.min() >= -1e-12 and abs(lam @ w) <= 1e-12
        np.testing.assert_allclose(w, Q @ lam + q, atol=1e-14)
    with pytest.raises(ValueError, match="no solution"):
        lcs.solve_lcp(np.diag([-1.0, 1.0]), np.array([-1.0, 0.0]))
    with pytest.raises(ValueError, match=r"\(2, 2\)"):
        lcs.solve_lcp(np.eye(3), np.zeros(3))


@pytest.mark.parametrize("compliance", [True, False])
def test_protocol_rows_vanish_on_the_simulated_data(compliance):
    """The estimator's rows are the simulator's implicit Euler step: zero at the data with the true parameters."""
    params = SETS[1]
    traj = lcs.simulate(params, T=100)
    problem = cs.CartPoleSoftWallsEstimation(traj.times, traj.x, traj.u, compliance=compliance, truth=params)
    p = problem.internal(params).reshape(3, 1).astype(object)
    dt = np.diff(traj.times)
    worst = 0.0
    for n in range(traj.u.size):
        c = np.zeros((6, 1), dtype=object)
        problem.constraint(c, traj.times[n + 1], traj.x[n + 1], (traj.x[n + 1] - traj.x[n]) / dt[n],
                           np.concatenate([traj.lam[n], traj.gap[n]]), traj.u[n:n + 1], p)
        worst = max(worst, np.abs(c.astype(float)).max())
    assert worst < 1e-12
    np.testing.assert_allclose(problem.physical(problem.internal(params)), params, rtol=1e-15)


def test_noise_free_estimate_recovers_the_true_parameters_on_the_coarse_grid():
    example = get_example("cartpole_softwalls_estimation")
    sol = example.run(**dict(example.coarse))
    assert sol.success, sol.status
    report = sol.report
    np.testing.assert_allclose(report["true"], cs.NOMINAL)
    assert np.max(report["relative error |p̂ − p|/p"]) < 0.01
    np.testing.assert_allclose(report["estimate"], cs.NOMINAL, rtol=0.01)
    assert sol.complementarity_residual < 1e-6
    # the guess is off the truth by 25 %
    assert np.min(cs.relative_error(report["initial guess"], cs.NOMINAL)) >= 0.2


@pytest.mark.parametrize("params", [SETS[2], SETS[4]])
def test_noise_free_estimate_of_sampled_sets_both_parametrisations(params):
    for compliance in (True, False):
        sol = cs.estimate(cs.make_problem(100, params=params, compliance=compliance))
        assert sol.success, sol.status
        assert np.max(sol.report["relative error |p̂ − p|/p"]) < 0.01


def test_noisy_estimate_stays_within_ten_percent():
    """σ = 0.01 on every state (coarse grid, seed 0): the nominal set is recovered within 10 % (measured 1.9 %)."""
    example = get_example("cartpole_softwalls_estimation_noisy")
    sol = example.run(**dict(example.coarse))
    assert sol.success, sol.status
    assert sol.report["noise std"] == 0.01
    assert np.max(sol.report["relative error |p̂ − p|/p"]) < 0.10


def test_bad_data_give_clear_errors():
    traj = lcs.simulate(cs.NOMINAL, T=50)
    with pytest.raises(pyrobocop.ProblemDefinitionError, match=r"observed .*shape \(51, 4\).*got \(50, 4\)"):
        cs.CartPoleSoftWallsEstimation(traj.times, traj.x[:-1], traj.u)
    with pytest.raises(pyrobocop.ProblemDefinitionError, match=r"u must hold .* 50 elements.*got \(51,\)"):
        cs.CartPoleSoftWallsEstimation(traj.times, traj.x, np.append(traj.u, 0.0))
    with pytest.raises(pyrobocop.ProblemDefinitionError, match="finite"):
        bad = traj.x.copy()
        bad[3, 1] = np.nan
        cs.CartPoleSoftWallsEstimation(traj.times, bad, traj.u)
    with pytest.raises(pyrobocop.ProblemDefinitionError, match="strictly increasing"):
        cs.CartPoleSoftWallsEstimation(traj.times[::-1], traj.x, traj.u)
    with pytest.raises(pyrobocop.ProblemDefinitionError, match="constant"):
        cs.CartPoleSoftWallsEstimation(traj.times, np.zeros_like(traj.x), traj.u)
    with pytest.raises(ValueError, match=r"\(m_p, k1, k2\)"):
        lcs.simulate((0.1, 10.0))
    with pytest.raises(ValueError, match="> 0"):
        lcs.lcs_matrices(0.1, -1.0, 10.0)
    with pytest.raises(ValueError, match="noise_std"):
        lcs.observe(traj, -0.1)
    with pytest.raises(ValueError, match=r"\(n_sets, 3\)"):
        mc.estimation_study(1, params=np.ones((2, 2)))


def test_small_study_returns_typed_records_a_table_and_a_figure(tmp_path):
    params = np.array([cs.NOMINAL])
    study = mc.estimation_study(2, (1e-4, 1e-2), params=params, T=100, workers=1)
    assert len(study.records) == 4 and len(study.noise_free) == 1
    assert {(r.noise_std, r.realisation) for r in study.records} == {(1e-4, 0), (1e-4, 1), (1e-2, 0), (1e-2, 1)}
    assert all(r.success for r in study.records)
    assert study.noise_free[0].realisation == -1 and max(study.noise_free[0].rel_error) < 1e-3
    assert study.errors(0, 1e-4).shape == (2, 3) and study.errors(0, 1e-4).max() < 0.01
    table = study.table()
    assert table.count("\n") == 1 + 2 and "| 1 | 0.1000, 10.000, 10.000 | 0.0001 | 2/2 |" in table
    from pyrobocop.viz.figure import save_figure

    path = save_figure(study.figure(), tmp_path / "errors.png")
    assert path.stat().st_size > 1000
