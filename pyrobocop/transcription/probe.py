"""Trace user code at every float time, reusing a trace where the code only compared ``t`` with numbers.

User code is first called with a ``ProbeTime`` instead of the float time: it compares like the float (and records
each comparison with a number and its outcome), and any other use (arithmetic, ``float(t)``, ``np.interp(t, ...)``,
``str(t)``, hashing, ...) returns what the float would and marks the time as *used as a value*. A trace that only
compared ``t`` is a function of the comparison outcomes alone (user code is assumed to be deterministic, as the
symbolic-time path assumes too), so any other time whose outcomes of the recorded comparisons are the same gets the
same trace without calling user code again: a branch ``if t <= 1.0`` costs two traces, not one per point. Once a
trace used ``t`` as a value (a look-up by time), the remaining points that match no recorded branch are traced with
their plain float times.
"""

from __future__ import annotations

import operator
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from numbers import Real
from typing import Any

import numpy as np

_COMPARISONS = {"__lt__": operator.lt, "__le__": operator.le, "__gt__": operator.gt, "__ge__": operator.ge,
                "__eq__": operator.eq, "__ne__": operator.ne}
_VALUE_USES = ("__float__", "__int__", "__index__", "__bool__", "__hash__", "__str__", "__repr__", "__format__",
               "__round__", "__trunc__", "__floor__", "__ceil__", "__neg__", "__pos__", "__abs__",
               "__add__", "__radd__", "__sub__", "__rsub__", "__mul__", "__rmul__", "__truediv__", "__rtruediv__",
               "__floordiv__", "__rfloordiv__", "__mod__", "__rmod__", "__divmod__", "__rdivmod__", "__pow__",
               "__rpow__")


class ProbeTime:
    """A stand-in for a float time that records how user code uses it (see the module docstring)."""

    __slots__ = ("_value", "comparisons", "used")

    def __init__(self, value: float) -> None:
        self._value = float(value)
        self.comparisons: list[tuple[Callable, float, bool]] = []
        self.used = False

    def __array__(self, dtype=None, copy=None):
        self.used = True
        return np.asarray(self._value, dtype=dtype)

    def __getattr__(self, name: str) -> Any:  # float's own attributes (t.real, t.is_integer(), ...)
        if name.startswith("__"):
            raise AttributeError(name)
        self.used = True
        return getattr(self._value, name)


def _comparison(op: Callable) -> Callable:
    def method(self: ProbeTime, other: Any):
        if isinstance(other, Real) and not isinstance(other, (bool, ProbeTime)):
            result = bool(op(self._value, float(other)))
            self.comparisons.append((op, float(other), result))
            return result
        self.used = True
        return op(self._value, other)

    return method


def _value_use(name: str) -> Callable:
    def method(self: ProbeTime, *args: Any):
        self.used = True
        args = tuple(a._value if isinstance(a, ProbeTime) else a for a in args)
        return getattr(self._value, name)(*args)

    return method


for _name, _op in _COMPARISONS.items():
    setattr(ProbeTime, _name, _comparison(_op))
for _name in _VALUE_USES:
    setattr(ProbeTime, _name, _value_use(_name))


@dataclass
class ProbeStats:
    """How many points were traced by calling user code, and whether some trace used ``t`` as a value."""

    calls: int = 0
    branches: int = 0
    value_used: bool = False
    recorded: list = field(default_factory=list)  # (comparisons, trace) of the comparison-only traces


def trace_all(times: Sequence[float], trace: Callable[[Any, int], Any]) -> tuple[list, ProbeStats]:
    """``trace(t, i)`` for every time ``times[i]`` (``t`` a ``ProbeTime`` or a float), reusing comparison-only
    traces where the recorded comparisons have the same outcomes."""
    stats, out = ProbeStats(), []
    for i, t in enumerate(times):
        reused = next((result for comparisons, result in stats.recorded
                       if all(op(t, other) == outcome for op, other, outcome in comparisons)), None)
        if reused is not None:
            out.append(reused)
            continue
        stats.calls += 1
        if not stats.value_used:
            probe = ProbeTime(t)
            try:
                result = trace(probe, i)
            except Exception:  # noqa: BLE001 - the plain float trace below raises the user's own error, if any
                probe.used = True
            if not probe.used:
                stats.recorded.append((probe.comparisons, result))
                stats.branches += 1
                out.append(result)
                continue
            stats.value_used = True
        out.append(trace(float(t), i))
    return out, stats
