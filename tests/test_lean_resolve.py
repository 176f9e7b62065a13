"""The lean re-solve path: ``CompiledProblem.resolve`` gives the numbers ``solve`` gives, decides success the same
way (complementarity included), keeps a failed run's last iterate, still sees stale problems, and rebuilds nothing."""

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop import LeanSolution, _solve
from pyrobocop.examples import mpc_cartpole, mpc_pushing
from pyrobocop.mpc import MPCController, MPCOptions
from pyrobocop.nlp import ipopt
from pyrobocop.transcription.layout import Layout
from tests.toys import Cart

FIELDS = ("x", "x_points", "xdot", "y", "u", "p", "times", "collocation_times", "z", "lam_z", "lam_g")


def _same_numbers(lean, full, atol=1e-12):
    assert lean.status is full.status and lean.success == full.success
    assert lean.iterations == full.iterations
    assert lean.objective == pytest.approx(full.objective, rel=0, abs=atol)
    assert lean.complementarity_residual == pytest.approx(full.complementarity_residual, rel=0, abs=atol)
    assert lean.max_violation == pytest.approx(full.max_violation, rel=0, abs=atol)
    for name in FIELDS:
        a, b = getattr(lean, name), getattr(full, name)
        assert a.shape == b.shape, name
        np.testing.assert_allclose(a, b, rtol=0, atol=atol, err_msg=name)


@pytest.fixture(scope="module")
def pushing():
    return P.compile(mpc_pushing.PushingTracking(T=12), complementarity=P.Penalty(weight=10.0),
                     references={"ref": np.zeros(3)}, complementarity_tol=1e-3)


def test_lean_equals_the_full_solution_cold_and_warm_started(pushing):
    """Pushing with contact pairs and a reference: the cold solve and a shifted warm re-solve, each by both paths
    from the same numbers, agree to 1e-12 in every trajectory, the objective, the status and the residual."""
    ref = mpc_pushing.reference_path(pushing.collocation_times)
    x0 = np.array([0.0, 0.004, 0.02, 0.1])
    lean, full = pushing.resolve(x0=x0, references={"ref": ref}), pushing.solve(x0=x0, references={"ref": ref})
    assert lean.success
    _same_numbers(lean, full)
    _same_numbers(lean, lean.to_solution())
    x1 = lean.x[1] + np.array([0.0, 0.002, 0.0, 0.0])
    warm = dict(x0=x1, references={"ref": mpc_pushing.reference_path(pushing.collocation_times + 0.1)})
    lean2 = pushing.resolve(initial_guess=pushing.shift(lean), **warm)
    full2 = pushing.solve(initial_guess=pushing.shift(full), **warm)
    assert lean2.success and lean2.iterations < full.iterations  # the warm start did its job
    _same_numbers(lean2, full2)
    stats, full_stats = lean2.stats, full2.stats
    assert stats.wall_solve_s == lean2.wall_solve_s > 0 and stats.solves == full_stats.solves == 1
    assert set(stats.history) == set(full_stats.history) >= {"mu", "obj", "weight"}
    np.testing.assert_array_equal(stats.history["weight"], 10.0)


@pytest.mark.parametrize("scheme", [P.Radau(1), P.Radau(3), P.Legendre(2)], ids=repr)
def test_lazy_fields_are_the_unpacked_iterate(scheme):
    """Each lazy field is the layout's unpacking of z (K points per element, shared or separate end state), ẋ is the
    collocation derivative of the states, and the stats carry the run's sizes."""
    compiled = P.compile(Cart(T=8), scheme, references={"ref": 0.0})
    lean = compiled.resolve(x0=[0.3, -0.2], references={"ref": 0.1})
    assert lean.success
    traj = compiled.nlp.transcription.layout.unpack(lean.z)
    for name in ("x", "x_points", "y", "u", "p"):
        np.testing.assert_array_equal(getattr(lean, name), getattr(traj, name))
    np.testing.assert_array_equal(lean.x[0], [0.3, -0.2])
    # the dynamics hold at every point: x1' = v and m v' = u - c v, with the collocation derivative
    model = Cart()
    np.testing.assert_allclose(lean.xdot[..., 0], lean.x_points[..., 1], atol=1e-7)
    np.testing.assert_allclose(model.m * lean.xdot[..., 1], lean.u[..., 0] - model.c * lean.x_points[..., 1],
                               atol=1e-7)
    assert lean.stats.n_variables == lean.z.size and lean.stats.n_constraints == lean.lam_g.size
    assert lean.complementarity_residual == 0.0 and lean.max_violation < 1e-7 and lean.violations == ()


