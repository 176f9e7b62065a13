"""Estimation with finite elements with switch detection (``estimate(..., fesd=FESD())``, estimation/moving.py).

The analytic problem: xdot = p where x < 0 and 1 where x > 0 (an LCS with a switch variable w), x(0) = -1, so x
reaches 0 at t* = 1/p and x(t) = t - 1/p after it. Measured exactly on [0.4, 1] only (after the switch, where the
data are linear in time and the linear interpolation of the misfit is exact): the misfit is zero exactly when
1/p = 1/3, so the estimate is p = 3. With FESD the boundary moves onto the switch (t* = 1/3 inside the grid's element
[0.2, 0.4]) and the estimate is exact; on the fixed grid the switch element slides along x = 0 and the estimate is
biased.
"""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.errors import IncompatibleOptionsError
from pyrobocop.estimation import (
    EstimationProblem,
    Measurements,
    MovingGridEstimation,
    Parameter,
    WeightedLeastSquares,
    estimate,
)
from pyrobocop.examples import cartpole_softwalls as cs
from pyrobocop.examples.cartpole_softwalls_study import sample_parameter_sets

P_TRUE = 3.0
TIMES = np.linspace(0.0, 1.0, 6)


class Slope:
    """xdot = p - (p - 1) w, x = s_plus - s_minus, v = 1 - w, 0 <= w ⊥ s_minus >= 0, 0 <= v ⊥ s_plus >= 0;
    y = (w, v, s_plus, s_minus)."""

    fesd_boundary = "second"  # s_plus, s_minus are continuous in the state; w jumps at the switch

    def get_info(self):
        return 1, 4, 0, 1, 2, TIMES.size - 1, TIMES, 0, 0

    def bounds(self, t):
        inf = np.inf
        return np.array([-inf, -inf, 0.0, 0.0, 0.0, 0.0]), np.array([inf, inf, 1.0, 1.0, inf, inf])

    def initialpoint(self, t):
        return [-1.0 + 3.5 * TIMES[min(t, TIMES.size - 1)]], [3.5], [0.5, 0.5, 0.1, 0.1], []

    def initialcondition(self):
        return [-1.0]

    def bounds_params(self):
        return [2.6], [4.9]

    def initialpoint_params(self):
        return [3.5]

    def get_complementarity_info(self):
        return np.array([0, 1]), np.array([0, 0]), np.array([3, 2]), np.array([0, 0])

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def constraint(self, c, t, x, xdot, y, u, params):
        p = params[0, 0]
        c[0] = -xdot[0] + p - (p - 1.0) * y[0]
        c[1] = x[0] - y[2] + y[3]
        c[2] = y[0] + y[1] - 1.0


def slope_problem() -> EstimationProblem:
    times = np.array([0.4, 0.6, 0.8, 1.0])
    return EstimationProblem(Slope(), Measurements(times, times - 1.0 / P_TRUE),
                             [Parameter("p", 2.6, 4.9, 3.5)], misfit=WeightedLeastSquares())


@pytest.mark.parametrize("scheme", [P.Radau(1), P.Radau(2)], ids=str)
def test_fesd_estimate_is_exact_where_the_fixed_grid_is_biased(scheme):
    problem = slope_problem()
    fixed = estimate(problem, scheme, ipopt_options={"tol": 1e-10})
    moving = estimate(problem, scheme, ipopt_options={"tol": 1e-10}, fesd=P.FESD())
    assert fixed.success and moving.success
    # measured: the fixed grid's estimates 4.33 (Radau(1)) and 2.90 (Radau(2)), FESD's within 5e-6 of 3 (the
    # complementarity residual, ~1e-7, limits it)
    assert abs(fixed.estimate[0] - P_TRUE) > 5e-2
    assert abs(moving.estimate[0] - P_TRUE) < 2e-5
    sol = moving.solution
    # two elements per element of the grid; the grid's own element ends stay where they were
    assert sol.times.size == 2 * (TIMES.size - 1) + 1
    np.testing.assert_allclose(sol.times[::2], TIMES, atol=1e-12)
    # a switch on a boundary at the estimated model's own switch time 1/p, which is the true one
    switches = np.asarray(sol.report["switches"]["times"])
    assert np.min(np.abs(switches - 1.0 / moving.estimate[0])) < 1e-7
    assert np.min(np.abs(switches - 1.0 / P_TRUE)) < 2e-6
    # the clock is the physical time of every boundary, and the measured states are fitted (so are they by the
    # fixed grid's wrong estimate: its sliding switch element absorbs the difference, the fit does not show it)
    np.testing.assert_allclose(sol.x[:, 1], sol.times, atol=1e-9)
    assert moving.nrmse[0] < 1e-5


