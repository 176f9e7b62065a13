"""Compile once, solve many: ``compile_problem`` (``pyrobocop.compile``) and its warm starts."""

from .compiled import CompiledProblem as CompiledProblem
from .compiled import compile_problem as compile_problem
from .warm import WarmStart as WarmStart
