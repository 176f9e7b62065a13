"""What a compiled NLP baked in from the problem object, checked before every re-solve.

The sizes and grid of ``get_info()`` fix the structure; every numeric attribute of the object (numbers, strings,
tuples, arrays) that is not a declared runtime value was a constant while tracing. A change to either after
``compile`` would be silently ignored by a re-solve, so ``check`` raises ``StaleCompiledProblem`` naming it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import StaleCompiledProblem

_VALUES = (bool, int, float, complex, str, tuple, np.ndarray, np.generic)


def _info(problem: Any) -> tuple:
    info = tuple(problem.get_info())
    return tuple(int(v) for v in info[:6]) + (np.asarray(info[6], dtype=float).copy(),)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.shape == b.shape \
            and bool(np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))
    try:
        return bool(a == b)
    except ValueError:  # a tuple of arrays
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))


@dataclass(frozen=True, eq=False)
class Fingerprint:
    """``get_info()`` (sizes, times) and a copy of the object's numeric attributes at compile time."""

    info: tuple
    attributes: dict[str, Any]

    @classmethod
    def of(cls, problem: Any, runtime_names: tuple[str, ...]) -> Fingerprint:
        attributes = {k: (v.copy() if isinstance(v, np.ndarray) else v)
                      for k, v in vars(problem).items() if isinstance(v, _VALUES) and k not in runtime_names}
        return cls(info=_info(problem), attributes=attributes)

    def check(self, problem: Any) -> None:
        name = type(problem).__name__
        now = _info(problem)
        labels = ("n_d", "n_a", "n_u", "n_p", "n_cc", "T")
        for label, was, is_ in zip(labels + ("times",), self.info, now, strict=True):
            if not _same(was, is_):
                raise StaleCompiledProblem(
                    f"{name}.get_info() now returns {label} = {is_!r}, compiled with {was!r}: the compiled NLP has "
                    "another structure; compile the problem again")
        current = vars(problem)
        for key, was in self.attributes.items():
            # the same object is the same value: only arrays (stored as copies) can change in place
            if key not in current or (current[key] is not was and not _same(was, current[key])):
                raise StaleCompiledProblem(
                    f"{name}.{key} changed after compile (was {was!r}, now {current.get(key, '<deleted>')!r}); the "
                    f"compiled NLP holds the old value. Declare it as a runtime parameter (compile(..., "
                    f"parameters={{{key!r}: ...}})) or compile again")
