"""Names, units and physical time: validation, where they end up, and physical time of a minimum-time problem."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop.results.solution import Solution
from pyrobocop.viz import plot_solution


class MinTimeIntegrator(pyrobocop.Problem):
    """ẋ = v, v̇ = u, |u| <= 1, from rest at 0 to rest at 1 in minimum time: t_f = 2 (bang-bang, switch at 1).

    Normalised grid τ ∈ [0, 1]; p = (t_f,); physical_time = τ·t_f.
    """

    T = 40

    def __init__(self, names=None, units=None):
        self.names, self.units = names, units

    def get_info(self):
        return 2, 0, 1, 1, 0, self.T, np.linspace(0, 1, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-10, -10, -np.inf, -np.inf, -1.0]), np.array([10, 10, np.inf, np.inf, 1.0])

    def bounds_finaltime(self):
        return np.array([1.0, 0.0]), np.array([1.0, 0.0])

    def initialcondition(self):
        return np.zeros(2)

    def bounds_params(self):
        return np.array([0.1]), np.array([10.0])

    def initialpoint_params(self):
        return np.array([1.0])

    def objective_mayer(self, x0, xf, params):
        return params[0][0]

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + params[0][0] * x[1]
        c[1] = -xdot[1] + params[0][0] * u[0]

    def get_variable_names(self):
        return self.names if self.names is not None else {"x": ["position", "velocity"], "u": ["force"],
                                                          "p": ["t_f"]}

    def get_variable_units(self):
        return self.units if self.units is not None else {"x": ["m", "m/s"], "u": ["N"], "p": ["s"]}

    def physical_time(self, t, params):
        return t * params[0]


def test_physical_time_of_minimum_time_problem(tmp_path):
    sol = pyrobocop.solve(MinTimeIntegrator(), ipopt_options={"tol": 1e-9}).raise_for_status()
    tf = sol.p[0]
    assert tf == pytest.approx(2.0, abs=2e-2)  # implicit Euler, 40 elements: O(h)
    assert sol.final_time == pytest.approx(tf, rel=1e-12)
    np.testing.assert_allclose(sol.physical_times, sol.times * tf, rtol=1e-12)
    np.testing.assert_allclose(sol.physical_collocation_times, sol.collocation_times * tf, rtol=1e-12)
    assert sol.names["x"] == ["position", "velocity"] and sol.units["p"] == ["s"]
    assert sol.label("x", 1) == "velocity [m/s]"
    assert "t_f = " in sol.summary() and "physical time" in sol.summary()
    loaded = Solution.load(sol.save(tmp_path / "s.npz"))
    np.testing.assert_array_equal(loaded.physical_times, sol.physical_times)
    assert loaded.names == sol.names and loaded.units == sol.units
    assert sol.metadata()["final_time"] == pytest.approx(tf)
    from pyrobocop.viz.plots import states_figure, variable_labels

    fig = states_figure(sol, variable_labels(sol)["x"])
    ax = fig.get_axes()[0]
    assert ax.get_title(loc="left") == "position [m]"
    assert ax.get_xlim()[1] == pytest.approx(tf, rel=0.05)  # seconds, not the normalised 1
    assert [p.name for p in plot_solution(sol, tmp_path)] == ["states.png", "controls.png"]


def test_labels_of_variables_use_names():
    from pyrobocop._solve import build

    layout = build(MinTimeIntegrator()).nlp.transcription.layout
    labels = [layout.label(i) for i in range(layout.n)]
    assert labels[0] == "position @ t0 (initialcondition)"
    assert "force @ element 0, point 1" in labels and labels[-1] == "t_f"


@pytest.mark.parametrize("names, units, message", [
    ({"x": ["a"]}, None, "get_variable_names()['x'] has 1 entries; expected differential states n_d = 2"),
    ({"x": ["a", "a"]}, None, "the name 'a' is used twice (x[0] and x[1])"),
    ({"x": ["a", "b"], "u": ["a"]}, None, "the name 'a' is used twice (x[0] and u[0])"),
    ({"z": ["a"]}, None, "get_variable_names() returned the keys ['z']"),
    ({"x": ["a", 3]}, None, "get_variable_names()['x'][1] is int 3; expected a str"),
    ({"x": "ab"}, None, "get_variable_names()['x'] is the string 'ab'"),
    (["a", "b"], None, "get_variable_names() returned list; expected a dict"),
    ({"x": ["a", " "]}, None, "get_variable_names(): x[1] has an empty name"),
    (None, {"p": ["s", "s"]}, "get_variable_units()['p'] has 2 entries; expected parameters n_p = 1"),
])
def test_bad_names(names, units, message):
    with pytest.raises(pyrobocop.ProblemDefinitionError) as err:
        pyrobocop.solve(MinTimeIntegrator(names, units))
    assert message in str(err.value)


class BadTime(MinTimeIntegrator):
    def __init__(self, fn):
        super().__init__()
        self.fn = fn

    def physical_time(self, t, params):
        return self.fn(t, params)


@pytest.mark.parametrize("fn, message", [
    (lambda t, p: t[:-1] * p[0], "returned shape (40,) for t of shape (41,)"),
    (lambda t, p: t * np.nan, "returned NaN or inf"),
    (lambda t, p: -t * p[0], "decreases between times[0] = 0.0"),
])
def test_bad_physical_time(fn, message):
    with pytest.raises(pyrobocop.ProblemDefinitionError) as err:
        pyrobocop.solve(BadTime(fn))
    assert "physical_time" in str(err.value) and message in str(err.value)


def test_solution_without_names_gets_defaults():
    class Plain(MinTimeIntegrator):
        get_variable_names = get_variable_units = physical_time = None

    sol = pyrobocop.solve(Plain(), ipopt_options={"max_iter": 3})
    assert sol.names["x"] == ["x[0]", "x[1]"] and sol.units["u"] == [""]
    np.testing.assert_array_equal(sol.physical_times, sol.times)


def test_collision_variables_are_labelled_apart(tmp_path):
    from pyrobocop.examples.registry import get_example

    example = get_example("car_obstacle")
    sol = pyrobocop.solve(example.factory(**example.coarse), example.scheme, **example.solve_kwargs)
    n_user_u = sol.u.shape[2] - sol.added["u"]
    assert sol.added["y"] + sol.added["u"] > 0
    assert all(n.startswith("collision ") for n in sol.names["y"][sol.y.shape[2] - sol.added["y"]:])
    assert not any(n.startswith("collision ") for n in sol.names["u"][:n_user_u])
    written = [p.name for p in plot_solution(sol, tmp_path)]
    assert written[-1] == "collision_variables.png"
    # one panel per kind of collision variable, one legend entry per appended column
    from pyrobocop.viz.plots import collision_figure

    n_y, n_u = sol.y.shape[2] - sol.added["y"], n_user_u
    labels = sol.names["y"][n_y:] + sol.names["u"][n_u:]
    fig = collision_figure(sol, np.concatenate([sol.y[:, :, n_y:], sol.u[:, :, n_u:]], axis=2), labels)
    kinds = {n.rpartition(": ")[2].partition("[")[0] for n in labels}
    assert sorted(ax.get_title(loc="left") for ax in fig.axes) == sorted(kinds)
    assert sum(len(ax.get_legend().get_texts()) for ax in fig.axes) == len(labels)


def test_mode_sequence_physical_time():
    from pyrobocop.modes.results import physical_time

    tau = np.array([0.0, 0.5, 1.0, 1.25, 2.0])
    np.testing.assert_allclose(physical_time(tau, np.array([2.0, 4.0])), [0.0, 1.0, 2.0, 3.0, 6.0])
