"""Compile once, solve many: ``compile_problem`` (``pyrobocop.compile``), its warm starts and lean re-solves."""

from .compiled import CompiledProblem as CompiledProblem
from .compiled import compile_problem as compile_problem
from .lean import LeanSolution as LeanSolution
from .warm import WarmStart as WarmStart
