"""A receding-horizon controller on a compiled problem: measure, re-solve warm-started, apply the first control.

Each ``step(measured_state, t)`` re-solves the compiled problem (``CompiledProblem.resolve``: a lean result whose
trajectories are read only when needed) with ``x0`` = the measurement, the references evaluated on the horizon
starting at ``t``, and the previous plan shifted by the elements of one sample as the primal-dual starting point.
IPOPT's ``max_iter`` / ``max_wall_time`` bound every step. When a step fails (or runs out of its budget) the
controller falls back to the last successful plan, shifted by the time elapsed since it was made, and reports it;
the next step warm-starts from that shifted plan again.
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal, get_args

import numpy as np

from .._logging import details_at
from .._validate import real_array
from ..errors import IncompatibleOptionsError, ProblemDefinitionError
from ..nlp.fatrop import Fatrop
from ..nlp.ipopt import Ipopt
from ..nlp.rti import RTI
from ..nlp.solver import SolverChoice, check_solver
from ..nlp.status import Status
from ..parametric.compiled import CompiledProblem
from ..parametric.lean import LeanSolution

#: How a step starts: from the last plan moved by the samples since, from the last plan as is, or from the guess.
WarmStartRule = Literal["shift", "previous", "cold"]

#: A reference on the horizon: ``f(times) -> values`` for an array of absolute times (T, K), values (T, K, ...).
ReferenceFn = Callable[[np.ndarray], np.ndarray]


log = logging.getLogger(__name__)


@dataclass(frozen=True)
class MPCOptions:
    """How the controller re-solves.

    ``sampling_time``: seconds between steps (a whole number of the compiled grid's uniform elements; None: one
    element). ``warm_start``: ``"shift"`` (the previous plan moved by one sample, the receding-horizon default),
    ``"previous"`` (the previous plan as is) or ``"cold"`` (the problem's own guess every step).
    ``max_iter`` / ``max_wall_time`` (s): IPOPT's budget per solve (None: IPOPT's default).
    ``retry_cold``: when a warm-started solve fails, solve once more from the problem's own guess with IPOPT's
    cold options before falling back (after a push the shifted plan can be a poor start; the step then takes up to
    twice the budget).
    ``prepare_solvers``: build every solver the steps use when the controller is made (``MPCController``), so the
    first step costs what later ones cost.
    ``solver``: None (the compiled problem's own, IPOPT by default), ``Ipopt()``, ``Fatrop()`` or ``RTI(...)`` (one
    SQP step per sample: its iterate is applied although it is not a converged optimum,
    ``Status.REAL_TIME_ITERATION``). A real-time iteration needs a plan to linearise at: a step without one (the
    first, after ``reset``, the cold retry) is solved to convergence with IPOPT (one SQP step from the class's
    guess settles the cart-pole away from upright: BENCHMARKS.md, "Numbers behind the code's choices").
    """

    sampling_time: float | None = None
    warm_start: WarmStartRule = "shift"
    max_iter: int | None = 50
    max_wall_time: float | None = None
    retry_cold: bool = True
    solver: SolverChoice | None = None
    prepare_solvers: bool = True

    def __post_init__(self) -> None:
        if self.warm_start not in get_args(WarmStartRule):
            raise IncompatibleOptionsError(
                f"MPCOptions(warm_start={self.warm_start!r}): expected 'shift', 'previous' or 'cold'")
        for name in ("sampling_time", "max_wall_time"):
            value = getattr(self, name)
            if value is not None and (not math.isfinite(value) or value <= 0):
                raise IncompatibleOptionsError(f"MPCOptions({name}={value!r}): expected a number > 0 or None")
        if self.max_iter is not None and (isinstance(self.max_iter, bool) or int(self.max_iter) != self.max_iter
                                          or self.max_iter < 1):
            raise IncompatibleOptionsError(f"MPCOptions(max_iter={self.max_iter!r}): expected an integer >= 1")
        check_solver(self.solver)
        if isinstance(self.solver, Fatrop) and self.max_wall_time is not None:
            raise IncompatibleOptionsError("MPCOptions(max_wall_time=...) with solver=Fatrop(): FATROP has no "
                                           "wall-time limit; bound the step with max_iter")

    def ipopt_options(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.max_iter is not None:
            out["max_iter"] = int(self.max_iter)
        if self.max_wall_time is not None:
            out["max_wall_time"] = float(self.max_wall_time)
        return out


@dataclass(frozen=True, eq=False)
class MPCStep:
    """One controller step: the ``control`` to apply from ``t`` for one sample, where it came from (``fallback``:
    the step's solve failed and the control is the shifted previous plan's; ``"first iterate"`` when there was no
    previous plan), the step's ``solution`` (a ``LeanSolution``, also when it failed; ``solution.to_solution()``
    is the full ``Solution``), and timings: ``wall_s`` the whole step, ``solve_s`` inside the solver calls,
    ``iterations`` the solver's (both summed over a cold retry)."""

    t: float
    state: np.ndarray
    control: np.ndarray
    solution: LeanSolution
    fallback: bool
    source: str
    wall_s: float
    solve_s: float
    iterations: int

    @property
    def status(self) -> Status:
        return self.solution.status


