"""The solver family: what every solver of an ``NLP`` provides, whatever runs it (IPOPT, FATROP, RTI).

* ``SolverChoice`` -- a frozen option object a user passes as ``solver=`` (``Ipopt()``, ``Fatrop()``, ``RTI()``);
  ``choice.solver(nlp, merged_ipopt_options, verbose, inputs=..., **kwargs)`` builds a ``Solver`` for one NLP.
* ``Solver`` -- built once per NLP and option set, run many times: ``inputs`` (``SolveInputs``: the variable bounds
  and runtime values, replaceable between runs) and ``solve(z0, q, lam_z0, lam_g0) -> SolveResult`` in the
  transcription's z. The reformulations (``complementarity/``) and ``CompiledProblem`` only use this interface.
* ``SolveResult`` -- one run: the last iterate (also on failure), the multipliers, the status saying why it stopped,
  timings and the solver's statistics.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from ..errors import IncompatibleOptionsError
from .problem import NLP
from .status import Status


@dataclass(eq=False)  # not frozen: a frozen dataclass sets each field through object.__setattr__ (every re-solve)
class SolveResult:
    """What one solver run returned: the last iterate (also on failure), multipliers, status and timings
    (``IpoptResult`` is the same class under its first name).

    ``wall_s`` is the wall time of the solver call itself (for IPOPT the buffer evaluation); ``stats`` the solver's
    statistics of the run, from which ``internal_s``, ``eval_s`` and ``history`` are computed on first use."""

    z: np.ndarray
    f: float
    g: np.ndarray
    lam_z: np.ndarray
    lam_g: np.ndarray
    status: Status
    return_status: str
    iterations: int
    wall_s: float
    stats: Mapping[str, Any]
    stats_s: float = 0.0  # wall time of reading ``stats`` after the run (CasADi's only source of status, iterations)
    stats_before: Mapping[str, Any] | None = None  # the solver's previous run's (its timers add up over runs)
    record: Mapping[str, Any] | None = None  # what a strategy noted about the run (a homotopy stage's stall)

    @cached_property
    def eval_s(self) -> float:
        """Wall time spent evaluating functions and derivatives in this run (the ``t_wall_nlp_*`` statistics)."""
        total = _evaluations(self.stats)
        before = 0.0 if self.stats_before is None else _evaluations(self.stats_before)
        return total - before if total >= before else total  # timers that started again count this run only

    @cached_property
    def internal_s(self) -> float:
        """IPOPT's own work (linear algebra, line search): the call's wall time minus the evaluations."""
        return max(float(self.stats.get("t_wall_total", self.wall_s)) - self.eval_s, 0.0)

    @cached_property
    def history(self) -> dict[str, np.ndarray]:
        """Per-iteration ``mu``, ``obj``, ``inf_pr`` and ``inf_du``."""
        iterations = self.stats.get("iterations", {})
        return {k: np.asarray(iterations[k], dtype=float) for k in ("mu", "obj", "inf_pr", "inf_du")
                if k in iterations}


def _evaluations(stats: Mapping[str, Any]) -> float:
    return sum(float(v) for k, v in stats.items() if k.startswith("t_wall_nlp"))


@dataclass
class SolveInputs:
    """The numbers a solve takes that change without rebuilding: the variable bounds (the final-state bounds live
    there), the initial state ``x0`` (None: the bounds' own first entries) and the runtime part of the NLP
    parameters q."""

    lbz: np.ndarray
    ubz: np.ndarray
    runtime: np.ndarray
    x0: np.ndarray | None = None

    @classmethod
    def of(cls, nlp: NLP) -> SolveInputs:
        """The NLP's own bounds and the declared defaults of its runtime values."""
        return cls(nlp.lbz, nlp.ubz, nlp.q_value[nlp.n_strategy_q:])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The variable bounds of the solve: ``lbz``, ``ubz`` with the initial state fixed at ``x0``."""
        if self.x0 is None:
            return self.lbz, self.ubz
        lbz, ubz = self.lbz.copy(), self.ubz.copy()
        lbz[: self.x0.size] = ubz[: self.x0.size] = self.x0
        return lbz, ubz


class Solver(ABC):
    """A solver of one ``NLP`` for one option set, built once and run many times.

    Contract: ``nlp`` is the NLP it solves; ``inputs`` (a ``SolveInputs``) supplies the variable bounds, the initial
    state and the runtime part of the NLP parameters, and may be replaced between runs; ``solve(z0, q, lam_z0,
    lam_g0)`` runs once from ``z0`` (None: ``nlp.z0``) with ``q`` the reformulation's part of the parameters (None:
    its defaults) and optional multipliers, and returns a ``SolveResult`` in the transcription's z whose ``f`` and
    ``g`` are those of ``nlp`` at the returned point -- also when the run failed, whose status says why. ``stats()``
    is the solver's statistics of the last run.
    """

    nlp: NLP
    inputs: SolveInputs

    @abstractmethod
    def solve(self, z0: np.ndarray | None = None, q: np.ndarray | None = None, lam_z0: np.ndarray | None = None,
              lam_g0: np.ndarray | None = None) -> SolveResult:
        """One run; see the class docstring."""

    @abstractmethod
    def stats(self) -> dict[str, Any]:
        """The solver's statistics of the current or last run."""

    def full_q(self, q: np.ndarray | None = None) -> np.ndarray:
        """All NLP parameters: the reformulation's ``q`` (its defaults when None) and the runtime values."""
        nlp = self.nlp
        own = nlp.q_value[: nlp.n_strategy_q] if q is None else np.asarray(q, dtype=float).reshape(-1)
        return np.concatenate([own, self.inputs.runtime])


