"""The transcribed NLP against hand-derived formulas, its size, and the core's behaviours."""

import casadi as ca
import numpy as np
import pytest

import pyrobocop
from pyrobocop import Legendre, Radau, Status
from pyrobocop.nlp.problem import build_nlp
from pyrobocop.protocol.adapter import read_problem
from pyrobocop.transcription.assemble import transcribe

from .toys import DoubleIntegratorLQR, MinTimeDoubleIntegrator


class Tiny:
    """x' = -a x^2 + u on two elements of different widths; integrand x^2 + u^2 + t."""

    times = np.array([0.0, 0.4, 1.0])

    def get_info(self):
        return 1, 0, 1, 0, 0, 2, self.times, 0, 0

    def bounds(self, t):
        return np.array([-5.0, -np.inf, -2.0]), np.array([5.0, np.inf, 2.0])

    def initialpoint(self, t):
        return np.array([0.3]), np.zeros(1), [], np.array([0.1])

    def initialcondition(self):
        return np.array([0.5])

    def objective(self, t, x, xdot, y, u, params):
        return x[0] ** 2 + u[0] ** 2 + t

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] - 0.7 * x[0] ** 2 + u[0]


def _evaluate(problem, scheme, z):
    tr = transcribe(read_problem(problem), scheme)
    nlp = build_nlp(tr)
    f, g = ca.Function("fg", [nlp.z], [nlp.f, nlp.g])(z)
    return tr, float(f), np.asarray(g).ravel()


def test_radau2_residuals_match_the_hand_formula():
    """Radau-2: nodes 1/3, 1; D = [[-2, 2], [1.5, -4.5], [0.5, 2.5]]; weights 3/4, 1/4."""
    z = np.random.default_rng(1).uniform(-1, 1, 9)
    tr, f, g = _evaluate(Tiny(), Radau(2), z)
    # z = (B0, [S, U1, U2, B1], [S, U1, U2, B2]) for Radau-2: one interior state per element
    B0, (s1, u11, u12, B1), (s2, u21, u22, B2) = z[0], z[1:5], z[5:9]
    D = np.array([[-2.0, 2.0], [1.5, -4.5], [0.5, 2.5]])
    expected_g, expected_f = [], 0.0
    for (t0, h), start, s, (ua, ub), end in (((0.0, 0.4), B0, s1, (u11, u12), B1),
                                             ((0.4, 0.6), B1, s2, (u21, u22), B2)):
        X = np.array([start, s, end])
        for k, (tau, w, u) in enumerate(((1 / 3, 0.75, ua), (1.0, 0.25, ub))):
            x, xdot = X[k + 1], X @ D[:, k] / h
            expected_g.append(-xdot - 0.7 * x**2 + u)
            expected_f += h * w * (x**2 + u**2 + t0 + h * tau)
    np.testing.assert_allclose(g, expected_g, rtol=1e-13, atol=1e-13)
    assert f == pytest.approx(expected_f, rel=1e-13)
    assert tr.layout.n == 9  # n_d + T*((K-1) n_d + K n_u + n_d) = 1 + 2*(1 + 2 + 1)


def test_legendre1_has_midpoint_rows_and_continuity():
    """Legendre-1: x_mid free, xdot = 2(x_mid - x_start)/h, x_end = 2 x_mid - x_start."""
    z = np.random.default_rng(2).uniform(-1, 1, 7)
    tr, f, g = _evaluate(Tiny(), Legendre(1), z)
    B0, (s1, u1, B1), (s2, u2, B2) = z[0], z[1:4], z[4:7]
    dae = [-(2 * (s1 - B0) / 0.4) - 0.7 * s1**2 + u1, -(2 * (s2 - B1) / 0.6) - 0.7 * s2**2 + u2]
    continuity = [2 * s1 - B0 - B1, 2 * s2 - B1 - B2]
    np.testing.assert_allclose(g, dae + continuity, atol=1e-13)
    assert f == pytest.approx(0.4 * (s1**2 + u1**2 + 0.2) + 0.6 * (s2**2 + u2**2 + 0.7), rel=1e-13)


