"""What a solve returns: ``Solution`` (trajectories, status, diagnostics, ``save``/``load``) and its ``Stats``;
the per-block ``Violation`` report."""

from .diagnostics import Violation
from .solution import Solution, Stats

__all__ = ["Solution", "Stats", "Violation"]
