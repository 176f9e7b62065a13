"""Collision pass: distance oracle, the rows of both formulations at hand-computed configurations, the wrapped
problem's sizes, protocol errors, 3-D objects, derivatives and the report."""

from __future__ import annotations

import logging

import casadi as ca
import numpy as np
import pytest
from scipy.optimize import minimize

import pyrobocop
from pyrobocop import CollisionOptions, MinimumDistance, SeparatingHyperplane
from pyrobocop.collision.shapes import box, square
from pyrobocop.errors import IncompatibleOptionsError, ProblemDefinitionError
from pyrobocop.examples.car import car_one_obstacle, car_two_obstacles
from pyrobocop.examples.pushing_obstacles import PushingObstacles
from pyrobocop.protocol import trace

R2 = np.sqrt(2.0)


# ---- toy problems ---------------------------------------------------------------------------------------------
class SlidingSquare:
    """A unit square (half-side 1) at (x, y), turned by θ, driven by velocity controls; a static diamond of
    circumradius √2 at (3, 0). No ``self.n_a`` attribute (quirk 14). n_d = 3, n_a = 0, n_u = 3."""

    def __init__(self, T=4, start=(0.0, 0.0, 0.0), goal=None):
        self.T, self.start, self.goal = T, np.asarray(start, float), goal

    def get_info(self):
        return 3, 0, 3, 0, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(9, -np.inf), np.full(9, np.inf)

    def bounds_finaltime(self):
        if self.goal is None:
            return np.full(3, -np.inf), np.full(3, np.inf)
        return np.asarray(self.goal, float), np.asarray(self.goal, float)

    def initialpoint(self, t):
        return self.start.copy(), np.zeros(3), [], np.zeros(3)

    def initialcondition(self):
        return self.start.copy()

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2 + u[2] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        for i in range(3):
            c[i] = -xdot[i] + u[i]

    def get_objects_info(self):
        return 2, [True, False], [4, 4]

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        if ind == 0:
            verts[:, :] = square((x[0], x[1]), 1.0, x[2])
        else:
            verts[:, :] = square((3.0, 0.0), 1.0, np.pi / 4)  # corners (3 ± √2, 0), (3, ±√2)


class SlidingSquareWithPairs(SlidingSquare):
    """The same with one user complementarity pair given as (n_cc, 1) index arrays (quirk 15)."""

    def get_info(self):
        return 3, 2, 3, 0, 1, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.r_[np.full(6, -np.inf), 0.0, 0.0, np.full(3, -np.inf)], np.full(11, np.inf)

    def initialpoint(self, t):
        return self.start.copy(), np.zeros(3), np.zeros(2), np.zeros(3)

    def constraint(self, c, t, x, xdot, y, u, params):
        super().constraint(c, t, x, xdot, y, u, params)
        c[3] = y[0] - y[1] - u[0]

    def get_complementarity_info(self):
        return np.array([[0]]), np.array([[0]]), np.array([[1]]), np.array([[0]])


def wrapped_rows(problem, options):
    """The wrapped problem and a numeric function (x, xdot, y, u) -> rows of its constraint (traced as in solve)."""
    w = pyrobocop.with_collision_avoidance(problem, options)
    n_d, n_a, n_u = w.get_info()[:3]
    X, XD, Y, U = ca.SX.sym("x", n_d), ca.SX.sym("xd", n_d), ca.SX.sym("y", n_a), ca.SX.sym("u", n_u)
    rows = trace.constraint_rows(w, 0.0, X, XD, Y, U, ca.SX(0, 1), n_d + n_a - w.get_info()[4])
    fn = ca.Function("rows", [X, XD, Y, U], [rows])
    return w, lambda x, xd, y, u: np.asarray(fn(x, xd, y, u)).ravel()


# ---- distance oracle --------------------------------------------------------------------------------------------
def test_distance_between_squares_and_diamond_is_hand_computed():
    V1, V2 = square((0, 0), 1.0)[:2].astype(float), square((3, 0), 1.0, np.pi / 4)[:2].astype(float)
    c = pyrobocop.polytope_distance(V1, V2)
    assert c.distance == pytest.approx(2 - R2, abs=1e-12)
    assert np.allclose(c.p, [1, 0]) and np.allclose(c.q, [3 - R2, 0])
    assert not c.overlap


