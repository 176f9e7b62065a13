"""Compile an estimation problem once, estimate from many data sets: ``compile_estimation``.

A Monte Carlo study estimates one model from many noisy copies of one experiment: the same sample times, outputs,
known inputs and unknowns, new measured values. ``compile_estimation`` hands the problem to ``pyrobocop.compile``
with the data as runtime values: the measured outputs at every collocation point (the reference ``measured`` of
``EstimationProblem``) and the misfit's output weights (the parameter ``weights``; the normalised RMSE's depend on
the data's range). ``CompiledEstimation.estimate(measurements)`` then costs one IPOPT run per data set: no tracing,
no derivatives, no solver built, and the same NLP as ``estimate`` builds for those data.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..errors import ProblemDefinitionError
from .data import Measurements
from .problem import EstimationProblem, EstimationResult, result_of


class CompiledEstimation:
    """``problem`` transcribed, differentiated and handed to IPOPT once (``compiled``, a ``CompiledProblem``);
    ``estimate`` re-solves it with other measured values. Arguments as for ``estimate``; the IPOPT options given here
    apply to every estimate."""

    _compared_by_identity = True  # by a compiled problem's staleness check (parametric/stale.py)

    def __init__(self, problem: EstimationProblem, scheme: Any = None, *,
                 ipopt_options: Mapping[str, Any] | None = None, complementarity: Any = None,
                 verbose: bool = False) -> None:
        from ..parametric import compile_problem

        if not isinstance(problem, EstimationProblem):
            raise TypeError(f"compile_estimation: expected an EstimationProblem; got {type(problem).__name__}")
        self.problem = problem
        self.compiled = compile_problem(problem, scheme, complementarity=complementarity, ipopt_options=ipopt_options,
                                        verbose=verbose, parameters={"weights": problem.weights},
                                        references={"measured": np.zeros(problem.measurements.n_outputs)})
        self.horizon = problem.span  # the span the samples cover (the misfit's weights are per unit of it)

    def estimate(self, measurements: Measurements | None = None, *, initial_guess: Any = None,
                 ipopt_options: Mapping[str, Any] | None = None) -> EstimationResult:
        """The estimate from ``measurements`` (default: the problem's own): the same sample times and outputs as the
        compiled problem's, other values. ``initial_guess``: a previous estimate's ``solution`` (primal and dual
        start, with the compiled problem's warm-start options) or None (the problem's initial point)."""
        m = self.problem.measurements if measurements is None else self._check(measurements)
        weights = self.problem.misfit.output_weights(m.values, self.horizon, m.names)
        sol = self.compiled.solve(parameters={"weights": weights},
                                  references={"measured": m.sampled(self.compiled.collocation_times)},
                                  initial_guess=initial_guess, ipopt_options=ipopt_options)
        return result_of(self.problem, sol, m)

    def _check(self, m: Measurements) -> Measurements:
        own = self.problem.measurements
        if not isinstance(m, Measurements):
            raise TypeError(f"CompiledEstimation.estimate: measurements must be a Measurements; got {type(m).__name__}")
        if m.times.shape != own.times.shape or not np.array_equal(m.times, own.times):
            raise ProblemDefinitionError(
                f"CompiledEstimation.estimate: the measurements' sample times differ from the compiled problem's "
                f"({m.times.size} times from {m.times[0]} to {m.times[-1]}, compiled with {own.times.size} from "
                f"{own.times[0]} to {own.times[-1]}); compile the problem for these data")
        if m.n_outputs != own.n_outputs or not _same_outputs(m.outputs, own.outputs):
            raise ProblemDefinitionError(
                f"CompiledEstimation.estimate: the measurements are of other outputs ({m.n_outputs} columns, outputs "
                f"{m.outputs!r}; compiled with {own.n_outputs}, outputs {own.outputs!r}); compile the problem for them")
        return m


def _same_outputs(a: Any, b: Any) -> bool:
    return a is b or (not callable(a) and not callable(b) and a == b)


def compile_estimation(problem: EstimationProblem, scheme: Any = None, *,
                       ipopt_options: Mapping[str, Any] | None = None, complementarity: Any = None,
                       verbose: bool = False) -> CompiledEstimation:
    """``problem`` compiled for estimates from many data sets with its sample times and outputs (module doc)."""
    return CompiledEstimation(problem, scheme, ipopt_options=ipopt_options, complementarity=complementarity,
                              verbose=verbose)