def test_layout_sizes_follow_the_formulas():
    spec = read_problem(DoubleIntegratorLQR(T=10))
    for scheme, n_e in ((Radau(1), 1 + 2), (Radau(3), 3 + 2 * 2 + 2), (Legendre(2), 2 + 2 * 2 + 2)):
        tr = transcribe(spec, scheme)
        K = scheme.degree
        assert tr.layout.n == 2 + 10 * n_e
        rows = 10 * K * 2 + (0 if scheme.shares_end_state else 10 * 2)
        assert build_nlp(tr).g.shape[0] == rows


def test_finite_xdot_bounds_act_like_the_equivalent_control_bound():
    """With x2' = u, bounding xdot[1] by 0.25 is the same as bounding u by 0.25."""

    class XdotBounded(DoubleIntegratorLQR):
        def bounds(self, t):
            return np.array([-9, -9, -9, -0.25, -9.0]), np.array([9, 9, 9, 0.25, 9.0])

    class UBounded(DoubleIntegratorLQR):
        def bounds(self, t):
            return np.array([-9, -9, -np.inf, -np.inf, -0.25]), np.array([9, 9, np.inf, np.inf, 0.25])

    a = pyrobocop.solve(XdotBounded(T=30), Radau(2), ipopt_options={"tol": 1e-10})
    b = pyrobocop.solve(UBounded(T=30), Radau(2), ipopt_options={"tol": 1e-10})
    assert a.success and b.success
    assert np.max(np.abs(b.u)) == pytest.approx(0.25, abs=1e-6)  # the bound is active
    assert a.objective == pytest.approx(b.objective, rel=1e-8)
    assert np.max(np.abs(a.xdot[:, :, 1])) <= 0.25 + 1e-7


class Switching:
    """x' = u + d(t), d = +1 for t <= 1 and -1 after, written with a Python branch on the float time."""

    def __init__(self, T=20, branch=True):
        self.T, self.branch = T, branch

    def get_info(self):
        return 1, 0, 1, 0, 0, self.T, np.linspace(0.0, 2.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-9.0, -np.inf, -9.0]), np.array([9.0, np.inf, 9.0])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), [], np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - 1.0) ** 2 + u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        if self.branch:
            d = 1.0 if t <= 1.0 else -1.0
        else:
            d = ca.if_else(t <= 1.0, 1.0, -1.0)
        c[0] = -xdot[0] + u[0] + d


def test_branches_on_float_time_fall_back_to_per_point_tracing():
    branched = pyrobocop.solve(Switching(branch=True))
    symbolic = pyrobocop.solve(Switching(branch=False))
    assert not branched.stats.symbolic_time and symbolic.stats.symbolic_time
    assert branched.success and symbolic.success
    assert branched.objective == pytest.approx(symbolic.objective, rel=1e-10)


def test_returning_constraint_variant_gives_the_same_optimum():
    class Returning(DoubleIntegratorLQR):
        def constraint(self, t, x, xdot, y, u, params):
            return np.array([-xdot[0] + x[1], -xdot[1] + u[0]])

    class Adapter(Returning):
        def constraint(self, c, t, x, xdot, y, u, params):
            return Returning.constraint(self, t, x, xdot, y, u, params)

    a = pyrobocop.solve(Adapter())
    b = pyrobocop.solve(DoubleIntegratorLQR())
    assert a.objective == pytest.approx(b.objective, rel=1e-12)


def test_mayer_receives_x0_and_xf_columns():
    seen = {}

    class Probe(DoubleIntegratorLQR):
        def objective_mayer(self, x0, xf, params):
            seen["shapes"] = (x0.shape, xf.shape, params)
            return 3.0 * x0[0, 0] + super().objective_mayer(x0, xf, params)

    a = pyrobocop.solve(Probe())
    b = pyrobocop.solve(DoubleIntegratorLQR())
    assert seen["shapes"] == ((2, 1), (2, 1), [])
    assert a.objective == pytest.approx(b.objective + 3.0 * 1.0, rel=1e-9)


