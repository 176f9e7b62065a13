"""``pyrobocop.multistart``: solve from many starting points, cluster the local optima, return the best
(docs/multistart.md).

The problem is compiled once per process (``pyrobocop.compile``, kept by ``batch.worker_cache``); every start is
one task of the batch runner (in this process, on local workers or on a Dask cluster) that draws its own starting
point from the seed and its index (``starts.py``) and re-solves the compiled problem from it, cold: IPOPT starts at
that point without multipliers, as a solve from the class's guess does. Start 0 is exactly ``compiled.solve()``.
Results do not depend on where or in which order the starts ran.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..batch import FAILED, SOLVED, Outcome, Task, run_batch, worker_cache
from ..batch.cache import share, shared, structure_key
from ..errors import IncompatibleOptionsError
from ..parametric import WarmStart, compile_problem
from ..results.solution import Solution
from .cluster import Optimum, cluster
from .starts import kind_of, start_z

#: a start other than the class's guess is handed to the compiled problem as a primal point (a ``WarmStart`` with
#: zero multipliers); these options (IPOPT's own defaults) undo the warm-start options such a solve would get
COLD_OPTIONS: Mapping[str, Any] = {"warm_start_init_point": "no", "mu_init": 0.1, "mu_strategy": "monotone"}


@dataclass(frozen=True)
class StartRecord:
    """One start: its index, how it was drawn (``guess``, ``perturbed``, ``uniform``), IPOPT's status name,
    success, objective, iterations, wall time [s] and the optimum it reached (index into ``optima``, -1: none)."""

    index: int
    kind: str
    status: str
    success: bool
    objective: float
    iterations: int
    wall_s: float
    optimum: int = -1


@dataclass(frozen=True, eq=False)
class MultistartResult:
    """What ``multistart`` returns: the ``best`` solution (of start ``best_start``; None when no start
    converged), the distinct ``optima`` (best first), every start's record, the backend and the wall time."""

    best: Solution | None
    best_start: int
    optima: tuple[Optimum, ...]
    starts: tuple[StartRecord, ...]
    backend: str
    wall_s: float

    @property
    def solves(self) -> int:
        return len(self.starts)

    def table(self) -> str:
        """The optima found and how often, as text."""
        ok = sum(s.success for s in self.starts)
        lines = [(f"{len(self.optima)} distinct local optima from {ok} of {len(self.starts)} converged starts "
                  f"({self.wall_s:.2f} s, {self.backend}):"),
                 f"  {'#':>3} {'objective':>14} {'count':>5}  starts"]
        for i, o in enumerate(self.optima):
            shown = ", ".join(str(s) for s in o.starts[:12]) + (" ..." if o.count > 12 else "")
            lines.append(f"  {i:>3} {o.objective:>14.8g} {o.count:>5}  {shown}")
        guess = self.starts[0] if self.starts else None
        if guess is not None:
            where = f"optimum {guess.optimum}" if guess.optimum >= 0 else f"no optimum ({guess.status})"
            lines.append(f"the class's guess (start 0) reached {where}")
        return "\n".join(lines)

    def report(self) -> dict[str, Any]:
        """JSON-able, for ``summary.json``."""
        return {"best_start": self.best_start, "wall_s": self.wall_s, "backend": self.backend,
                "optima": [{"objective": o.objective, "count": o.count, "starts": list(o.starts)} for o in self.optima],
                "starts": [{"index": s.index, "kind": s.kind, "status": s.status, "success": s.success,
                            "objective": s.objective, "iterations": s.iterations, "optimum": s.optimum}
                           for s in self.starts]}


def _compiled(structure: str, inputs: tuple | None = None):
    """The compiled problem of ``structure``, once per process, from ``inputs`` = (problem, scheme, settings) or
    from what ``multistart`` shared (``batch.cache.share``)."""
    problem, scheme, settings = shared(structure, inputs)
    return worker_cache(("multistart", structure), lambda: compile_problem(problem, scheme, **settings),
                        source=problem)


def _solve_start(compiled, index: int, perturbation: float, seed: int):
    if index == 0:
        return compiled.resolve()
    z = start_z(compiled, index, perturbation, seed)
    cold = {k: v for k, v in COLD_OPTIONS.items() if k not in compiled.options}
    guess = WarmStart(z=z, lam_z=np.zeros_like(z), lam_g=np.zeros(int(compiled.nlp.g.shape[0])))
    return compiled.resolve(initial_guess=guess, ipopt_options=cold)


