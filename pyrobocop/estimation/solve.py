"""Solve an estimation problem: ``estimate`` (on the problem's grid, or on a moving grid with FESD)."""

from __future__ import annotations

from dataclasses import replace

from .._solve import solve
from ..transcription.fesd import FESD
from .moving import MovingGridEstimation
from .problem import EstimationProblem, EstimationResult, result_of


def estimate(problem: EstimationProblem, scheme=None, *, ipopt_options: dict | None = None, initial_guess=None,
             complementarity=None, verbose: bool = False, fesd: FESD | None = None) -> EstimationResult:
    """Solve ``problem``; the estimate and the fit also go into ``Solution.report``.

    ``fesd``: finite elements with switch detection (``FESD(...)``, a Radau scheme): the problem is solved as a
    ``MovingGridEstimation`` (``moving.py``) with ``fesd.elements_per_interval`` elements (default 2) per element of
    its grid, whose lengths FESD moves onto the contact switches; the solution then holds a clock state last."""
    target: EstimationProblem | MovingGridEstimation = problem
    if fesd is not None:
        target = MovingGridEstimation(problem, fesd.elements_per_interval or 2)
        fesd = replace(fesd, elements_per_interval=target.m)
    sol = solve(target, scheme, ipopt_options=ipopt_options, initial_guess=initial_guess,
                complementarity=complementarity, verbose=verbose, fesd=fesd)
    return result_of(target, sol, problem.measurements)