def test_distance_3d_boxes_edge_to_edge_and_overlap():
    V1 = box((0, 0, 0), (1, 1, 1)).astype(float)
    V2 = box((3, 3, 0.5), (1, 1, 1)).astype(float)  # nearest: vertical edges at (1, 1) and (2, 2)
    assert pyrobocop.polytope_distance(V1, V2).distance == pytest.approx(R2, abs=1e-12)
    V3 = box((1.5, 0.5, 2.5), (1, 1, 1)).astype(float)  # face to face along z with x,y overlap: gap 0.5
    assert pyrobocop.polytope_distance(V1, V3).distance == pytest.approx(0.5, abs=1e-12)
    over = pyrobocop.polytope_distance(V1, box((0.5, 0, 0), (1, 1, 1)).astype(float))
    assert over.overlap and over.distance == 0.0


def test_distance_agrees_with_a_scipy_qp_on_random_polytopes():
    rng = np.random.default_rng(3)
    for _ in range(25):
        dim = int(rng.choice([2, 3]))
        n1, n2 = rng.integers(1, 6, 2)
        V1 = rng.normal(size=(dim, n1))
        V2 = rng.normal(size=(dim, n2)) + rng.uniform(0, 4) * rng.normal(size=(dim, 1))
        # squared: the QP's objective is d², and its square root would magnify SLSQP's 1e-12 on touching sets
        assert pyrobocop.polytope_distance(V1, V2).distance ** 2 == pytest.approx(qp_distance(V1, V2) ** 2, abs=1e-9)


# ---- the rows at hand-computed configurations --------------------------------------------------------------------
def kkt_point(margin, eps=1e-4):
    """The exact KKT point of the distance QP between the unit square at the origin and the diamond at (3, 0).

    Square corners (counter-clockwise from 45°): (1, 1), (−1, 1), (−1, −1), (1, −1); diamond corners: (3, √2),
    (3 − √2, 0), (3, −√2), (3 + √2, 0). Closest points p = (1, 0) (half of corners 0 and 3), q = (3 − √2, 0)."""
    a1 = np.array([0.5, 0, 0, 0.5])
    a2 = np.array([0, 1.0, 0, 0])
    w = np.array([1 - (3 - R2), 0.0])  # p − q
    V1 = np.array([[1, -1, -1, 1], [1, 1, -1, -1]], float)
    V2 = np.array([[3, 3 - R2, 3, 3 + R2], [R2, 0, -R2, 0]])
    l1 = -(V1.T @ w).min()
    l2 = (V2.T @ w).max()
    n1 = V1.T @ w + l1
    n2 = -(V2.T @ w) + l2
    s = np.sqrt(w @ w + eps) - np.sqrt(margin**2 + eps)
    return np.r_[a1, a2, n1, n2, s, l1, l2], (l1, l2, n1, n2)


def test_minimum_distance_rows_vanish_at_the_hand_computed_kkt_point():
    w, rows = wrapped_rows(SlidingSquare(), CollisionOptions(margin=0.1, formulation=MinimumDistance()))
    assert w.get_info()[1] == 19 and w.get_info()[4] == 8  # 2*4 + 2*4 + 3 variables, 4 + 4 pairs
    y, (l1, l2, n1, n2) = kkt_point(0.1)
    assert l1 == pytest.approx(2 - R2) and l2 == pytest.approx((3 - R2) * (R2 - 2))
    assert np.allclose(n1, [0, 2 * (2 - R2), 2 * (2 - R2), 0])  # zero exactly where α1 > 0
    x, u = np.zeros(3), np.array([0.3, -0.2, 0.1])
    r = rows(x, u, y, u)  # xdot = u: the user's rows vanish too
    assert r.shape == (3 + 11,)
    assert np.abs(r).max() < 1e-12
    # the complementarity pairs α_i ⊥ ν_i hold there
    var1, _, var2, _ = w.get_complementarity_info()
    assert np.abs(y[var1] * y[var2]).max() < 1e-12
    # the distance row measures sqrt(|w|^2 + eps) - sqrt(margin^2 + eps) - s
    y_far = y.copy()
    y_far[16] = 0.0  # s = 0: the row then equals the smoothed distance excess
    expect = np.sqrt((2 - R2) ** 2 + 1e-4) - np.sqrt(0.1**2 + 1e-4)
    assert rows(x, u, y_far, u)[3] == pytest.approx(expect, abs=1e-12)


