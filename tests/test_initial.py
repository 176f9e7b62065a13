"""The starting point (``pyrobocop.transcription.initial``): candidates, the measured choice, and the optima the
defaults reach on the original's model classes (``original=True``)."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop import IncompatibleOptionsError, InitialPoint
from pyrobocop._solve import build, choose_initial_point
from pyrobocop.collision.report import collision_distances
from pyrobocop.examples.car import car_one_obstacle, car_two_obstacles
from pyrobocop.examples.pushing import PlanarPushing
from pyrobocop.protocol.adapter import read_problem
from pyrobocop.transcription.initial import state_candidates


def test_xdot_candidate_has_the_class_xdot_guess_as_its_derivative():
    problem = car_one_obstacle(original=True, T=10)
    spec = read_problem(problem)
    x = state_candidates(spec)["xdot"]
    h = np.diff(spec.times)
    # implicit Euler: xdot at element t is (x_{t+1} - x_t) / h_t with x_0 = x(t0) and row t holding x_{t+1}
    states = np.vstack([spec.x_init, x[: spec.T]])
    np.testing.assert_allclose(np.diff(states, axis=0) / h[:, None], spec.guess[: spec.T, 4:8], atol=1e-12)


def test_linear_candidate_joins_the_initial_condition_and_the_final_box():
    spec = read_problem(PlanarPushing(T=20))
    x = state_candidates(spec)["linear"]
    times = spec.times
    np.testing.assert_allclose(x[:, 2], np.pi * np.append(times[1:], times[-1]) / times[-1], atol=1e-12)
    np.testing.assert_allclose(x[spec.T - 1], [0, 0, np.pi, 0], atol=1e-12)
    np.testing.assert_allclose(x[:, [0, 1, 3]], 0.0)


def test_measured_infeasibility_matches_the_hand_formula():
    """Zero guess, θ pinned to π at t_f: the only violated rows are the last element's θ dynamics (π/h) and its
    θ-rate bound (π/h − 5); on the line every element's θ row is off by π/t_f: norm π/t_f·√T."""
    T, h = 50, 0.2
    choice = choose_initial_point(build(PlanarPushing(T=T)), None)
    assert choice.states == "linear"
    assert choice.infeasibility["user"] == pytest.approx(np.hypot(np.pi / h, np.pi / h - 5), rel=1e-9)
    assert choice.infeasibility["linear"] == pytest.approx(np.pi / 10 * np.sqrt(T), rel=1e-9)


def test_user_guess_is_kept_when_no_candidate_is_clearly_better():
    built = build(car_one_obstacle())
    choice = choose_initial_point(built, None)
    assert choice.states == "user"
    assert min(choice.infeasibility.values()) * 2 > choice.infeasibility["user"]
    # the user's rows (with the collision variables at its closest points) are exactly the class's initial point
    np.testing.assert_array_equal(built.nlp.transcription.layout.guess(choice.guess), built.nlp.z0)
    forced = choose_initial_point(built, InitialPoint(states="linear"))
    assert forced.states == "linear" and forced.infeasibility == {}


@pytest.mark.parametrize("bad", [dict(states="zeros"), dict(keep_ratio=0.5), dict(keep_ratio=np.inf)])
def test_bad_options_are_named(bad):
    with pytest.raises(IncompatibleOptionsError, match="InitialPoint"):
        InitialPoint(**bad)


def test_initial_point_must_be_an_object():
    with pytest.raises(IncompatibleOptionsError, match="initial_point='linear'"):
        pyrobocop.solve(PlanarPushing(T=10), initial_point="linear")


def test_car_two_obstacles_original_class_reaches_the_best_optimum():
    """The original's class (compass kinematics, index-as-time guess) with the defaults: 16.2183 through the gap,
    every distance ≥ the margin; from the class's own guess the hyperplanes lock a detour (242.55)."""
    problem = car_two_obstacles(original=True)
    sol = pyrobocop.solve(problem)
    sol.raise_for_status()
    assert sol.report["initial_point"]["states"] == "linear"
    assert sol.objective == pytest.approx(16.218327, abs=1e-5)
    assert collision_distances(sol, pyrobocop.with_collision_avoidance(problem)).min_distance >= 0.02 - 1e-6
    assert sol.iterations <= 100
    user = pyrobocop.solve(problem, initial_point=InitialPoint(states="user"))
    assert user.objective > 200  # the locked detour: the reason the default does not start there


def test_pushing_original_class_reaches_the_original_optimum_in_fewer_iterations():
    sol = pyrobocop.solve(PlanarPushing(original=True))
    sol.raise_for_status()
    assert sol.complementarity_residual <= 1e-6
    assert sol.objective <= 10.6046837
    assert sol.iterations <= 163


def test_car_one_obstacle_original_class_within_the_original_optimum():
    sol = pyrobocop.solve(car_one_obstacle(original=True))
    sol.raise_for_status()
    assert sol.objective <= 35.2541 * 1.001
    assert sol.report["collision"]["min_distance"] >= 0.02 - 1e-6


def test_mode_sequence_original_class_same_durations_fewer_iterations():
    from pyrobocop.examples.mode_sequence import HybridPlanarPusher

    sol = pyrobocop.solve(HybridPlanarPusher(200, original=True))
    sol.raise_for_status()
    assert sol.objective == pytest.approx(12.8835519, rel=1e-6)
    np.testing.assert_allclose(sol.p, [12.3262, 0.55736], rtol=1e-4)
    assert sol.iterations <= 86


def test_a_collision_free_class_guess_is_kept():
    """Zero guess of the obstacle pushing scenario: the slider at the origin is clear of both obstacles, so its
    guess is kept although the line to the goal is ten times less infeasible (that line passes an obstacle)."""
    from pyrobocop.examples.pushing_obstacles import PushingObstacles

    built = build(PushingObstacles(T=40))
    assert built.problem.keeps_clear(built.problem.spec.guess)
    choice = choose_initial_point(built, None)
    assert choice.states == "user"
    assert choice.infeasibility["linear"] * 2 < choice.infeasibility["user"]
    assert not built.problem.keeps_clear(_user_rows(built, "linear"))


def _user_rows(built, name):
    spec = built.problem.spec
    rows = spec.guess.copy()
    rows[:, : spec.n_d] = state_candidates(spec)[name]
    return rows
