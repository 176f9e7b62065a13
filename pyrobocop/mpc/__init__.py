"""Closed-loop model predictive control on compiled problems: controller, plants, the loop."""

from ..errors import ClosedLoopInterrupted
from .controller import MPCController, MPCOptions, MPCStep
from .loop import ClosedLoop, run_closed_loop
from .plant import Plant, PlantStep, ProtocolPlant

__all__ = ["ClosedLoop", "ClosedLoopInterrupted", "MPCController", "MPCOptions", "MPCStep", "Plant", "PlantStep",
           "ProtocolPlant", "run_closed_loop"]
