"""Infeasibility diagnosis: problems built infeasible for a known reason, each with its expected minimal
conflicting set; a feasible problem costs one elastic solve."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pyrobocop
from pyrobocop import DiagnoseOptions, PointConstraint
from pyrobocop.collision.shapes import square
from pyrobocop.errors import IncompatibleOptionsError


class Swing:
    """θ'' = u on [0, 1] s from rest, |u| <= umax, θ(t_f) = goal: reachable iff goal <= umax/2 (bang-bang reaches
    umax * (1/2)^2 * ... the reachable set of θ(1) is [-umax/2, umax/2] for the exact dynamics)."""

    def __init__(self, goal=10.0, umax=1.0, T=20):
        self.goal, self.umax, self.T = goal, umax, T

    def get_info(self):
        return 2, 0, 1, 0, 0, self.T, np.linspace(0, 1, self.T + 1), 0, 0

    def bounds(self, t):
        inf = np.inf
        return np.r_[-inf, -inf, -inf, -inf, -self.umax], np.r_[inf, inf, inf, inf, self.umax]

    def bounds_finaltime(self):
        return np.r_[self.goal, -np.inf], np.r_[self.goal, np.inf]

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), [], np.zeros(1)

    def initialcondition(self):
        return np.zeros(2)

    def objective(self, t, x, xdot, y, u, p):
        return u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, p):
        c[0] = xdot[0] - x[1]
        c[1] = xdot[1] - u[0]

    def get_variable_names(self):
        return {"x": ["θ", "ω"], "u": ["torque"]}

    def get_variable_units(self):
        return {"x": ["rad", "rad/s"], "u": ["N m"]}


class TwoPointConstraints(Swing):
    """θ(0.5) >= 1 ("high") and θ(0.5) <= -1 ("low") with no bound on the torque or the final state."""

    def __init__(self):
        super().__init__(goal=0.0, umax=np.inf)

    def bounds_finaltime(self):
        return np.full(2, -np.inf), np.full(2, np.inf)

    def get_point_constraints(self):
        return [PointConstraint(time=0.5, function=lambda x, xd, y, u, p: x[0], lb=1.0, ub=np.inf, name="high"),
                PointConstraint(time=0.5, function=lambda x, xd, y, u, p: x[0], lb=-np.inf, ub=-1.0, name="low")]


class SquareToGoal:
    """A unit square driven by velocity controls from (0, 0) to a goal inside a static diamond at (3, 0)."""

    def __init__(self, goal=(3.0, 0.0), T=10):
        self.goal, self.T = np.asarray(goal, float), T

    def get_info(self):
        return 2, 0, 2, 0, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(6, -np.inf), np.full(6, np.inf)

    def bounds_finaltime(self):
        return self.goal.copy(), self.goal.copy()

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), [], np.zeros(2)

    def initialcondition(self):
        return np.zeros(2)

    def objective(self, t, x, xdot, y, u, p):
        return u[0] ** 2 + u[1] ** 2

    def constraint(self, c, t, x, xdot, y, u, p):
        c[0] = -xdot[0] + u[0]
        c[1] = -xdot[1] + u[1]

    def get_variable_names(self):
        return {"x": ["px", "py"]}

    def get_variable_units(self):
        return {"x": ["m", "m"]}

    def get_objects_info(self):
        return 2, [True, False], [4, 4]

    def get_object_vertices(self, verts, ind, x, xdot, y, u):
        if ind == 0:
            verts[:, :] = square((x[0], x[1]), 0.5, 0.0)
        else:
            verts[:, :] = square((3.0, 0.0), 1.0, np.pi / 4)


class NoComplementarySolution:
    """0 <= λ ⊥ gap >= 0 with gap = 1 + u² (a row) and a path constraint λ >= 1: every λ·gap >= 1."""

    T = 6

    def get_info(self):
        return 1, 2, 1, 0, 1, self.T, np.linspace(0, 1, self.T + 1), 0, 0

    def bounds(self, t):
        inf = np.inf
        return np.r_[-inf, -inf, 0.0, 0.0, -inf], np.r_[inf, inf, inf, inf, inf]

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.ones(2), np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, p):
        return u[0] ** 2 + x[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, p):
        c[0] = xdot[0] - u[0] + y[0]
        c[1] = y[1] - 1.0 - u[0] ** 2

    def get_complementarity_info(self):
        return np.array([0]), np.array([0]), np.array([1]), np.array([0])

    def path_constraints(self, t, x, xdot, y, u, params):
        return [y[0]]

    def bounds_path_constraints(self):
        return np.array([1.0]), np.array([np.inf])

    def get_variable_names(self):
        return {"y": ["λ", "gap"]}


def test_unreachable_final_state_conflicts_with_the_torque_bound():
    d = pyrobocop.diagnose(Swing(goal=10.0))
    assert not d.feasible and d.minimal
    assert set(d.conflicting_names) == {"u[0] (torque) upper bound", "x[0] (θ) at t_f (bounds_finaltime row 0)"}
    # the elastic L1 optimum relaxes θ(t_f) alone, by the gap to the reachable end: with implicit Euler on 20
    # elements and u = 1 throughout, θ(1) = h² Σ_{k=1..20} k = 0.0025 · 210 = 0.525
    (r,) = d.relaxations
    assert r.group.unit == "rad" and r.amount == pytest.approx(10.0 - 0.525, abs=1e-5)
    assert "by 9.475 rad" in r.label


def test_a_feasible_problem_reports_feasible_after_one_solve():
    d = pyrobocop.diagnose(Swing(goal=0.3))
    assert d.feasible and d.solves == 1 and d.conflicting == () and d.relaxations == ()
    assert "feasible" in d.summary()


def test_two_contradictory_point_constraints():
    d = pyrobocop.diagnose(TwoPointConstraints())
    assert d.minimal and set(d.conflicting_names) == {"point constraint high", "point constraint low"}
    # the L1 optimum splits the gap of 2 between the two rows
    assert sum(r.amount for r in d.relaxations) == pytest.approx(2.0, abs=1e-5)


@pytest.mark.slow
def test_an_obstacle_covering_the_goal_conflicts_with_the_final_position():
    d = pyrobocop.diagnose(SquareToGoal())
    assert d.minimal
    assert set(d.conflicting_names) == {"collision object 0–object 1", "x[0] (px) at t_f (bounds_finaltime row 0)",
                                        "x[1] (py) at t_f (bounds_finaltime row 1)"}


def test_a_complementarity_system_without_a_complementary_solution():
    d = pyrobocop.diagnose(NoComplementarySolution())
    assert d.minimal
    assert set(d.conflicting_names) == {"complementarity pair 0 (λ ⊥ gap)", "path_constraints row 0"}
    # the product λ·gap >= 1·1 must be relaxed at every collocation point (or λ >= 1 by 1): L1 picks one per point
    assert sum(r.amount for r in d.relaxations) >= 1.0 - 1e-6


@pytest.mark.slow
def test_report_is_json_and_the_figure_draws():
    d = pyrobocop.diagnose(Swing(goal=10.0))
    text = json.dumps(d.report())
    assert "torque" in text and json.loads(text)["minimal"] is True
    fig = d.figure()
    assert len(fig.axes[0].lines) == len(d.relaxations)


def test_the_filter_respects_its_budget_and_says_the_set_is_not_proven():
    d = pyrobocop.diagnose(Swing(goal=10.0), options=DiagnoseOptions(max_solves=2))
    assert d.solves <= 2 and not d.minimal
    assert "x[0] (θ) at t_f (bounds_finaltime row 0)" in d.conflicting_names


def test_bad_options_are_named():
    with pytest.raises(IncompatibleOptionsError, match="unknown kinds"):
        DiagnoseOptions(hard=("physics",))
    with pytest.raises(IncompatibleOptionsError, match="max_solves"):
        DiagnoseOptions(max_solves=0)


def test_the_command_line_diagnoses_on_request_into_summary_json(tmp_path):
    from pyrobocop.cli.main import main

    assert main(["solve", "pendulum", "--coarse", "--quiet", "--no-plots", "--diagnose", "--out",
                 str(tmp_path)]) == 0
    report = json.loads((tmp_path / "summary.json").read_text())["report"]["diagnosis"]
    assert report["feasible"] is True and report["solves"] == 1
    assert main(["solve", "mode_enumeration", "--coarse", "--diagnose", "--out", str(tmp_path / "m")]) == 2


@pytest.mark.slow
def test_the_filter_gives_the_same_set_on_two_local_workers():
    here = pyrobocop.diagnose(Swing(goal=10.0), options=DiagnoseOptions(round_size=3))
    there = pyrobocop.diagnose(Swing(goal=10.0), options=DiagnoseOptions(round_size=3), workers=2)
    assert there.conflicting == here.conflicting and there.solves == here.solves and there.minimal


class BrokenModel(Swing):
    """A model row that no state satisfies (1 = 0 at every point): the hard part alone is infeasible."""

    def get_info(self):
        return 1, 1, 1, 0, 0, 4, np.linspace(0, 1, 5), 0, 0

    def bounds(self, t):
        return np.full(4, -np.inf), np.full(4, np.inf)

    def bounds_finaltime(self):
        return np.full(1, -np.inf), np.full(1, np.inf)

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1)

    def initialcondition(self):
        return np.zeros(1)

    def constraint(self, c, t, x, xdot, y, u, p):
        c[0] = xdot[0] - u[0]
        c[1] = 1.0 + 0.0 * y[0]

    def get_variable_names(self):
        return {}

    def get_variable_units(self):
        return {}


def test_an_inconsistent_model_is_said_so_and_relaxing_it_names_one_element():
    d = pyrobocop.diagnose(BrokenModel())
    assert not d.feasible and d.conflicting == () and "hard=()" in d.summary()
    d = pyrobocop.diagnose(BrokenModel(), options=DiagnoseOptions(hard=()))
    assert d.minimal and len(d.conflicting) == 1 and d.conflicting[0].kind == "dynamics"
    assert sum(r.amount for r in d.relaxations if r.group.kind == "dynamics") == pytest.approx(4.0, abs=1e-6)


def test_a_changed_problem_is_diagnosed_again_not_from_the_worker_cache():
    """The elastic problem is cached per worker under a key made from the problem's pickle (or its identity when it
    does not pickle); a change the key cannot see (a method replaced on the class, an attribute of an object that
    does not pickle) must build it again: each diagnosis equals one of a fresh object with the changed values."""
    class Changing(Swing):
        pass

    problem = Changing(goal=10.0)
    assert not pyrobocop.diagnose(problem).feasible

    def reachable(self):
        return np.r_[0.3, -np.inf], np.r_[0.3, np.inf]

    Changing.bounds_finaltime = reachable  # the pickle of the instance is what it was
    again = pyrobocop.diagnose(problem)
    assert again.feasible and again.solves == 1 and again.relaxations == ()

    unpicklable = Swing(goal=10.0)
    unpicklable.hook = lambda: None  # no pickle: the key is the object's identity
    first = pyrobocop.diagnose(unpicklable)
    unpicklable.goal = 20.0
    changed, fresh = pyrobocop.diagnose(unpicklable), pyrobocop.diagnose(Swing(goal=20.0))
    assert [r.amount for r in first.relaxations] == pytest.approx([10.0 - 0.525], abs=1e-5)
    assert [r.amount for r in changed.relaxations] == pytest.approx([r.amount for r in fresh.relaxations], abs=1e-8)
    assert [r.amount for r in changed.relaxations] == pytest.approx([20.0 - 0.525], abs=1e-5)
