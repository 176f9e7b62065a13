"""pyrobocop: optimal control, estimation and planning for robotic DAE systems with contact and obstacles.

The names below are the public API (``__all__``, listed with a line each in docs/reference/api.md); the
subpackages ``mpc`` and ``estimation`` are reached as ``pyrobocop.mpc`` and ``pyrobocop.estimation``.
``pyrobocop.compile`` is ``compile_problem`` under its short name, kept out of ``__all__`` so that
``from pyrobocop import *`` does not shadow the builtin ``compile``.
"""

from . import estimation, mpc
from ._solve import solve
from ._version import __version__
from .collision import (
    CollisionDistances,
    CollisionOptions,
    MinimumDistance,
    SeparatingHyperplane,
    collision_distances,
    polytope_distance,
    with_collision_avoidance,
)
from .complementarity import (
    BarrierLinked,
    ComplementarityReport,
    Homotopy,
    Penalty,
    PerElement,
    PerPair,
    complementarity_report,
)
from .derivatives import DerivativeCheck, check_derivatives
from .diagnosis import DiagnoseOptions, Diagnosis, diagnose
from .errors import (
    ClosedLoopInterrupted,
    IncompatibleOptionsError,
    OutputPathError,
    ProblemDefinitionError,
    SolutionFileError,
    SolveFailed,
    SolveInterrupted,
    StaleCompiledProblem,
)
from .filippov import FilippovProblem, FilippovSystem
from .modes import (
    EnumerationResult,
    Mode,
    ModeSequence,
    ModeSequenceSolution,
    enumerate_mode_sequences,
    solve_mode_sequence,
)
from .nlp import RTI, Fatrop, Ipopt, Status
from .parametric import CompiledProblem, LeanSolution, WarmStart, compile_problem
from .protocol import ControlGrid, Conventions, PointBounds, PointConstraint, Problem
from .results import Solution, Stats
from .search import MultistartResult, multistart
from .transcription import BuildPath, ExplicitEuler, InitialPoint, Legendre, Radau, Tracing
from .transcription.fesd import FESD
from .viz.api import plot

compile = compile_problem  # the documented short name (see the docstring)

__all__ = [
    # solve, compile, check
    "solve", "compile_problem", "check_derivatives", "DerivativeCheck",
    # schemes and the build
    "Radau", "Legendre", "ExplicitEuler", "InitialPoint", "Tracing", "BuildPath",
    # complementarity
    "PerPair", "PerElement", "Penalty", "Homotopy", "BarrierLinked", "complementarity_report",
    "ComplementarityReport",
    # switch detection and Filippov systems
    "FESD", "FilippovSystem", "FilippovProblem",
    # collision avoidance
    "with_collision_avoidance", "CollisionOptions", "MinimumDistance", "SeparatingHyperplane",
    "collision_distances", "CollisionDistances", "polytope_distance",
    # solvers and results
    "Ipopt", "Fatrop", "RTI", "Status", "Solution", "Stats",
    # compiled problems
    "CompiledProblem", "LeanSolution", "WarmStart",
    # the protocol's optional parts
    "Problem", "Conventions", "ControlGrid", "PointBounds", "PointConstraint",
    # why infeasible, better local optima
    "diagnose", "Diagnosis", "DiagnoseOptions", "multistart", "MultistartResult",
    # figures
    "plot",
    # mode sequences
    "Mode", "ModeSequence", "solve_mode_sequence", "ModeSequenceSolution", "enumerate_mode_sequences",
    "EnumerationResult",
    # subpackages
    "mpc", "estimation",
    # errors
    "ProblemDefinitionError", "IncompatibleOptionsError", "SolveFailed", "SolveInterrupted", "StaleCompiledProblem",
    "OutputPathError", "SolutionFileError", "ClosedLoopInterrupted",
    "__version__",
]