def test_failed_solve_returns_last_iterate_and_names_violations():
    class Unreachable(MinTimeDoubleIntegrator):
        def bounds_params(self):
            return np.array([0.5]), np.array([1.0])  # 1 s is not enough to travel 1 with |u| <= 1

    sol = pyrobocop.solve(Unreachable(T=20))
    assert not sol.success
    assert sol.status in (Status.INFEASIBLE_PROBLEM_DETECTED, Status.RESTORATION_FAILED)
    assert sol.x.shape == (21, 2) and np.all(np.isfinite(sol.x))
    assert sol.violations and sol.max_violation > 1e-3
    assert any("@ element" in v.label for v in sol.violations)
    with pytest.raises(pyrobocop.SolveFailed, match=sol.status.name):
        sol.raise_for_status()


def test_iteration_limit_is_a_status_not_an_exception():
    sol = pyrobocop.solve(MinTimeDoubleIntegrator(T=20), Radau(3), ipopt_options={"max_iter": 2})
    assert sol.status is Status.MAXIMUM_ITERATIONS_EXCEEDED and not sol.success
    assert sol.iterations == 2 and np.all(np.isfinite(sol.x))


def test_solution_shapes_and_times():
    sol = pyrobocop.solve(DoubleIntegratorLQR(T=8), Radau(3))
    assert sol.x.shape == (9, 2) and sol.xdot.shape == (8, 3, 2) and sol.u.shape == (8, 3, 1)
    assert sol.y.shape == (8, 3, 0) and sol.p.shape == (0,)
    np.testing.assert_allclose(sol.x[0], [1.0, -0.5])
    np.testing.assert_allclose(sol.collocation_times[:, -1], sol.times[1:])
    np.testing.assert_allclose(sol.x_points[:, -1], sol.x[1:])
    np.testing.assert_allclose(sol.xdot[:, :, 0], sol.x_points[:, :, 1], atol=1e-7)  # x1' = x2 holds
    assert sol.complementarity_residual == 0.0


def test_save_and_load_round_trip(tmp_path):
    sol = pyrobocop.solve(MinTimeDoubleIntegrator(T=10))
    back = pyrobocop.Solution.load(sol.save(tmp_path / "s.npz"))
    assert back.status is sol.status and back.objective == sol.objective and back.iterations == sol.iterations
    for name in ("x", "xdot", "u", "p", "times", "collocation_times", "lam_g"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sol, name))
    assert back.stats.wall_solve_s == sol.stats.wall_solve_s


def test_warm_start_from_a_solution_converges_quickly():
    cold = pyrobocop.solve(MinTimeDoubleIntegrator(T=30))
    warm = pyrobocop.solve(MinTimeDoubleIntegrator(T=30), initial_guess=cold,
                           ipopt_options={"mu_init": 1e-6, "warm_start_bound_push": 1e-9,
                                          "warm_start_mult_bound_push": 1e-9})
    assert warm.success and warm.iterations < cold.iterations / 2
    assert warm.objective == pytest.approx(cold.objective, rel=1e-8)


@pytest.mark.parametrize("scheme", [Radau(1), Radau(3), Legendre(2), pyrobocop.ExplicitEuler()], ids=repr)
def test_derivatives_match_finite_differences(scheme):
    check = pyrobocop.check_derivatives(Tiny(), scheme)
    assert check.ok(1e-6), str(check)
    assert "@" in check.jacobian_worst


def test_derivative_check_reports_a_disagreement_by_name():
    """A step in the residual at the guess: AD says 0, finite differences see the jump, and the check says where."""

    class Step(Tiny):
        def initialpoint(self, t):
            return np.array([0.3]), np.zeros(1), [], np.array([0.0])

        def initialcondition(self):
            return np.array([0.3])

        def constraint(self, c, t, x, xdot, y, u, params):
            c[0] = -xdot[0] + ca.if_else(x[0] >= 0.3, 1.0, 0.0) + u[0]

    check = pyrobocop.check_derivatives(Step(), Radau(1), perturbation=0.0)
    assert not check.ok()
    assert check.jacobian_error > 0.5  # relative: |ad - fd| / max(1, |fd|) with fd = 1/(2 step)
    assert check.jacobian_worst.startswith("d[constraint row 0 @ element")
    assert "x[0] @ end of element" in check.jacobian_worst
