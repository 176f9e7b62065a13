"""``pyrobocop solve NAME --starts N``, ``--guess G`` and ``--diagnose``: the multi-start search, a named starting
guess and the infeasibility diagnosis of a bundled example (thin: call the API, print, put the reports in
``summary.json``).

A solve that fails as infeasible (IPOPT's ``Infeasible_Problem_Detected``, or a failed restoration) is diagnosed
without being asked; ``--diagnose`` asks for it whatever the outcome.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..nlp.status import Status
from ..results.solution import Solution
from ..transcription.schemes import Scheme
from .output import echo
from .usage import UsageError

#: the solve statuses that make ``pyrobocop solve`` diagnose without being asked
INFEASIBLE = (Status.INFEASIBLE_PROBLEM_DETECTED, Status.RESTORATION_FAILED)


def _plain(example: Any, what: str) -> None:
    if example.run is not None:
        raise UsageError(f"example {example.name!r} runs its own solves; {what} needs an example solved by one "
                         "`pyrobocop.solve` call")


def check_search(example: Any, starts: int | None, diagnose: bool, guess: str | None = None) -> None:
    """Refuse the options before anything is solved when the example cannot take them."""
    if guess is not None:
        if starts is not None:
            raise UsageError("--guess and --starts: the starts draw their own guesses; give one of them")
        _plain(example, "--guess")
    if starts is not None:
        if starts < 1:
            raise UsageError(f"--starts {starts}: expected an integer >= 1")
        _plain(example, "--starts")
    if diagnose:
        _plain(example, "--diagnose")


def multistart_example(example: Any, kwargs: Mapping[str, Any], scheme: Scheme | None, starts: int,
                       workers: int) -> tuple[Any, Solution]:
    """The example solved from ``starts`` starts; the table of optima is printed and kept in the report."""
    from ..search import multistart

    problem = example.factory(**kwargs)
    solve_kwargs = dict(example.solve_kwargs)
    result = multistart(problem, scheme or example.scheme, n=starts, workers=workers,
                        ipopt_options=dict(example.ipopt_options), **solve_kwargs)
    for line in result.table().splitlines():
        echo(line)
    if result.best is None:
        raise UsageError(f"--starts {starts}: no start converged ({', '.join(s.status for s in result.starts)})")
    full = result.report()
    brief = {"best_start": full["best_start"], "starts": len(full["starts"]),
             "converged": sum(s["success"] for s in full["starts"]), "wall_s": full["wall_s"],
             "optima": [{"objective": o["objective"], "count": o["count"]} for o in full["optima"]]}
    report = {**result.best.report, "multistart": brief}
    return problem, dataclasses.replace(result.best, report=report)


def guessed_example(example: Any, kwargs: Mapping[str, Any], scheme: Scheme | None, guess: str,
                    verbose: bool) -> tuple[Any, Solution]:
    """The example solved from the named guess (``search.guesses``; ``auto``: the chain ``solve_guessed``)."""
    from ..search.guesses import solve_from, solve_guessed

    problem = example.factory(**kwargs)
    settings = {"ipopt_options": dict(example.ipopt_options), "verbose": verbose, **example.solve_kwargs}
    scheme = scheme or example.scheme
    if guess == "auto":
        return problem, solve_guessed(problem, scheme, **settings)
    return problem, solve_from(problem, guess, scheme, **settings)


def maybe_diagnose(example: Any, kwargs: Mapping[str, Any], scheme: Scheme | None, problem: Any,
                   solution: Solution, asked: bool, out: Path) -> tuple[Solution, list[Path]]:
    """Diagnose when ``asked`` or when the solve failed as infeasible: print the diagnosis, write
    ``diagnosis.png`` and put the report in the solution's ``report["diagnosis"]`` (so in ``summary.json``)."""
    if not asked and (solution.status not in INFEASIBLE or example.run is not None):
        return solution, []
    from ..diagnosis import diagnose
    from ..viz.figure import save_figure

    problem = problem if problem is not None else example.factory(**kwargs)
    collision = example.solve_kwargs.get("collision")
    result = diagnose(problem, scheme or example.scheme, solution=solution, collision=collision)
    for line in result.summary().splitlines():
        echo(line)
    written = [] if result.feasible else [save_figure(result.figure(), out / "diagnosis.png")]
    return dataclasses.replace(solution, report={**solution.report, "diagnosis": result.report()}), written
