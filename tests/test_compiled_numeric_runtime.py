"""A runtime parameter read by ``bounds``, ``initialpoint``, ``initialcondition``, ``bounds_finaltime`` or
``bounds_params`` is followed by every re-solve (those methods are evaluated again with the solve's value), and what a
compiled NLP cannot follow is refused by name: each re-solve equals a fresh solve of the class with that value."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop as P
from tests.toys import Cart

TIGHT = {"tol": 1e-10}


class Limited(Cart):
    """The cart with its force limit ``umax`` read by ``bounds`` and by the objective (the issue's case), its start
    ``start`` read by ``initialcondition``, a goal ``goal`` read by ``bounds_finaltime`` (no overshoot) and
    ``initialpoint``."""

    def __init__(self, umax=3.0, start=0.0, goal=1.0, T=10):
        super().__init__(T=T)
        self.umax, self.start, self.goal = umax, start, goal

    def bounds(self, t):
        lb, ub = super().bounds(t)
        lb[-1], ub[-1] = -self.umax, self.umax
        return lb, ub

    def initialcondition(self):
        return np.array([self.start, 0.0])

    def initialpoint(self, t):
        return np.array([self.goal * t / self.T, 0.0]), np.zeros(2), [], np.zeros(1)

    def bounds_finaltime(self):
        return np.array([self.goal - 2.0, -np.inf]), np.array([self.goal + 0.05, np.inf])

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - self.goal) ** 2 + 0.1 * x[1] ** 2 + 0.01 * u[0] ** 2 / self.umax


def _fresh(**values):
    sol = P.solve(Limited(**values), ipopt_options=TIGHT)
    assert sol.success
    return sol


def test_a_limit_read_by_bounds_and_objective_follows_each_solve():
    """The issue's case: umax declared, read by the objective and by bounds; a re-solve with umax = 0.1 keeps
    |u| <= 0.1 (it gave 0.727) and equals the fresh solve, cold and warm, in any order."""
    compiled = P.compile(Limited(), parameters={"umax": 3.0}, ipopt_options=TIGHT)
    previous = None
    for umax in (0.1, 1.0, 0.1, 3.0, 0.4):
        sol = compiled.solve(parameters={"umax": umax}, initial_guess=previous)
        fresh = _fresh(umax=umax)
        assert sol.success and np.max(np.abs(sol.u)) <= umax * (1 + 1e-7) + 1e-8
        assert sol.objective == pytest.approx(fresh.objective, rel=1e-7, abs=1e-9)
        np.testing.assert_allclose(sol.u, fresh.u, atol=1e-6)
        previous = sol
    assert np.max(np.abs(compiled.solve(parameters={"umax": 0.1}).u)) == pytest.approx(0.1, abs=1e-7)
    lean = compiled.resolve(parameters={"umax": 0.2})
    assert lean.success and np.max(np.abs(lean.u)) <= 0.2 + 1e-8 and lean.max_violation < 1e-7


def test_start_goal_and_limit_together_follow_each_solve():
    compiled = P.compile(Limited(), parameters={"umax": 3.0, "start": 0.0, "goal": 1.0}, ipopt_options=TIGHT)
    for values in ({"umax": 0.5, "start": 0.2, "goal": 0.6}, {"umax": 2.0, "start": -0.3, "goal": 1.2}):
        sol = compiled.solve(parameters=values)
        fresh = _fresh(**values)
        assert sol.objective == pytest.approx(fresh.objective, rel=1e-7, abs=1e-9)
        np.testing.assert_allclose(sol.z, fresh.z, atol=1e-6)
        assert sol.x[0, 0] == pytest.approx(values["start"], abs=1e-12)
        assert sol.x[-1, 0] <= values["goal"] + 0.05 + 1e-8
    # a given x0 is checked against the bounds of the solve's own values
    assert compiled.solve(x0=[0.1, 0.0], parameters={"goal": 0.8}).success


def test_a_parameter_read_only_by_bounds_is_followed_not_refused():
    class OnlyBounds(Limited):
        def objective(self, t, x, xdot, y, u, params):
            return (x[0] - 1.0) ** 2 + 0.1 * x[1] ** 2 + 0.01 * u[0] ** 2

    compiled = P.compile(OnlyBounds(), parameters={"umax": 3.0}, ipopt_options=TIGHT)
    assert compiled.reread is not None and compiled.reread.methods == ("bounds",)
    for umax in (0.2, 0.7):
        sol = compiled.solve(parameters={"umax": umax})
        fresh = P.solve(OnlyBounds(umax=umax), ipopt_options=TIGHT)
        assert sol.objective == pytest.approx(fresh.objective, rel=1e-7)
        assert np.max(np.abs(sol.u)) <= umax * (1 + 1e-7) + 1e-8


def test_a_parameter_bound_read_by_bounds_params_is_followed():
    class Estimate(Cart):
        """The mass is the unknown p, bounded above by the declared ``heaviest``."""

        heaviest = 10.0

        def get_info(self):
            return 2, 0, 1, 1, 0, self.T, np.linspace(0.0, 2.0, self.T + 1), 0, 0

        def bounds_params(self):
            return np.array([0.1]), np.array([self.heaviest])

        def initialpoint_params(self):
            return np.array([0.5 * self.heaviest])

        def objective(self, t, x, xdot, y, u, params):
            return (x[0] - 1.0) ** 2 + (u[0] - 1.0) ** 2 - 0.1 * params[0] * self.heaviest / 10.0

        def constraint(self, c, t, x, xdot, y, u, params):
            c[0] = -xdot[0] + x[1]
            c[1] = -params[0] * xdot[1] + u[0] - self.c * x[1]

    compiled = P.compile(Estimate(T=8), parameters={"heaviest": 10.0}, ipopt_options=TIGHT)
    for heaviest in (0.5, 0.8):
        sol = compiled.solve(parameters={"heaviest": heaviest})
        fresh_problem = Estimate(T=8)
        fresh_problem.heaviest = heaviest
        fresh = P.solve(fresh_problem, ipopt_options=TIGHT)
        assert sol.p[0] == pytest.approx(heaviest, rel=1e-6)  # the unknown sits at its bound
        assert sol.objective == pytest.approx(fresh.objective, rel=1e-7)
        np.testing.assert_allclose(sol.p, fresh.p, atol=1e-6)


def test_a_limit_read_through_the_attribute_dict_is_followed():
    """``vars(self)["umax"]`` in ``bounds`` (a lookup the watch of attribute reads does not see) is found by
    evaluating ``bounds`` with another value: re-solves follow it; a reference read that way is refused."""

    class ByDict(Limited):
        def bounds(self, t):
            lb, ub = Cart.bounds(self, t)
            lb[-1], ub[-1] = -vars(self)["umax"], self.__dict__["umax"]
            return lb, ub

    compiled = P.compile(ByDict(), parameters={"umax": 3.0}, ipopt_options=TIGHT)
    assert compiled.reread is not None and "bounds" in compiled.reread.methods
    for umax in (0.1, 0.6):
        sol = compiled.solve(parameters={"umax": umax})
        fresh = P.solve(ByDict(umax=umax), ipopt_options=TIGHT)
        assert np.max(np.abs(sol.u)) <= umax * (1 + 1e-7) + 1e-8
        assert sol.objective == pytest.approx(fresh.objective, rel=1e-7, abs=1e-9)
    with pytest.raises(P.ProblemDefinitionError, match=r"ByDict.bounds\(\) reads the runtime reference 'umax'"):
        P.compile(ByDict(), references={"umax": 3.0})


def test_a_random_start_is_not_taken_for_a_read():
    """An ``initialpoint`` that differs between two calls (a random guess) does not depend on the declared
    reference: compiling does not refuse it, and a re-solve with another reference equals a fresh solve."""
    rng = np.random.default_rng(0)

    class Shaken(Cart):
        def initialpoint(self, t):
            return 1e-3 * rng.normal(size=2), np.zeros(2), [], np.zeros(1)

    compiled = P.compile(Shaken(T=10), references={"ref": 0.0}, ipopt_options=TIGHT)
    assert compiled.reread is None
    sol = compiled.solve(references={"ref": 0.5})
    target = Shaken(T=10)
    target.ref = 0.5
    assert sol.objective == pytest.approx(P.solve(target, ipopt_options=TIGHT).objective, rel=1e-7)


def test_what_cannot_be_followed_is_refused_by_name():
    with pytest.raises(P.ProblemDefinitionError, match=r"Limited.bounds\(\) reads the runtime reference 'umax': it "
                                                       r"gives one value per element"):
        P.compile(Limited(), references={"umax": 3.0})

    class Sized(Limited):
        def get_info(self):
            return 2, 0, 1, 0, 0, self.T + 0 * int(self.umax), np.linspace(0.0, 2.0, self.T + 1), 0, 0

    with pytest.raises(P.ProblemDefinitionError, match=r"Sized.get_info\(\) reads the runtime parameter 'umax'"):
        P.compile(Sized(), parameters={"umax": 3.0})

    class RateLimited(Limited):
        """umax also bounds xdot[1], which is a row of the NLP, not a variable bound."""

        def bounds(self, t):
            lb, ub = super().bounds(t)
            lb[3], ub[3] = -10 * self.umax, 10 * self.umax
            return lb, ub

    compiled = P.compile(RateLimited(), parameters={"umax": 3.0})
    assert compiled.solve(parameters={"umax": 3.0}).success
    with pytest.raises(P.ProblemDefinitionError, match=r"bounds\(0\) gives another lb for xdot with umax = 0.5 than "
                                                       r"when compiled"):
        compiled.solve(parameters={"umax": 0.5})


def test_a_problem_without_numeric_reads_rereads_nothing():
    compiled = P.compile(Cart(), parameters={"m": 2.0})
    assert compiled.reread is None


def test_a_controller_whose_limit_changes_between_steps_keeps_each_limit():
    """MPC with a changing force limit: each step's plan stays inside the limit of that step, warm-started from the
    plan made under the previous limit, and equals the cold fresh solve of the class with that limit."""
    from pyrobocop.mpc import MPCController, MPCOptions

    controller = MPCController(P.compile(Limited(), parameters={"umax": 3.0}, ipopt_options=TIGHT),
                               MPCOptions(max_iter=200), parameters={"umax": 3.0})
    x = np.zeros(2)
    for k, umax in enumerate((3.0, 0.3, 0.3, 1.0)):
        controller.parameters["umax"] = umax
        step = controller.step(x, 0.2 * k)
        plan = step.solution
        assert plan.success and not step.fallback
        assert np.max(np.abs(plan.u)) <= umax * (1 + 1e-7) + 1e-8
        here = Limited(umax=umax)
        here.initialcondition = lambda x=x: x  # the measured state as the class's own x(t0)
        fresh = P.solve(here, ipopt_options=TIGHT)
        assert plan.objective == pytest.approx(fresh.objective, rel=1e-6, abs=1e-9)  # a convex problem
        x = plan.x[1].copy()  # the plan's own next state
