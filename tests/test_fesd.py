"""Finite elements with switch detection: exact switch times of analytic problems, the fixed grid's first order, the
same optimum without switches, the Filippov formulations, polishing and the errors."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.errors import IncompatibleOptionsError

#: xdot = 3 where x < 0, 1 where x > 0, x(0) = -1 (nosnoc's simplest example): the switch is at t = 1/3, and on
#: [0, pi/4] x(pi/4) = pi/4 - 1/3
SIMPLEST = P.FilippovSystem(modes=lambda x, u: [[3.0 + 0 * x[0]], [1.0 + 0 * x[0]]], switching=lambda x: [x[0]],
                            n_x=1)
HORIZON = np.pi / 4
EXACT = HORIZON - 1.0 / 3.0


def simplest(N: int, formulation: str = "stewart") -> P.FilippovProblem:
    return P.FilippovProblem(SIMPLEST, x0=[-1.0], horizon=HORIZON, elements=N, formulation=formulation)


@pytest.mark.parametrize("formulation", ["stewart", "heaviside"])
@pytest.mark.parametrize("K, N", [(1, 2), (1, 4), (3, 2), (2, 3)])
def test_fesd_puts_the_switch_of_the_simplest_system_exactly_on_a_boundary(formulation, K, N):
    sol = P.solve(simplest(N, formulation), P.Radau(K), fesd=P.FESD(), complementarity_tol=1e-9)
    assert sol.success
    assert sol.complementarity_residual <= 1e-9
    assert abs(sol.x[-1, 0] - EXACT) <= 1e-8
    switches = sol.report["switches"]
    assert switches["exact"]
    assert switches["times"] and np.allclose(switches["times"], 1.0 / 3.0, atol=1e-8, rtol=0)
    assert sol.times[-1] == pytest.approx(HORIZON, abs=1e-12)  # the lengths still sum to the horizon
    assert np.all(np.diff(sol.times) > 0)
    # the boundary where the switch happens holds x = 0 (the switching surface)
    t = switches["switches"][0]["element"]
    assert abs(sol.x[t, 0]) <= 1e-8
    modes = simplest(N, formulation).active_modes(sol.y)
    assert np.all(modes[:t] == 0) and np.all(modes[t:] == 1)


@pytest.mark.parametrize("K", [1, pytest.param(3, marks=pytest.mark.slow)])
def test_the_fixed_grid_is_first_order_on_the_simplest_switch(K):
    """Log-log regression of the error of x(T) over N: the fixed grid places the switch inside an element, an O(h)
    error whatever the collocation degree (the error oscillates with the switch's place in its element, hence the
    wide range of N)."""
    Ns = np.array([8, 16, 32, 64, 128, 256])
    errors = []
    for N in Ns:
        sol = P.solve(simplest(int(N)), P.Radau(K), complementarity_tol=1e-7)
        assert sol.success
        errors.append(abs(sol.x[-1, 0] - EXACT))
        interpolated = sol.report["switches"]
        assert not interpolated["exact"]
        assert np.all(np.abs(np.array(interpolated["times"]) - 1 / 3) <= 2 * HORIZON / N)
    slope = np.polyfit(np.log(Ns), np.log(errors), 1)[0]
    # Radau(1) is implicit Euler, 0.92 here; Radau(3) is no better than first order, and erratic (0.58): inside the
    # switching element its relaxed solutions are not unique
    assert -1.3 <= slope <= (-0.8 if K == 1 else -0.45), (slope, errors)


class NoSwitch(P.FilippovProblem):
    """xdot = u (x < 0) or u + 1 (x > 0) from x0 = -2, min int (x + 1)^2 + u^2 over [0, 1], |u| <= 5: x stays
    below zero, so nothing switches."""

    def __init__(self, T: int = 10) -> None:
        system = P.FilippovSystem(modes=lambda x, u: [[u[0]], [u[0] + 1.0]], switching=lambda x: [x[0]], n_x=1, n_u=1)
        super().__init__(system, x0=[-2.0], horizon=1.0, elements=T, u_bounds=([-5.0], [5.0]),
                         objective=lambda x, u: (x[0] + 1.0) ** 2 + u[0] ** 2)


@pytest.mark.parametrize("K", [1, 3])
def test_fesd_and_the_fixed_grid_give_the_same_optimum_without_switches(K):
    """Where nothing switches the equilibration holds neighbouring lengths equal, so the lengths return to the
    nominal grid: exactly as rho grows (a moved grid could lower the objective of Radau(1) by 1e-4)."""
    fixed = P.solve(NoSwitch(), P.Radau(K))
    assert fixed.success
    for fesd, tol in ((P.FESD(), 1e-5), (P.FESD(rho=1e4), 1e-7)):
        moving = P.solve(NoSwitch(), P.Radau(K), fesd=fesd)
        assert moving.success
        assert moving.report["switches"]["times"] == []
        assert moving.objective == pytest.approx(fixed.objective, abs=tol)
        assert np.allclose(np.diff(moving.times), 0.1, atol=100 * tol, rtol=0)
        assert np.allclose(moving.x, fixed.x, atol=100 * tol)


def test_polishing_reaches_the_tolerance_on_a_fixed_grid():
    """With complementarity_tol below the last delta's products, the active sets are fixed and the smooth rest
    solved: every product is exactly zero."""
    sol = P.solve(simplest(8), P.Radau(2), complementarity=P.Homotopy(), complementarity_tol=1e-12)
    assert sol.success and sol.complementarity_residual == 0.0
    assert sol.stats.solves >= 2
    rough = P.solve(simplest(8), P.Radau(2), complementarity=P.Homotopy(polish=False), complementarity_tol=1e-12)
    assert rough.status is P.Status.COMPLEMENTARITY_VIOLATED and rough.complementarity_residual > 1e-12


def test_heaviside_needs_every_sign_vector():
    with pytest.raises(P.ProblemDefinitionError, match="2\\^n_c sign vectors"):
        P.FilippovProblem(P.FilippovSystem(modes=lambda x, u: [[1.0], [2.0]], switching=lambda x: [x[0], x[0]],
                                           n_x=1, n_c=2, signs=[[1, 1], [-1, -1]]),
                          x0=[0.5], horizon=1.0, elements=4, formulation="heaviside")


def test_fesd_refuses_what_it_cannot_do():
    with pytest.raises(IncompatibleOptionsError, match="Radau"):
        P.solve(simplest(4), P.Legendre(2), fesd=P.FESD())
    with pytest.raises(IncompatibleOptionsError, match="n_cc = 0"):
        from pyrobocop.examples.pendulum import PendulumSwingUp

        P.solve(PendulumSwingUp(), fesd=P.FESD())
    with pytest.raises(IncompatibleOptionsError, match="step_bounds"):
        P.FESD(step_bounds=(1.2, 2.0))

    class TimeVarying(P.FilippovProblem):
        def objective(self, t, x, xdot, y, u, params):
            return t * x[0] ** 2

    with pytest.raises(IncompatibleOptionsError, match="depend on the time"):
        P.solve(TimeVarying(SIMPLEST, x0=[-1.0], horizon=1.0, elements=4), fesd=P.FESD())


def test_the_contact_mode_figure_marks_the_switch():
    from pyrobocop.viz.switches import plot_contact_modes

    sol = P.solve(simplest(4), P.Radau(1), fesd=P.FESD(), complementarity_tol=1e-9)
    fig = plot_contact_modes(sol, names=["θ0 ⊥ λ0", "θ1 ⊥ λ1"])
    ax = fig.axes[0]
    lines = [c for c in ax.collections if c.__class__.__name__ == "LineCollection"]
    xs = sorted(float(seg[0][0]) for c in lines for seg in c.get_segments())
    assert np.allclose(xs, 1.0 / 3.0, atol=1e-8)  # one switch line per pair, at the exact switch
    assert [t.get_text() for t in ax.get_yticklabels()] == ["θ0 ⊥ λ0", "θ1 ⊥ λ1"]


#: a block pushed by a = 0.5 against Coulomb friction mu g = 1 from v0 = 2: it slows at 0.5 and sticks at t = 4,
#: x = v0^2 / (2 (mu g - a)) = 4, and stays (the friction cone holds it: a sliding mode on v = 0)
BLOCK = P.FilippovSystem(modes=lambda x, u: [[x[1], -0.5 + 0 * x[0]], [x[1], 1.5 + 0 * x[0]]],
                         switching=lambda x: [x[1]], n_x=2, signs=[[1], [-1]])


@pytest.mark.slow
def test_the_stick_slip_block_sticks_at_the_exact_time():
    sol = P.solve(P.FilippovProblem(BLOCK, x0=[0.0, 2.0], horizon=6.0, elements=16), P.Radau(3), fesd=P.FESD(),
                  complementarity_tol=1e-10)
    assert sol.success
    assert abs(sol.x[-1, 0] - 4.0) <= 1e-6 and abs(sol.x[-1, 1]) <= 1e-8
    assert np.allclose(sol.report["switches"]["times"], 4.0, atol=1e-8, rtol=0)


def test_the_early_polish_reaches_the_full_homotopys_solution_in_fewer_iterations():
    """FESD's default homotopy polishes from delta = 1e-4 on and stops at the first complementary polish: on the
    stick-slip block the exact solution (p = 2t - t^2/4, v = 2 - t/2 until the stick at t = 4, then p = 4, v = 0) at
    every element boundary, as the whole sequence to 1e-8 with its polish at the end gives, after fewer
    iterations."""
    from pyrobocop.complementarity import FESD_DELTAS, FESD_POLISH_FROM, FESD_WARM_OPTIONS, Homotopy

    problem = P.FilippovProblem(BLOCK, x0=[0.0, 2.0], horizon=6.0, elements=16)
    early = P.solve(problem, P.Radau(2), fesd=P.FESD(), complementarity_tol=1e-10)
    full = P.solve(problem, P.Radau(2), fesd=P.FESD(), complementarity_tol=1e-10,
                   complementarity=Homotopy(deltas=FESD_DELTAS, warm_options=FESD_WARM_OPTIONS))
    for sol in (early, full):
        assert sol.success and sol.complementarity_residual <= 1e-10
        assert np.allclose(sol.report["switches"]["times"], 4.0, atol=1e-9)
        t = np.minimum(sol.times, 4.0)
        np.testing.assert_allclose(sol.x, np.column_stack([2 * t - t ** 2 / 4, 2 - t / 2]), atol=1e-9)
    deltas = np.unique(early.stats.history["delta"])
    assert deltas.min() <= FESD_POLISH_FROM and deltas.min() > FESD_DELTAS[-1]  # it stopped early
    assert early.iterations < full.iterations
    with pytest.raises(P.IncompatibleOptionsError, match="polish_from"):
        Homotopy(polish_from=0.0)


def test_pushing_solves_with_fesd_and_reports_its_switches_on_boundaries():
    """The paper's pushing example (sticking and slipping pairs) with moving elements: solved, complementary, and
    every reported switch is one of the solved element boundaries."""
    from pyrobocop.examples.pushing import PlanarPushing

    sol = P.solve(PlanarPushing(T=20), P.Radau(1), fesd=P.FESD())
    assert sol.success and sol.complementarity_residual <= 1e-6
    switches = sol.report["switches"]
    assert switches["exact"] and switches["times"]
    assert all(np.min(np.abs(sol.times - t)) == 0.0 for t in switches["times"])
    assert sol.times[-1] == pytest.approx(PlanarPushing(T=20).times[-1], abs=1e-9)


@pytest.mark.slow
def test_sliding_mode_ocp_controls_reach_the_target_in_an_accurate_simulation():
    """nosnoc's sliding-mode OCP (sliding on two curved surfaces and their crossing): with FESD and Radau(2) the
    computed controls, applied in an accurate Filippov simulation, reach the target to the simulation's own floor
    (~1e-6) from two elements per control interval on; the log-log slope of the miss over N = 1, 2, 3 is far above
    the order 2 the issue asks for, while the fixed grid's miss stays at the first-order level."""
    from pyrobocop.examples import sliding_mode as sm

    Ns = [1, 2, 3]
    misses = []
    for N in Ns:
        sol = P.solve(sm.sliding_mode_ocp(N), P.Radau(2), fesd=P.FESD(), complementarity_tol=1e-9)
        assert sol.success and sol.complementarity_residual <= 1e-9
        assert np.allclose(sol.x[-1, :2], sm.TARGET, atol=1e-8)  # the NLP's own terminal constraint
        # the control intervals keep their nominal lengths: the controls are applied on the same grid
        assert np.allclose(sol.times[::N], np.linspace(0, sm.HORIZON, sm.INTERVALS + 1), atol=1e-9)
        misses.append(sm.miss(sm.interval_controls(sol)))
    assert max(misses[1:]) <= 1e-5, misses
    slope = -np.polyfit(np.log(Ns), np.log(misses), 1)[0]
    assert slope >= 2.0, (slope, misses)
    fixed = P.solve(sm.sliding_mode_ocp(3), P.Radau(2), complementarity_tol=1e-7)
    assert fixed.success
    assert sm.miss(sm.interval_controls(fixed)) > 100 * misses[2]


