"""Compile once, solve many: re-solves agree with fresh solves, do not rebuild, and reject bad input by name."""

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.examples.pendulum import PendulumSwingUp
from tests.mpcc_problems import LCPControl
from tests.toys import Cart

TIGHT = {"tol": 1e-11}


class CartSine(Cart):
    """The same cart with the reference written into the class: ref(t) = 0.5 sin(2t)."""

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - 0.5 * np.sin(2 * t)) ** 2 + 0.1 * x[1] ** 2 + 0.01 * u[0] ** 2


class CartGoal(Cart):
    def bounds_finaltime(self):
        return np.array([1.0, 0.0]), np.array([1.0, 0.0])


class LCPTarget(LCPControl):
    """LCPControl with the control target ``a`` an attribute: u* = (a + 2)/2 for a ≤ 2 (v > 0), u* = a above (v = 0)."""

    a = 1.0

    def objective(self, t, x, xdot, y, u, params):
        return (u[0] - self.a) ** 2 + (5.0 - y[0]) ** 2


def test_new_initial_state_matches_a_fresh_solve_and_does_not_rebuild():
    cart = Cart()
    compiled = P.compile(cart, ipopt_options=TIGHT)
    traces = cart.traces
    first = compiled.solve()
    builds = compiled.solver_builds
    for x0 in ([0.5, -0.2], [-1.0, 0.3], [0.2, 0.0]):
        sol = compiled.solve(x0=x0)
        fresh = P.solve(Cart(x0=x0), ipopt_options=TIGHT)
        assert sol.success and fresh.success
        assert sol.objective == pytest.approx(fresh.objective, abs=1e-8)
        np.testing.assert_allclose(sol.z, fresh.z, atol=1e-8)
        np.testing.assert_allclose(sol.x[0], x0)
    assert compiled.solver_builds == builds == 1 and cart.traces == traces  # no new solver, no re-trace
    assert first.stats.wall_build_s > 0 and sol.stats.wall_build_s == 0.0


def test_runtime_mass_matches_a_class_with_that_mass():
    compiled = P.compile(Cart(), ipopt_options=TIGHT, parameters={"m": 2.0})
    for mass in (0.5, 4.0):
        sol = compiled.solve(parameters={"m": mass})
        fresh = P.solve(Cart(m=mass), ipopt_options=TIGHT)
        assert sol.objective == pytest.approx(fresh.objective, abs=1e-8)
        np.testing.assert_allclose(sol.z, fresh.z, atol=1e-8)
    assert compiled.solver_builds == 1


def test_runtime_parameters_of_the_pendulum_example():
    """Two attributes at once (mass and inertia), on a bundled example: same optimum as the class with them."""
    compiled = P.compile(PendulumSwingUp(T=30), P.Radau(3), ipopt_options=TIGHT, parameters={"m": 1.0, "I": 1.0})
    sol = compiled.solve(parameters={"m": 1.3, "I": 1.3})
    heavy = PendulumSwingUp(T=30)
    heavy.m = heavy.I = 1.3
    fresh = P.solve(heavy, P.Radau(3), ipopt_options=TIGHT)
    assert sol.objective == pytest.approx(fresh.objective, abs=1e-8)


@pytest.mark.parametrize("scheme", [P.Radau(1), P.Legendre(2)], ids=repr)
def test_reference_per_point_matches_the_reference_written_into_the_class(scheme):
    compiled = P.compile(Cart(), scheme, ipopt_options=TIGHT, references={"ref": 0.0})
    fresh = P.solve(CartSine(), scheme, ipopt_options=TIGHT)
    values = 0.5 * np.sin(2 * compiled.collocation_times)
    for ref in (values, lambda t: 0.5 * np.sin(2 * t)):
        sol = compiled.solve(references={"ref": ref})
        assert sol.objective == pytest.approx(fresh.objective, abs=1e-8)
    # a reference per element is held over the element's points
    per_element = compiled.solve(references={"ref": values[:, 0]})
    held = compiled.solve(references={"ref": np.repeat(values[:, :1], scheme.degree, axis=1)})
    assert per_element.objective == pytest.approx(held.objective, abs=1e-10)


