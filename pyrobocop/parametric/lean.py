"""The lean result of a re-solve: the outcome at once, the trajectories and diagnostics when first read.

A controller re-solves every few milliseconds and reads a handful of numbers (the status, the first control, the
multipliers for the next warm start). Building a full ``Solution`` (unpacking every trajectory, the violations, the
statistics, the names) costs a noticeable share of a millisecond re-solve, so ``CompiledProblem.resolve`` returns a
``LeanSolution`` instead: what decides success is computed before it is returned, everything else on first access
from the arrays IPOPT returned (copies, so a later re-solve cannot change them).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _solve, pipeline
from .._logging import detail_level
from ..collision import report as collision_report
from ..nlp.ipopt import IpoptResult, SolveInputs
from ..nlp.status import Status
from ..results.diagnostics import Violation, largest_violations, max_violation
from ..results.solution import Solution, Stats

if TYPE_CHECKING:  # only for annotations: compiled.py imports this module
    from .compiled import CompiledProblem

log = logging.getLogger("pyrobocop")


class _Unpacked:
    """A trajectory of ``LeanSolution.z``, read through the compiled problem's index map of the same name
    (``CompiledProblem.z_index``) on first access and kept."""

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name

    def __get__(self, lean: LeanSolution | None, owner: type | None = None) -> Any:
        if lean is None:
            return self
        value = lean.z[getattr(lean._compiled.z_index, self.name)]
        lean.__dict__[self.name] = value  # an instance attribute from now on (this is a non-data descriptor)
        return value


class LeanSolution:
    """One re-solve of a ``CompiledProblem`` (``resolve``); reads like a ``Solution``.

    Set at once: ``success``, ``status``, ``objective`` (the problem's own), ``penalty``, ``iterations``,
    ``complementarity_residual`` (a success
    needs it ≤ the compiled problem's ``complementarity_tol`` when the problem has pairs, as for ``solve``),
    ``wall_solve_s`` (wall time of the solver calls), and the last iterate ``z`` with its multipliers ``lam_z``,
    ``lam_g`` (also when the solve failed). Computed on first access, with the values ``solve`` would give: ``x``,
    ``x_points``, ``xdot``, ``y``, ``u``, ``p``, ``times``, ``collocation_times``, ``max_violation``,
    ``violations`` (the largest five), ``stats``. ``to_solution()`` builds the full ``Solution`` (names, reports).
    """

    _compared_by_identity = True  # by a compiled problem's staleness check (parametric/stale.py)

    def __init__(self, compiled: CompiledProblem, results: list[IpoptResult],
                 history: Mapping[str, np.ndarray] | None, inputs: SolveInputs, build_s: float,
                 warm: bool) -> None:
        """``history``: the reformulation's per-iteration history of the runs ``results`` (None: the one run's
        own); ``inputs``: the bounds, initial state and runtime values of the solve (the collision report measures
        against the geometry they give); ``build_s``: the build time it accounts for; ``warm``: it started from an
        ``initial_guess`` (else from the compiled problem's initial point)."""
        last = results[-1]
        self._compiled, self._results, self._history, self._inputs = compiled, results, history, inputs
        self.build_s, self._warm = build_s, warm
        #: a cold solve that failed with the start rules' options and was solved again without them: the record
        #: ``StartOptions.report`` puts into ``report["start_options"]["plain_retry"]`` (None: no retry)
        self.start_retry: dict[str, Any] | None = None
        self.z, self.lam_z, self.lam_g = last.z, last.lam_z, last.lam_g
        nlp = compiled.nlp
        #: the problem's own objective; ``penalty``: a complementarity ``Penalty``'s term (None without one)
        self.objective, penalty = nlp.split_objective(last.z, last.f, inputs.runtime)
        self.penalty = penalty if nlp.has_extra_objective else None
        if len(results) == 1:
            self.iterations, self.wall_solve_s = last.iterations, last.wall_s
        else:
            self.iterations, self.wall_solve_s = sum(r.iterations for r in results), sum(r.wall_s for r in results)
        gaps, status = compiled.gap_index, last.status
        residual = 0.0 if gaps is None else gaps.residual(last.z)
        if nlp.cross is not None and not np.isnan(residual):
            # with FESD the cross-complementarity terms must vanish too, as ``solve`` measures them
            residual = max(residual, nlp.cross_residual(last.z))
        self.complementarity_residual = residual
        if status.success and not residual <= compiled.complementarity_tol:  # 0.0 without pairs; NaN fails
            status = Status.COMPLEMENTARITY_VIOLATED
        self.status, self.success = status, status.success
        if not status.success:  # a controller runs its re-solves with details at DEBUG and reports them itself
            log.log(detail_level(), "%s did not solve: %s", compiled.spec.name, status)

    def __repr__(self) -> str:
        return (f"LeanSolution({self.status.name}, objective={self.objective!r}, iterations={self.iterations}, "
                f"complementarity_residual={self.complementarity_residual:.3g})")

    # ---- trajectories: one fancy-indexing pass over z each ------------------------------------------------------
    x = _Unpacked()  # (T+1, n_d) at the element boundaries
    x_points = _Unpacked()  # (T, K, n_d) at the collocation points
    y = _Unpacked()  # (T, K, n_a)
    u = _Unpacked()  # (T, K, n_u)
    p = _Unpacked()  # (n_p,)

    @cached_property
    def h(self) -> np.ndarray | None:
        """The solved element lengths (T,) with FESD; None on the fixed grid."""
        index = self._compiled.z_index.h
        return None if index is None else self.z[index]

    @cached_property
    def xdot(self) -> np.ndarray:
        """State derivatives at the collocation points (T, K, n_d)."""
        return _solve.state_derivatives(self._compiled.nlp.transcription, self.x, self.x_points, self.h)

    @cached_property
    def _times(self) -> tuple[np.ndarray, np.ndarray]:
        if self.h is None:
            return self._compiled.nlp.transcription.grid[0], self._compiled.collocation_times
        return pipeline.element_times(self._compiled.nlp.transcription, self.h)

    @property
    def times(self) -> np.ndarray:
        """Element boundaries (T+1): with FESD the solved ones, else the grid's."""
        return self._times[0].copy()

    @property
    def collocation_times(self) -> np.ndarray:
        """Collocation times (T, K): with FESD those of the solved element lengths, else the grid's."""
        return self._times[1].copy()

    # ---- diagnostics --------------------------------------------------------------------------------------------
    @cached_property
    def _bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The variable bounds of this solve."""
        return self._inputs.bounds()

    @cached_property
    def max_violation(self) -> float:
        """Largest violation over all rows and bounds of this solve (0.0 when feasible)."""
        with self._compiled.lock:  # evaluates the compiled problem's functions
            return max_violation(self._compiled.nlp, self.z, self._results[-1].g, self._bounds)

    @cached_property
    def violations(self) -> tuple[Violation, ...]:
        """The largest violations above 1e-6, named in the problem's terms."""
        with self._compiled.lock:
            return largest_violations(self._compiled.nlp, self.z, self._results[-1].g, bounds=self._bounds)

    @property
    def _full_history(self) -> Mapping[str, np.ndarray]:
        return self._results[-1].history if self._history is None else self._history

    @cached_property
    def stats(self) -> Stats:
        return _solve.solve_stats(self._compiled.nlp, self._results, self._full_history, self.build_s)

    def to_solution(self, diagnostics: bool = True) -> Solution:
        """The full ``Solution`` of this re-solve, as ``CompiledProblem.solve`` returns it (``diagnostics``: see
        there)."""
        with self._compiled.lock:  # evaluates the compiled problem's functions and the collision report
            return self._solution(diagnostics)

    def _solution(self, diagnostics: bool) -> Solution:
        compiled = self._compiled
        solution = _solve.make_solution(compiled.nlp, self._results, self._full_history, self.build_s,
                                        compiled.complementarity_tol, bounds=self._bounds, diagnostics=diagnostics,
                                        runtime=self._inputs.runtime)
        if not self._warm:
            report = {**solution.report, "initial_point": compiled.start.report()}
            if compiled.start_options is not None:
                report["start_options"] = compiled.start_options.report(self.start_retry)
            solution = dataclasses.replace(solution, report=report)
        return collision_report.annotate(solution, compiled.built.problem, compiled.point_data(self._inputs.runtime))

    def raise_for_status(self) -> LeanSolution:
        """Raise ``SolveFailed`` (carrying the full Solution) unless the solve succeeded; return self otherwise."""
        if not self.success:
            self.to_solution().raise_for_status()
        return self

    def __getattr__(self, name: str) -> Any:
        # the fields only a full Solution has (names, units, report, ...) are a clear error, not a silent None
        if name.startswith("_"):
            raise AttributeError(name)
        if name in Solution.__dataclass_fields__ or hasattr(Solution, name):
            raise AttributeError(f"LeanSolution has no {name!r}; lean.to_solution().{name} has it")
        raise AttributeError(f"LeanSolution has no attribute {name!r}")
