"""Generic plots: files written, figure contents, and matplotlib kept out of the core's imports."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import pyrobocop
from pyrobocop.viz import plot_solution
from pyrobocop.viz.plots import points_figure, states_figure, variable_labels


class BrakedCart(pyrobocop.Problem):
    """Push a cart from 0 to near 1; ``y0 = ½ v²`` (kinetic energy) is an algebraic variable. n_d=2, n_a=1, n_u=1."""

    def __init__(self, T: int = 10) -> None:
        self.T = T

    def get_info(self):
        return 2, 1, 1, 0, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return (np.array([-np.inf, -np.inf, -np.inf, -np.inf, 0.0, -2.0]),
                np.array([np.inf, np.inf, np.inf, np.inf, np.inf, 2.0]))

    def initialcondition(self):
        return np.zeros(2)

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - 1.0) ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + u[0]
        c[2] = -y[0] + 0.5 * x[1] ** 2


class Integrators(pyrobocop.Problem):
    """``n`` independent integrators ``ẋ_i = u`` driven to ``i/n``: many states, one control, no algebraic."""

    def __init__(self, n: int = 14, T: int = 6) -> None:
        self.n, self.T = n, T

    def get_info(self):
        return self.n, 0, 1, 0, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(2 * self.n + 1, -10.0), np.full(2 * self.n + 1, 10.0)

    def initialcondition(self):
        return np.zeros(self.n)

    def objective(self, t, x, xdot, y, u, params):
        return sum((x[i] - i / self.n) ** 2 for i in range(self.n)) + u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        for i in range(self.n):
            c[i] = -xdot[i] + u[0] * (i + 1) / self.n


@pytest.fixture(scope="module")
def cart() -> pyrobocop.Solution:
    return pyrobocop.solve(BrakedCart(), scheme=pyrobocop.Radau(1)).raise_for_status()


def _png_size(path) -> tuple[int, int]:
    with Image.open(path) as im:
        assert im.format == "PNG"
        return im.size


def test_plot_solution_writes_states_controls_algebraic(cart, tmp_path):
    labels = {"x": ["position [m]", "velocity [m/s]"], "u": ["force [N]"], "y": ["energy [J/kg]"]}
    paths = plot_solution(cart, tmp_path / "figs", labels=labels)
    assert [p.name for p in paths] == ["states.png", "controls.png", "algebraic.png"]
    for p in paths:
        w, h = _png_size(p)
        assert w > 300 and h > 200


def test_no_algebraic_figure_without_algebraic_variables(tmp_path):
    sol = pyrobocop.solve(Integrators(n=2), scheme=pyrobocop.Radau(1))
    assert [p.name for p in plot_solution(sol, tmp_path)] == ["states.png", "controls.png"]


def test_figure_contents_use_labels_time_axis_and_grid(cart):
    fig = states_figure(cart, ["position [m]", "velocity [m/s]"])
    axes = fig.get_axes()
    assert [ax.get_title(loc="left") for ax in axes] == ["position [m]", "velocity [m/s]"]
    assert axes[-1].get_xlabel() == "time [s]"
    assert all(ax.xaxis.get_gridlines()[0].get_visible() for ax in axes)
    assert fig.get_suptitle() == "States"  # the figure says what it shows; the class's name is no caption
    # Radau(1): no interior collocation points, so the line goes through the T+1 boundary values only.
    line = axes[0].get_lines()[0]
    np.testing.assert_allclose(line.get_xdata(), cart.times)
    np.testing.assert_allclose(line.get_ydata(), cart.x[:, 0])


def test_radau1_controls_are_steps_over_elements(cart):
    fig = points_figure(cart, cart.u, "controls", ["force [N]"])
    (ax,) = fig.get_axes()
    (steps,) = ax.patches  # one StepPatch from Axes.stairs
    np.testing.assert_allclose(steps.get_data().edges, cart.times)
    np.testing.assert_allclose(steps.get_data().values, cart.u[:, 0, 0])


@pytest.mark.parametrize("scheme", [pyrobocop.Radau(3), pyrobocop.Legendre(2), pyrobocop.ExplicitEuler()],
                         ids=repr)
def test_states_include_interior_collocation_points(scheme):
    sol = pyrobocop.solve(BrakedCart(T=5), scheme=scheme)
    line = states_figure(sol, variable_labels(sol)["x"]).get_axes()[0].get_lines()[0]
    t = np.asarray(line.get_xdata())
    assert np.all(np.diff(t) >= 0)
    interior = {"Radau": 2, "Legendre": 2, "ExplicitEuler": 0}[type(scheme).__name__]
    assert t.size == sol.times.size + interior * 5
    # Every plotted value is a boundary state or the collocation state at that time.
    for ti, xi in zip(t, line.get_ydata()):
        at_boundary = np.isclose(sol.times, ti)
        at_point = np.isclose(sol.collocation_times, ti)
        candidates = np.concatenate([sol.x[at_boundary, 0], sol.x_points[at_point][:, 0]])
        assert np.any(np.isclose(candidates, xi))


def test_many_states_share_at_most_twelve_panels(tmp_path):
    sol = pyrobocop.solve(Integrators(n=14), scheme=pyrobocop.Radau(1))
    fig = states_figure(sol, variable_labels(sol)["x"])
    axes = fig.get_axes()
    assert len(axes) == 7  # 14 states, two per panel
    assert sum(len([ln for ln in ax.get_lines() if not ln.get_label().startswith("_")]) for ax in axes) == 14


def test_labels_are_checked(cart):
    with pytest.raises(ValueError, match=r"labels\['x'\] has 1 entries; the solution has 2 states"):
        variable_labels(cart, {"x": ["only one"]})
    with pytest.raises(ValueError, match="expected some of"):
        variable_labels(cart, {"z": ["?"]})


def test_failed_solution_says_so_in_the_title():
    sol = pyrobocop.solve(BrakedCart(), ipopt_options={"max_iter": 1})
    assert not sol.success
    assert "FAILED" in states_figure(sol, variable_labels(sol)["x"]).get_suptitle()


def test_core_and_cli_do_not_import_matplotlib():
    code = ("import sys, pyrobocop, pyrobocop.viz, pyrobocop.cli.main; "
            "bad = [m for m in sys.modules if m.startswith('matplotlib')]; assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)