class CartSwitch(Cart):
    """A branch on t (the weight doubles after 1 s): the grouped build path, or per point."""

    def objective(self, t, x, xdot, y, u, params):
        weight = 1.0 if t <= 1.0 else 2.0
        return weight * (x[0] - self.ref) ** 2 + 0.1 * x[1] ** 2 + 0.01 * u[0] ** 2


@pytest.mark.parametrize("tracing", [P.Tracing(), P.Tracing(grouping=False)], ids=["grouped", "per-point"])
def test_runtime_values_on_the_float_time_paths(tracing):
    compiled = P.compile(CartSwitch(), ipopt_options=TIGHT, parameters={"m": 2.0}, references={"ref": 0.0},
                         tracing=tracing)
    assert not compiled.nlp.transcription.symbolic_time
    sol = compiled.solve(parameters={"m": 3.0}, references={"ref": 0.5})
    fresh_problem = CartSwitch(m=3.0)
    fresh_problem.ref = 0.5
    fresh = P.solve(fresh_problem, ipopt_options=TIGHT, tracing=tracing)
    assert sol.objective == pytest.approx(fresh.objective, abs=1e-8)


def test_final_bounds_match_bounds_finaltime():
    compiled = P.compile(Cart(), ipopt_options=TIGHT)
    sol = compiled.solve(final_bounds=([1.0, 0.0], [1.0, 0.0]))
    fresh = P.solve(CartGoal(), ipopt_options=TIGHT)
    assert sol.objective == pytest.approx(fresh.objective, abs=1e-8)
    np.testing.assert_allclose(sol.x[-1], [1.0, 0.0], atol=1e-9)
    assert compiled.solve().x[-1][0] != pytest.approx(1.0, abs=1e-3)  # the next solve is free again


def test_warm_start_and_shift():
    compiled = P.compile(Cart(T=30), ipopt_options={"tol": 1e-9}, references={"ref": 0.0})
    cold = compiled.solve(references={"ref": 1.0})
    warm = compiled.solve(references={"ref": 1.0}, initial_guess=cold)
    assert warm.success and warm.iterations <= 2
    assert warm.objective == pytest.approx(cold.objective, abs=1e-8)
    shifted = compiled.shift(cold)
    np.testing.assert_allclose(shifted.z[:2], cold.x[1])  # the new start state is the old second one
    nxt = compiled.solve(x0=cold.x[1], references={"ref": 1.0}, initial_guess=shifted)
    fresh = compiled.solve(x0=cold.x[1], references={"ref": 1.0})
    assert nxt.success and nxt.iterations < fresh.iterations
    assert nxt.objective == pytest.approx(fresh.objective, abs=1e-7)
    assert compiled.solver_builds == 2  # one cold, one warm option set, whatever the number of solves


@pytest.mark.parametrize("strategy", [P.Homotopy(per_element=True), P.PerPair(delta=P.BarrierLinked())], ids=repr)
def test_complementarity_strategies_re_solve_without_rebuilding(strategy):
    compiled = P.compile(LCPTarget(), complementarity=strategy, parameters={"a": 1.0})
    first = compiled.solve()
    builds = compiled.solver_builds
    for a in (3.0, 1.0, 0.0):
        sol = compiled.solve(parameters={"a": a}, initial_guess=first)
        target = LCPTarget()
        target.a = a
        fresh = P.solve(target, complementarity=strategy)
        assert sol.success and fresh.success
        assert sol.objective == pytest.approx(fresh.objective, abs=1e-6)
        assert sol.u[0, 0, 0] == pytest.approx(a if a >= 2 else (a + 2) / 2, abs=1e-4)
    again = compiled.solve(parameters={"a": 3.0}, initial_guess=first)
    assert again.success and compiled.solver_builds <= builds + 2  # warm option sets, built once each
    n = compiled.solver_builds
    compiled.solve(parameters={"a": 0.5}, initial_guess=again)
    assert compiled.solver_builds == n


