"""Obstacle geometry as a runtime value: a compiled re-solve with moved obstacles is a fresh solve with the obstacles
there (same optimum, same trajectory), without re-tracing or rebuilding, and its collision report measures against
the moved obstacles."""

import numpy as np
import pytest

import pyrobocop as P
from pyrobocop.collision.shapes import square
from pyrobocop.examples.car import car_one_obstacle, car_two_obstacles

TIGHT = {"tol": 1e-10}
MARGIN = 0.02


class PointBelowObstacle:
    """A point x in R^2, x' = u, from (0, 0), pulled towards g = (0.2, 1.1) just inside the bottom face of a square
    obstacle of half-side 0.5 centred at ``obstacle`` (read only by get_object_vertices): min ∫ |x - g|² + 0.01 |u|²
    dt over 2 s. While g is nearest the bottom face, the point ends resting on it: x(tf) = (0.2, c_y - 0.5 - margin)
    (the x_1 error decays like exp(-t / 0.1))."""

    GOAL = (0.2, 1.1)
    HALF = 0.5

    def __init__(self, obstacle=(0.3, 1.5), T=20, tf=2.0):
        self.obstacle = np.asarray(obstacle, dtype=float)
        self.T, self.tf = T, tf
        self.vertex_calls = self.constraint_calls = 0

    def get_info(self):
        return 2, 0, 2, 0, 0, self.T, np.linspace(0.0, self.tf, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(6, -np.inf), np.full(6, np.inf)

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), [], np.zeros(2)

    def initialcondition(self):
        return np.zeros(2)

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - self.GOAL[0]) ** 2 + (x[1] - self.GOAL[1]) ** 2 + 0.01 * (u[0] ** 2 + u[1] ** 2)

    def constraint(self, c, t, x, xdot, y, u, params):
        self.constraint_calls += 1
        c[0] = xdot[0] - u[0]
        c[1] = xdot[1] - u[1]

    def get_objects_info(self):
        return 2, [True, False], [1, 4]

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        self.vertex_calls += 1
        if ind == 0:
            verts[0, 0], verts[1, 0] = x[0], x[1]
        else:
            verts[:, :] = square(self.obstacle, self.HALF)


def resting_point(obstacle):
    return np.array([PointBelowObstacle.GOAL[0], obstacle[1] - PointBelowObstacle.HALF - MARGIN])


def distance_to_square(points, centre, half=PointBelowObstacle.HALF):
    """Euclidean distance of each point (n, 2) to the axis-aligned square (hand formula)."""
    d = np.maximum(np.abs(points - np.asarray(centre)) - half, 0.0)
    return np.hypot(d[:, 0], d[:, 1])


def test_a_moved_obstacle_is_the_fresh_solve_with_the_obstacle_there_and_nothing_is_rebuilt():
    point = PointBelowObstacle()
    compiled = P.compile(point, parameters={"obstacle": point.obstacle.copy()}, ipopt_options=TIGHT)
    calls = (point.vertex_calls, point.constraint_calls)
    first = compiled.solve()
    np.testing.assert_allclose(first.x[-1], resting_point(point.obstacle), atol=1e-6)
    for moved in ([0.1, 1.3], [0.4, 1.45]):
        sol = compiled.solve(parameters={"obstacle": moved})
        fresh = P.solve(PointBelowObstacle(obstacle=moved), ipopt_options=TIGHT)
        assert sol.success and fresh.success
        assert sol.objective == pytest.approx(fresh.objective, abs=1e-8)
        np.testing.assert_allclose(sol.z, fresh.z, atol=1e-8)
        np.testing.assert_allclose(sol.x[-1], resting_point(moved), atol=1e-6)
        # the report measures against the moved obstacle: the distance is the margin (the row is active) and is
        # the hand formula's at every point; against the compiled obstacle it would be something else
        report = sol.report["collision"]
        hand = distance_to_square(sol.x_points.reshape(-1, 2), moved)
        np.testing.assert_allclose(report["distance"]["object 0–object 1"], hand, atol=1e-9)
        assert report["min_distance"] == pytest.approx(MARGIN, abs=1e-6)
        assert distance_to_square(sol.x_points.reshape(-1, 2), point.obstacle).min() > MARGIN + 0.04
    assert (point.vertex_calls, point.constraint_calls) == calls  # no re-trace
    assert compiled.solver_builds == 1  # no new solver
    assert np.array_equal(point.obstacle, [0.3, 1.5])  # the object keeps its own value


def test_a_moving_obstacle_as_a_reference():
    """Declared as a reference, the obstacle can move along the horizon; the point follows the bottom face, which
    rises with it (c_y(t) = 1.3 + 0.1 t), and rests on it at the end."""
    point = PointBelowObstacle()
    compiled = P.compile(point, references={"obstacle": point.obstacle.copy()}, ipopt_options=TIGHT)
    constant = compiled.solve(references={"obstacle": [0.1, 1.3]})
    fresh = P.solve(PointBelowObstacle(obstacle=(0.1, 1.3)), ipopt_options=TIGHT)
    np.testing.assert_allclose(constant.z, fresh.z, atol=1e-8)
    rising = compiled.solve(references={"obstacle": lambda t: np.array([0.1, 1.3 + 0.1 * t])})
    assert rising.success
    np.testing.assert_allclose(rising.x[-1], resting_point([0.1, 1.3 + 0.1 * point.tf]), atol=1e-6)
    centres = np.stack([np.full(compiled.collocation_times.size, 0.1), 1.3 + 0.1 * compiled.collocation_times.ravel()],
                       axis=1)
    hand = np.hypot(*np.maximum(np.abs(rising.x_points.reshape(-1, 2) - centres) - 0.5, 0.0).T)
    np.testing.assert_allclose(rising.report["collision"]["distance"]["object 0–object 1"], hand, atol=1e-9)
    assert compiled.solver_builds == 1


