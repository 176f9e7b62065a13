"""The stage-wise reformulation and the solvers on it: FATROP and the real-time iteration agree with IPOPT, fail
honestly, and refuse what they cannot handle by name."""

import casadi as ca
import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.examples import mpc_cartpole, mpc_pushing
from pyrobocop.mpc import MPCOptions, run_closed_loop
from pyrobocop.nlp.stagewise import stagewise
from tests.toys import DoubleIntegratorLQR

TIGHT = {"tol": 1e-10}


class ParameterFit:
    """x' = u, x(0) = 0, x(1) = 1, min ∫ u² + (p − u)² dt with a global unknown p: u ≡ 1, p = 1, J = 1 on any grid
    (the constant u is exact for every scheme)."""

    T = 8

    def get_info(self):
        return 1, 0, 1, 1, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-5.0, -np.inf, -5.0]), np.array([5.0, np.inf, 5.0])

    def bounds_finaltime(self):
        return np.array([1.0]), np.array([1.0])

    def bounds_params(self):
        return np.array([-10.0]), np.array([10.0])

    def initialpoint_params(self):
        return np.array([0.0])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), [], np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + (params[0] - u[0]) ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + u[0]


class QuarticFit(ParameterFit):
    """min ∫ u⁴ + (p − u)² dt, the same constraints: still u ≡ 1, p = 1 (∫ u = 1 and Jensen), J = 1, but nonlinear."""

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 4 + (params[0] - u[0]) ** 2


class EndToEnd(DoubleIntegratorLQR):
    """A Mayer term on both ends of the horizon: not stage-wise."""

    def objective_mayer(self, x0, xf, params):
        return (xf[0, 0] - x0[0, 0]) ** 2


@pytest.mark.parametrize("scheme", [P.Radau(1), P.Radau(2), P.Legendre(2)])
def test_fatrop_finds_the_analytic_optimum_with_a_global_unknown(scheme):
    solution = P.compile(ParameterFit(), scheme, ipopt_options=TIGHT, solver=P.Fatrop()).solve()
    assert solution.success
    assert solution.objective == pytest.approx(1.0, abs=1e-7)
    assert solution.p[0] == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_allclose(solution.u, 1.0, atol=1e-6)


