"""The boundary: a user's class in the PyRoboCOP protocol in, a validated, frozen ``ProblemSpec`` out
(``read_problem``); ``Problem`` is an optional base class with the protocol's defaults, and the optional methods'
value types (``Conventions``, ``ControlGrid``, ``PointBounds``, ``PointConstraint``) live here too."""

from .adapter import read_problem
from .base import Problem
from .compat import numpy_aliases
from .extensions import ControlGrid, Conventions, PointBounds, PointConstraint
from .interface import ProblemProtocol
from .scalar import Scalar, SymbolicNumberError, SymbolicTruthError
from .spec import PairSpec, ProblemSpec

__all__ = ["ControlGrid", "Conventions", "PairSpec", "PointBounds", "PointConstraint", "Problem", "ProblemProtocol",
           "ProblemSpec", "Scalar", "SymbolicNumberError", "SymbolicTruthError", "numpy_aliases", "read_problem"]