def test_minimum_distance_rows_follow_the_state():
    """Moving the square by (dx, dy) shifts v1 and hence w, exactly as the row formula says."""
    w, rows = wrapped_rows(SlidingSquare(), CollisionOptions(margin=0.1, formulation=MinimumDistance()))
    y, _ = kkt_point(0.1)
    x = np.array([0.25, 0.0, 0.0])
    r = rows(x, np.zeros(3), y, np.zeros(3))
    w_new = np.array([1.25 - (3 - R2), 0.0])
    V1 = np.array([[1, -1, -1, 1], [1, 1, -1, -1]], float) + np.array([[0.25], [0.0]])
    assert r[3] == pytest.approx(np.sqrt(w_new @ w_new + 1e-4) - np.sqrt(0.01 + 1e-4) - y[16], abs=1e-12)
    assert np.allclose(r[4:8], V1.T @ w_new - y[8:12] + y[17], atol=1e-12)


def test_original_margin_row_is_the_originals_formula():
    """margin 0.02 with smoothing 1e-4: sqrt(|w|^2 + tol) - sqrt(5 tol) - s."""
    _, rows = wrapped_rows(SlidingSquare(), CollisionOptions(margin=0.02, formulation=MinimumDistance()))
    y, _ = kkt_point(0.02)
    y[16] = 0.0
    assert rows(np.zeros(3), np.zeros(3), y, np.zeros(3))[3] == pytest.approx(
        np.sqrt((2 - R2) ** 2 + 1e-4) - np.sqrt(5e-4), abs=1e-12)


def test_separating_hyperplane_rows_at_a_hand_computed_plane():
    w, rows = wrapped_rows(SlidingSquare(), CollisionOptions(margin=0.1, formulation=SeparatingHyperplane()))
    n_d, n_a, n_u, _, n_cc = w.get_info()[:5]
    assert (n_a, n_u, n_cc) == (9, 6, 0)  # slacks 4 + 4 + 1 in y; a (2-D) and b in u; no pairs
    b = 0.5 * (1 + 3 - R2)  # plane x = b half-way between the faces
    a = np.array([1.0, 0.0])
    V1 = np.array([[1, -1, -1, 1], [1, 1, -1, -1]], float)
    V2 = np.array([[3, 3 - R2, 3, 3 + R2], [R2, 0, -R2, 0]])
    s1 = b - 0.05 - V1.T @ a
    s2 = V2.T @ a - b - 0.05
    assert s1.min() >= 0 and s2.min() >= 0  # the gap 2 − √2 exceeds the margin 0.1
    y = np.r_[s1, s2, 0.0]
    u = np.r_[0.0, 0.0, 0.0, a, b]
    r = rows(np.zeros(3), np.zeros(3), y, u)
    assert np.abs(r).max() < 1e-12
    u_half = np.r_[0.0, 0.0, 0.0, 0.5 * a, b]  # |a| = 0.5: the norm slack takes 0.75
    assert rows(np.zeros(3), np.zeros(3), y, u_half)[-1] == pytest.approx(0.75)


def test_closest_point_guess_is_the_kkt_point():
    w = pyrobocop.with_collision_avoidance(SlidingSquare(start=(0.0, 0.0, 0.0)),
                                           CollisionOptions(margin=0.1, formulation=MinimumDistance()))
    y_guess = w.initialpoint(0)[2]
    assert np.allclose(y_guess, kkt_point(0.1)[0], atol=1e-9)
    z = pyrobocop.with_collision_avoidance(SlidingSquare(), CollisionOptions(guess="zero",
                                                                             formulation=MinimumDistance()))
    assert not np.any(z.initialpoint(0)[2])


# ---- wrapped sizes, as the reference gives them ------------------------------------------------------------------
@pytest.mark.parametrize("factory, n_a, n_cc", [(car_one_obstacle, 19, 8), (car_two_obstacles, 38, 16),
                                               (PushingObstacles, 42, 18)])
