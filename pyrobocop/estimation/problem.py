"""An estimation problem stated from measured data, for the user's own model (a protocol class, unknowns in p).

``EstimationProblem(model, measurements, parameters, inputs=None, misfit=NormalisedRMSE())`` is itself a protocol
class: the model's dynamics, bounds, initial point, initial condition and complementarity pairs (contact), the
measured misfit as the objective (the model's own objective and Mayer term are not used), the known inputs pinned
element by element, the parameters' bounds and guesses. So every scheme and every complementarity strategy work.
``estimate(problem)`` (``solve.py``) solves it and returns an ``EstimationResult``.

The data are looked up at the collocation time (``Measurements.at``): a CasADi linear interpolant of the samples at the
symbolic element time, so the element is traced once and mapped like a problem without data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol.adapter import check_info
from .data import Measurements
from .misfit import NormalisedRMSE, WeightedLeastSquares

_FORWARDED = ("get_complementarity_info", "complementarity_names", "get_objects_info", "get_object_vertices",
              "get_variable_names", "get_variable_units", "physical_time", "bounds_finaltime")


@dataclass(frozen=True)
class Parameter:
    """An unknown: its name, finite bounds ``lower < upper`` and an initial ``guess`` inside them (in the units
    of the model's p)."""

    name: str
    lower: float
    upper: float
    guess: float

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ProblemDefinitionError(f"Parameter(name={self.name!r}): expected a string")
        for field_name in ("lower", "upper", "guess"):
            value = getattr(self, field_name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ProblemDefinitionError(
                    f"Parameter {self.name!r}: {field_name} is {type(value).__name__} {value!r}; expected a real "
                    "number" + (" (a string is not read as one)" if isinstance(value, str) else ""))
        lo, hi, g = (float(v) for v in (self.lower, self.upper, self.guess))
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ProblemDefinitionError(
                f"Parameter {self.name!r}: bounds must be finite (an estimate needs a search range); got "
                f"[{lo}, {hi}]")
        if not lo < hi:
            raise ProblemDefinitionError(f"Parameter {self.name!r}: lower = {lo} must be < upper = {hi}")
        if not (np.isfinite(g) and lo <= g <= hi):
            raise ProblemDefinitionError(f"Parameter {self.name!r}: guess = {g} must lie in [{lo}, {hi}]")


class EstimationProblem:
    """The model's unknown p estimated from ``measurements`` (see the module doc). ``parameters``: one
    ``Parameter`` per entry of p, or None to take the model's ``bounds_params`` / ``initialpoint_params`` (which
    must then be finite). ``inputs``: the known input of each element, (T, n_u) or (T,) for n_u = 1, held on the
    element (zero-order hold) and pinned by the bounds; None leaves the model's control bounds as they are."""

    def __init__(self, model: Any, measurements: Measurements, parameters: Sequence[Parameter] | None = None, *,
                 inputs: np.ndarray | None = None,
                 misfit: NormalisedRMSE | WeightedLeastSquares = NormalisedRMSE()) -> None:
        if not isinstance(measurements, Measurements):
            raise TypeError(f"measurements must be a Measurements; got {type(measurements).__name__}")
        if not isinstance(misfit, (NormalisedRMSE, WeightedLeastSquares)):
            raise TypeError(f"misfit must be NormalisedRMSE() or WeightedLeastSquares(...); got {misfit!r}")
        info = model.get_info()
        n_d, n_a, n_u, n_p, _n_cc, T, grid = check_info(info)
        self.model, self.measurements, self.misfit = model, measurements, misfit
        # None: the objective looks the data up by time; a compiled estimation (compiled.py) traces it as a runtime
        # reference, the measured outputs at each collocation point
        self.measured = None
        self.n_d, self.n_u, self.T, self.grid, self._info = int(n_d), int(n_u), int(T), grid, tuple(info)
        if int(n_p) < 1:
            raise ProblemDefinitionError(f"{_name(model)}.get_info: n_p = {n_p}; the unknowns of an estimation are "
                                         "the model's parameters p, so n_p must be >= 1")
        self.parameters = self._read_parameters(model, parameters, int(n_p))
        x_example = np.asarray(model.initialcondition(), dtype=float).ravel()
        measurements.check_against(self.n_d, grid, x_example)
        self.inputs = self._read_inputs(inputs)
        first, last = measurements.span
        # the misfit integrates over the span the samples cover; outside it the integrand is 0 (no invented data)
        self.partial = first > grid[0] or last < grid[-1]
        self.span = min(last, float(grid[-1])) - max(first, float(grid[0]))
        self.weights = misfit.output_weights(measurements.values, self.span, measurements.names)

    # ---- checks
    @staticmethod
    def _read_parameters(model, parameters, n_p) -> tuple[Parameter, ...]:
        if parameters is None:
            if not (hasattr(model, "bounds_params") and hasattr(model, "initialpoint_params")):
                raise ProblemDefinitionError(
                    f"{_name(model)}: give parameters=[Parameter(name, lower, upper, guess), ...] or define "
                    "bounds_params and initialpoint_params")
            lo, hi = (np.asarray(b, dtype=float).ravel() for b in model.bounds_params())
            guess = np.asarray(model.initialpoint_params(), dtype=float).ravel()
            if not (lo.size == hi.size == guess.size == n_p):
                raise ProblemDefinitionError(f"{_name(model)}.bounds_params / initialpoint_params: expected {n_p} "
                                             f"entries each; got {lo.size}, {hi.size}, {guess.size}")
            parameters = [Parameter(f"p[{i}]", lo[i], hi[i], guess[i]) for i in range(n_p)]
        parameters = tuple(parameters)
        if len(parameters) != n_p:
            raise ProblemDefinitionError(f"{len(parameters)} parameters given for the model's n_p = {n_p}")
        names = [p.name for p in parameters]
        if len(set(names)) != len(names):
            raise ProblemDefinitionError(f"parameter names must be unique; got {names}")
        return parameters

    def _read_inputs(self, inputs) -> np.ndarray | None:
        if inputs is None:
            return None
        u = np.asarray(inputs, dtype=float)
        if u.ndim == 1 and self.n_u == 1:
            u = u[:, None]
        if self.n_u == 0:
            raise ProblemDefinitionError("inputs given, but the model has no controls (n_u = 0)")
        if u.shape != (self.T, self.n_u):
            raise ProblemDefinitionError(
                f"inputs must hold the known input of each of the {self.T} elements, shape ({self.T}, {self.n_u}); "
                f"got {u.shape}")
        if not np.all(np.isfinite(u)):
            raise ProblemDefinitionError("inputs must be finite (no NaN or inf)")
        return u

    # ---- the protocol
    def get_info(self):
        return self._info

    def bounds(self, t):
        lb, ub = (np.array(b, dtype=float).ravel() for b in self.model.bounds(t))
        if self.inputs is not None:
            u = self.inputs[min(t, self.T - 1)]
            lb[-self.n_u:], ub[-self.n_u:] = u, u
        return lb, ub

    def initialpoint(self, t):
        return self.model.initialpoint(t)

    def initialcondition(self):
        return self.model.initialcondition()

    def bounds_params(self):
        return (np.array([p.lower for p in self.parameters]), np.array([p.upper for p in self.parameters]))

    def initialpoint_params(self):
        return np.array([p.guess for p in self.parameters])

    def objective(self, t, x, xdot, y, u, params):
        measured = self.measurements.at(t) if self.measured is None else self.measured
        h = self.measurements.output(x)
        misfit = sum(self.weights[i] * (h[i] - measured[i]) ** 2 for i in range(len(measured)))
        return self.measurements.covers(t) * misfit if self.partial else misfit

    def constraint(self, c, t, x, xdot, y, u, params):
        return self.model.constraint(c, t, x, xdot, y, u, params)

    def __getattr__(self, name: str) -> Any:
        # the model's optional protocol methods (contact pairs, obstacles, names), only when it has them
        if name in _FORWARDED and "model" in self.__dict__:
            return getattr(self.__dict__["model"], name)
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

    # ---- results
    def fit(self, solution, measurements: Measurements | None = None) -> np.ndarray:
        """Per-output nRMSE of a solution at the sample times (states linear between the element boundaries and
        the collocation points) against ``measurements`` (default: the problem's own)."""
        m = self.measurements if measurements is None else measurements
        t_all = np.concatenate([solution.times, np.asarray(solution.collocation_times).ravel()])
        x_all = np.vstack([solution.x, np.asarray(solution.x_points).reshape(-1, self.n_d)])
        t_all, first = np.unique(t_all, return_index=True)
        x_all = x_all[first]
        x = np.column_stack([np.interp(m.times, t_all, x_all[:, i]) for i in range(self.n_d)])
        modelled = np.array([[float(v) for v in m.output(row)] for row in x])
        rmse = np.sqrt(((modelled - m.values) ** 2).mean(axis=0))
        spread = m.values.max(axis=0) - m.values.min(axis=0)
        return np.divide(rmse, spread, out=np.full_like(rmse, np.nan), where=spread > 0)


@dataclass(frozen=True, eq=False)
class EstimationResult:
    """``estimate`` (n_p,) in the model's p, by name in ``named``; ``nrmse`` per measured output at the sample
    times; ``solution`` the full ``Solution`` (its ``report`` holds the same)."""

    estimate: np.ndarray
    named: dict
    nrmse: np.ndarray
    solution: Any

    @property
    def success(self) -> bool:
        return self.solution.success


def result_of(problem: Any, sol, measurements: Measurements) -> EstimationResult:
    """The ``EstimationResult`` of a solution of ``problem`` (an ``EstimationProblem`` or a
    ``MovingGridEstimation``) fitted to ``measurements``; the estimate and the fit also go into ``Solution.report``."""
    p = np.asarray(sol.p, dtype=float).ravel()
    named = {par.name: float(v) for par, v in zip(problem.parameters, p, strict=True)}
    nrmse = problem.fit(sol, measurements)
    report = {"estimate": named, "nRMSE per output": dict(zip(measurements.names, nrmse.tolist(), strict=True)),
              **sol.report}
    sol = replace(sol, report=report)
    return EstimationResult(p, named, nrmse, sol)


def _name(model: Any) -> str:
    return type(model).__name__
