"""The optional methods beyond the paper's protocol, each checked against an analytic optimum that depends on it."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop import ControlGrid, Conventions, PointBounds, PointConstraint

from .test_naming import MinTimeIntegrator

TOL = {"tol": 1e-10, "print_level": 0}


class Integrator(pyrobocop.Problem):
    """ẋ = u on [0, 1] with T elements; cost ∫ u² dt; x(t0) = 0 (override the optional methods per test)."""

    T = 10
    n_d = 1

    def get_info(self):
        return self.n_d, 0, self.n_d, 0, 0, self.T, np.linspace(0, 1, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(3 * self.n_d, -10.0), np.full(3 * self.n_d, 10.0)

    def initialcondition(self):
        return np.zeros(self.n_d)

    def objective(self, t, x, xdot, y, u, params):
        return sum(u[i] ** 2 for i in range(self.n_d))

    def constraint(self, c, t, x, xdot, y, u, params):
        for i in range(self.n_d):
            c[i] = -xdot[i] + u[i]


def solve(problem, scheme=None):
    return pyrobocop.solve(problem, scheme, ipopt_options=TOL).raise_for_status()


# ---- free initial state ------------------------------------------------------------------------------------------
class FreeStart(Integrator):
    """x(1) = 1, x(0) ∈ [lo, 5], cost ∫u² + x(0)²: u = 1 − x0, J = (1 − x0)² + x0², optimum x0 = max(1/2, lo)."""

    def __init__(self, lo=-5.0):
        self.lo = lo

    def bounds_initialcondition(self):
        return [self.lo], [5.0]

    def bounds_finaltime(self):
        return [1.0], [1.0]

    def objective_mayer(self, x0, xf, params):
        return x0[0][0] ** 2


@pytest.mark.parametrize("lo, x0", [(-5.0, 0.5), (0.7, 0.7)])
def test_free_initial_state(lo, x0):
    sol = solve(FreeStart(lo))
    assert sol.x[0, 0] == pytest.approx(x0, abs=1e-7)
    assert sol.objective == pytest.approx((1 - x0) ** 2 + x0**2, abs=1e-7)


# ---- boundary conditions -----------------------------------------------------------------------------------------
class Affine(FreeStart):
    """x(1) − 2 x(0) = 1 with x(0) free: u = 1 + x0, J = (1 + x0)² + x0² -> x0 = −1/2, J = 1/2."""

    def bounds_finaltime(self):
        return [-10.0], [10.0]

    def boundary_constraints(self, x0, xf, params):
        return [xf[0] - 2 * x0[0]]

    def bounds_boundary_constraints(self):
        return [1.0], [1.0]


def test_boundary_condition_linking_both_ends():
    sol = solve(Affine())
    assert sol.x[0, 0] == pytest.approx(-0.5, abs=1e-7)
    assert sol.objective == pytest.approx(0.5, abs=1e-7)


class ToCircle(Integrator):
    """2-D ẋ = u from (2, 0) to the unit circle |x(1)|² = 1: straight line to (1, 0), J = 1."""

    n_d = 2

    def initialcondition(self):
        return np.array([2.0, 0.0])

    def initialpoint(self, t):
        return np.array([2.0 - 0.1 * t, 0.1]), np.zeros(2), [], np.zeros(2)

    def boundary_constraints(self, x0, xf, params):
        return xf[0] ** 2 + xf[1] ** 2

    def bounds_boundary_constraints(self):
        return 1.0, 1.0


def test_boundary_condition_on_a_function_of_the_final_state():
    sol = solve(ToCircle())
    np.testing.assert_allclose(sol.x[-1], [1.0, 0.0], atol=1e-6)
    assert sol.objective == pytest.approx(1.0, abs=1e-7)


# ---- path constraints --------------------------------------------------------------------------------------------
class Climb(Integrator):
    """max ∫ x dt subject to u² <= 1 and x <= cap(t), as path constraints (no slack variables)."""

    def __init__(self, time_cap=False):
        self.time_cap = time_cap

    def objective(self, t, x, xdot, y, u, params):
        return -x[0]

    def path_constraints(self, t, x, xdot, y, u, params):
        return [u[0] ** 2, x[0] - (0.5 * t if self.time_cap else 0.3)]

    def bounds_path_constraints(self):
        return [-np.inf, -np.inf], [1.0, 0.0]


@pytest.mark.parametrize("time_cap, optimum", [(False, -(0.045 + 0.3 * 0.7)), (True, -0.25)])
def test_path_constraints(time_cap, optimum):
    sol = solve(Climb(time_cap), pyrobocop.Radau(3))
    assert sol.objective == pytest.approx(optimum, abs=1e-7)
    assert sol.stats.n_variables == 1 + 10 * (3 + 3)  # B_0, then per element 3 states and 3 controls: no slacks
    assert sol.stats.symbolic_time


def test_path_constraints_with_a_branch_on_t_trace_every_point():
    class Branchy(Climb):
        def path_constraints(self, t, x, xdot, y, u, params):
            cap = 0.3 if float(t) <= 0.5 else 0.4  # the cap steps up at t = 0.5: x climbs again until t = 0.6
            return [u[0] ** 2, x[0] - cap]

    sol = solve(Branchy(), pyrobocop.Radau(3))
    assert sol.objective == pytest.approx(-(0.045 + 0.3 * 0.2 + 0.035 + 0.4 * 0.4), abs=1e-7)


# ---- point constraints and per-point bounds ----------------------------------------------------------------------
class Via(Integrator):
    """x(0.5) = 1 (a point constraint at a chosen time) and x(1) = 0: u = ±2, J = 4."""

    def bounds_finaltime(self):
        return [0.0], [0.0]

    def get_point_constraints(self):
        return [PointConstraint(time=0.5, function=lambda x, xdot, y, u, p: x[0], lb=1.0, ub=1.0, name="via")]


def test_point_constraint_at_a_time():
    sol = solve(Via())
    assert sol.objective == pytest.approx(4.0, abs=1e-7)
    assert sol.x[5, 0] == pytest.approx(1.0, abs=1e-8)


class Pinned(Integrator):
    """x(1) = 1 with u = 2 on element 0 only (per-point bounds): J = 0.4 + 0.64/0.9."""

    def bounds_finaltime(self):
        return [1.0], [1.0]

    def get_point_constraints(self):
        inf = np.inf
        return [PointBounds(lb=[-inf, -inf, 2.0], ub=[inf, inf, 2.0], element=0, point=1, name="kick")]


def test_point_bounds_inside_one_element():
    sol = solve(Pinned())
    assert sol.objective == pytest.approx(0.4 + 0.64 / 0.9, abs=1e-7)
    assert sol.u[0, 0, 0] == pytest.approx(2.0)


# ---- control parameterisations -----------------------------------------------------------------------------------
class Track(Integrator):
    """min ∫ (u − r(t))² with a target r; the controls' parameterisation decides the optimum."""

    T = 8

    def __init__(self, grid, target):
        self.grid, self.target = grid, target

    def objective(self, t, x, xdot, y, u, params):
        return (u[0] - self.target(t)) ** 2

    def get_control_parameterisation(self):
        return self.grid


