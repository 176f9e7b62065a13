"""pyrobocop: optimal control, estimation and planning for robotic DAE systems with contact and obstacles."""

from ._solve import solve as solve
from .complementarity import BarrierLinked as BarrierLinked
from .complementarity import PerElement as PerElement
from .complementarity import PerPair as PerPair
from .derivatives.check import DerivativeCheck as DerivativeCheck
from .derivatives.check import check_derivatives as check_derivatives
from .errors import IncompatibleOptionsError as IncompatibleOptionsError
from .errors import ProblemDefinitionError as ProblemDefinitionError
from .errors import SolveFailed as SolveFailed
from .nlp.status import Status as Status
from .protocol.base import Problem as Problem
from .results.solution import Solution as Solution
from .results.solution import Stats as Stats
from .transcription.schemes import ExplicitEuler as ExplicitEuler
from .transcription.schemes import Legendre as Legendre
from .transcription.schemes import Radau as Radau

__version__ = "0.1.0"
