"""``solve``: the one entry point. Problem class in, ``Solution`` out; its steps are ``pipeline.py``'s, in order.

The shared steps used to live here and are still importable from this module (``build``, ``check_tolerance``,
``check_initial_point``, ``choose_initial_point``, ``adapt_start``, ``with_warm_options``, ``make_solution``,
``state_derivatives``, ``solve_stats``); new code imports them from ``pyrobocop.pipeline``.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from . import pipeline
from .collision import report as collision_report
from .collision.wrap import CollisionOptions
from .complementarity.base import Reformulation
from .errors import IncompatibleOptionsError, SolveInterrupted
from .nlp.ipopt import IpoptResult, IpoptSolver, check_options
from .nlp.start import StartOptions, plain_retry, retries_plain
from .nlp.status import Status
from .pipeline import Built as Built
from .pipeline import adapt_start as adapt_start
from .pipeline import build as build
from .pipeline import check_guess_finite as check_guess_finite
from .pipeline import check_initial_point as check_initial_point
from .pipeline import check_tolerance as check_tolerance
from .pipeline import choose_initial_point as choose_initial_point
from .pipeline import make_solution as make_solution
from .pipeline import solve_stats as solve_stats
from .pipeline import state_derivatives as state_derivatives
from .pipeline import with_warm_options as with_warm_options
from .protocol.interface import ProblemProtocol
from .results.solution import Solution
from .transcription.fesd import FESD
from .transcription.initial import InitialPoint
from .transcription.paths import Tracing
from .transcription.schemes import Scheme

log = logging.getLogger("pyrobocop")


def solve(problem: ProblemProtocol, scheme: Scheme | str | None = None, *, complementarity: Reformulation | None = None,
          ipopt_options: Mapping[str, Any] | None = None, verbose: bool = False,
          complementarity_tol: float = 1e-6, initial_guess: Solution | None = None,
          collision: CollisionOptions | float | None = None, tracing: Tracing | None = None,
          initial_point: InitialPoint | None = None, fesd: FESD | None = None) -> Solution:
    """Transcribe ``problem`` (a PyRoboCOP-protocol object) with ``scheme``, solve it with IPOPT, return a Solution.

    ``scheme``: ``Radau(K)`` (default ``Radau(1)``, implicit Euler), ``Legendre(K)`` or ``ExplicitEuler()``, or
    the command line's spelling of one (``"radau:3"``, ``"legendre:2"``, ``"explicit"``).
    ``complementarity``: a reformulation object for problems with pairs (``None`` picks the default).
    ``ipopt_options``: passed to IPOPT unchanged (``tol`` defaults to 1e-6). ``verbose`` shows IPOPT's progress.
    ``initial_guess``: a previous ``Solution`` of the same problem and scheme to start from (primal and dual).
    ``collision``: ``CollisionOptions(margin=..., formulation=...)`` or a bare margin, for classes with
    ``get_objects_info`` (default margin 0.02); the distances are in ``solution.report["collision"]``.
    ``initial_point``: ``InitialPoint(states=...)``, how the state guess IPOPT starts from is chosen (default: the
    class's guess unless a consistent candidate is measurably less infeasible; ``solution.report["initial_point"]``
    says which one was used), and whether IPOPT options follow from the start (``nlp/start.py``; the measured
    properties and the options set are in ``solution.report["start_options"]``). Ignored with ``initial_guess``.
    ``fesd``: ``FESD(...)``, finite elements with switch detection (element lengths are variables; docs/fesd.md):
    ``solution.times`` are then the solved element boundaries and ``solution.report["switches"]`` the switches.
    A solve that does not converge returns its last iterate with ``success=False``; it does not raise. Its
    ``objective``, ``max_violation`` and ``violations`` are evaluated at that iterate. Ctrl-C during IPOPT raises
    ``SolveInterrupted`` (a ``KeyboardInterrupt``) once IPOPT has stopped; its ``.solution`` is the last iterate.
    """
    start = time.perf_counter()
    complementarity_tol = pipeline.check_tolerance(complementarity_tol)
    options = check_options(ipopt_options)
    built = pipeline.build(problem, scheme, complementarity=complementarity, collision=collision, tracing=tracing,
                           fesd=fesd)
    problem, strategy, nlp = built.problem, built.strategy, built.nlp
    pipeline.check_initial_point(nlp)
    z0 = lam_z0 = lam_g0 = None
    chosen = None
    adapted: StartOptions | None = None
    plain_strategy, plain_options = strategy, options  # the retry's, without the start rules' options
    if initial_guess is not None:
        if initial_guess.z.size != nlp.z.shape[0] or initial_guess.lam_g.size != nlp.g.shape[0]:
            raise IncompatibleOptionsError("initial_guess comes from a problem of another size or scheme")
        pipeline.check_guess_finite(nlp, initial_guess)
        z0, lam_z0, lam_g0 = initial_guess.z, initial_guess.lam_z, initial_guess.lam_g
    else:
        begin = pipeline.start(built, initial_point, announce=True)
        chosen, z0, adapted, strategy = begin.choice, begin.z0, begin.adapted, begin.strategy
        if adapted is not None:
            options = {**adapted.ipopt, **options}
    if initial_guess is not None:
        options.setdefault("warm_start_init_point", "yes")
    transcribed = time.perf_counter()

    solvers: list[IpoptSolver] = []

    def finish(results: list[IpoptResult], history: dict[str, np.ndarray], retry: Mapping[str, Any] | None) \
            -> Solution:
        build_s = (transcribed - start) + (solvers[0].build_s if solvers else 0.0)
        solution = pipeline.make_solution(nlp, results, history, build_s, complementarity_tol,
                                          extra_build_s=sum(s.build_s for s in solvers[1:]))
        if chosen is not None:
            report = {**solution.report, "initial_point": chosen.report()}
            if adapted is not None:
                report["start_options"] = adapted.report(retry)
            solution = dataclasses.replace(solution, report=report)
        return collision_report.annotate(solution, problem)

    def attempt(strategy: Any, options: Mapping[str, Any], retry: Mapping[str, Any] | None = None) -> Solution:
        def make_solver(overrides: Mapping[str, Any] | None = None, defaults: Mapping[str, Any] | None = None,
                        **kwargs: Any) -> IpoptSolver:
            # precedence: a strategy's defaults < the user's ipopt_options < a strategy's overrides
            t = time.perf_counter()
            solver = IpoptSolver(nlp, {**(defaults or {}), **options, **(overrides or {})}, verbose=verbose,
                                 **kwargs)
            solver.build_s = time.perf_counter() - t
            solvers.append(solver)
            return solver

        try:
            if strategy is not None:
                results, history = strategy.run(nlp, make_solver, z0=z0, lam_z0=lam_z0, lam_g0=lam_g0,
                                                tol=complementarity_tol)
            else:
                results = [make_solver().solve(z0=z0, lam_z0=lam_z0, lam_g0=lam_g0)]
                history = results[0].history
        except SolveInterrupted as stop:
            # Ctrl-C: IPOPT has stopped; the caller gets the KeyboardInterrupt, carrying the last iterate
            stop.solution = finish([stop.result], stop.result.history, retry)
            raise
        return finish(results, history, retry)

    solution = attempt(strategy, options)
    if adapted is not None and adapted.changes and retries_plain(solution.status):
        # the start rules' options must never make a feasible problem fail: solve once more without them
        log.info("%s: %s with the start rules' options (%s); solving again with IPOPT's plain start",
                 nlp.transcription.spec.name, solution.status.name, ", ".join(adapted.ipopt or adapted.warm))
        retry = plain_retry(solution.status, solution.iterations, solution.stats.wall_solve_s)
        # the record passed in is what a Ctrl-C during the retry carries; a finished retry's is written below
        plain = attempt(plain_strategy, plain_options, {**retry, "status": Status.INTERRUPTED.name})
        retry["status"] = plain.status.name
        retry["kept"] = "plain" if plain.success else "adapted"
        if plain.success:
            solution = plain
        solution = dataclasses.replace(solution, report={**solution.report,
                                                         "start_options": adapted.report(retry)})
    return solution
