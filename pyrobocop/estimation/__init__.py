"""Parameter estimation from measured data for any protocol model (unknowns in p), contact included."""

from .compiled import CompiledEstimation as CompiledEstimation
from .compiled import compile_estimation as compile_estimation
from .data import Measurements as Measurements
from .misfit import NormalisedRMSE as NormalisedRMSE
from .misfit import WeightedLeastSquares as WeightedLeastSquares
from .moving import MovingGridEstimation as MovingGridEstimation
from .problem import EstimationProblem as EstimationProblem
from .problem import EstimationResult as EstimationResult
from .problem import Parameter as Parameter
from .solve import estimate as estimate

__all__ = ["CompiledEstimation", "EstimationProblem", "EstimationResult", "Measurements", "MovingGridEstimation",
           "NormalisedRMSE",
           "Parameter", "WeightedLeastSquares", "compile_estimation", "estimate"]
