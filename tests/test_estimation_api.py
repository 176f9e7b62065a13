"""Estimation for the user's own model: recovery on a smooth model, outputs as a subset or a function of the
states, both misfits, higher-order schemes, and clear errors for bad data."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop.estimation import (
    EstimationProblem,
    Measurements,
    NormalisedRMSE,
    Parameter,
    WeightedLeastSquares,
    estimate,
)
from pyrobocop.examples import cartpole_softwalls as cs
from pyrobocop.examples import pendulum_estimation as pe
from pyrobocop.examples.registry import get_example

PARAMS = [Parameter("L", 0.1, 5.0, 1.2), Parameter("b", 0.0, 5.0, 0.1)]


def test_noise_free_pendulum_recovers_length_and_friction():
    """The data come from an adaptive Runge-Kutta simulation, not from the transcription: the estimate carries
    only Radau(3)'s error on 50 elements and the data's linear interpolation (measured 8e-6 and 3e-4)."""
    result = estimate(pe.make_problem(50), pyrobocop.Radau(3), ipopt_options={"tol": 1e-10})
    assert result.success, result.solution.status
    np.testing.assert_allclose(result.estimate, pe.TRUTH, rtol=1e-3)
    assert result.named == {"L [m]": pytest.approx(0.8, rel=1e-4), "b [1/s]": pytest.approx(0.3, rel=1e-3)}
    assert result.nrmse[0] < 2e-3
    assert result.solution.report["estimate"] == result.named


def test_noisy_pendulum_example_is_within_one_percent():
    example = get_example("pendulum_estimation")
    sol = example.run(**dict(example.coarse))
    assert sol.success, sol.status
    assert max(sol.report["relative error |p̂ − p|/p"]) < 0.01  # measured 0.07 % at σ = 0.01 rad
    # the fit is the noise: nRMSE ≈ σ / range of θ (2 rad)
    assert 0.5 * 0.01 / 2 < sol.report["nRMSE per output"]["θ [rad]"] < 2 * 0.01 / 2


@pytest.mark.parametrize(("scheme", "rtol"), [(pyrobocop.Legendre(2), 2e-3), (pyrobocop.Radau(2), 2e-2)])
def test_other_collocation_schemes_recover_the_pendulum(scheme, rtol):
    """Gauss-Legendre adds no numerical damping; Radau IIA's (order 3 here) shows up in the friction estimate
    (measured 1.1 % at T = 50); implicit Euler's absorbs the whole friction (b → 0 at T = 100)."""
    result = estimate(pe.make_problem(50), scheme, ipopt_options={"tol": 1e-10})
    assert result.success
    np.testing.assert_allclose(result.estimate, pe.TRUTH, rtol=rtol)


def test_a_function_of_the_states_with_weighted_least_squares():
    """Measure the bob's horizontal offset sin θ and the vertical one cos θ (not θ itself)."""
    times, states = pe.simulate()
    measured = np.column_stack([np.sin(states[:, 0]), np.cos(states[:, 0])])
    model = pe.DampedPendulum(50)
    m = Measurements(times, measured, outputs=lambda x: [np.sin(x[0]), np.cos(x[0])], names=("sin θ", "cos θ"))
    problem = EstimationProblem(model, m, PARAMS, misfit=WeightedLeastSquares([1.0, 4.0]))
    result = estimate(problem, pyrobocop.Radau(3), ipopt_options={"tol": 1e-10})
    assert result.success
    np.testing.assert_allclose(result.estimate, pe.TRUTH, rtol=2e-3)
    np.testing.assert_allclose(problem.weights, [1.0, 4.0])


def test_the_misfit_is_the_papers_nrmse_on_data_at_the_grid():
    """NormalisedRMSE with Radau(1) and samples at the element ends: the objective is Σ_i nRMSE_i² exactly."""
    problem = cs.make_problem(50, noise_std=0.01)
    assert isinstance(problem, EstimationProblem) and isinstance(problem.misfit, NormalisedRMSE)
    sol = cs.estimate(problem)
    assert sol.success
    assert sol.objective == pytest.approx(np.sum(problem.nrmse(sol) ** 2), rel=1e-9)


def test_model_parameters_can_come_from_the_model_itself():
    model = pe.DampedPendulum(20)
    model.bounds_params = lambda: (np.array([0.1, 0.0]), np.array([5.0, 5.0]))
    model.initialpoint_params = lambda: np.array([1.0, 0.2])
    times, states = pe.simulate()
    problem = EstimationProblem(model, Measurements(times, states[:, :1], outputs=[0]))
    assert [p.name for p in problem.parameters] == ["p[0]", "p[1]"]
    np.testing.assert_allclose(problem.initialpoint_params(), [1.0, 0.2])