def test_wrapped_sizes_match_the_reference(factory, n_a, n_cc):
    w = pyrobocop.with_collision_avoidance(factory(T=4) if factory is not PushingObstacles else factory(T=4),
                                           CollisionOptions(formulation=MinimumDistance()))
    info = w.get_info()
    assert (info[1], info[4]) == (n_a, n_cc)
    lb, ub = w.bounds(0)
    assert lb.size == 2 * info[0] + info[1] + info[2]
    var1, bnd1, var2, bnd2 = w.get_complementarity_info()
    assert var1.size == n_cc and not bnd1.any() and not bnd2.any()


def test_user_pairs_come_first_and_column_index_arrays_are_accepted():
    w = pyrobocop.with_collision_avoidance(SlidingSquareWithPairs(), CollisionOptions(formulation=MinimumDistance()))
    var1, _, var2, _ = w.get_complementarity_info()
    assert (var1[0], var2[0]) == (0, 1)
    assert var1[1] == 2 and var2[1] == 2 + 8  # α1[0] ⊥ ν1[0] of the first block (after the user's 2 y)


def test_planar_problems_use_a_2d_normal_and_3d_ones_a_3d_normal():
    assert pyrobocop.with_collision_avoidance(SlidingSquare()).objects.dim == 2
    assert pyrobocop.with_collision_avoidance(Drone3D(T=4)).objects.dim == 3


# ---- errors -------------------------------------------------------------------------------------------------------
class Broken(SlidingSquare):
    def __init__(self, info=None, vertices=None, **kw):
        super().__init__(**kw)
        self._info, self._vertices = info, vertices

    def get_objects_info(self):
        return self._info if self._info is not None else super().get_objects_info()

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        if self._vertices is None:
            return super().get_object_vertices(verts, ind, x, xdot, y, u)
        return self._vertices(verts, ind, x)


@pytest.mark.parametrize("kwargs, match", [
    (dict(info=(2, [True], [4, 4])), r"object_dynamic with 1 entries; expected one per object \(2\)"),
    (dict(info=(2, [True, False], [4, 0])), r"n_vertices = \[4, 0\]"),
    (dict(info=(2, [False, False], [4, 4])), r"declares object 0 static, but get_object_vertices"),
    (dict(vertices=lambda verts, ind, x: np.zeros((3, 3))), r"returned an array of shape \(3, 3\); expected \(3, 4\)"),
    (dict(vertices=lambda verts, ind, x: verts.fill(np.nan)), r"NaN or inf vertices|residual must be finite|NaN"),
    (dict(vertices=lambda verts, ind, x: None), r"left verts untouched .* in place"),
])
def test_bad_object_definitions_are_named(kwargs, match):
    with pytest.raises(ProblemDefinitionError, match=match):
        pyrobocop.with_collision_avoidance(Broken(**kwargs))


def test_collision_options_need_objects_and_valid_values():
    from tests.toys import DoubleIntegratorLQR

    with pytest.raises(IncompatibleOptionsError, match="declares no objects"):
        pyrobocop.solve(DoubleIntegratorLQR(T=4), collision=CollisionOptions())
    with pytest.raises(IncompatibleOptionsError, match="margin must be finite and >= 0"):
        CollisionOptions(margin=-1.0)
    with pytest.raises(IncompatibleOptionsError, match="guess"):
        CollisionOptions(guess="random")
    with pytest.raises(IncompatibleOptionsError, match="expected CollisionOptions"):
        pyrobocop.solve(SlidingSquare(), collision="tight")


def test_a_pinned_goal_closer_than_the_margin_is_reported(caplog):
    with caplog.at_level(logging.WARNING, logger="pyrobocop"):
        pyrobocop.with_collision_avoidance(SlidingSquare(goal=(0.55, 0.0, 0.0)), CollisionOptions(margin=0.1))
    assert "the problem is infeasible" in caplog.text and "0.0357864" in caplog.text


