"""Compatibility with the original PyRoboCOP: its stored collocation roots and NumPy aliases its classes use.

This is the one place where numbers are typed in: they are the original's table (6-7 digits, with the Radau-3
middle root 0.6444949 where the true root is 0.6449490), kept so that its results can be reproduced.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..transcription.coefficients import Coefficients, coefficients_for
from ..transcription.schemes import Legendre, Radau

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


@dataclass(frozen=True, repr=False)
class OriginalLegendre(Legendre):
    """Gauss-Legendre collocation on the original's stored (rounded) roots."""

    @cached_property
    def coefficients(self) -> Coefficients:
        return coefficients_for(np.array(ORIGINAL_ROOTS["legendre"][self.degree]))


def numpy_aliases() -> None:
    """Restore ``np.infty``, ``np.Infinity`` and ``np.NINF`` (removed in NumPy 2) for original classes that use them.

    Opt-in, because it changes the ``numpy`` module for the whole process.
    """
    for name, value in (("infty", np.inf), ("Infinity", np.inf), ("NINF", -np.inf), ("PINF", np.inf)):
        if not hasattr(np, name):
            setattr(np, name, value)