class SolverChoice(ABC):
    """A user's choice of solver (``solver=``): a frozen option object that builds ``Solver``s.

    Contract: ``name`` says which solver it is; ``solver(nlp, ipopt_options, verbose, inputs=None, **kwargs)`` builds
    one for ``nlp``, translating the merged IPOPT options (``ipopt_options``) into its own and refusing with an
    ``IncompatibleOptionsError`` what it cannot honour (among ``kwargs``: the barrier link's MX wrapper and
    callbacks, which only IPOPT takes). ``is_ipopt``: the built-in IPOPT path of ``CompiledProblem`` (whose cold
    solves get the start options beneath the user's); ``warm_stage_options`` the defaults of a homotopy's warm
    stages. Choices are hashable: ``CompiledProblem`` keys its cache of
    built solvers by them (a frozen dataclass is).
    """

    name: ClassVar[str]
    is_ipopt: ClassVar[bool] = False

    @abstractmethod
    def solver(self, nlp: NLP, ipopt_options: Mapping[str, Any], verbose: bool = False,
               inputs: SolveInputs | None = None, **kwargs: Any) -> Solver:
        """A ``Solver`` of ``nlp``; see the class docstring."""

    def warm_stage_options(self, ipopt_warm: Mapping[str, Any]) -> Mapping[str, Any]:
        """The default options of a homotopy's warm-started stages under this solver, given IPOPT's
        (``ipopt_warm``: ``complementarity.options.HOMOTOPY_WARM_OPTIONS``); the homotopy's ``warm_options`` and
        the user's ``ipopt_options`` are merged over them. IPOPT's unchanged; a solver whose warm start differs
        from IPOPT's primal-dual one gives its own (``Fatrop``)."""
        return ipopt_warm


def check_solver(solver: object) -> SolverChoice | None:
    """The backend of ``solver``: None for IPOPT (``None`` or ``Ipopt()``), the ``SolverChoice`` as given otherwise
    (``Fatrop(...)``, ``RTI(...)``); anything else is an ``IncompatibleOptionsError``."""
    if solver is None:
        return None
    if isinstance(solver, SolverChoice):
        return None if solver.is_ipopt else solver
    raise IncompatibleOptionsError(
        f"solver={solver!r}: expected None or pyrobocop.Ipopt() (IPOPT), pyrobocop.Fatrop(...) or pyrobocop.RTI(...)")