# ---- bad input ------------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def cart_compiled():
    return P.compile(Cart(), parameters={"m": 2.0}, references={"ref": 0.0})


@pytest.mark.parametrize("kwargs, match", [
    ({"parameters": {"mass": 1.0}}, r"parameters\['mass'\]: 'mass' is not a declared runtime parameter of Cart "
                                    r"\(declared: m\)"),
    ({"parameters": {"m": [1.0, 2.0]}}, r"parameters\['m'\] has shape \(2,\); expected \(\)"),
    ({"parameters": {"m": np.nan}}, r"parameters\['m'\] holds nan"),
    ({"references": {"ref": np.zeros((3, 2))}}, r"references\['ref'\] has shape \(3, 2\); expected \(T, K\)"),
    ({"references": {"ref": lambda t: np.inf}}, r"references\['ref'\] holds inf"),
    ({"references": {"x": 1.0}}, r"'x' is not a declared runtime reference"),
    ({"x0": [0.0]}, r"x0 has 1 entries .* expected n_d = 2"),
    ({"x0": [0.0, np.nan]}, r"x0\[1\] is nan"),
    ({"x0": [9.0, 0.0]}, r"x0\[0\] = 9.0 is outside bounds\(0\) \[-5.0, 5.0\]"),
    ({"final_bounds": ([1.0, 0.0], [0.0, 0.0])}, r"final_bounds: no value of x\[0\]"),
    ({"final_bounds": ([1.0, 0.0], [1.0, 0.0], [0.0, 0.0])}, r"final_bounds must be a pair"),
])
def test_bad_runtime_input_is_named(cart_compiled, kwargs, match):
    with pytest.raises(P.ProblemDefinitionError, match=match):
        cart_compiled.solve(**kwargs)


def test_bad_declarations_and_guesses():
    with pytest.raises(P.ProblemDefinitionError, match=r"parameters\['mass'\]: Cart has no attribute 'mass'"):
        P.compile(Cart(), parameters={"mass": 1.0})
    with pytest.raises(P.ProblemDefinitionError, match=r"Cart.objective is a method"):
        P.compile(Cart(), references={"objective": 1.0})
    with pytest.raises(P.ProblemDefinitionError, match=r"'m' is declared both"):
        P.compile(Cart(), parameters={"m": 1.0}, references={"m": 1.0})
    compiled = P.compile(Cart(T=10))
    other = P.solve(Cart(T=12))
    with pytest.raises(P.IncompatibleOptionsError, match=r"initial_guess.z is of length \d+; this compiled problem "
                                                         r"expects \d+ entries"):
        compiled.solve(initial_guess=other)
    with pytest.raises(P.ProblemDefinitionError, match=r"shift\(elements=10\)"):
        compiled.shift(compiled.solve(), elements=10)


def test_a_runtime_value_the_nlp_never_reads_is_refused():
    """A declared value no row or objective term reads (here: read by nothing) would make every re-solve with a new
    value silently solve the old problem, so compiling says so (obstacle geometry is read: test_compiled_obstacles)."""

    class Unread(Cart):
        offset = 0.0

    with pytest.raises(P.ProblemDefinitionError, match=r"runtime parameter 'offset': no row or objective term of "
                                                       r"Unread depends on it"):
        P.compile(Unread(T=10), parameters={"offset": 0.0})
    with pytest.raises(P.ProblemDefinitionError, match=r"runtime reference 'offset'"):
        P.compile(Unread(T=10), references={"offset": 0.0})


def test_a_compiled_problem_whose_object_changed_says_so():
    cart = Cart()
    compiled = P.compile(cart, parameters={"m": 2.0})
    cart.m = 3.0  # a declared runtime parameter: allowed, the solve uses the value passed (or the default)
    assert compiled.solve().success
    cart.c = 0.9
    with pytest.raises(P.StaleCompiledProblem, match=r"Cart.c changed after compile \(was 0.3, now 0.9\).*"
                                                     r"parameters=\{'c': ...\}"):
        compiled.solve()
    cart.c = 0.3
    cart.T = 25
    with pytest.raises(P.StaleCompiledProblem, match=r"get_info\(\) now returns T = 25, compiled with 20"):
        compiled.solve()


