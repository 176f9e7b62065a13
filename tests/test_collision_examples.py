"""Verification of the collision examples: at every collocation point of the solution, the distance between every
pair of polytopes, computed independently (vertices from the problem's own ``get_object_vertices`` on floats;
intersection by a scipy LP, distance by exhaustive segment–segment distances; nothing from the NLP's variables),
is at least the margin up to ``TOL``. Plus the figures and the original's quirks.

Stated tolerance: ``TOL = 1e-6`` for the default ``SeparatingHyperplane`` formulation (its rows are exact and IPOPT
meets them to about 1e-8 at tol 1e-6).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from PIL import Image
from scipy.optimize import linprog

import pyrobocop
from pyrobocop.examples.registry import all_examples

TOL = 1e-6
NAMES = ["car_obstacle", "car_two_obstacles", "pushing_obstacles", "pushing_obstacles_mintime",
         "pushing_obstacles_paper_b", "pushing_obstacles_paper_b_text"]
EXAMPLES = all_examples()


def vertices(problem, ind, x, xdot, y, u):
    n = problem.get_objects_info()[2][ind]
    verts = np.zeros((3, n), dtype=object)
    problem.get_object_vertices(verts, ind, x, xdot, y, u)
    return np.asarray(verts, dtype=float)[:2]


def _point_segment(p, a, b):
    ab = b - a
    t = 0.0 if not ab.any() else float(np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + t * ab)))


def polygon_distance(P, Q):
    """Distance between the convex hulls of the 2-D point sets P, Q (columns): 0 when an LP finds a common point,
    else the smallest distance between segments joining two vertices of each (hull edges are among them)."""
    n1, n2 = P.shape[1], Q.shape[1]
    A_eq = np.vstack([np.hstack([P, -Q]), np.r_[np.ones(n1), np.zeros(n2)], np.r_[np.zeros(n1), np.ones(n2)]])
    lp = linprog(np.zeros(n1 + n2), A_eq=A_eq, b_eq=np.r_[0.0, 0.0, 1.0, 1.0], bounds=(0, None), method="highs")
    if lp.status == 0:
        return 0.0
    best = np.inf
    for i, j in itertools.combinations_with_replacement(range(n1), 2):
        for k, m in itertools.combinations_with_replacement(range(n2), 2):
            a, b, c, d = P[:, i], P[:, j], Q[:, k], Q[:, m]
            best = min(best, _point_segment(a, c, d), _point_segment(b, c, d), _point_segment(c, a, b),
                       _point_segment(d, a, b))
    return best


def independent_distances(solution, problem):
    n_objects, dynamic, _ = problem.get_objects_info()
    n_a, n_u = problem.get_info()[1:3]
    pairs = [(i, j) for i in range(n_objects) for j in range(i + 1, n_objects) if dynamic[i] or dynamic[j]]
    T, K = solution.collocation_times.shape
    out = np.zeros((T, K, len(pairs)))
    for t, k in itertools.product(range(T), range(K)):
        point = (solution.x_points[t, k], solution.xdot[t, k], solution.y[t, k, :n_a], solution.u[t, k, :n_u])
        for p, (i, j) in enumerate(pairs):
            out[t, k, p] = polygon_distance(vertices(problem, i, *point), vertices(problem, j, *point))
    return out


@pytest.fixture(scope="module")
def solved():
    cache = {}

    def get(name):
        if name not in cache:
            ex = EXAMPLES[name]
            problem = ex.factory(**dict(ex.coarse))
            cache[name] = problem, pyrobocop.solve(problem, ex.scheme, ipopt_options=dict(ex.ipopt_options),
                                                   **dict(ex.solve_kwargs))
        return cache[name]

    return get


def test_the_oracle_itself():
    sq = np.array([[1, -1, -1, 1], [1, 1, -1, -1]], float)
    assert polygon_distance(sq, sq + np.array([[3.0], [0.0]])) == pytest.approx(1.0)
    assert polygon_distance(sq, sq + np.array([[3.0], [3.0]])) == pytest.approx(np.sqrt(2.0))
    assert polygon_distance(sq, sq + 0.5) == 0.0


@pytest.mark.parametrize("name", NAMES)
def test_every_pair_keeps_the_margin_at_every_point(name, solved):
    problem, sol = solved(name)
    assert sol.success, sol.status
    margin = sol.report["collision"]["margin"]
    d = independent_distances(sol, problem)
    t, k, p = np.unravel_index(int(np.argmin(d)), d.shape)
    assert d.min() >= margin - TOL, f"{name}: distance {d.min():.3g} < margin {margin} at element {t}"
    # the library's own diagnostics agree with the independent computation
    assert np.allclose(pyrobocop.collision_distances(sol, problem).distances, d, atol=1e-9)
    # and the margin is reached (every example is built so that an obstacle matters)
    assert d.min() <= margin + 0.05


def test_the_minimum_time_scenarios_reach_their_goal(solved):
    for name in ("pushing_obstacles_mintime", "pushing_obstacles_paper_b", "pushing_obstacles_paper_b_text"):
        problem, sol = solved(name)
        assert np.allclose(sol.x[-1, :3], problem.goal, atol=1e-6)
        assert 1.0 < sol.p[0] < 100.0


def test_collision_figures_and_gif_are_written(solved, tmp_path):
    problem, sol = solved("car_obstacle")
    assert {p.name for p in EXAMPLES["car_obstacle"].plots(sol, problem, tmp_path / "png")} == {
        "collision_path.png", "collision_distances.png"}  # the animation only when asked for
    written = EXAMPLES["car_obstacle"].plots(sol, problem, tmp_path, gif=True)
    assert {"collision_path.png", "collision_distances.png", "collision.gif"} <= {p.name for p in written}
    gif = Image.open(tmp_path / "collision.gif")
    assert 10 < gif.n_frames <= 40


def test_pushing_obstacle_plots_include_the_contact_figure(solved, tmp_path):
    problem, sol = solved("pushing_obstacles_paper_b_text")
    written = EXAMPLES["pushing_obstacles_paper_b_text"].plots(sol, problem, tmp_path, gif=True)
    assert {p.name for p in written} == {"pushing_path.png", "pushing_contact.png", "pushing.gif",
                                         "collision_distances.png"}
    assert all(p.stat().st_size > 1000 for p in written)


def test_original_switch_rotates_the_slider_the_other_way():
    from pyrobocop.examples.pushing_obstacles import PushingObstacles

    x = np.array([0.0, 0.0, 0.3, 0.0])
    z = (np.zeros(4), np.zeros(4), np.zeros(2))
    right = vertices(PushingObstacles(T=4), 1, x, *z)
    wrong = vertices(PushingObstacles(T=4, original=True), 1, x, *z)
    d = np.sqrt(2) * 0.045
    assert np.allclose(right[:, 0], [d * np.cos(np.pi / 4 + 0.3), d * np.sin(np.pi / 4 + 0.3)])  # +θ
    assert np.allclose(wrong[:, 0], [d * np.cos(np.pi / 4 - 0.3), d * np.sin(np.pi / 4 - 0.3)])  # −θ ⚑


def test_car_conventions_describe_the_same_motion():
    """original=True (compass heading, −θ vertices, index-as-time guess) and the default (θ from the x axis,
    +θ) reach the same optimum: the original's two car quirks amount to a change of angle convention."""
    from pyrobocop.examples.car import car_one_obstacle

    a = pyrobocop.solve(car_one_obstacle(T=20, dt=0.25))
    sol_b = pyrobocop.solve(car_one_obstacle(T=20, dt=0.25, original=True))
    assert a.success and sol_b.success
    assert a.objective == pytest.approx(sol_b.objective, rel=1e-6)
    assert np.allclose(a.x[-1, :2], sol_b.x[-1, :2])
