"""Closed-loop model predictive control on compiled problems: controller, plants, the loop."""

from .controller import MPCController as MPCController
from .controller import MPCOptions as MPCOptions
from .controller import MPCStep as MPCStep
from .loop import ClosedLoop as ClosedLoop
from .loop import run_closed_loop as run_closed_loop
from .plant import Plant as Plant
from .plant import PlantStep as PlantStep
from .plant import ProtocolPlant as ProtocolPlant
