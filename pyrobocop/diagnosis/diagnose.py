"""``pyrobocop.diagnose``: why a problem is infeasible, by the names of its constraints (docs/diagnose.md).

Build the problem as ``solve`` does (``_solve.build``), group its constraints (``groups.py``), solve the elastic
problem once (``elastic.py``) from a failed solve's iterate or the problem's own start, and when it needs a slack,
find a minimal conflicting set with the deletion filter (``conflict.py``), whose tests are tasks of the batch runner
(in this process, on local workers or on a Dask cluster: each worker builds the elastic problem once,
``batch.worker_cache``).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import _solve
from ..batch import FAILED, SOLVED, Outcome, Task, run_batch, worker_cache
from ..batch.cache import share, shared, structure_key
from ..errors import IncompatibleOptionsError
from ..search.guesses import rollout
from .conflict import deletion_filter
from .elastic import ElasticProblem, ElasticResult
from .groups import DEFAULT_HARD, KINDS, Constraints, constraints
from .report import Diagnosis, Relaxation, spans

log = logging.getLogger("pyrobocop")


@dataclass(frozen=True)
class DiagnoseOptions:
    """How a diagnosis runs.

    ``hard``: kinds of groups that are never relaxed (``groups.KINDS``; default the dynamics and the initial state:
    the model). ``feasibility_tol``: a group is violated when one of its slacks exceeds this (in its unit).
    ``max_solves``: at most this many elastic solves in all (the first included); when the filter runs out, the
    conflicting set found so far is reported as not proven minimal. ``round_size``: tests per round of the filter
    (run in parallel; the result depends on it, not on the workers). ``weights``: the L1 weight of a group, by its
    name or kind (default 1). ``ipopt_options``: over the elastic solves' own (``elastic.ELASTIC_OPTIONS``).
    """

    hard: tuple[str, ...] = DEFAULT_HARD
    feasibility_tol: float = 1e-6
    max_solves: int = 60
    round_size: int = 2
    weights: Mapping[str, float] = field(default_factory=dict)
    ipopt_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        unknown = sorted(set(self.hard) - set(KINDS))
        if unknown:
            raise IncompatibleOptionsError(f"DiagnoseOptions(hard=...): unknown kinds {unknown}; expected some of "
                                           f"{list(KINDS)}")
        object.__setattr__(self, "hard", tuple(self.hard))
        if not (np.isfinite(self.feasibility_tol) and self.feasibility_tol > 0):
            raise IncompatibleOptionsError(
                f"DiagnoseOptions(feasibility_tol={self.feasibility_tol!r}): expected a finite number > 0")
        for name in ("max_solves", "round_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise IncompatibleOptionsError(f"DiagnoseOptions({name}={value!r}): expected an integer >= 1")
        for key, w in self.weights.items():
            if not (np.isfinite(w) and w > 0):
                raise IncompatibleOptionsError(f"DiagnoseOptions(weights[{key!r}]={w!r}): expected a number > 0")


@dataclass(frozen=True, eq=False)
class _Context:
    """What every elastic solve of one diagnosis shares (built once per process)."""

    name: str
    cons: Constraints
    elastic: ElasticProblem
    z_start: np.ndarray
    tolerance: float
    z_second: np.ndarray  # the rollout of z_start (z_start itself when the rollout does not converge)

    def solve(self, mask: np.ndarray, z_ref: np.ndarray) -> tuple[ElasticResult, int]:
        """The elastic solve from ``z_ref`` and, when that leaves a slack above the tolerance, from ``z_second``;
        the better of the two (lower weighted L1 norm) and the number of solves."""
        r = self.elastic.solve(mask, z_ref)
        if r.converged and not np.any(r.violation[mask] > self.tolerance):
            return r, 1
        again = self.elastic.solve(mask, self.z_second)
        if again.converged and (not r.converged or again.objective < r.objective):
            return again, 2
        return r, 2


def _build(problem: Any, scheme: Any, collision: Any, options: DiagnoseOptions) -> _Context:
    built = _solve.build(problem, scheme, collision=collision)
    nlp = built.nlp
    tr = nlp.transcription
    cons = constraints(built, options.hard)
    weights = np.array([options.weights.get(g.name, options.weights.get(g.kind, 1.0)) for g in cons.groups],
                       dtype=float)
    elastic = ElasticProblem(tr.z, cons, tr.runtime.q, tr.runtime.values(), weights,
                             ipopt_options=dict(options.ipopt_options))
    z_start = tr.layout.guess(_solve.choose_initial_point(built, None).guess)
    # a second start where the dynamics hold: the model simulated under the guessed controls (the elastic problem
    # is not convex; from a point far from the dynamics a local solve can stop with slack a feasible point avoids)
    simulated = rollout(built, np.clip(z_start, *tr.layout.bounds()))
    return _Context(name=tr.spec.name, cons=cons, elastic=elastic, z_start=z_start,
                    tolerance=options.feasibility_tol, z_second=z_start if simulated is None else simulated)


def _context(structure: str, inputs: tuple | None = None) -> _Context:
    """The elastic problem of ``structure``, built once per process from ``inputs`` = (problem, scheme, collision,
    options) or from what ``diagnose`` shared (``batch.cache.share``)."""
    given = shared(structure, inputs)
    return worker_cache(("diagnosis", structure), lambda: _build(*given), source=given[0])


def elastic_test(structure: str, active: list[int], z_ref: np.ndarray, inputs: tuple | None = None) -> Outcome:
    """One test of the filter (a batch task): the elastic solve with the groups ``active`` relaxed and the
    others left out (``_Context.solve``: from ``z_ref``, and from the rollout when that leaves a slack);
    ``values``: each group's largest slack of the better solve
    (``violation``) and the number of solves. ``inputs``: the problem and its options, for a task sent to a Dask
    cluster (otherwise shared by ``diagnose``)."""
    ctx = _context(structure, inputs)
    mask = np.zeros(len(ctx.cons.groups), bool)
    mask[list(active)] = True
    r, solves = ctx.solve(mask, z_ref)
    return Outcome(status=SOLVED if r.converged else FAILED, solver_status=r.status, iterations=r.iterations,
                   objective=float(np.sum(r.violation[mask])), values={"violation": r.violation.tolist(),
                                                                       "solves": solves})


def diagnose(problem: Any, scheme: Any = None, *, solution: Any = None, collision: Any = None,
             options: DiagnoseOptions | None = None, workers: int = 0, scheduler: Any = None,
             store: Any = None) -> Diagnosis:
    """Say which constraints of ``problem`` conflict, by name (docs/diagnose.md).

    ``scheme``/``collision`` as for ``solve`` (the same transcription). ``solution``: a failed ``Solution`` of that
    problem and scheme; the elastic solve starts from its iterate (default: the problem's own start).
    ``options``: ``DiagnoseOptions``. ``workers`` / ``scheduler`` / ``store``: where the filter's tests run
    (``run_batch``: 0 = this process, n local worker processes, or a Dask scheduler; a store keeps every test).
    Returns a ``Diagnosis``: feasible after one elastic solve, or the relaxations the elastic solve needs (by group,
    amount in the group's unit and elements) and a minimal conflicting set of groups.
    """
    options = DiagnoseOptions() if options is None else options
    if not isinstance(options, DiagnoseOptions):
        raise IncompatibleOptionsError(f"diagnose(options={options!r}): expected DiagnoseOptions(...)")
    start = time.perf_counter()
    structure = structure_key(problem=problem, scheme=repr(scheme), collision=collision, options=options)
    inputs = (problem, scheme, collision, options)
    share(structure, inputs)
    ctx = _context(structure)
    cons, n_groups = ctx.cons, len(ctx.cons.groups)
    z_ref = ctx.z_start
    if solution is not None:
        z = np.asarray(solution.z, float).reshape(-1)
        if z.size != z_ref.size:
            raise IncompatibleOptionsError(
                f"diagnose(solution=...): its z has {z.size} entries; the problem with this scheme has {z_ref.size}")
        z_ref = z
    relaxable = sorted(set(cons.group[cons.group >= 0].tolist()))
    everything = np.zeros(n_groups, bool)
    everything[relaxable] = True
    first, first_solves = ctx.solve(everything, z_ref)
    tol = options.feasibility_tol
    violated = [g for g in relaxable if first.violation[g] > tol]
    relaxations = _relaxations(cons, first, violated, tol)
    base = {"problem": ctx.name, "status": first.status, "tolerance": tol, "groups": cons.groups,
            "times": cons.time[cons.group >= 0], "slack": first.slack[cons.group >= 0],
            "group_of": cons.group[cons.group >= 0], "z": first.z}
    if not first.converged:
        log.warning("%s: the elastic solve did not converge (%s): the hard constraints (%s) may be inconsistent "
                    "themselves; DiagnoseOptions(hard=()) relaxes them too", ctx.name, first.status,
                    ", ".join(options.hard) or "none")
    if not violated and first.converged:
        return Diagnosis(feasible=True, relaxations=(), conflicting=(), minimal=True, solves=first_solves,
                         wall_s=time.perf_counter() - start, **base)
    if not first.converged:  # nothing to filter: the hard part alone may have no solution
        return Diagnosis(feasible=False, relaxations=relaxations, conflicting=(), minimal=False,
                         solves=first_solves, wall_s=time.perf_counter() - start, **base)

    def tests(masks: Sequence[np.ndarray]) -> list[tuple[bool | None, int]]:
        carried = {"inputs": inputs} if scheduler is not None else {}
        tasks = [Task.call(elastic_test, {"structure": structure, "active": np.flatnonzero(m).tolist(),
                                          "z_ref": first.z, **carried},
                           label=f"diagnosis of {ctx.name}: {int(m.sum())} groups") for m in masks]
        result = run_batch(tasks, workers=workers, scheduler=scheduler, store=store, quiet=True)
        answers: list[tuple[bool | None, int]] = []
        for m, record in zip(masks, result.records, strict=True):
            n = int(record.values.get("solves", 1)) if record.values else 1
            if record.status != SOLVED:
                answers.append((None, n))
                continue
            v = np.asarray(record.values["violation"], float)
            answers.append((bool(not np.any(v[m] > tol)), n))
        return answers

    search = deletion_filter(relaxable, first.violation, n_groups, tests, tol, options.max_solves - first_solves,
                             options.round_size)
    conflicting = tuple(cons.groups[g] for g in search.members)
    return Diagnosis(feasible=False, relaxations=relaxations, conflicting=conflicting, minimal=search.proven,
                     solves=first_solves + search.solves, wall_s=time.perf_counter() - start, **base)


def _relaxations(cons: Constraints, r: ElasticResult, violated: list[int], tol: float) -> tuple[Relaxation, ...]:
    out = []
    for g in violated:
        sel = (cons.group == g) & (r.slack > tol)
        out.append(Relaxation(group=cons.groups[g], amount=float(r.violation[g]), elements=spans(cons.element[sel])))
    return tuple(sorted(out, key=lambda x: -x.amount))