def start_task(structure: str, index: int, perturbation: float, start_seed: int,
               inputs: tuple | None = None) -> Outcome:
    """One start (a batch task): solve the compiled problem from start ``index``; ``inputs`` (the problem, its
    scheme and settings) for a task sent to a Dask cluster."""
    compiled = _compiled(structure, inputs)
    lean = _solve_start(compiled, index, perturbation, start_seed)
    return Outcome(status=SOLVED if lean.success else FAILED, solver_status=lean.status.name,
                   objective=float(lean.objective), iterations=int(lean.iterations),
                   values={"start": index, "kind": kind_of(index)},
                   arrays={"x_points": np.asarray(lean.x_points), "u": np.asarray(lean.u), "p": np.asarray(lean.p)})


def multistart(problem: Any, scheme: Any = None, *, n: int = 16, perturbation: float = 0.3, seed: int = 0,
               workers: int = 0, scheduler: Any = None, store: Any = None, complementarity: Any = None,
               collision: Any = None, ipopt_options: Mapping[str, Any] | None = None,
               objective_tol: float = 1e-6, distance_tol: float = 1e-2, complementarity_tol: float = 1e-6
               ) -> MultistartResult:
    """Solve ``problem`` from ``n`` starts and return the best local optimum found (docs/multistart.md).

    Start 0 is the class's guess; the others are perturbed (``perturbation`` times each variable's scale) and
    uniform draws inside the bounds, reproducible from ``seed`` (``search/starts.py``). ``workers`` /
    ``scheduler`` / ``store``: where the starts run and where they are kept (``run_batch``: 0 = this process; a
    store makes the search resumable). ``scheme``, ``complementarity``, ``collision``, ``ipopt_options``,
    ``complementarity_tol``: as for ``pyrobocop.compile``. The converged starts are clustered into distinct optima
    by objective (``objective_tol``, relative) and trajectory distance (``distance_tol``, RMS of the scaled
    states and controls); ``best`` is re-solved here from the best start.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise IncompatibleOptionsError(f"multistart(n={n!r}): expected an integer >= 1")
    if not (np.isfinite(perturbation) and perturbation >= 0):
        raise IncompatibleOptionsError(f"multistart(perturbation={perturbation!r}): expected a finite number >= 0")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise IncompatibleOptionsError(f"multistart(seed={seed!r}): expected an integer")
    start = time.perf_counter()
    settings = {"complementarity": complementarity, "collision": collision,
                "ipopt_options": dict(ipopt_options or {}), "complementarity_tol": complementarity_tol}
    structure = structure_key(problem=problem, scheme=repr(scheme), settings=settings)
    name = type(problem).__name__
    inputs = (problem, scheme, settings)
    share(structure, inputs)
    carried = {"inputs": inputs} if scheduler is not None else {}
    tasks = [Task.call(start_task, {"structure": structure, "index": i, "perturbation": float(perturbation),
                                    "start_seed": int(seed), **carried}, label=f"{name} start {i}")
             for i in range(int(n))]
    batch = run_batch(tasks, workers=workers, scheduler=scheduler, store=store, quiet=True)
    records = batch.records
    ok = [i for i, r in enumerate(records) if r.status == SOLVED]
    trajectories = [np.hstack([records[i].arrays["x_points"].reshape(-1, records[i].arrays["x_points"].shape[-1]),
                               records[i].arrays["u"].reshape(-1, records[i].arrays["u"].shape[-1])]) for i in ok]
    optima = cluster(ok, [records[i].objective for i in ok], trajectories, objective_tol, distance_tol)
    which = {s: c for c, o in enumerate(optima) for s in o.starts}
    starts = tuple(StartRecord(index=i, kind=kind_of(i), status=r.solver_status or r.status,
                               success=r.status == SOLVED, objective=float(r.objective), iterations=int(r.iterations),
                               wall_s=float(r.wall_s), optimum=which.get(i, -1)) for i, r in enumerate(records))
    best, best_start = None, -1
    if optima:
        best_start = optima[0].starts[0]
        compiled = _compiled(structure)
        best = _solve_start(compiled, best_start, float(perturbation), int(seed)).to_solution()
        best = _with_report(best, {"multistart": {"best_start": best_start, "optima": len(optima)}})
    return MultistartResult(best=best, best_start=best_start, optima=optima, starts=starts, backend=batch.backend,
                            wall_s=time.perf_counter() - start)


def _with_report(solution: Solution, extra: Mapping[str, Any]) -> Solution:
    import dataclasses

    return dataclasses.replace(solution, report={**solution.report, **extra})