class MPCController:
    """Receding-horizon control with a ``CompiledProblem`` (its grid is the horizon; uniform elements).

    ``references``: name -> ``f(times)`` giving a declared reference on absolute times (see ``ReferenceFn``);
    ``parameters``: fixed values of declared runtime parameters for every step.

    With ``MPCOptions(prepare_solvers=True)`` (the default) the constructor solves the horizon once cold and once
    warm-started from the compiled problem's own initial state, with the steps' solvers and budgets, and forgets
    the result: CasADi builds a solver (IPOPT's for cold and for warm starts, a reformulation's stages, FATROP's,
    the real-time iteration's) when it is first asked for, which would otherwise fall into the first steps.
    """

    _compared_by_identity = True  # by a compiled problem's staleness check (parametric/stale.py)

    def __init__(self, compiled: CompiledProblem, options: MPCOptions | None = None, *,
                 references: Mapping[str, ReferenceFn] | None = None,
                 parameters: Mapping[str, Any] | None = None) -> None:
        if getattr(compiled, "fesd", None) is not None:
            raise IncompatibleOptionsError(
                "MPCController: the problem was compiled with fesd=FESD(...); its element lengths are variables, so "
                "the first element's duration (the control applied per sample) and the shifted warm start are not "
                "known in advance; compile the controller's problem without fesd")
        self.compiled = compiled
        self.options = MPCOptions() if options is None else options
        h = np.diff(compiled.times)
        if not np.allclose(h, h[0], rtol=1e-9, atol=0.0):
            raise IncompatibleOptionsError("MPCController needs a compiled problem on a uniform grid")
        self.element = float(h[0])
        dt = self.element if self.options.sampling_time is None else float(self.options.sampling_time)
        per = dt / self.element
        if abs(per - round(per)) > 1e-9 or round(per) < 1 or round(per) >= compiled.spec.T:
            raise IncompatibleOptionsError(
                f"sampling_time {dt!r} s must be a whole number (1..T-1) of the horizon's elements of "
                f"{self.element!r} s")
        self.sampling_time, self.elements_per_sample = dt, int(round(per))
        self.references = dict(references or {})
        self.parameters = dict(parameters or {})
        self._offsets = compiled.collocation_times - compiled.times[0]  # (T, K) from the horizon's start
        self._options_of: MPCOptions | None = None  # the options self._ipopt_options was made from
        self.reset()
        if self.options.prepare_solvers:
            self._prepare()

    def _prepare(self) -> None:
        """Build the solvers the steps ask for by asking for them now: one cold solve and, unless every step is
        cold, one solve warm-started from it as a step's would be (a re-solve carries nothing over to the next)."""
        compiled, options = self.compiled, self.options
        solve = {"parameters": self.parameters, "ipopt_options": options.ipopt_options()}
        with details_at(logging.DEBUG):  # the results are forgotten: so are their progress lines
            first = compiled.resolve(solver=self._solver(None), **solve)
            if options.warm_start != "cold":
                guess = compiled.shift(first, self.elements_per_sample) if options.warm_start == "shift" else first
                compiled.resolve(initial_guess=guess, solver=self._solver(guess), **solve)

    def reset(self) -> None:
        """Forget the previous plan (the next step starts cold)."""
        self._plan: LeanSolution | None = None
        self._age = 0  # samples since the plan was made

    def step(self, measured_state: Any, t: float) -> MPCStep:
        """Solve the horizon starting at ``t`` from ``measured_state`` and return the control for this sample."""
        start = time.perf_counter()
        compiled, m = self.compiled, self.elements_per_sample
        guess = None
        if self._plan is not None and self.options.warm_start != "cold":
            elements = min((self._age + 1) * m, compiled.spec.T - 1) if self.options.warm_start == "shift" else 0
            guess = compiled.shift(self._plan, elements) if elements else self._plan
        times = float(t) + self._offsets
        references = {name: self._reference(name, fn, times, t) for name, fn in self.references.items()}
        if self._options_of is not self.options:  # options may be replaced between steps
            self._options_of, self._ipopt_options = self.options, self.options.ipopt_options()
        state = measured_state if type(measured_state) is np.ndarray and measured_state.dtype == float else \
            real_array(measured_state, "MPCController.step: measured_state")
        solve = dict(x0=state, references=references, parameters=self.parameters,
                     ipopt_options=self._ipopt_options)
        with details_at(logging.DEBUG):  # the step reports what happened in one line below
            solution = compiled.resolve(initial_guess=guess, solver=self._solver(guess), **solve)
            first = solution.status
            iterations, solve_s = solution.iterations, solution.wall_solve_s
            retried = not _usable(solution) and guess is not None and self.options.retry_cold
            if retried:
                solution = compiled.resolve(solver=self._solver(None), **solve)
                iterations, solve_s = iterations + solution.iterations, solve_s + solution.wall_solve_s
        if _usable(solution):
            self._plan, self._age = solution, 0
            control, source = solution.u[0, 0].copy(), "solution"
        elif self._plan is not None:
            self._age += 1
            index = min(self._age * m, compiled.spec.T - 1)
            control, source = self._plan.u[index, 0].copy(), "previous plan"
        else:
            control, source = solution.u[0, 0].copy(), "first iterate"
        if not _usable(solution) or retried:
            log.info("MPC step at t = %.3f s: %s", t, _what_happened(first, retried, solution.status, source))
        return MPCStep(t=float(t), state=np.array(state, dtype=float).reshape(-1), control=control,
                       solution=solution, fallback=not _usable(solution), source=source,
                       wall_s=time.perf_counter() - start, solve_s=solve_s, iterations=iterations)

    @staticmethod
    def _reference(name: str, fn: ReferenceFn, times: np.ndarray, t: float) -> Any:
        """``fn(times)``; a function that returns nothing is named (NumPy would read None as NaN)."""
        value = fn(times)
        if value is None:
            raise ProblemDefinitionError(
                f"MPCController: the reference function {name!r} returned None for the horizon from t = {t!r}; "
                f"expected its values at the horizon's times, shape {times.shape} + the reference's shape")
        return value

    def _solver(self, guess: Any) -> Any:
        """The step's solver: the options' one, but IPOPT for a real-time iteration without a plan to start from."""
        return Ipopt() if guess is None and isinstance(self.options.solver, RTI) else self.options.solver


def _what_happened(first: Status, retried: bool, last: Status, source: str) -> str:
    """One line for a step whose first solve was not usable: why it ended, the retry, what was applied."""
    why = ("used its iteration budget" if first is Status.MAXIMUM_ITERATIONS_EXCEEDED else
           "used its time budget" if first is Status.MAXIMUM_WALLTIME_EXCEEDED else f"ended with {first.name}")
    out = f"the {'warm ' if retried else ''}solve {why}"
    if retried:
        out += "; the cold retry " + ("converged" if source == "solution" else f"ended with {last.name}")
    applied = {"solution": "its plan", "previous plan": "the previous plan, shifted (fallback)",
               "first iterate": "the solve's last iterate (no earlier plan)"}[source]
    return f"{out}; applied {applied}"


def _usable(solution: LeanSolution) -> bool:
    """A converged solve, or a real-time iteration's step (applied by design, see ``MPCOptions.solver``)."""
    return solution.success or solution.status is Status.REAL_TIME_ITERATION