# ---- 3-D, solve, report, derivatives ------------------------------------------------------------------------------
class Drone3D:
    """A cube of half-side 0.2 flown by velocity commands from (−2, 0, 0) to (2, 0, 0) past a static box
    (half-sizes 0.5, 0.5, 2) at the origin: it must go round it sideways (z is blocked by the tall box)."""

    def __init__(self, T=20):
        self.T = T

    def get_info(self):
        return 3, 0, 3, 0, 0, self.T, np.linspace(0.0, 2.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.r_[np.full(6, -np.inf), -5 * np.ones(3)], np.r_[np.full(6, np.inf), 5 * np.ones(3)]

    def bounds_finaltime(self):
        return np.array([2.0, 0, 0]), np.array([2.0, 0, 0])

    def initialpoint(self, t):
        return np.array([-2.0 + 4.0 * t / self.T, 0.1, 0.0]), np.zeros(3), [], np.zeros(3)

    def initialcondition(self):
        return np.array([-2.0, 0.0, 0.0])

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2 + u[2] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        for i in range(3):
            c[i] = -xdot[i] + u[i]

    def get_objects_info(self):
        return 2, [False, True], [8, 8]

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        verts[:, :] = box((0, 0, 0), (0.5, 0.5, 2.0)) if ind == 0 else box((x[0], x[1], x[2]), (0.2, 0.2, 0.2))


def qp_distance(V1, V2):
    """Distance by a scipy SLSQP QP over the two simplices (independent of the library's NNLS oracle)."""
    n1, n2 = V1.shape[1], V2.shape[1]

    def f(z):
        d = V1 @ z[:n1] - V2 @ z[n1:]
        return d @ d

    cons = [{"type": "eq", "fun": lambda z: z[:n1].sum() - 1}, {"type": "eq", "fun": lambda z: z[n1:].sum() - 1}]
    z0 = np.r_[np.full(n1, 1 / n1), np.full(n2, 1 / n2)]
    res = minimize(f, z0, method="SLSQP", bounds=[(0, 1)] * (n1 + n2), constraints=cons,
                   options={"ftol": 1e-16, "maxiter": 500})
    return float(np.sqrt(max(res.fun, 0.0)))


@pytest.mark.parametrize("formulation", [SeparatingHyperplane(), MinimumDistance()])
def test_3d_box_goes_round_the_obstacle(formulation):
    problem = Drone3D(T=12)
    kwargs = {} if isinstance(formulation, SeparatingHyperplane) else {
        "complementarity": pyrobocop.PerPair(delta=pyrobocop.BarrierLinked())}
    sol = pyrobocop.solve(problem, collision=CollisionOptions(margin=0.05, formulation=formulation), **kwargs)
    assert sol.success, sol.status
    tol = 1e-6 if isinstance(formulation, SeparatingHyperplane) else 1e-3
    for t in range(problem.T):
        x = sol.x_points[t, 0]
        V_box = box((0, 0, 0), (0.5, 0.5, 2.0)).astype(float)
        V_drone = box(x, (0.2, 0.2, 0.2)).astype(float)
        assert qp_distance(V_box, V_drone) >= 0.05 - tol
    assert abs(sol.x[problem.T // 2, 1]) > 0.5  # went round sideways
    assert sol.report["collision"]["min_distance"] >= 0.05 - tol


def test_report_is_in_the_solution_and_survives_save_and_load(tmp_path):
    sol = pyrobocop.solve(car_one_obstacle(T=20, dt=0.25))
    assert sol.success
    rep = sol.report["collision"]
    assert rep["formulation"] == "SeparatingHyperplane" and rep["margin"] == 0.02
    assert set(rep["distance"]) == {"obstacle 0–car"} and len(rep["distance"]["obstacle 0–car"]) == 20
    d = pyrobocop.collision_distances(sol, car_one_obstacle(T=20, dt=0.25))
    assert d.distances.shape == (20, 1, 1)
    assert d.min_distance == pytest.approx(rep["min_distance"]) and d.min_distance >= 0.02 - 1e-6
    assert "obstacle 0–car @ element" in d.worst()
    back = pyrobocop.Solution.load(sol.save(tmp_path / "car"))
    assert back.report["collision"]["min_distance"] == pytest.approx(rep["min_distance"])
    assert sol.problem == "CarObstacles"


@pytest.mark.parametrize("formulation", [SeparatingHyperplane(), MinimumDistance()])
def test_derivatives_of_the_collision_rows(formulation):
    cc = None if isinstance(formulation, SeparatingHyperplane) else pyrobocop.PerPair(delta=1e-4)
    check = pyrobocop.check_derivatives(car_one_obstacle(T=3, dt=0.5), complementarity=cc,
                                        collision=CollisionOptions(formulation=formulation))
    assert check.ok(1e-5), str(check)
