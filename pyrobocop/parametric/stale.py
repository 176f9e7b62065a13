"""What a compiled NLP baked in from the problem object, checked before every re-solve.

The sizes and grid of ``get_info()`` fix the structure; every numeric attribute of the object (numbers, strings,
tuples, arrays) that is not a declared runtime value was a constant while tracing, whether the instance holds it or
its class does (``type(problem).mu = 0.5`` changes what ``self.mu`` reads). A change to either after ``compile``
would be silently ignored by a re-solve, so ``check`` raises ``StaleCompiledProblem`` naming it.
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


def _class_values(problem: Any) -> dict[str, Any]:
    """The numeric attributes ``problem`` reads from its classes: through the MRO, the nearest definition of each
    name (a method or property there hides a number further up), unless the instance holds the name itself."""
    own, seen, out = vars(problem), set(), {}
    for klass in type(problem).__mro__[:-1]:  # not ``object``
        for k, v in vars(klass).items():
            if k in seen or k.startswith("__"):
                continue
            seen.add(k)
            if isinstance(v, _VALUES) and k not in own:
                out[k] = v
    return out


def _kept(value: Any) -> tuple[Any, bytes | None]:
    value = value.copy() if isinstance(value, np.ndarray) else value
    return value, _snapshot(value)


@dataclass(frozen=True, eq=False)
class Fingerprint:
    """``get_info()`` (sizes, times) and a copy of the numeric attributes the object read at compile time: its own
    (``attributes``) and its classes' (``class_attributes``), arrays with their bytes, for a cheap comparison on
    every re-solve."""

    info: tuple
    attributes: dict[str, tuple[Any, bytes | None]]
    times: bytes  # of info[6]
    class_attributes: dict[str, tuple[Any, bytes | None]]

    @classmethod
    def of(cls, problem: Any, runtime_names: tuple[str, ...]) -> Fingerprint:
        attributes = {k: _kept(v) for k, v in vars(problem).items()
                      if isinstance(v, _VALUES) and k not in runtime_names}
        class_attributes = {k: _kept(v) for k, v in _class_values(problem).items() if k not in runtime_names}
        info = _info(problem)
        return cls(info=info, attributes=attributes, times=info[6].tobytes(), class_attributes=class_attributes)

    def check(self, problem: Any) -> None:
        now = tuple(problem.get_info())
        if not (tuple(now[:6]) == self.info[:6] and _unchanged(self.info[6], self.times, now[6])):
            self._check_info(problem)
        current = vars(problem)
        for key, (was, snapshot) in self.attributes.items():
            value = current.get(key, _MISSING)
            if value is not was and not _unchanged(was, snapshot, value):  # the same object: a re-solve's usual case
                _stale(problem, key, was, value, "")
        for key, (was, snapshot) in self.class_attributes.items():
            # what ``self.key`` reads now: the class's value, or one the instance (or another class) set since
            value = getattr(problem, key, _MISSING)
            if value is not was and not _unchanged(was, snapshot, value):
                _stale(problem, key, was, value, " (a class attribute)")

    def _check_info(self, problem: Any) -> None:
        """``get_info()`` compared entry by entry, as numbers (the fast comparison in ``check`` failed)."""
        labels = ("n_d", "n_a", "n_u", "n_p", "n_cc", "T", "times")
        for label, was, is_ in zip(labels, self.info, _info(problem), strict=True):
            if not _same(was, is_):
                raise StaleCompiledProblem(
                    f"{type(problem).__name__}.get_info() now returns {label} = {is_!r}, compiled with {was!r}: the "
                    "compiled NLP has another structure; compile the problem again")


_MISSING = object()


def _stale(problem: Any, key: str, was: Any, value: Any, kind: str) -> None:
    raise StaleCompiledProblem(
        f"{type(problem).__name__}.{key}{kind} changed after compile (was {was!r}, now "
        f"{'<deleted>' if value is _MISSING else repr(value)}); the compiled NLP holds the old value. "
        f"Declare it as a runtime parameter (compile(..., parameters={{{key!r}: ...}})) or compile again")
