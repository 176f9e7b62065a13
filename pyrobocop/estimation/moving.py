"""An estimation problem on a grid whose element boundaries move (FESD): ``MovingGridEstimation``.

With finite elements with switch detection (``transcription/fesd.py``) the element lengths are variables, so user
code must not depend on the time t; an ``EstimationProblem``'s misfit does (it compares the model with the
measurement at each point's time). ``MovingGridEstimation(problem, elements_per_sample=m)`` restates it for FESD:

* a **clock state** ``tau`` is appended to the model's states (``tau(t0) = t0``, ``d tau/dt = 1``, a row after the
  model's differential rows): collocation integrates it exactly, so ``tau`` is the physical time of every point
  however the boundaries move, and the misfit looks the measurements up at ``tau`` instead of t;
* each element of the model's grid is split into ``m`` elements, and FESD keeps each group of ``m`` summing to the
  original element (``FESD(elements_per_interval=m)``): the known inputs, pinned per original element, keep their
  switching times, and the element ends of the original grid stay fixed; inside, the boundaries move onto the
  contact switches.

The misfit is the same integral as ``EstimationProblem``'s (the data linear between samples), evaluated at the moving
collocation points. ``estimate(problem, Radau(K), fesd=FESD(...))`` builds this problem; its ``Solution`` holds the
clock as the last state (named ``"clock"``), and the estimate, fit and report are those of the original problem.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import IncompatibleOptionsError, ProblemDefinitionError
from ..protocol.trace import constraint_entries
from .problem import EstimationProblem

#: optional methods of the model that refer to the time grid or the final state, which the moving grid changes
_REFUSED = ("bounds_finaltime", "physical_time", "get_control_parameterisation", "get_conventions")
#: optional methods forwarded unchanged (they refer to y, to the states by index, or to the initial state)
_FORWARDED = ("get_complementarity_info", "complementarity_names", "get_objects_info", "get_object_vertices",
              "fesd_initial_gaps")


class MovingGridEstimation:
    """``problem`` (an ``EstimationProblem``) on ``elements_per_sample`` elements per element of its grid, with a
    clock state (module doc); a protocol class that ``solve(..., fesd=FESD(elements_per_interval=m))`` takes."""

    def __init__(self, problem: EstimationProblem, elements_per_sample: int = 2) -> None:
        if not isinstance(problem, EstimationProblem):
            raise TypeError(f"MovingGridEstimation: expected an EstimationProblem; got {type(problem).__name__}")
        m = elements_per_sample
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or m < 1:
            raise ProblemDefinitionError(f"MovingGridEstimation(elements_per_sample={m!r}): expected an integer >= 1")
        model = problem.model
        for name in _REFUSED:
            if hasattr(model, name):
                raise IncompatibleOptionsError(
                    f"estimation with FESD: {type(model).__name__}.{name} refers to the fixed time grid or the final "
                    "state, which the moving grid (a clock state, m elements per element) restates; not supported")
        self.problem, self.m = problem, int(m)
        n_d, n_a, n_u, n_p, n_cc, T, grid = problem.get_info()[:7]
        self.n_d, self.n_u, self.T = int(n_d), int(n_u), int(T) * self.m
        grid = np.asarray(grid, dtype=float)
        steps = np.linspace(0.0, 1.0, self.m + 1)[:-1]
        self.times = np.r_[(grid[:-1, None] + np.diff(grid)[:, None] * steps[None, :]).ravel(), grid[-1]]
        self._info = (self.n_d + 1, int(n_a), self.n_u, int(n_p), int(n_cc), self.T, self.times, 0, 0)
        self.parameters, self.measurements = problem.parameters, problem.measurements
        for name in _FORWARDED:
            if hasattr(model, name):
                setattr(self, name, getattr(model, name))
        if getattr(model, "fesd_boundary", None) is not None:
            self.fesd_boundary = model.fesd_boundary

    # ---- the protocol: the model's, with the clock appended to x and xdot
    def get_info(self):
        return self._info

    def _original(self, t: int) -> int:
        return min(int(t) // self.m, self.problem.T)

    def _with_clock(self, full: Any, clock: float, rate: float) -> np.ndarray:
        """[x, xdot, y, u] of the model with the clock's entries after x and after xdot."""
        v = np.asarray(full, dtype=float).ravel()
        n = self.n_d
        return np.r_[v[:n], clock, v[n: 2 * n], rate, v[2 * n:]]

    def bounds(self, t):
        lb, ub = self.problem.bounds(self._original(t))
        return self._with_clock(lb, -np.inf, -np.inf), self._with_clock(ub, np.inf, np.inf)

    def initialpoint(self, t):
        x0, xd0, y0, u0 = self.problem.initialpoint(self._original(t))
        clock = float(self.times[min(int(t), self.T)])
        return (np.r_[np.asarray(x0, dtype=float).ravel(), clock], np.r_[np.asarray(xd0, dtype=float).ravel(), 1.0],
                y0, u0)

    def initialcondition(self):
        x0 = np.asarray(self.problem.initialcondition(), dtype=float).ravel()
        return np.r_[x0, self.times[0]]

    def bounds_params(self):
        return self.problem.bounds_params()

    def initialpoint_params(self):
        return self.problem.initialpoint_params()

    def objective(self, t, x, xdot, y, u, params):
        # the misfit at the clock's time: the point's physical time however the element boundaries moved
        n = self.n_d
        return self.problem.objective(x[n], x[:n], xdot[:n], y, u, params)

    def constraint(self, c, t, x, xdot, y, u, params):
        n = self.n_d
        # the model's rows, checked as the tracer checks them (every row written, the right count), then the clock's
        rows = constraint_entries(self.problem, (t, x[:n], xdot[:n], y, u, params), c.shape[0] - 1,
                                  f"{type(self.problem.model).__name__}.constraint", call=_direct)
        for i, value in enumerate(rows):
            c[i if i < n else i + 1] = value
        c[n] = xdot[n] - 1.0

    def get_variable_names(self):
        names = dict(getattr(self.problem.model, "get_variable_names", dict)())
        names["x"] = [*names.get("x", [f"x[{i}]" for i in range(self.n_d)]), "clock"]
        return names

    def get_variable_units(self):
        units = dict(getattr(self.problem.model, "get_variable_units", dict)())
        if "x" in units:
            units["x"] = [*units["x"], "s"]
        return units

    # ---- results: those of the original problem
    def fit(self, solution, measurements=None) -> np.ndarray:
        """Per-output nRMSE at the sample times (``EstimationProblem.fit``), the clock left out."""
        return self.problem.fit(_ModelStates(solution, self.n_d), measurements)


def _direct(method: str, fn: Any, *args: Any) -> Any:
    return fn(*args)  # the tracer that called this wrapper names the user's line of an error


class _ModelStates:
    """The parts of a solution ``EstimationProblem.fit`` reads, with the model's states only."""

    def __init__(self, solution: Any, n_d: int) -> None:
        self.times = solution.times
        self.collocation_times = solution.collocation_times
        self.x = np.asarray(solution.x)[:, :n_d]
        points = np.asarray(solution.x_points)
        self.x_points = points.reshape(-1, n_d + 1)[:, :n_d]
