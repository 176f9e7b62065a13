"""Checks of the values given to pyrobocop, written once: numbers that are not bools, arrays of real numbers, vectors
as the protocol allows them. Callers word the error (the method, the element, what was expected and what came
back); these decide.

``bool`` is an ``int`` in Python, so ``isinstance(True, int)`` holds: a flag passed where a count or a tolerance
belongs would pass a plain ``isinstance`` check. Every number check of the package goes through ``is_real`` or
``is_integer`` instead.

``np.asarray(v, dtype=float)`` silently drops the imaginary part of a complex number (a ``ComplexWarning`` at
most), parses strings (``"0.1"`` becomes 0.1) and turns ``None`` into NaN, so a wrong input would reach the solver as
another number: ``real_array`` names the input and the element instead.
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


def _what_is(value: Any) -> str | None:
    """Why ``value`` (one element) is not a real number, or None when it is one."""
    if value is None:
        return "None"
    if isinstance(value, (str, bytes, np.str_, np.bytes_)):
        return f"the string {value!r}"
    if isinstance(value, (complex, np.complexfloating)):
        return f"the complex number {value!r} (its imaginary part would be dropped)"
    if isinstance(value, (numbers.Real, np.bool_)):
        return None
    return None  # anything else: NumPy's own conversion decides (and fails with its message)


def real_array(value: Any, what: str) -> np.ndarray:
    """``value`` as a float array, or a ``ProblemDefinitionError`` naming ``what`` and the first element that is
    None, a string or a complex number, or that NumPy cannot convert. NaN and ±inf pass (the caller decides)."""
    raw = value if isinstance(value, np.ndarray) else None
    if raw is None or raw.dtype.kind not in "biuf":
        try:
            raw = np.asarray(value, dtype=object) if raw is None else raw
        except ValueError:  # ragged nesting
            raise ProblemDefinitionError(f"{what} is {value!r}; expected an array of numbers (a ragged "
                                         "nesting?)") from None
        if raw.dtype.kind in "cUSO":
            flat = raw.reshape(-1)
            if raw.dtype.kind == "c":  # name an entry whose imaginary part is not zero, if there is one
                nonzero = np.flatnonzero(flat.imag != 0)
                flat = flat[nonzero[:1]] if nonzero.size else flat[:1]
                offset = int(nonzero[0]) if nonzero.size else 0
            else:
                offset = 0
            for i, entry in enumerate(flat.tolist(), start=offset):
                problem = _what_is(entry)
                if problem is not None:
                    where = f"{what}[{', '.join(str(int(k)) for k in np.unravel_index(i, raw.shape))}]" \
                        if raw.ndim else what
                    raise ProblemDefinitionError(f"{where} is {problem}; expected a real number")
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProblemDefinitionError(f"{what} is {type(value).__name__} {value!r}; expected numbers ({exc})") \
            from None