def test_bad_data_give_clear_errors():
    times, states = pe.simulate()
    theta = states[:, :1]
    model = pe.DampedPendulum(20)
    err = pyrobocop.ProblemDefinitionError
    with pytest.raises(err, match=r"times\[501\] = 5.01 lies outside the model's horizon \[0.0, 5.0\]"):
        EstimationProblem(model, Measurements(np.append(times, 5.01), np.append(theta, 0.0)[:, None],
                                              outputs=[0]), PARAMS)
    bad = theta.copy()
    bad[7, 0] = np.nan
    with pytest.raises(err, match=r"values must be finite; got nan at index \(7, 0\)"):
        Measurements(times, bad, outputs=[0])
    bad[7, 0] = np.inf
    with pytest.raises(err, match="values must be finite; got inf"):
        Measurements(times, bad, outputs=[0])
    with pytest.raises(err, match=r"one row per sample time, shape \(501, n_outputs\); got \(500, 1\)"):
        Measurements(times, theta[:-1], outputs=[0])
    with pytest.raises(err, match="strictly increasing"):
        Measurements(times[::-1], theta, outputs=[0])
    with pytest.raises(err, match=r"Parameter 'L': bounds must be finite .*got \[0.1, inf\]"):
        Parameter("L", 0.1, np.inf, 1.0)
    with pytest.raises(err, match=r"guess = 9.0 must lie in \[0.1, 5.0\]"):
        Parameter("L", 0.1, 5.0, 9.0)
    with pytest.raises(err, match="1 parameters given for the model's n_p = 2"):
        EstimationProblem(model, Measurements(times, theta, outputs=[0]), PARAMS[:1])
    with pytest.raises(err, match=r"output state indices \[2\] must lie in 0..1"):
        EstimationProblem(model, Measurements(times, theta, outputs=[2]), PARAMS)
    with pytest.raises(err, match="without outputs=, the 1 measured columns must be the model's 2 states"):
        EstimationProblem(model, Measurements(times, theta), PARAMS)
    with pytest.raises(err, match=r"outputs\(x\) returned 2 values for 1 measured columns"):
        EstimationProblem(model, Measurements(times, theta, outputs=lambda x: [x[0], x[1]]), PARAMS)
    with pytest.raises(err, match="constant"):
        EstimationProblem(model, Measurements(times, np.ones_like(theta), outputs=[0]), PARAMS)
    with pytest.raises(err, match="expected 1 finite positive weights"):
        EstimationProblem(model, Measurements(times, theta, outputs=[0]), PARAMS,
                          misfit=WeightedLeastSquares([1.0, -1.0]))
    with pytest.raises(err, match="inputs given, but the model has no controls"):
        EstimationProblem(model, Measurements(times, theta, outputs=[0]), PARAMS, inputs=np.zeros(20))
    with pytest.raises(err, match="give parameters="):
        EstimationProblem(model, Measurements(times, theta, outputs=[0]))
    traj = cs.simulate(cs.NOMINAL, T=20)
    lcs = cs.CartPoleSoftWallsLCS(traj.times, traj.x, traj.u)
    with pytest.raises(err, match=r"inputs must hold the known input of each of the 20 elements, shape \(20, 1\)"):
        EstimationProblem(lcs, Measurements(traj.times, traj.x), inputs=np.zeros(21))


@pytest.mark.parametrize("window", [(0.0, 2.5), (1.0, 3.5)])
def test_data_on_part_of_the_horizon_recover_the_truth_estimated_and_compiled(window):
    """Samples cover only part of the 5 s horizon: the misfit counts that span only. Holding the last sample to t_f
    compared the model after the data with an invented constant and gave (0.806, 0.741) for (0.8, 0.3)."""
    times, states = pe.simulate()
    keep = (times >= window[0] - 1e-12) & (times <= window[1] + 1e-12)
    m = Measurements(times[keep], states[keep, :1], outputs=[0])
    model = pe.DampedPendulum(50)
    theta = np.interp(model.times, m.times, m.values[:, 0])  # the start: the data where there are some, held
    model.x_guess = np.column_stack([theta, np.gradient(theta, model.times)])
    problem = EstimationProblem(model, m, PARAMS)
    assert problem.span == pytest.approx(window[1] - window[0])
    direct = estimate(problem, pyrobocop.Radau(3), ipopt_options={"tol": 1e-10})
    compiled = pyrobocop.estimation.compile_estimation(problem, pyrobocop.Radau(3), ipopt_options={"tol": 1e-10})
    for result in (direct, compiled.estimate()):
        assert result.success, result.solution.status
        np.testing.assert_allclose(result.estimate, pe.TRUTH, rtol=1e-3)
    # the integrand is zero where there are no data: the collocation points outside the window add nothing
    assert m.covers(window[0]) == m.covers(window[1]) == 1.0
    assert m.covers(window[1] + 0.01) == m.covers(window[0] - 0.01) == 0.0
