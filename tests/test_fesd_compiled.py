"""FESD as an option of ``compile``: the compiled cold solve, re-solves with a new initial state (cold, warm, lean)
and runtime parameters give what ``solve(..., fesd=FESD())`` gives, with the solved element times and the switch
report; a stale problem is refused or followed; the paths FESD cannot run are refused by name."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.errors import IncompatibleOptionsError
from pyrobocop.mpc import MPCController

#: xdot = 3 where x < 0, 1 where x > 0 (docs/fesd.md): from x(0) = x0 < 0 the switch is at t = -x0/3 and
#: x(pi/4) = pi/4 + x0/3
SIMPLEST = P.FilippovSystem(modes=lambda x, u: [[3.0 + 0 * x[0]], [1.0 + 0 * x[0]]], switching=lambda x: [x[0]],
                            n_x=1)
HORIZON = np.pi / 4
TOL = 1e-9


def simplest(x0: float = -1.0, N: int = 4) -> P.FilippovProblem:
    # a Mayer term, so that the objective compared below is not identically zero
    return P.FilippovProblem(SIMPLEST, x0=[x0], horizon=HORIZON, elements=N, mayer=lambda x: (x[0] - 1.0) ** 2)


def exact_end(x0: float) -> float:
    return HORIZON + x0 / 3.0


def assert_same(a: P.Solution, b: P.Solution, atol: float = 1e-9) -> None:
    assert a.objective == pytest.approx(b.objective, abs=atol)
    assert np.allclose(a.x, b.x, atol=atol, rtol=0)
    assert np.allclose(a.times, b.times, atol=atol, rtol=0)
    assert np.allclose(a.collocation_times, b.collocation_times, atol=atol, rtol=0)
    assert np.allclose(a.report["switches"]["times"], b.report["switches"]["times"], atol=atol, rtol=0)


def assert_exact(sol: P.Solution, x0: float) -> None:
    assert sol.success and sol.complementarity_residual <= TOL
    assert abs(sol.x[-1, 0] - exact_end(x0)) <= 1e-8
    switches = sol.report["switches"]
    assert switches["exact"]
    assert switches["times"] and np.allclose(switches["times"], -x0 / 3.0, atol=1e-8, rtol=0)
    assert sol.times[-1] == pytest.approx(HORIZON, abs=1e-12)
    # the solved grid, not the nominal one: the switch sits on a boundary that is not a nominal one
    assert np.min(np.abs(sol.times - -x0 / 3.0)) <= 1e-8
    assert np.min(np.abs(np.linspace(0.0, HORIZON, 5) - -x0 / 3.0)) > 1e-2


@pytest.fixture(scope="module")
def compiled() -> P.CompiledProblem:
    return P.compile(simplest(), P.Radau(3), fesd=P.FESD(), complementarity_tol=TOL)


def test_the_compiled_fesd_solve_equals_solve_with_fesd(compiled):
    fresh = P.solve(simplest(), P.Radau(3), fesd=P.FESD(), complementarity_tol=TOL)
    sol = compiled.solve()
    assert_exact(fresh, -1.0)
    assert_exact(sol, -1.0)
    assert_same(sol, fresh)
    # the homotopy and the polish ran as in solve: the same solves and iterations
    assert sol.stats.solves == fresh.stats.solves and sol.iterations == fresh.iterations


def test_a_re_solve_with_a_new_initial_state_equals_a_fresh_solve_and_the_exact_switch(compiled):
    fresh = P.solve(simplest(-0.5), P.Radau(3), fesd=P.FESD(), complementarity_tol=TOL)
    assert_exact(fresh, -0.5)
    cold = compiled.solve(x0=np.array([-0.5]))
    assert_exact(cold, -0.5)
    assert_same(cold, fresh)
    # warm from the x0 = -1 solution: the same optimum (IPOPT's tolerance apart)
    warm = compiled.solve(x0=np.array([-0.5]), initial_guess=compiled.solve())
    assert_exact(warm, -0.5)
    assert_same(warm, fresh, atol=1e-7)


def test_the_lean_re_solve_reads_the_solved_times_and_the_cross_complementarity(compiled):
    lean = compiled.resolve(x0=np.array([-0.5]))
    full = lean.to_solution()
    assert lean.success and full.success
    assert np.array_equal(lean.times, full.times) and np.array_equal(lean.collocation_times, full.collocation_times)
    assert np.allclose(lean.xdot, full.xdot, atol=1e-12, rtol=0)
    assert lean.complementarity_residual == full.complementarity_residual
    assert np.allclose(np.diff(lean.times), lean.h, atol=1e-14, rtol=0)
    assert np.min(np.abs(lean.times - 1.0 / 6.0)) <= 1e-8
    # xdot from the solved lengths: 3 before the switch, 1 after it (the nominal lengths would give neither)
    t = int(np.argmin(np.abs(lean.times - 1.0 / 6.0)))
    assert np.allclose(lean.xdot[:t, :, 0], 3.0, atol=1e-6) and np.allclose(lean.xdot[t:, :, 0], 1.0, atol=1e-6)


def test_a_stale_problem_is_refused_and_a_runtime_parameter_is_followed():
    problem = simplest()
    compiled = P.compile(problem, P.Radau(3), fesd=P.FESD(), complementarity_tol=TOL)
    problem.x0[0] = -0.5  # baked into the compiled NLP's bounds
    with pytest.raises(P.StaleCompiledProblem, match="x0"):
        compiled.solve()
    problem = simplest()
    followed = P.compile(problem, P.Radau(3), fesd=P.FESD(), complementarity_tol=TOL,
                         parameters={"x0": np.array([-1.0])})
    assert_exact(followed.solve(parameters={"x0": np.array([-0.5])}), -0.5)


def test_what_fesd_cannot_run_is_refused_by_name(compiled):
    with pytest.raises(IncompatibleOptionsError, match=r"compile\(solver=Fatrop.*fesd.*IPOPT"):
        P.compile(simplest(), P.Radau(3), fesd=P.FESD(), solver=P.Fatrop())
    with pytest.raises(IncompatibleOptionsError, match=r"solve\(solver=RTI.*fesd"):
        compiled.solve(solver=P.RTI())
    with pytest.raises(IncompatibleOptionsError, match=r"solve\(solver=Fatrop.*fesd"):
        compiled.resolve(solver=P.Fatrop())
    with pytest.raises(IncompatibleOptionsError, match=r"shift: .*fesd.*element lengths are variables"):
        compiled.shift(compiled.solve())
    with pytest.raises(IncompatibleOptionsError, match=r"MPCController: .*fesd"):
        MPCController(compiled)
    with pytest.raises(IncompatibleOptionsError, match=r"references=\['x0'\].*nominal grid"):
        P.compile(simplest(), P.Radau(3), fesd=P.FESD(), references={"x0": np.array([-1.0])})
    with pytest.raises(IncompatibleOptionsError, match=r"fesd=.*expected pyrobocop.FESD"):
        P.compile(simplest(), P.Radau(3), fesd="yes")
    # IPOPT named explicitly is FESD's own solver
    assert compiled.solve(solver=P.Ipopt(), x0=np.array([-0.5])).success