def test_one_element_per_sample_without_fesd_is_the_original_problem():
    """The moving-grid restatement (clock state, m = 1) solved on the fixed grid is the original NLP plus a clock:
    the same estimate and objective."""
    problem = cs.make_problem(40, noise_std=1e-3, seed=3)
    original = P.solve(problem, P.Radau(1), ipopt_options=dict(cs.IPOPT_OPTIONS))
    restated = P.solve(MovingGridEstimation(problem, 1), P.Radau(1), ipopt_options=dict(cs.IPOPT_OPTIONS))
    assert original.success and restated.success
    np.testing.assert_allclose(restated.p, original.p, rtol=1e-7)
    np.testing.assert_allclose(restated.objective, original.objective, rtol=1e-7)
    np.testing.assert_allclose(restated.x[:, :4], original.x, atol=1e-8)
    np.testing.assert_allclose(restated.x[:, 4], original.times, atol=1e-10)
    assert restated.names["x"][-1] == "clock"


def test_refusals_and_bad_input():
    problem = slope_problem()
    with pytest.raises(P.ProblemDefinitionError, match="elements_per_sample"):
        MovingGridEstimation(problem, 0)
    with pytest.raises(TypeError, match="EstimationProblem"):
        MovingGridEstimation(Slope(), 2)

    class FreeFinalTime(Slope):
        def bounds_finaltime(self):
            return [-np.inf], [np.inf]

    free = EstimationProblem(FreeFinalTime(), slope_problem().measurements, [Parameter("p", 2.6, 4.9, 3.5)],
                             misfit=WeightedLeastSquares())
    with pytest.raises(IncompatibleOptionsError, match="bounds_finaltime"):
        estimate(free, P.Radau(1), fesd=P.FESD())


def test_fixed_grid_solution_as_a_primal_start_of_the_moving_grid():
    """Stage 2's start: the fixed grid's values on the FESD layout, element lengths nominal, no multipliers."""
    from pyrobocop import pipeline
    from pyrobocop.estimation.solve import PINNED_COMPLEMENTARITY, _on_moving_grid

    problem = MovingGridEstimation(slope_problem(), 2)
    fixed = P.solve(problem, P.Radau(2), ipopt_options={"tol": 1e-10})
    fesd = P.FESD(elements_per_interval=2)
    start = _on_moving_grid(problem, P.Radau(2), fesd, fixed)
    nlp = pipeline.build(problem, P.Radau(2), fesd=fesd, complementarity=PINNED_COMPLEMENTARITY).nlp
    assert start.z.size == nlp.z.shape[0] and start.lam_g.size == nlp.g.shape[0]
    assert not start.lam_z.any() and not start.lam_g.any()
    values = nlp.transcription.layout.unpack(start.z)
    np.testing.assert_array_equal(values.x, fixed.x)
    np.testing.assert_array_equal(values.y, fixed.y)
    np.testing.assert_array_equal(values.x_points, fixed.x_points)
    np.testing.assert_array_equal(values.p, np.ravel(fixed.p))
    np.testing.assert_allclose(values.h, np.diff(problem.times), rtol=1e-12)


@pytest.mark.slow
def test_staged_fesd_estimate_of_the_cartpole_on_continuous_time_data():
    """The three stages on the cart-pole with soft walls (T = 20, Radau(3), data of the continuous-time system):
    stage 2 holds stage 1's estimate; the last stage fits as well as the fixed grid with the same elements (within
    5 %; measured 0.5 % above it, and at T = 50 0.45 % below, where FESD from the class's guess ends 100x above), its
    switches lie on element boundaries with every product below 1e-7, and a fresh FESD solve started from it
    stays there (a local optimum of the FESD problem, not a stage's leftover)."""
    problem = cs.make_problem(20, noise_std=1e-3, seed=0, substeps=400)
    result = estimate(problem, P.Radau(3), ipopt_options=dict(cs.IPOPT_OPTIONS), fesd=P.FESD())
    sol = result.solution
    stages = sol.report["estimation stages"]
    assert [s["name"] for s in stages] == ["fixed grid", "FESD, parameters pinned to the fixed grid's", "FESD"]
    assert all(s["success"] for s in stages), [s["status"] for s in stages]
    np.testing.assert_allclose(stages[1]["p"], stages[0]["p"], rtol=1e-12)
    assert sol.success and sol.objective <= 1.05 * stages[0]["objective"]
    assert sol.report["switches"]["exact"] and len(sol.report["switches"]["times"]) >= 2
    assert sol.complementarity_residual <= 1e-7  # the rows allow (K + 1) delta = 4e-8 per point
    # measured: the largest relative error 3.95 %, the fixed grid's (one element per sample) 4.3 %
    assert np.max(cs.relative_error(problem.physical(sol.p), cs.NOMINAL)) < 0.05
    again = estimate(problem, P.Radau(3), ipopt_options=dict(cs.IPOPT_OPTIONS), fesd=P.FESD(), initial_guess=sol)
    assert again.solution.success
    np.testing.assert_allclose(again.solution.objective, sol.objective, rtol=1e-6)
    np.testing.assert_allclose(again.solution.p, sol.p, rtol=1e-5)