def test_piecewise_constant_controls_on_a_coarser_grid():
    # u constant on intervals of L = 0.25 tracking 2t: the mean on each interval, J = Σ L³/3 = L²/3
    sol = solve(Track(ControlGrid(piecewise_constant=[0], elements_per_interval=2), lambda t: 2 * t),
                pyrobocop.Radau(3))
    assert sol.objective == pytest.approx(0.25**2 / 3, abs=1e-8)
    u = sol.u[:, :, 0].reshape(4, -1)
    np.testing.assert_allclose(u, np.repeat([[0.25], [0.75], [1.25], [1.75]], 6, axis=1), atol=1e-7)


def _continuous_optimum(tau, T, target, rate):
    """Least squares for u's collocation polynomials (Lagrange values at the points) with continuity rows, by
    Radau quadrature; the reference the NLP must reproduce."""
    from pyrobocop.transcription.controls import _lagrange

    K, h = tau.size, 1.0 / T
    w = pyrobocop.Radau(K).coefficients.w
    W = np.diag(np.tile(w * h, T))
    r = np.array([target(h * (t + tk)) for t in range(T) for tk in tau])
    v1, d1 = _lagrange(tau, 1.0)
    v0, d0 = _lagrange(tau, 0.0)
    a, b = (d1, d0) if rate else (v1, v0)
    A = np.zeros((T - 1, T * K))
    for t in range(T - 1):
        A[t, t * K:(t + 1) * K] = a
        A[t, (t + 1) * K:(t + 2) * K] = -b
    KKT = np.block([[2 * W, A.T], [A, np.zeros((T - 1, T - 1))]])
    sol = np.linalg.solve(KKT, np.concatenate([2 * W @ r, np.zeros(T - 1)]))
    u = sol[: T * K]
    return float((u - r) @ W @ (u - r))