def test_a_class_attribute_changed_after_compile_says_so():
    """``self.a`` of LCPTarget reads a class attribute: changing it on the class (or shadowing it on the instance)
    changes the problem the compiled NLP no longer matches; a declared one is a runtime value."""

    class Target(LCPTarget):
        pass

    problem = Target()
    compiled = P.compile(problem)
    assert compiled.solve().success
    try:
        LCPTarget.a = 2.0  # through the MRO
        with pytest.raises(P.StaleCompiledProblem, match=r"Target.a \(a class attribute, on LCPTarget\) changed after "
                                                         r"compile \(was 1.0, now 2.0\)"):
            compiled.solve()
        LCPTarget.a = 1.0
        problem.a = 1.0  # the same value on the instance: nothing changed
        assert compiled.solve().success
        problem.a = 3.0
        with pytest.raises(P.StaleCompiledProblem, match=r"now 3.0"):
            compiled.solve()
        del problem.a
        declared = P.compile(Target(), parameters={"a": 1.0})
        LCPTarget.a = 2.0  # declared: the solve uses its runtime value
        sol = declared.solve(parameters={"a": 3.0})
        assert sol.success and sol.u[0, 0, 0] == pytest.approx(3.0, abs=1e-5)  # u* = a for a >= 2
    finally:
        LCPTarget.a = 1.0


def test_compiled_solve_starts_where_solve_starts():
    """The zero guess of the pushing example is replaced by the line to the goal; a compiled problem's cold solve
    starts there too (same start report, same iterates, same optimum) and a forced choice is honoured."""
    from pyrobocop.examples.pushing import PlanarPushing

    direct = P.solve(PlanarPushing(T=50))
    compiled = P.compile(PlanarPushing(T=50))
    again = compiled.solve()
    assert direct.report["initial_point"]["states"] == "linear"
    assert again.report["initial_point"] == direct.report["initial_point"]
    assert again.iterations == direct.iterations
    assert again.objective == pytest.approx(direct.objective, rel=1e-10)
    np.testing.assert_allclose(again.z, direct.z, atol=1e-8)
    forced = P.compile(PlanarPushing(T=50), initial_point=P.InitialPoint(states="user"))
    assert forced.start.states == "user"
    np.testing.assert_array_equal(forced.nlp.transcription.layout.guess(forced.start.guess), forced.nlp.z0)


def test_each_solve_sees_only_its_own_initial_state_and_final_bounds():
    """IPOPT's bound buffers are written in full only when the bounds change: an x0 or final bounds of one solve must
    not leak into the next solve that does not give them (a stale x0 would solve another problem as a success)."""
    cart = Cart()
    compiled = P.compile(cart, ipopt_options=TIGHT)
    own = compiled.solve()
    moved = compiled.solve(x0=[0.5, -0.2])
    np.testing.assert_allclose(moved.x[0], [0.5, -0.2])
    again = compiled.solve()
    np.testing.assert_allclose(again.x[0], own.x[0])
    assert again.objective == pytest.approx(own.objective, abs=1e-10)
    goal = compiled.solve(x0=[0.5, -0.2], final_bounds=([1.0, 0.0], [1.0, 0.0]))
    np.testing.assert_allclose(goal.x[-1], [1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(goal.x[0], [0.5, -0.2])
    free = compiled.solve(x0=[0.5, -0.2])
    assert free.objective == pytest.approx(moved.objective, abs=1e-10)
    assert compiled.solve().objective == pytest.approx(own.objective, abs=1e-10)
    with pytest.raises(ValueError):  # the NLP's own bounds are read-only: solvers write them once
        compiled.nlp.lbz[0] = 1.0