def test_sliding_mode_simulation_converges_as_the_smoothing_vanishes():
    """The accurate simulation the sliding-mode test relies on: its result changes by O(eps) with the smoothing."""
    from pyrobocop.examples import sliding_mode as sm

    u = np.array([[0.0057, 0.0236], [0.0032, -0.0152], [-0.0025, -0.0508], [-0.0082, 0.2038], [0.0029, -1.8238],
                  [-2.3759, 0.5141]])
    a, b, c = (sm.simulate(u, eps) for eps in (1e-6, 1e-7, 1e-8))
    assert np.max(np.abs(b - c)) <= 0.2 * np.max(np.abs(a - b)) and np.max(np.abs(b - c)) <= 1e-5


def block_fixed(N: int) -> P.FilippovProblem:
    return P.FilippovProblem(BLOCK, x0=[0.0, 2.0], horizon=6.0, elements=N)


def test_a_stalled_warm_stage_is_retried_cold_and_gives_the_unguarded_solution():
    """A guard whose limit every iteration exceeds (floor 1e-12 s, factor 1: the first iteration of the first warm
    stage, which has no earlier one, is over the floor) stops that stage: it is reported as stalled, and the stage
    and the later ones run cold; the solution equals that of the homotopy without the guard."""
    from pyrobocop.complementarity import StallGuard

    always = P.Homotopy(stall_guard=StallGuard(floor_s=1e-12, factor=1.0))
    sol = P.solve(block_fixed(16), P.Radau(3), complementarity=always, complementarity_tol=1e-8)
    plain = P.solve(block_fixed(16), P.Radau(3), complementarity=P.Homotopy(stall_guard=None),
                    complementarity_tol=1e-8)
    assert sol.success and plain.success
    (stall,) = sol.report["homotopy_stalls"]
    assert stall["solve"] == 1 and stall["delta"] == 1e-4 and stall["iteration"] == 1
    assert stall["iteration_s"] > stall["limit_s"] == 1e-12 and stall["median_earlier_s"] is None
    assert "homotopy_stalls" not in plain.report
    assert np.abs(sol.x - plain.x).max() <= 1e-6 and sol.objective == pytest.approx(plain.objective, abs=1e-8)


