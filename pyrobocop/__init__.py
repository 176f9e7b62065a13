"""pyrobocop: optimal control, estimation and planning for robotic DAE systems with contact and obstacles."""

from ._solve import solve as solve
from .collision import CollisionDistances as CollisionDistances
from .collision import CollisionOptions as CollisionOptions
from .collision import MinimumDistance as MinimumDistance
from .collision import SeparatingHyperplane as SeparatingHyperplane
from .collision import collision_distances as collision_distances
from .collision import polytope_distance as polytope_distance
from .collision import with_collision_avoidance as with_collision_avoidance
from .complementarity import BarrierLinked as BarrierLinked
from .complementarity import ComplementarityReport as ComplementarityReport
from .complementarity import Homotopy as Homotopy
from .complementarity import Penalty as Penalty
from .complementarity import PerElement as PerElement
from .complementarity import PerPair as PerPair
from .complementarity import complementarity_report as complementarity_report
from .derivatives.check import DerivativeCheck as DerivativeCheck
from .derivatives.check import check_derivatives as check_derivatives
from .errors import IncompatibleOptionsError as IncompatibleOptionsError
from .errors import OutputPathError as OutputPathError
from .errors import ProblemDefinitionError as ProblemDefinitionError
from .errors import SolutionFileError as SolutionFileError
from .errors import SolveFailed as SolveFailed
from .errors import SolveInterrupted as SolveInterrupted
from .modes.enumerate import EnumerationResult as EnumerationResult
from .modes.enumerate import enumerate_mode_sequences as enumerate_mode_sequences
from .modes.results import ModeSequenceSolution as ModeSequenceSolution
from .modes.sequence import Mode as Mode
from .modes.sequence import ModeSequence as ModeSequence
from .modes.sequence import solve_mode_sequence as solve_mode_sequence
from .nlp.status import Status as Status
from .protocol.base import Problem as Problem
from .protocol.extensions import Conventions as Conventions
from .protocol.extensions import ControlGrid as ControlGrid
from .protocol.extensions import PointBounds as PointBounds
from .protocol.extensions import PointConstraint as PointConstraint
from .results.solution import Solution as Solution
from .results.solution import Stats as Stats
from .transcription.schemes import ExplicitEuler as ExplicitEuler
from .transcription.schemes import Legendre as Legendre
from .transcription.paths import BuildPath as BuildPath
from .transcription.paths import Tracing as Tracing
from .transcription.schemes import Radau as Radau

__version__ = "0.1.0"
