"""A warm-started homotopy on the relaxation delta: one NLP, delta an NLP parameter, a short sequence of solves.

Solve j imposes ``P <= deltas[j]`` (per pair, or the per-element sum with ``per_element=True``). Solve 0 starts
from the problem's guess (or ``initial_guess``); every later solve starts from the previous primal and dual solution
with IPOPT's warm-start options, on a second solver object (IPOPT options are fixed when CasADi builds a solver).
The NLP is built once. The sequence stops early only once every product is at most ``tol`` (``solve``'s
``complementarity_tol``, the test the status uses): products below the *next* delta are not enough, since on
degenerate (biactive) pairs a loosely relaxed solve ends with products of 1e-6 to 1e-5 that the tighter solves
remove. Each stage is logged at INFO (delta, iterations, largest product), and a summary line at the end.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any
from weakref import WeakKeyDictionary

import numpy as np

from .._logging import detail_level
from ..errors import IncompatibleOptionsError
from ..nlp.ipopt import IpoptResult
from ..nlp.problem import NLP
from ..nlp.status import Status
from ..transcription.assemble import Transcription
from .base import Reformulation, products, solver_choice
from .options import HOMOTOPY_WARM_OPTIONS, SOLVE_OPTIONS
from .relaxation import MakeSolver, Run, _Relaxation
from .stall import StallGuard, Watch

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Homotopy(Reformulation):
    """Relaxation ``P <= delta`` solved for each delta of ``deltas`` in turn, warm-starting primal and dual.

    ``deltas``: strictly decreasing, > 0 (default 1e-2, 1e-4, 1e-6, 1e-8). ``per_element``: relax the per-element sum
    (``PerElement`` rows) instead of every pair (``PerPair`` rows). ``warm_options``: IPOPT options of solves 1, 2, ...
    merged over ``HOMOTOPY_WARM_OPTIONS`` (``options.py``: the previous primal-dual point, bound pushes 1e-9,
    ``mu_init`` 1e-6, adaptive mu, MUMPS' scaling off; under ``Fatrop()``, which gets the primal point only, the
    options it takes with ``mu_init`` 1e-4: ``Fatrop.warm_stage_options``); a user's ``ipopt_options`` override
    both.
    A warm-started solve that fails is retried once from the same point with the first solve's options.
    ``polish``: when the last solve still has a product above ``tol``, fix every pair's identified active side and
    solve the smooth rest once more (``polish.py``); the polished solve replaces the last one if it converges.
    ``polish_from``: with ``polish``, also try the polish after every earlier solve whose delta is at most this; the
    first polished solve that converges with every product at most ``tol`` ends the sequence (a polish that does not
    is kept in the history, and the sequence goes on from the solve before it). None: only after the last solve.
    ``stall_guard``: a warm stage whose latest iteration took far longer than its earlier ones is stopped after it
    (``stall.py``), reported as ``Status.STALLED`` with a record of the iteration times in
    ``Solution.report["homotopy_stalls"]``, and retried cold; the later stages then run cold from the previous
    stage's point. None: no guard.
    ``Solution.stats.history`` concatenates the iterations of all solves; ``history["delta"]`` holds the delta of
    each iteration and ``history["solve"]`` the solve index.
    """

    deltas: tuple[float, ...] = (1e-2, 1e-4, 1e-6, 1e-8)
    per_element: bool = False
    warm_options: Mapping[str, Any] | None = field(default=None, compare=False)
    polish: bool = True
    polish_from: float | None = None
    stall_guard: StallGuard | None = StallGuard()

    def __post_init__(self) -> None:
        try:
            deltas = tuple(float(d) for d in self.deltas)
        except (TypeError, ValueError):
            raise IncompatibleOptionsError(f"Homotopy(deltas=...) must be a sequence of numbers; got {self.deltas!r}")\
                from None
        if not deltas or any(not math.isfinite(d) or d <= 0 for d in deltas) \
                or any(b >= a for a, b in zip(deltas, deltas[1:], strict=False)):
            raise IncompatibleOptionsError(
                f"Homotopy(deltas=...) must be strictly decreasing numbers > 0; got {self.deltas!r}"
            )
        object.__setattr__(self, "deltas", deltas)
        if self.polish_from is not None and (isinstance(self.polish_from, bool) or not isinstance(
                self.polish_from, (int, float)) or not self.polish_from > 0):
            raise IncompatibleOptionsError(f"Homotopy(polish_from=...) must be a number > 0 or None; got "
                                           f"{self.polish_from!r}")
        if self.stall_guard is not None and not isinstance(self.stall_guard, StallGuard):
            raise IncompatibleOptionsError(
                f"Homotopy(stall_guard=...) must be a StallGuard or None; got {self.stall_guard!r}")
        if self.warm_options is not None:
            object.__setattr__(self, "warm_options", MappingProxyType(dict(self.warm_options)))

    @property
    def relaxation(self) -> _Relaxation:
        from .relaxation import PerElement, PerPair

        cls = PerElement if self.per_element else PerPair
        return cls(delta=self.deltas[0])

    def build(self, tr: Transcription) -> NLP:
        return self.relaxation.build(tr)

    def warm_defaults(self, make_solver: MakeSolver) -> dict[str, Any]:
        """The defaults of the warm stages built by ``make_solver`` (beneath the user's ``ipopt_options``):
        ``warm_options`` over ``HOMOTOPY_WARM_OPTIONS`` as the maker's solver takes them
        (``SolverChoice.warm_stage_options``: IPOPT's unchanged, FATROP's ``mu_init`` 1e-4)."""
        backend = solver_choice(make_solver)
        base = HOMOTOPY_WARM_OPTIONS if backend is None else backend.warm_stage_options(HOMOTOPY_WARM_OPTIONS)
        return {**base, **(self.warm_options or {})}

    def run(self, nlp: NLP, make_solver: MakeSolver, z0=None, lam_z0=None, lam_g0=None, tol: float = 1e-6) -> Run:
        results: list[IpoptResult] = []
        histories: list[dict[str, np.ndarray]] = []
        cold = make_solver(defaults=dict(SOLVE_OPTIONS))
        warm, watch, stalled = None, None, False
        for j, delta in enumerate(self.deltas):
            ran_cold = j == 0 or stalled
            if ran_cold:
                # after a stall the later stages start cold: warm, each stalled again from its predecessor's point
                result = cold.solve(z0=z0, q=np.array([delta]), lam_z0=None if j else lam_z0,
                                    lam_g0=None if j else lam_g0)
            else:
                if warm is None:
                    warm, watch = _warm_solver(nlp, make_solver, self.warm_defaults(make_solver), self.stall_guard)
                if watch is not None:
                    watch.reset()
                result = warm.solve(z0=z0, q=np.array([delta]), lam_z0=lam_z0, lam_g0=lam_g0)
                if watch is not None and watch.record is not None:
                    stalled = True
                    record = {"solve": len(results), "delta": delta, **watch.record}
                    result = dataclasses.replace(result, status=Status.STALLED, record=record)
                    log.log(detail_level(), "homotopy solve %d (delta = %g, warm): iteration %d took %.3g s (limit "
                            "%.3g s); stopped as stalled", j, delta, record["iteration"], record["iteration_s"],
                            record["limit_s"])
            results.append(result)
            histories.append(_tagged(result, delta, len(results) - 1))
            if not result.status.success and not ran_cold:
                # a failed warm start: retry this delta from the previous solution with the cold solver's options
                log.log(detail_level(), "homotopy solve %d (delta = %g, warm) ended with %s; retrying it cold", j,
                        delta, result.status.name)
                result = cold.solve(z0=z0, q=np.array([delta]))
                results.append(result)
                histories.append(_tagged(result, delta, len(results) - 1))
            worst = _largest_product(nlp, result)
            log.log(detail_level(), "homotopy stage %d/%d: delta = %g, %d iterations, largest product %.3g (%s)", j + 1,
                     len(self.deltas), delta, result.iterations, worst, result.status.name)
            if not result.status.success:
                break
            z0, lam_z0, lam_g0 = result.z, result.lam_z, result.lam_g
            if worst <= tol:
                break
            if self.polish and self.polish_from is not None and delta <= self.polish_from \
                    and j < len(self.deltas) - 1:
                polished, reached = _polished(nlp, make_solver, result, delta)
                results.append(polished)
                histories.append(_tagged(polished, delta, len(results) - 1))
                if polished.status.success and reached <= tol:
                    worst = reached
                    break
        else:
            if self.polish and result.status.success and not worst <= tol:
                polished, reached = _polished(nlp, make_solver, result, delta)
                if polished.status.success:
                    results.append(polished)
                    histories.append(_tagged(polished, delta, len(results) - 1))
                    worst = reached
        skipped = len(self.deltas) - 1 - j
        log.log(detail_level(),
                "homotopy: %d solve(s), %d iterations, largest product %.3g %s complementarity_tol %g%s",
                len(results), sum(r.iterations for r in results), worst, "<=" if worst <= tol else ">", tol,
                f"; {skipped} tighter delta(s) not needed" if skipped and worst <= tol else "")
        return results, _concatenate(histories)


def _largest_product(nlp: NLP, result: IpoptResult) -> float:
    """The largest complementarity product of ``result``; with FESD the cross-complementarity terms must vanish too
    (``cross.py``)."""
    spec, layout = nlp.transcription.spec, nlp.transcription.layout
    return max(float(np.max(products(spec, layout.unpack(result.z).y), initial=0.0)), nlp.cross_residual(result.z))


def _polished(nlp: NLP, make_solver: MakeSolver, result: IpoptResult, delta: float) -> tuple[IpoptResult, float]:
    """The polish of ``result`` (``polish.py``) and its largest product."""
    from .polish import polish

    polished = polish(nlp, make_solver, result, np.array([delta]))
    reached = _largest_product(nlp, polished)
    log.log(detail_level(), "homotopy polish at delta = %g: largest product %.3g (%s)", delta, reached,
            polished.status.name)
    return polished, reached


_WATCHES: WeakKeyDictionary[NLP, dict[StallGuard, Watch]] = WeakKeyDictionary()


def _warm_solver(nlp: NLP, make_solver: MakeSolver, defaults: dict[str, Any], guard: StallGuard | None):
    """The warm stages' solver, with the guard's iteration callback when the solver takes one (IPOPT; FATROP and
    the RTI refuse callbacks: no guard). One ``Watch`` per NLP and guard, so that a compiled problem's re-solve
    finds the solver it built before (its cache is keyed by the callback's identity)."""
    if guard is None:
        return make_solver(defaults=defaults), None
    per_guard = _WATCHES.setdefault(nlp, {})
    if guard not in per_guard:
        per_guard[guard] = Watch(guard, nlp.z.shape[0], nlp.g.shape[0], nlp.q.shape[0])
    watch = per_guard[guard]
    try:
        solver = make_solver(defaults=defaults, casadi_options={"iteration_callback": watch})
    except IncompatibleOptionsError:
        return make_solver(defaults=defaults), None
    # CasADi holds only a weak reference to a Python callback: ``_WATCHES`` keeps it as long as the NLP (which the
    # solver holds) lives
    return solver, watch


def _tagged(result: IpoptResult, delta: float, index: int) -> dict[str, np.ndarray]:
    history = dict(result.history)
    n = len(next(iter(history.values()))) if history else result.iterations + 1
    history["delta"] = np.full(n, delta)
    history["solve"] = np.full(n, float(index))
    return history


def _concatenate(histories: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    keys = [k for k in histories[0] if all(k in h for h in histories)]
    return {k: np.concatenate([h[k] for h in histories]) for k in keys}