def test_a_warm_start_from_the_old_obstacle_reaches_the_new_optimum():
    point = PointBelowObstacle()
    compiled = P.compile(point, parameters={"obstacle": point.obstacle.copy()}, ipopt_options=TIGHT)
    old = compiled.solve()
    warm = compiled.solve(parameters={"obstacle": [0.1, 1.3]}, initial_guess=old)
    fresh = P.solve(PointBelowObstacle(obstacle=(0.1, 1.3)), ipopt_options=TIGHT)
    assert warm.success and warm.objective == pytest.approx(fresh.objective, abs=1e-7)
    np.testing.assert_allclose(warm.x, fresh.x, atol=1e-6)


def test_the_cold_start_follows_the_moved_obstacle():
    """Without an initial guess a re-solve starts from the compiled state guess with the collision variables
    computed for its own obstacles: the z a fresh solve with the obstacle there starts from."""
    point = PointBelowObstacle()
    compiled = P.compile(point, parameters={"obstacle": point.obstacle.copy()})
    moved = np.array([0.1, 1.3])
    runtime = compiled.runtime.values({"obstacle": moved})
    fresh = P.compile(PointBelowObstacle(obstacle=moved))
    np.testing.assert_array_equal(compiled._cold_start(runtime), fresh._z_start)
    assert not np.array_equal(compiled._cold_start(runtime), compiled._z_start)
    np.testing.assert_array_equal(compiled._cold_start(compiled.runtime.values()), compiled._z_start)


def test_the_car_drives_around_moved_obstacles_as_a_fresh_solve_does():
    car = car_one_obstacle(T=20, dt=0.25)
    compiled = P.compile(car, parameters={"obstacles": car.obstacles})
    for moved in ([[2.0, 1.6]], [[1.7, 2.2]]):
        sol = compiled.solve(parameters={"obstacles": moved})
        other = car_one_obstacle(T=20, dt=0.25)
        other.obstacles = np.array(moved)
        fresh = P.solve(other)
        assert sol.success and fresh.success
        assert sol.objective == pytest.approx(fresh.objective, abs=1e-6)
        np.testing.assert_allclose(sol.x, fresh.x, atol=1e-6)
        assert sol.report["collision"]["min_distance"] == pytest.approx(fresh.report["collision"]["min_distance"],
                                                                         abs=1e-9)
    assert compiled.solver_builds == 1


def test_bad_obstacle_values_are_named():
    point = PointBelowObstacle()
    compiled = P.compile(point, parameters={"obstacle": point.obstacle.copy()})
    with pytest.raises(P.ProblemDefinitionError, match=r"parameters\['obstacle'\] has shape \(3,\); expected \(2,\)"):
        compiled.solve(parameters={"obstacle": [0.1, 1.3, 0.0]})
    with pytest.raises(P.ProblemDefinitionError, match=r"parameters\['obstacle'\] holds nan \(flat entry 1\)"):
        compiled.solve(parameters={"obstacle": [0.1, np.nan]})
    with pytest.raises(P.ProblemDefinitionError, match=r"parameters\['obstacles'\]: 'obstacles' is not a declared"):
        compiled.solve(parameters={"obstacles": [0.1, 1.3]})
    with pytest.raises(P.ProblemDefinitionError, match=r"parameters\['obstacle'\] \(the default\) holds inf"):
        P.compile(point, parameters={"obstacle": [np.inf, 1.0]})
    assert compiled.solver_builds == 0


@pytest.mark.parametrize("formulation", [P.SeparatingHyperplane(), P.MinimumDistance()])
def test_two_moved_obstacles_of_the_car_with_either_formulation(formulation):
    car = car_two_obstacles(T=30)
    options = P.CollisionOptions(formulation=formulation)
    compiled = P.compile(car, collision=options, parameters={"obstacles": car.obstacles})
    moved = car.obstacles + [[0.1, -0.05], [0.1, 0.05]]  # the gap shifted right and widened
    sol = compiled.solve(parameters={"obstacles": moved})
    other = car_two_obstacles(T=30)
    other.obstacles = moved
    fresh = P.solve(other, collision=options)
    assert sol.success and fresh.success
    assert sol.objective == pytest.approx(fresh.objective, abs=1e-6)
    np.testing.assert_allclose(sol.x, fresh.x, atol=1e-5)
    assert sol.report["collision"]["min_distance"] == pytest.approx(fresh.report["collision"]["min_distance"],
                                                                     abs=1e-7)
    builds = compiled.solver_builds
    assert compiled.solve(parameters={"obstacles": moved}).objective == pytest.approx(sol.objective, abs=1e-9)
    assert compiled.solver_builds == builds  # the reformulation's solvers are reused too
