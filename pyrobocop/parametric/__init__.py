"""Compile once, solve many: ``compile_problem`` (``pyrobocop.compile``), its warm starts and lean re-solves."""

from .compiled import CompiledProblem, compile_problem
from .lean import LeanSolution
from .warm import WarmStart

__all__ = ["CompiledProblem", "LeanSolution", "WarmStart", "compile_problem"]
