"""The original PyRoboCOP's stored collocation roots, as a scheme: the one place where nodes are typed in.

They are the original's table (6-7 digits, with the Radau-3 middle root 0.6444949 where the true root is 0.6449490),
kept so that its results can be reproduced: ``solve(problem, OriginalRadau(3))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .coefficients import Coefficients, coefficients_for
from .schemes import Radau

ORIGINAL_ROOTS = {
    "radau": {
        1: (1.0,),
        2: (0.3333333, 1.0),
        3: (0.155051, 0.6444949, 1.0),
        4: (0.088588, 0.409467, 0.787659, 1.0),
        5: (0.057104, 0.276843, 0.583590, 0.860240, 1.0),
    },
    "legendre": {
        1: (0.5,),
        2: (0.211325, 0.788675),
        3: (0.112702, 0.5, 0.887298),
        4: (0.069432, 0.330009, 0.669991, 0.930568),
        5: (0.046910, 0.230765, 0.5, 0.769235, 0.953090),
    },
}


@dataclass(frozen=True, repr=False)
class OriginalRadau(Radau):
    """Radau collocation on the original's stored roots (reproduces its Radau-3 results, e.g. the cart-pole)."""

    @cached_property
    def coefficients(self) -> Coefficients:
        return coefficients_for(np.array(ORIGINAL_ROOTS["radau"][self.degree]))