def test_the_residual_is_the_largest_pair_product_and_decides_success():
    """Cart-pole walls: pairs λ_i ⊥ w_i (y0 ⊥ y2, y1 ⊥ y3, both ≥ 0). The lean residual is the largest product
    by hand; with a tolerance below it IPOPT's success becomes COMPLEMENTARITY_VIOLATED on both paths."""
    model = mpc_cartpole.CartPoleWallsMPC(T=10, dt=0.05)
    x0 = np.array([0.0, 0.3, 0.0, 1.5])  # towards a wall: contact in the plan
    strict = P.compile(model, complementarity=P.Penalty(weight=100.0), complementarity_tol=1e-12)
    lean = strict.resolve(x0=x0)
    y = lean.y
    by_hand = max(float(np.max(y[..., 0] * y[..., 2])), float(np.max(y[..., 1] * y[..., 3])), 0.0)
    assert lean.complementarity_residual == by_hand > 1e-8
    gaps = strict.gap_index  # the same number from z directly; a NaN gap is a NaN residual, never a pass
    assert gaps.residual(lean.z) == by_hand
    z = lean.z.copy()
    z[strict.z_index.y[3, 0, 2]] = np.nan
    assert np.isnan(gaps.residual(z))
    with pytest.raises(ValueError, match="shape"):
        gaps.residual(z[:-1])
    assert lean.status is P.Status.COMPLEMENTARITY_VIOLATED and not lean.success
    assert strict.solve(x0=x0).status is P.Status.COMPLEMENTARITY_VIOLATED
    loose = P.compile(mpc_cartpole.CartPoleWallsMPC(T=10, dt=0.05), complementarity=P.Penalty(weight=100.0),
                      complementarity_tol=1.0)
    assert loose.resolve(x0=x0).success


def test_a_failed_resolve_keeps_its_last_iterate_and_says_why(pushing):
    x0 = np.array([0.0, 0.01, 0.0, 0.0])
    budget = {"max_iter": 2}
    lean, full = pushing.resolve(x0=x0, ipopt_options=budget), pushing.solve(x0=x0, ipopt_options=budget)
    assert lean.status is P.Status.MAXIMUM_ITERATIONS_EXCEEDED and not lean.success and lean.iterations == 2
    _same_numbers(lean, full)
    assert not np.allclose(lean.z, pushing.nlp.z0)  # IPOPT's iterate, not the guess
    f, _ = pushing.nlp.functions()(lean.z, pushing.nlp.q_value)
    # evaluated at the iterate (CasADi leaves 0); the problem's own objective and the Penalty's term apart
    assert lean.penalty > 0 and lean.objective + lean.penalty == pytest.approx(float(f), rel=1e-12)
    assert lean.violations and lean.max_violation == pytest.approx(lean.violations[0].amount)
    with pytest.raises(P.SolveFailed) as caught:
        lean.raise_for_status()
    assert caught.value.solution.status is P.Status.MAXIMUM_ITERATIONS_EXCEEDED


def test_lean_solution_names_what_only_the_full_solution_has(pushing):
    lean = pushing.resolve(x0=np.zeros(4))
    with pytest.raises(AttributeError, match=r"LeanSolution has no 'names'; lean.to_solution\(\).names has it"):
        lean.names  # noqa: B018 - the attribute access is what raises
    with pytest.raises(AttributeError, match="LeanSolution has no attribute 'velocity'"):
        lean.velocity  # noqa: B018 - the attribute access is what raises
    assert "LeanSolution(SOLVE_SUCCEEDED" in repr(lean)


def test_stale_problems_are_still_detected_by_resolve():
    """The cheap comparison (same object, or same bytes) must not hide a change: an array attribute changed in place,
    a number replaced, the grid's size changed; an equal array put back, or NaN kept, is not a change."""
    model = Cart(T=10)
    model.weights = np.array([1.0, np.nan])
    compiled = P.compile(model, references={"ref": 0.0})
    assert compiled.resolve(x0=[0.1, 0.0]).success
    model.weights = np.array([1.0, np.nan])  # another object, equal values (NaN included)
    compiled.resolve(x0=[0.1, 0.0])
    model.x0[1] = 0.5  # in place, same shape and dtype
    with pytest.raises(P.StaleCompiledProblem, match=r"Cart.x0 changed after compile"):
        compiled.resolve(x0=[0.1, 0.0])
    model.x0[1] = 0.0
    model.c = 0.31
    with pytest.raises(P.StaleCompiledProblem, match=r"Cart.c changed after compile \(was 0.3, now 0.31\)"):
        compiled.resolve()
    model.c = 0.3
    compiled.resolve()
    model.T = 11
    with pytest.raises(P.StaleCompiledProblem, match=r"get_info\(\) now returns T = 11, compiled with 10"):
        compiled.resolve()