@pytest.mark.slow
def test_the_last_stage_keeps_the_pinned_stages_fit():
    """On one of the study's sets (continuous-time data, T = 50), stage 2 (parameters pinned) fits as well as the
    fixed grid; stage 3, started from its primal point, keeps that fit and lands within 2 % of the truth (started
    primal-dual it went to a local optimum with a fit 12 times worse and 12 % error)."""
    problem = cs.make_problem(50, params=tuple(sample_parameter_sets(4, 0)[3]), noise_std=1e-3, seed=0,
                              substeps=400)
    sol = estimate(problem, P.Radau(3), ipopt_options=dict(cs.IPOPT_OPTIONS), fesd=P.FESD()).solution
    fixed, pinned, last = sol.report["estimation stages"]
    assert all(s["success"] for s in (fixed, pinned, last))
    assert pinned["objective"] <= 1.05 * fixed["objective"]
    assert sol.objective <= pinned["objective"] * (1 + 1e-6)
    assert sol.complementarity_residual <= 1e-7
    assert np.max(cs.relative_error(problem.physical(sol.p), problem.truth)) < 0.02


def test_failed_stages_are_reported_not_hidden():
    """When the stages before the last do not solve, the estimate says so: a warning naming them, and their
    statuses in the report (the last stage's own status is the solution's)."""
    with pytest.warns(RuntimeWarning, match="a stage before the last did not solve"):
        result = estimate(slope_problem(), P.Radau(1), ipopt_options={"max_iter": 2}, fesd=P.FESD())
    stages = result.solution.report["estimation stages"]
    assert [s["name"] for s in stages] == ["fixed grid", "the problem's own grid",
                                           "fixed grid, from the own grid's estimate",
                                           "FESD, parameters pinned to the fixed grid's", "FESD"]
    assert all(s["status"] == "MAXIMUM_ITERATIONS_EXCEEDED" for s in stages[:4])
    assert result.solution.status.name == stages[-1]["status"]


def test_first_stage_retried_from_the_problems_own_grid():
    """Stage 1 (the restated grid, two elements per sample) ends with a singular KKT matrix on one of the study's
    sets; the problem on its own grid solves, and stage 1 started at that estimate then solves too, so stage 2 starts
    from a good fit (before the retry this estimate ended 96 % off, reported as solved)."""
    from pyrobocop.estimation.solve import _Stages

    problem = cs.make_problem(50, params=tuple(sample_parameter_sets(4, 0)[2]), noise_std=1e-3, seed=0,
                              substeps=400)
    stages = _Stages(P.Radau(3), verbose=False)
    sol = stages.fixed_grid(MovingGridEstimation(problem, 2), dict(cs.IPOPT_OPTIONS))
    assert [s.name for s in stages.done] == ["fixed grid", "the problem's own grid",
                                             "fixed grid, from the own grid's estimate"]
    assert [s.success for s in stages.done] == [False, True, True], "the first attempt no longer fails: this test " \
        "does not exercise the retry"
    for stage in stages.done[1:]:
        # measured: 0.81 % on the own grid, 0.68 % on the restated one
        assert np.max(cs.relative_error(problem.physical(np.array(stage.p)), problem.truth)) < 0.02
    assert sol.success and sol.objective <= 1.1 * stages.done[1].objective


def test_a_last_fit_far_worse_than_the_fixed_grids_is_reported():
    """The doubts a staged estimate reports: a stage it continued from failed, or its last fit is more than
    ``WORSE_FIT`` times the fixed grid's (the ratio named); a fit as good as or better than the fixed grid's is not
    in doubt."""
    from pyrobocop.estimation.solve import WORSE_FIT, Stage, _doubts

    def stage(name: str, objective: float, success: bool = True) -> Stage:
        return Stage(name, "SOLVE_SUCCEEDED" if success else "INFEASIBLE", success, 10, objective, 1.0, (0.1,))

    fixed, pinned = stage("fixed grid", 3.6e-5), stage("pinned", 3.7e-5)
    assert _doubts([fixed, pinned], stage("FESD", 3.4e-5)) == []
    assert _doubts([fixed, pinned], stage("FESD", WORSE_FIT * 3.6e-5 * 0.99)) == []
    (doubt,) = _doubts([fixed, pinned], stage("FESD", 1.45e-4))
    assert "4.03 times the fixed grid's" in doubt and "local optimum" in doubt
    (doubt,) = _doubts([fixed, stage("pinned", 1.0, success=False)], stage("FESD", 3.4e-5))
    assert "before the last did not solve (pinned: INFEASIBLE)" in doubt
    assert _doubts([stage("fixed grid", 1.0, success=False), pinned], stage("FESD", 1.0))[0].startswith("a stage")