@pytest.mark.parametrize("K, rate", [(2, False), (3, False), (3, True)])
def test_control_continuity(K, rate):
    def target(t):  # a step for continuity, a kink for rate continuity: both fitted exactly without the rows
        return abs(t - 0.5) if rate else float(t > 0.5)
    grid = ControlGrid(rate_continuous=[0]) if rate else ControlGrid(continuous=[0])
    sol = solve(Track(grid, target), pyrobocop.Radau(K))
    tau = pyrobocop.Radau(K).coefficients.tau
    expected = _continuous_optimum(np.asarray(tau), 8, target, rate)
    assert expected > 1e-5  # without the rows the optimum is 0
    assert sol.objective == pytest.approx(expected, rel=1e-6)


def test_continuity_needs_two_points():
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match="K >= 2"):
        pyrobocop.solve(Track(ControlGrid(continuous=[0]), lambda t: t))


# ---- simpler shapes ----------------------------------------------------------------------------------------------
class ShortMinTime(MinTimeIntegrator):
    """The double integrator's minimum time (t_f = 2 in the limit) with flat arguments and bounds without xdot."""

    T = 20

    def get_conventions(self):
        return Conventions(flat_mayer=True, without_xdot=True)

    def bounds(self, t):
        return np.array([-10, -10, -1.0]), np.array([10, 10, 1.0])

    def initialpoint(self, t):
        return np.zeros(2), [], np.zeros(1)

    def objective_mayer(self, x0, xf, params):
        assert x0.shape == (2,) and params.shape == (1,)
        return params[0]


def test_simpler_shapes_give_the_original_layouts_optimum():
    class Original(MinTimeIntegrator):
        T = 20

    short, original = solve(ShortMinTime()), solve(Original())
    assert short.objective == pytest.approx(original.objective, rel=1e-9)
    assert short.objective == pytest.approx(2.0, abs=0.05)


# ---- bad input ---------------------------------------------------------------------------------------------------
def _raises(problem, *fragments):
    with pytest.raises((pyrobocop.ProblemDefinitionError, pyrobocop.IncompatibleOptionsError)) as err:
        pyrobocop.solve(problem)
    for f in fragments:
        assert f in str(err.value), str(err.value)


