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


def _snapshot(value: Any) -> bytes | None:
    """The raw bytes of a numeric array (None for anything else): equal bytes, equal values."""
    if isinstance(value, np.ndarray) and value.dtype.kind in "biufc":
        return value.tobytes()
    return None


def _unchanged(was: Any, snapshot: bytes | None, now: Any) -> bool:
    """``now`` is still ``was``. Fast paths first (a re-solve runs this for every attribute): the same object of an
    immutable type, or an array of the same shape and type holding the same bytes; otherwise the values compared."""
    if now is was:
        return True
    if snapshot is not None and isinstance(now, np.ndarray) and now.shape == was.shape and now.dtype == was.dtype \
            and now.tobytes() == snapshot:
        return True
    return _same(was, now)


@dataclass(frozen=True, eq=False)
class Fingerprint:
    """``get_info()`` (sizes, times) and a copy of the object's numeric attributes at compile time (arrays with
    their bytes, for a cheap comparison on every re-solve)."""

    info: tuple
    attributes: dict[str, tuple[Any, bytes | None]]
    times: bytes  # of info[6]

    @classmethod
    def of(cls, problem: Any, runtime_names: tuple[str, ...]) -> Fingerprint:
        attributes = {}
        for k, v in vars(problem).items():
            if isinstance(v, _VALUES) and k not in runtime_names:
                v = v.copy() if isinstance(v, np.ndarray) else v
                attributes[k] = (v, _snapshot(v))
        info = _info(problem)
        return cls(info=info, attributes=attributes, times=info[6].tobytes())

    def check(self, problem: Any) -> None:
        now = tuple(problem.get_info())
        if not (tuple(now[:6]) == self.info[:6] and _unchanged(self.info[6], self.times, now[6])):
            self._check_info(problem)
        current = vars(problem)
        missing = object()
        for key, (was, snapshot) in self.attributes.items():
            value = current.get(key, missing)
            if not _unchanged(was, snapshot, value):
                raise StaleCompiledProblem(
                    f"{type(problem).__name__}.{key} changed after compile (was {was!r}, now "
                    f"{'<deleted>' if value is missing else repr(value)}); the compiled NLP holds the old value. "
                    f"Declare it as a runtime parameter (compile(..., parameters={{{key!r}: ...}})) or compile again")

    def _check_info(self, problem: Any) -> None:
        """``get_info()`` compared entry by entry, as numbers (the fast comparison in ``check`` failed)."""
        labels = ("n_d", "n_a", "n_u", "n_p", "n_cc", "T", "times")
        for label, was, is_ in zip(labels, self.info, _info(problem), strict=True):
            if not _same(was, is_):
                raise StaleCompiledProblem(
                    f"{type(problem).__name__}.get_info() now returns {label} = {is_!r}, compiled with {was!r}: the "
                    "compiled NLP has another structure; compile the problem again")