def test_the_stall_guard_rule_and_its_errors():
    from pyrobocop.complementarity import StallGuard

    guard = StallGuard(floor_s=2.0, factor=10.0)
    assert guard.limit([]) == 2.0 and guard.limit([0.01, 0.05, 0.03]) == 2.0
    assert guard.limit([0.5, 0.1, 0.3]) == pytest.approx(3.0)
    for bad in ({"floor_s": 0.0}, {"floor_s": float("nan")}, {"factor": 0.5}, {"floor_s": True}):
        with pytest.raises(IncompatibleOptionsError, match="StallGuard"):
            StallGuard(**bad)
    with pytest.raises(IncompatibleOptionsError, match="stall_guard"):
        P.Homotopy(stall_guard=5.0)


@pytest.mark.slow
def test_a_real_warm_stage_stall_is_cut_and_the_solution_is_the_fresh_cold_solves():
    """The stick-slip block on a fixed grid of 256 Radau(3) elements with MUMPS' automatic scaling in the warm stages
    (``mumps_scaling`` 77; the default turns it off, which removes the stall: test_homotopy_warm.py): in the warm
    delta = 1e-4 stage one iteration takes seconds (MUMPS' delayed pivots; 1.5-6 s, 40-150x the stage's median). A
    guard with a 0.5 s floor stops the stage after it; the cold retry and cold later stages give the solution of a
    fresh cold solve at every delta."""
    from pyrobocop.complementarity import StallGuard

    stalling = P.Homotopy(stall_guard=StallGuard(floor_s=0.5), warm_options={"mumps_scaling": 77})
    sol = P.solve(block_fixed(256), P.Radau(3), complementarity=stalling, complementarity_tol=1e-8)
    assert sol.success
    stalls = sol.report["homotopy_stalls"]
    assert stalls and all(s["iteration_s"] > max(1.0, 20 * (s["median_earlier_s"] or 0.0)) for s in stalls)
    # every stage cold, each from the previous stage's point: no warm start at all
    cold = P.solve(block_fixed(256), P.Radau(3), complementarity=P.Homotopy(stall_guard=None, warm_options={
        "warm_start_init_point": "no", "mu_init": 0.1, "mu_strategy": "monotone"}), complementarity_tol=1e-8)
    assert cold.success and "homotopy_stalls" not in cold.report
    assert np.abs(sol.x - cold.x).max() <= 1e-6 and sol.objective == pytest.approx(cold.objective, abs=1e-8)


