"""Checks of the values given to pyrobocop, written once: numbers that are not bools, vectors as the protocol allows
them. Callers word the error (the method, the element, what was expected and what came back); these decide.

``bool`` is an ``int`` in Python, so ``isinstance(True, int)`` holds: a flag passed where a count or a tolerance
belongs would pass a plain ``isinstance`` check. Every number check of the package goes through ``is_real`` or
``is_integer`` instead.
"""

from __future__ import annotations

import math
import numbers
from typing import Any, TypeGuard

import numpy as np

from .errors import ProblemDefinitionError


def is_real(value: object) -> TypeGuard[float]:
    """A real number (Python or NumPy, ``int`` or ``float``), not a ``bool``."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def is_integer(value: object) -> TypeGuard[int]:
    """An integer (Python or NumPy), not a ``bool``."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def is_finite_real(value: object) -> TypeGuard[float]:
    """A real number (``is_real``) that is neither NaN nor infinite."""
    return is_real(value) and math.isfinite(value)


def vector(value: Any, subject: str, length: int | None = None) -> np.ndarray:
    """``value`` as a 1-D float vector: a number is a vector of one, a column or a row is flattened.

    ``subject`` begins the message of the ``ProblemDefinitionError`` raised otherwise, e.g.
    ``"bounds_finaltime() returned lbxf"`` gives ``"bounds_finaltime() returned lbxf of length 3; expected 2"``.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProblemDefinitionError(f"{subject} that is not numeric: {value!r} ({exc})") from None
    if arr.ndim == 2 and 1 in arr.shape:
        arr = arr.reshape(-1)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ProblemDefinitionError(f"{subject} of shape {arr.shape}; expected a vector")
    if length is not None and arr.size != length:
        raise ProblemDefinitionError(f"{subject} of length {arr.size}; expected {length}")
    return arr