def test_resolve_checks_its_inputs_like_solve(pushing):
    with pytest.raises(P.ProblemDefinitionError, match=r"x0\[1\] is nan"):
        pushing.resolve(x0=np.array([0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(P.ProblemDefinitionError, match=r"x0\[0\] is inf"):
        pushing.resolve(x0=np.array([np.inf, 0.0, 0.0, 0.0]))
    with pytest.raises(P.ProblemDefinitionError, match=r"x0\[3\] = 2.0 is outside bounds\(0\)"):
        pushing.resolve(x0=np.array([0.0, 0.0, 0.0, 2.0]))
    with pytest.raises(P.ProblemDefinitionError, match="x0 has 3 entries"):
        pushing.resolve(x0=np.zeros(3))
    with pytest.raises(P.ProblemDefinitionError, match=r"references\['ref'\] holds nan"):
        pushing.resolve(references={"ref": np.full(3, np.nan)})
    with pytest.raises(P.ProblemDefinitionError, match=r"parameters\['mass'\]: 'mass' is not a declared"):
        pushing.resolve(parameters={"mass": 1.0})
    with pytest.raises(P.ProblemDefinitionError, match="parameters must be a mapping"):
        pushing.resolve(parameters=[("mass", 1.0)])
    with pytest.raises(P.IncompatibleOptionsError, match="initial_guess.lam_g is of length 3"):
        pushing.resolve(initial_guess=P.WarmStart(pushing.nlp.z0, pushing.nlp.z0, np.zeros(3)))
    with pytest.raises(P.IncompatibleOptionsError, match=r"ipopt_options\['tol'\] = nan"):
        pushing.resolve(ipopt_options={"tol": float("nan")})


class _Counting:
    """Counts calls of a function of a module or class while the test runs (the function itself still runs)."""

    def __init__(self, monkeypatch, owner, name):
        self.calls, original = 0, getattr(owner, name)

        def counted(*args, **kwargs):
            self.calls += 1
            return original(*args, **kwargs)

        monkeypatch.setattr(owner, name, counted)


def test_controller_steps_rebuild_nothing_and_build_no_full_solution(monkeypatch):
    """40 cart-pole MPC steps after the first two: no new IPOPT solver, no trace, no transcription, no full Solution
    and no unpacking of z; the controls still come from successful solves."""
    settings = mpc_cartpole.CartPoleMPC(horizon=10)
    controller = settings.controller()
    plant = settings.plant()
    x = np.array([0.0, 0.2, 0.0, 0.0])
    for k in range(2):  # the cold and the warm solver are built here
        x = plant.step(x, controller.step(x, 0.05 * k).control, 0.05 * k).x
    compiled = controller.compiled
    builds = compiled.solver_builds
    counters = [_Counting(monkeypatch, ipopt.IpoptSolver, "__init__"), _Counting(monkeypatch, _solve, "make_solution"),
                _Counting(monkeypatch, _solve, "build"), _Counting(monkeypatch, Layout, "unpack")]
    steps = []
    for k in range(2, 42):
        step = controller.step(x, 0.05 * k)
        steps.append(step)
        x = plant.step(x, step.control, 0.05 * k).x
    assert [c.calls for c in counters] == [0, 0, 0, 0]
    assert compiled.solver_builds == builds
    assert all(isinstance(s.solution, LeanSolution) and s.solution.success and not s.fallback for s in steps)
    assert all(s.wall_s >= s.solve_s > 0 for s in steps)
    np.testing.assert_array_equal(steps[-1].control, steps[-1].solution.u[0, 0])


def test_controller_fallback_with_lean_results():
    """A step that fails on a too small budget falls back to the shifted previous (lean) plan."""
    compiled = P.compile(Cart(), references={"ref": 0.0})
    controller = MPCController(compiled, MPCOptions(max_iter=50, sampling_time=0.2), references={"ref": np.sin})
    first = controller.step([0.0, 0.0], 0.0)
    controller.options = MPCOptions(max_iter=1, sampling_time=0.2, retry_cold=False)
    failed = controller.step([0.3, 0.5], 0.2)
    assert failed.fallback and not failed.solution.success
    assert failed.solution.status is P.Status.MAXIMUM_ITERATIONS_EXCEEDED and failed.iterations == 1
    np.testing.assert_array_equal(failed.control, first.solution.u[2, 0])