def test_the_belt_drive_unit_hooks_the_belt_with_fesd_and_its_switch_on_a_boundary():
    """The paper's BDU (subtask 1, coarse grid): the belt's tautness pair switches once (slack to taut); with FESD
    the solve succeeds, is complementary, and the switch is a solved element boundary."""
    from pyrobocop.examples.bdu import BDUHook

    problem = BDUHook(T=20)
    sol = P.solve(problem, P.Radau(1), fesd=P.FESD())
    assert sol.success and sol.complementarity_residual <= 1e-6
    switches = sol.report["switches"]
    assert switches["exact"] and len(switches["times"]) >= 1
    assert all(np.min(np.abs(sol.times - t)) == 0.0 for t in switches["times"])
    assert sol.times[-1] == pytest.approx(problem.times[-1], abs=1e-9)


def test_the_cart_pole_estimation_is_refused_by_fesd_because_its_misfit_reads_the_time():
    """The cart-pole with soft walls is an estimation problem: its misfit compares the state at each collocation
    point with the measurement at that point's time, a number looked up on the fixed grid. With FESD the times are
    variables, so the misfit would compare with the wrong sample; the solve refuses, naming the problem."""
    from pyrobocop.examples import cartpole_softwalls as cs

    with pytest.raises(IncompatibleOptionsError, match="CartPoleSoftWallsEstimation.*depend on the time t"):
        P.solve(cs.make_problem(T=20), P.Radau(1), fesd=P.FESD())