def test_stage_wise_layout_is_block_diagonal_and_maps_back():
    """Every Lagrangian Hessian entry lies inside one stage's (x_k, u_k) block (FATROP would drop the others), the
    gap rows come first in each stage, and z -> w -> z is the identity."""
    nlp = P.compile(ParameterFit(), P.Radau(2)).nlp
    s = stagewise(nlp)
    lam = ca.SX.sym("lam", s.g.shape[0])
    H = ca.hessian(s.f + ca.dot(lam, s.g), s.w)[0].sparsity()
    stage = np.repeat(np.arange(s.N + 1), np.add(s.nx, s.nu))
    rows, cols = (np.asarray(a) for a in H.get_triplet())
    assert rows.size and (stage[rows] == stage[cols]).all()
    assert sum(s.ng) + s.N * s.nx[0] == s.g.shape[0] == nlp.g.shape[0] + s.N * s.nx[0]
    z = np.random.default_rng(0).normal(size=nlp.z.shape[0])
    np.testing.assert_array_equal(z[s.w_src][s.z_src], z)
    fg = ca.Function("fg", [s.w, nlp.q], [s.f, s.g])(z[s.w_src], nlp.q_value)
    f, g = ca.Function("fg", [nlp.z, nlp.q], [nlp.f, nlp.g])(z, nlp.q_value)
    assert float(fg[0]) == pytest.approx(float(f), rel=1e-12)
    np.testing.assert_allclose(s.lam_g(np.asarray(fg[1]).ravel()), np.asarray(g).ravel(), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("example", [mpc_pushing.PushingMPC(), mpc_cartpole.CartPoleMPC()],
                         ids=["pushing", "cartpole_softwalls"])
def test_fatrop_matches_ipopt_on_the_mpc_problems(example):
    """The compiled MPC problems (pushing T = 30, cart-pole T = 20; complementarity by penalty) from a displaced
    state: the same optimum as IPOPT to 1e-6 (z, objective). (From a slider displaced by 1 cm instead of 5 mm,
    FATROP runs into 3000 iterations away from IPOPT's optimum: bench/bench_mpc.py measures the closed loops.)"""
    compiled = example.controller().compiled
    references = {"ref": mpc_pushing.reference_path} if compiled.runtime.names else None
    x0 = [0.0, 0.005, 0.0, 0.0] if references else [0.0, 0.05, 0.0, 1.0]
    ipopt = compiled.solve(x0=x0, references=references, ipopt_options=TIGHT)
    fatrop = compiled.solve(x0=x0, references=references, ipopt_options={"tol": 1e-8}, solver=P.Fatrop())
    assert ipopt.success and fatrop.success, fatrop.status
    assert fatrop.objective == pytest.approx(ipopt.objective, abs=1e-6)
    np.testing.assert_allclose(fatrop.z, ipopt.z, atol=1e-6)


@pytest.mark.parametrize("qpsol", ["qpoases", "hpipm"])
def test_real_time_iterations_converge_to_the_ipopt_optimum(qpsol):
    """Repeated single SQP steps, each warm-started (primal and dual) from the last, reach the analytic optimum of
    the nonlinear QuarticFit; the first step is a REAL_TIME_ITERATION, and a step reported as a success is at the
    optimum."""
    compiled = P.compile(QuarticFit(), P.Radau(2))
    guess, statuses = None, []
    for _ in range(4):
        guess = compiled.solve(initial_guess=guess, solver=P.RTI(qpsol=qpsol))
        statuses.append(guess.status)
        if guess.success:
            assert guess.objective == pytest.approx(1.0, abs=1e-8)
    assert statuses[0] is P.Status.REAL_TIME_ITERATION and compiled.solver_builds == 2
    np.testing.assert_allclose(guess.u, 1.0, atol=1e-6)
    assert guess.p[0] == pytest.approx(1.0, abs=1e-6) and guess.objective == pytest.approx(1.0, abs=1e-8)


@pytest.mark.parametrize("qpsol", ["qpoases", "hpipm"])
def test_an_unsolved_qp_is_not_a_real_time_iteration(qpsol):
    """A QP stopped at its iteration limit (one iteration) gives QP_FAILED and the start as the last iterate."""
    compiled = P.compile(QuarticFit(), P.Radau(2))
    step = compiled.solve(solver=P.RTI(qpsol=qpsol, qp_max_iter=1))
    assert step.status is P.Status.QP_FAILED and not step.success
    np.testing.assert_array_equal(step.z, compiled.solve(ipopt_options={"max_iter": 0}).z)


def test_a_solve_can_name_ipopt_over_the_compiled_solver():
    compiled = P.compile(QuarticFit(), solver=P.RTI(qpsol="hpipm"))
    step = compiled.solve()
    converged = compiled.solve(solver=P.Ipopt())
    assert step.status is P.Status.REAL_TIME_ITERATION and converged.success
    assert converged.objective == pytest.approx(1.0, abs=1e-6) and compiled.solver_builds == 2


def test_failed_fatrop_solves_return_the_last_iterate_and_say_why():
    compiled = P.compile(ParameterFit(), P.Radau(1))
    stopped = compiled.solve(ipopt_options={"max_iter": 1}, solver=P.Fatrop())
    assert not stopped.success and stopped.status is P.Status.MAXIMUM_ITERATIONS_EXCEEDED
    assert stopped.iterations == 1 and stopped.objective != pytest.approx(1.0, abs=1e-3)
    f = ca.Function("f", [compiled.nlp.z, compiled.nlp.q], [compiled.nlp.f])(stopped.z, compiled.nlp.q_value)
    assert stopped.objective == pytest.approx(float(f), rel=1e-12)  # evaluated at the returned iterate
    # FATROP told that anything is converged stops at its start: success is checked against the original rows
    lax = compiled.solve(solver=P.Fatrop(options={"tol": 1e3, "constr_viol_tol": 1e3}))
    assert not lax.success and lax.status is P.Status.NOT_FEASIBLE


def test_what_the_stage_wise_solvers_refuse_is_named():
    with pytest.raises(P.IncompatibleOptionsError, match=r"objective term.*x\[0\] @ t0"):
        P.compile(EndToEnd(), solver=P.Fatrop()).solve()
    with pytest.raises(P.IncompatibleOptionsError, match="FATROP has no option 'mu_strategy'"):
        P.compile(ParameterFit(), solver=P.Fatrop(options={"mu_strategy": "adaptive"})).solve()
    with pytest.raises(P.IncompatibleOptionsError, match="max_wall_time"):
        P.compile(ParameterFit(), solver=P.Fatrop()).solve(ipopt_options={"max_wall_time": 0.1})
    with pytest.raises(P.IncompatibleOptionsError, match="barrier link"):
        P.compile(mpc_cartpole.CartPoleWallsMPC(T=4), complementarity=P.PerPair(delta=P.BarrierLinked()),
                  solver=P.Fatrop()).solve()
    with pytest.raises(P.IncompatibleOptionsError, match="expected None"):
        P.compile(ParameterFit(), solver="fatrop")
    with pytest.raises(P.IncompatibleOptionsError, match="qpsol"):
        P.RTI(qpsol="osqp")
    with pytest.raises(P.IncompatibleOptionsError, match="wall-time"):
        MPCOptions(solver=P.Fatrop(), max_wall_time=0.01)


def test_rti_closes_the_cartpole_loop_with_hpipm():
    """The cart-pole against the walls with one HPIPM-solved SQP step per sample: no fallback, the pole kept within
    0.2 rad RMS (measured 0.12; IPOPT's controller 0.13) over the pushes."""
    example = mpc_cartpole.CartPoleMPC(solver=P.RTI(qpsol="hpipm"))
    loop = run_closed_loop(example.controller(), example.plant(), np.zeros(4), example.duration)
    assert loop.fallbacks == 0
    # the first step has no plan to linearise at: IPOPT converges it
    assert loop.steps[0].status is P.Status.SOLVE_SUCCEEDED and loop.steps[0].solution.iterations >= 1
    assert P.Status.REAL_TIME_ITERATION in {s.status for s in loop.steps[1:]}
    assert {s.status for s in loop.steps} <= {P.Status.REAL_TIME_ITERATION, P.Status.SOLVE_SUCCEEDED}
    assert np.sqrt(np.mean(loop.states[:, 1] ** 2)) < 0.2
    assert mpc_cartpole.contact_steps(loop).any()


def test_cli_runs_a_closed_loop_with_another_solver(tmp_path, capsys):
    from pyrobocop.cli.main import main

    assert main(["mpc", "cartpole_softwalls", "--coarse", "--quiet", "--no-plots", "--solver", "rti-hpipm",
                 "--out", str(tmp_path)]) == 0
    assert '"fallbacks": 0' in (tmp_path / "summary.json").read_text()
    assert main(["mpc", "cartpole_softwalls", "--solver", "snopt"]) == 2
    assert "invalid choice: 'snopt'" in capsys.readouterr().err
