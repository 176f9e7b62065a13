"""Solve an estimation problem: ``estimate``, on the problem's grid or, with FESD, on a moving grid in three stages.

Why stages: started from the class's guess, FESD's homotopy (from delta = 1) lets the parameters wander while the
element lengths and the relaxed switches settle, and on the cart-pole with soft walls it ends at fits far worse
than the fixed grid's (BENCHMARKS.md §18). Started directly from the fixed grid's solution it fares no
better: that point violates the cross-complementarity rows wherever a switch falls inside an element, and the first
iterations leave it. A good FESD fit exists next to the fixed grid's, and it is reached by the route in
``_in_stages``: the fixed grid's estimate, the switches located with the parameters held there, then everything free.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .. import pipeline
from .._solve import solve
from ..complementarity import FESD_WARM_OPTIONS, Homotopy
from ..complementarity.options import NO_DELAYED_PIVOTS
from ..parametric.warm import WarmStart
from ..results.solution import Solution
from ..transcription.fesd import FESD
from .moving import MovingGridEstimation
from .problem import EstimationProblem, EstimationResult, result_of

#: Stage 2 (parameters pinned): a short homotopy from the fixed grid's primal point, FESD's primal-only warm stages
#: without MUMPS' automatic scaling (with it the same iterations took longer: BENCHMARKS.md §18).
PINNED_COMPLEMENTARITY = Homotopy(deltas=(1e-6, 1e-8), warm_options={**FESD_WARM_OPTIONS, "mumps_scaling": 0})
#: Stage 2's IPOPT options beneath the user's: MUMPS without threshold pivoting (``NO_DELAYED_PIVOTS``). With it,
#: pinned stages of the study's problems took up to 3 s per iteration, one ran out of 600 s; without it, the one
#: measured again solved in 10-21 s (BENCHMARKS.md §18).
PINNED_OPTIONS = dict(NO_DELAYED_PIVOTS)
#: Stage 3 (everything free), started from stage 2's primal point only.
FREE_COMPLEMENTARITY = Homotopy(deltas=(1e-6, 1e-8))
#: Stage 3's IPOPT options beneath the user's: a small initial barrier parameter. From stage 2's point with IPOPT's
#: own mu_init (0.1) the barrier terms outweigh a fit of 1e-5 to 1e-4, and the first iterations left stage 2's fit for
#: local optima up to 12 times worse (so did a primal-dual start from stage 2): BENCHMARKS.md §18.
FREE_OPTIONS = {"mu_init": 1e-6}
#: A last stage whose objective is above this multiple of stage 1's is reported: FESD's more accurate model fits the
#: data about as well as the fixed grid or better, so a fit this much worse is a local optimum of the FESD problem
#: (on 24 of the study's problems 0.97-1.02 times stage 1's; 4.0 times at a local optimum 5.9 % off that an earlier
#: route reached: BENCHMARKS.md §18).
WORSE_FIT = 2.0


@dataclass(frozen=True)
class Stage:
    """One solve of the staged FESD estimate, for ``Solution.report["estimation stages"]``: its estimate ``p`` (the
    NLP's parameters) with the solve's status (``success``: ``Solution.success``), iterations, objective and wall
    time."""

    name: str
    status: str
    success: bool
    iterations: int
    objective: float
    wall_s: float
    p: tuple[float, ...]


def estimate(problem: EstimationProblem, scheme=None, *, ipopt_options: dict | None = None, initial_guess=None,
             complementarity=None, verbose: bool = False, fesd: FESD | None = None) -> EstimationResult:
    """Solve ``problem``; the estimate and the fit also go into ``Solution.report``.

    ``fesd``: finite elements with switch detection (``FESD(...)``, a Radau scheme): the problem is solved as a
    ``MovingGridEstimation`` (``moving.py``) with ``fesd.elements_per_interval`` elements (default 2) per element of
    its grid, whose lengths FESD moves onto the contact switches; the solution then holds a clock state last.
    Without ``initial_guess`` it is solved in three stages (``_in_stages``), each listed in
    ``Solution.report["estimation stages"]``; ``complementarity`` is then the last stage's reformulation (default
    ``FREE_COMPLEMENTARITY``). With ``initial_guess`` (a solution of the FESD problem) one FESD solve starts from it,
    with the same short homotopy by default (FESD's own, from delta = 1, would leave the guess)."""
    if fesd is None:
        sol = solve(problem, scheme, ipopt_options=ipopt_options, initial_guess=initial_guess,
                    complementarity=complementarity, verbose=verbose)
        return result_of(problem, sol, problem.measurements)
    target = MovingGridEstimation(problem, fesd.elements_per_interval or 2)
    fesd = replace(fesd, elements_per_interval=target.m)
    if initial_guess is not None:
        sol = solve(target, scheme, ipopt_options=ipopt_options, initial_guess=initial_guess,
                    complementarity=FREE_COMPLEMENTARITY if complementarity is None else complementarity,
                    verbose=verbose, fesd=fesd)
    else:
        sol = _in_stages(target, scheme, fesd, dict(ipopt_options or {}), complementarity, verbose)
    return result_of(target, sol, problem.measurements)


def _in_stages(target: MovingGridEstimation, scheme: Any, fesd: FESD, options: dict, complementarity: Any,
               verbose: bool) -> Solution:
    """1. the fixed grid of ``target`` (the same m elements per sample, lengths nominal; ``_Stages.fixed_grid``);
    2. FESD with the parameters pinned to stage 1's estimate, from stage 1's primal point (lengths nominal): the
    boundaries move onto the switches of that model, a simulation with a fit to the data;
    3. FESD with the parameters free, from stage 2's primal point.
    The last stage's solution is returned (its status is the estimate's), with every stage in its report."""
    stages = _Stages(scheme, verbose)
    fixed = stages.fixed_grid(target, options)
    pinned = _PinnedParameters(target, fixed.p)
    run_pinned = stages.run("FESD, parameters pinned to the fixed grid's", pinned, fesd=fesd,
                            ipopt_options={**PINNED_OPTIONS, **options, "warm_start_init_point": "no"},
                            initial_guess=_on_moving_grid(pinned, scheme, fesd, fixed),
                            complementarity=PINNED_COMPLEMENTARITY)
    free = stages.run("FESD", target, fesd=fesd, ipopt_options={**FREE_OPTIONS, **options,
                                                                "warm_start_init_point": "no"},
                      initial_guess=run_pinned,
                      complementarity=FREE_COMPLEMENTARITY if complementarity is None else complementarity)
    doubts = _doubts(stages.done[-3:-1], stages.done[-1])  # stage 1's last solve and stage 2, then stage 3
    if doubts:
        warnings.warn(f"estimate(..., fesd=): {'; '.join(doubts)}; see Solution.report['estimation stages']",
                      RuntimeWarning, stacklevel=3)
    report = {**free.report, "estimation stages": [{**vars(s), "p": list(s.p)} for s in stages.done],
              "estimation wall_s": sum(s.wall_s for s in stages.done)}
    return replace(free, report=report)


def _doubts(continued: list[Stage], last: Stage) -> list[str]:
    """Why the staged estimate is in doubt: a stage the route ``continued`` from did not solve (the last stage may
    still converge, from their last iterate, to a local optimum far from the one the stages lead to), or the
    ``last`` stage's fit is more than ``WORSE_FIT`` times the fixed grid's (``continued[0]``)."""
    doubts = [f"a stage before the last did not solve ({s.name}: {s.status})" for s in continued if not s.success]
    first = continued[0]
    if first.success and last.success and last.objective > WORSE_FIT * first.objective:
        doubts.append(f"the last stage's fit ({last.objective:.3g}) is {last.objective / first.objective:.3g} times "
                      f"the fixed grid's ({first.objective:.3g}): a local optimum of the FESD problem")
    return doubts


@dataclass
class _Stages:
    """The solves of one staged estimate, in order (``done``)."""

    scheme: Any
    verbose: bool
    done: list[Stage] = field(default_factory=list)

    def run(self, name: str, problem: Any, **kwargs: Any) -> Solution:
        start = time.perf_counter()
        sol = solve(problem, self.scheme, verbose=self.verbose, **kwargs)
        self.done.append(Stage(name, sol.status.name, sol.success, int(sol.iterations), float(sol.objective),
                               time.perf_counter() - start, tuple(float(v) for v in np.ravel(sol.p))))
        return sol

    def fixed_grid(self, target: MovingGridEstimation, options: dict) -> Solution:
        """Stage 1: ``target`` on its fixed grid from the class's guess; when that does not solve, the problem on
        its own grid, then ``target`` again with the parameters started at that estimate (the restated grid can end
        with a singular KKT matrix where the problem's own grid solves: BENCHMARKS.md §18)."""
        fixed = self.run("fixed grid", target, ipopt_options=options)
        if fixed.success:
            return fixed
        own = self.run("the problem's own grid", target.problem, ipopt_options=options)
        return self.run("fixed grid, from the own grid's estimate", _StartedAt(target, own.p), ipopt_options=options)


def _on_moving_grid(problem: Any, scheme: Any, fesd: FESD, fixed: Solution) -> WarmStart:
    """``fixed`` (a solution of ``problem`` on its fixed grid) as a primal start of ``problem``'s FESD NLP (as stage
    2 solves it): the same values, the element lengths nominal, no multipliers."""
    nlp = pipeline.build(problem, scheme, fesd=fesd, complementarity=PINNED_COMPLEMENTARITY).nlp
    moving = nlp.transcription.layout
    z = moving.pack(fixed.x, np.asarray(fixed.x_points)[:, : moving.K_s, :], fixed.y, fixed.u, fixed.p)
    return WarmStart(z=z, lam_z=np.zeros(z.size), lam_g=np.zeros(nlp.g.shape[0]))


class _StartedAt(MovingGridEstimation):
    """``target``'s problem with the parameters' initial point ``p``."""

    def __init__(self, target: MovingGridEstimation, p: Any) -> None:
        super().__init__(target.problem, target.m)
        self._p = np.asarray(p, dtype=float).ravel()

    def initialpoint_params(self):
        return self._p


class _PinnedParameters(_StartedAt):
    """``target``'s problem with the parameters held at ``p`` (bounds lb = ub)."""

    def bounds_params(self):
        return self._p, self._p
