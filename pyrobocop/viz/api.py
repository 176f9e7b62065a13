"""``pyrobocop.plot``: the figures of any solved problem, the user's own included."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..results.solution import Solution


def plot(solution: Solution, problem: Any = None, *, out: str | Path,
         labels: Mapping[str, Sequence[str]] | None = None) -> list[Path]:
    """Write the figures of ``solution`` into the folder ``out`` and return their paths.

    Always: ``states.png``, and ``controls.png`` / ``algebraic.png`` / ``collision_variables.png`` when the
    problem has such variables, against physical time, labelled with the problem's names and units (``labels``
    overrides them: ``{"x": [...], "u": [...], "y": [...]}``). With the ``problem`` that was solved: its finite
    bounds near the values (dashed) and its final-state targets, and for a problem with obstacles the path among
    the obstacles and the distance of every pair (``collision_path.png``, ``collision_distances.png``).
    Figures are drawn on matplotlib's Agg canvas (no pyplot, no window) and written atomically.
    """
    from ..protocol.adapter import has_method, read_problem
    from .limits import Limits
    from .plots import plot_solution

    limits = Limits.of(read_problem(problem)) if problem is not None else None
    written = plot_solution(solution, out, labels=labels, limits=limits)
    if problem is not None and has_method(problem, "get_objects_info"):
        from .collision import collision_plots

        written += collision_plots(solution, problem, out)
    return written