def test_bad_input_names_the_method():
    class A(FreeStart):
        def bounds_initialcondition(self):
            return [1.0, 2.0], [3.0, 4.0]
    _raises(A(), "bounds_initialcondition(): lb has length 2; expected 1")

    class B(FreeStart):
        def bounds_initialcondition(self):
            return [2.0], [1.0]
    _raises(B(), "bounds_initialcondition(): lower bound above upper bound for x[0]")

    class C(Affine):
        def bounds_boundary_constraints(self):
            return [1.0, 0.0], [1.0, 0.0]
    _raises(C(), "boundary_constraints(x0, xf, params) returned 1 values but bounds_boundary_constraints() gives 2")

    class D(Affine):
        def bounds_boundary_constraints(self):
            return [np.nan], [1.0]
    _raises(D(), "bounds_boundary_constraints(): NaN bound")

    class E(Integrator):
        def boundary_constraints(self, x0, xf, params):
            return [xf[0]]
    _raises(E(), "defines boundary_constraints() but not bounds_boundary_constraints()")

    class F(Via):
        def get_point_constraints(self):
            return [PointConstraint(time=1.5, function=lambda x, xdot, y, u, p: x[0])]
    _raises(F(), "get_point_constraints()[0]: time = 1.5 lies outside the horizon [0.0, 1.0]")

    class G(Via):
        def get_point_constraints(self):
            f = PointConstraint(time=0.5, function=lambda x, xdot, y, u, p: x[0], name="via")
            return [f, f]
    _raises(G(), "the name 'via' is used twice (entries 0 and 1)")

    class H(Pinned):
        def get_point_constraints(self):
            return [PointBounds(lb=[0.0], ub=[1.0], element=0, point=1)]
    _raises(H(), "get_point_constraints()[0] (lb, ub): lb has length 1; expected 3")

    class I(Pinned):  # noqa: E742 - the cases are lettered A, B, ...
        def get_point_constraints(self):
            return [PointBounds(lb=[0.0] * 3, ub=[1.0] * 3, element=0, point=4)]
    _raises(I(), "element 0, point 4 does not exist; expected element 0..9 and point 1..1")

    class J(Climb):
        def bounds_path_constraints(self):
            return [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]
    _raises(J(), "path_constraints(t, x, xdot, y, u, params) returned 2 values but bounds_path_constraints() gives 3")

    _raises(Track(ControlGrid(piecewise_constant=[0, 0]), lambda t: t), "piecewise_constant lists u[0] twice")
    _raises(Track(ControlGrid(continuous=[3]), lambda t: t), "continuous has the index 3; expected controls 0..0")
    _raises(Track(ControlGrid(piecewise_constant=[0], elements_per_interval=0), lambda t: t),
            "elements_per_interval = 0; expected an integer in 1..T = 8")
    _raises(Track("every 2", lambda t: t), "get_control_parameterisation() returned str")

    class K(ShortMinTime):
        def bounds(self, t):
            return np.zeros(4), np.ones(4)
    _raises(K(), "bounds(0) returned lb of length 4; expected 2*n_d + n_a + n_u = 5", "or n_d + n_a + n_u = 3")


def test_optional_methods_pass_through_collision_avoidance():
    """A point mass among one obstacle with a path constraint on its own control and a point constraint: the
    wrapper's appended variables are invisible to the user's functions."""
    from pyrobocop.examples.registry import get_example
    from pyrobocop.protocol.adapter import read_problem

    example = get_example("car_obstacle")
    problem = example.factory(**example.coarse)

    class Limited(type(problem)):
        def path_constraints(self, t, x, xdot, y, u, params):
            assert len(u) == self.n_u_user
            return [u[0]]

        def bounds_path_constraints(self):
            return [-0.5], [0.5]

    problem.n_u_user = read_problem(problem).n_u
    problem.__class__ = Limited
    sol = pyrobocop.solve(problem, example.scheme, **example.solve_kwargs).raise_for_status()
    assert np.max(np.abs(sol.u[:, :, 0])) == pytest.approx(0.5, abs=1e-6)  # 1.047 without the path constraint


def test_nan_in_a_path_constraint_is_named_at_the_initial_point():
    class Bad(Climb):
        def path_constraints(self, t, x, xdot, y, u, params):
            return [u[0] ** 2, np.sqrt(x[0] - 1.0)]  # x = 0 at the guess: NaN

    _raises(Bad(), "path_constraints row 1 @ element 0, point 1")


def test_pairs_are_labelled_with_the_variables_names():
    from pyrobocop.examples.pendulum_softwalls import PendulumSoftWalls
    from pyrobocop.protocol.adapter import read_problem

    spec = read_problem(PendulumSoftWalls(T=10))
    assert spec.pairs.label(0) == "pair 0 (λ_L ⊥ gap_L)"
