"""Runtime values read by the methods pyrobocop evaluates with numbers: re-evaluated per solve, or refused.

``bounds``, ``initialpoint``, ``initialcondition``, ``bounds_finaltime``, ``bounds_params`` and
``initialpoint_params`` give numbers (variable bounds, the start, x(t0)), not rows. When one of them reads a
declared runtime parameter (a speed limit ``umax`` read by the objective *and* by ``bounds``), a re-solve with a new
value must use the bounds for that value. ``numeric_reads`` finds, at compile time, which declared names each
method reads: it calls the method with the object's class temporarily replaced by a subclass whose
``__getattribute__`` records the declared names looked up (on ``self``, also inside helpers the method calls), and
each declared name is then set to another value in turn: a method whose numbers change reads it too (a read through
``self.__dict__[...]`` or ``vars(self)``, which the watch does not see). ``Reread`` then evaluates those methods per
solve with the attributes set to the solve's values (``protocol.trace.bound_attributes``), validated as when compiling
(``protocol.adapter.read_numbers``), and gives the solve's variable bounds, start point and x(t0) range; the last
values' result is kept, so a controller whose limits do not change re-reads nothing.

Refused when compiling (``ProblemDefinitionError`` naming the method and the attribute), because the compiled NLP
cannot follow them: a reference read by one of these methods (they give one value per element, a reference has one
per collocation point), any declared name read by ``get_info``, ``get_complementarity_info`` or the bounds of the
optional boundary and path rows (their numbers are rows of the NLP), and any of them on a problem with obstacles
(the collision wrapper reads the user's numbers once). Also refused, per solve, is a new value that changes
numbers the compiled NLP holds as rows (a bound on xdot, the bound a complementarity pair measures its gap from).
"""

from __future__ import annotations

import dataclasses
from contextlib import contextmanager
from typing import Any

import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol import trace
from ..protocol.adapter import NUMERIC, has_method, read_numbers
from ..protocol.extensions import read_conventions
from ..transcription.initial import state_candidates
from ..transcription.layout import Layout

#: methods read once whose numbers are rows or structure: a declared name read there cannot be followed
_ONCE = ("get_info", "get_complementarity_info", "bounds_initialcondition", "bounds_boundary_constraints",
         "bounds_path_constraints", "get_point_constraints")


@contextmanager
def _watching(target: Any, names: frozenset[str]):
    """Record the declared ``names`` looked up on ``target`` while the block runs (the class swapped for a
    recording subclass); yields the set of names seen, or None when the class cannot be swapped."""
    cls: type = type(target)
    seen: set[str] = set()
    get: Any = cls.__getattribute__

    def __getattribute__(self: Any, name: str) -> Any:
        if name in names:
            seen.add(name)
        return get(self, name)

    try:
        watch = type(cls.__name__, (cls,), {"__getattribute__": __getattribute__, "__slots__": (),
                                            "__module__": cls.__module__, "__qualname__": cls.__qualname__})
        target.__class__ = watch
    except TypeError:  # a class that cannot be subclassed or swapped
        yield None
        return
    try:
        yield seen
    finally:
        target.__class__ = cls


def _calls(user: Any, T: int) -> dict[str, list[tuple]]:
    """Each method to watch with the arguments it is called with."""
    out: dict[str, list[tuple]] = {"bounds": [(t,) for t in range(T + 1)],
                                   "initialpoint": [(t,) for t in range(T + 1)], "initialcondition": [()]}
    for name in ("bounds_finaltime", "bounds_params", "initialpoint_params", "get_info", "get_complementarity_info",
                 "bounds_initialcondition", "bounds_boundary_constraints", "bounds_path_constraints",
                 "get_point_constraints"):
        if has_method(user, name):
            out[name] = [()]
    return out


def numeric_reads(user: Any, declared: Any, T: int) -> dict[str, frozenset[str]] | None:
    """Which declared names each numeric or once-read method of ``user`` reads (only methods that read some);
    None when reads cannot be watched (then every numeric method is re-evaluated)."""
    names = frozenset(declared.names)
    if not names:
        return {}
    out: dict[str, frozenset[str]] = {}
    results: dict[str, list[Any]] = {}  # the numeric methods' results (compared in ``_unwatched_reads``)
    for method, calls in _calls(user, T).items():
        with _watching(user, names) as seen:
            if seen is None:
                return None
            # reading the problem already validated these calls; one that fails here (an optional method with
            # unusual arguments) reads nothing we can follow
            results[method] = _results(user, method, calls)
        if seen:
            out[method] = frozenset(seen)
    for method, found in _unwatched_reads(user, declared, T, out, results).items():
        out[method] = out.get(method, frozenset()) | found
    return out


def _results(user: Any, method: str, calls: list[tuple]) -> list[Any]:
    out = []
    for args in calls:
        try:
            out.append(getattr(user, method)(*args))
        except Exception as exc:  # noqa: BLE001 - compared: a method that fails for one value only depends on it
            out.append(type(exc))
    return out


def _same(a: Any, b: Any) -> bool:
    """Equal numbers (NaN where NaN was) in equal nesting."""
    if isinstance(a, (tuple, list)) and isinstance(b, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, type) or isinstance(b, type):
        return a is b
    try:
        x, y = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        return repr(a) == repr(b)
    return x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=True))


def _unwatched_reads(user: Any, declared: Any, T: int, seen: dict[str, frozenset[str]],
                     base: dict[str, list[Any]]) -> dict[str, set[str]]:
    """The declared names a numeric method depends on although the watch did not see it look them up (through
    ``vars(self)`` or ``self.__dict__``, in a helper handed the attribute dict): each name is set to another value
    in turn, the methods that did not read it are called again, and a method whose numbers (or failures) change
    reads it (``base``: each method's results with the values as they are). A method whose numbers also differ
    between two calls with the same values (a random start) cannot be told apart this way and is left to the
    watch."""
    calls = {m: c for m, c in _calls(user, T).items() if m in NUMERIC}
    deterministic: dict[str, bool] = {}
    out: dict[str, set[str]] = {}
    for d in (*declared.parameters, *declared.references):
        todo = [m for m in calls if d.name not in seen.get(m, ())]
        if not todo:
            continue
        other = d.default + (np.abs(d.default) + 1.0) * 0.37
        with trace.bound_attributes(user, {d.name: float(other) if d.shape == () else other}):
            changed = {m: _results(user, m, calls[m]) for m in todo}
        for m, now in changed.items():
            if _same(base[m], now):
                continue
            if m not in deterministic:
                deterministic[m] = _same(base[m], _results(user, m, calls[m]))
            if deterministic[m]:
                out.setdefault(m, set()).add(d.name)
    return out


def check_reads(user: Any, reads: dict[str, frozenset[str]], declared: Any, wrapped: bool) -> None:
    """Refuse what the compiled NLP cannot follow (module doc)."""
    references = {d.name for d in declared.references}
    for method, seen in reads.items():
        name = sorted(seen)[0]
        kind = "reference" if name in references else "parameter"
        what = f"{type(user).__name__}.{method}() reads the runtime {kind}"
        if method in _ONCE:
            raise ProblemDefinitionError(
                f"{what} {name!r}: its numbers are read once and become the NLP's structure or rows, so a re-solve "
                f"with another value could not follow it. Compute what {method} returns from other attributes, or "
                f"compile again for each value")
        refs = sorted(seen & references)
        if refs:
            raise ProblemDefinitionError(
                f"{type(user).__name__}.{method}() reads the runtime reference {refs[0]!r}: it gives one value per "
                f"element, a reference has one per collocation point. Declare {refs[0]!r} as a parameter or read it "
                f"only in constraint/objective")
        if wrapped:
            raise ProblemDefinitionError(
                f"{what} {name!r}: a problem with obstacles (get_objects_info) reads its bounds and initial point "
                f"once, so a re-solve could not follow a new value; compile again for each value")


@dataclasses.dataclass(frozen=True, eq=False)
class Numbers:
    """The numbers of one solve that follow the runtime values: the spec they give, the variable bounds
    (read-only), the cold start and the x(t0) range ``CompiledProblem`` checks a given x0 against."""

    spec: Any
    lbz: np.ndarray
    ubz: np.ndarray
    z_start: np.ndarray
    x0_range: tuple[np.ndarray, np.ndarray]
    x0_lists: tuple[list, list]

    @classmethod
    def of(cls, spec: Any, lbz: np.ndarray, ubz: np.ndarray, z_start: np.ndarray) -> Numbers:
        largest = np.finfo(float).max
        x0_range = (np.maximum(spec.lb[0, : spec.n_d], -largest), np.minimum(spec.ub[0, : spec.n_d], largest))
        return cls(spec, lbz, ubz, z_start, x0_range, tuple(a.tolist() for a in x0_range))


class Reread:
    """The numeric methods that read declared parameters, evaluated per solve with the solve's values."""

    def __init__(self, compiled: Any, reads: dict[str, frozenset[str]] | None) -> None:
        spec = compiled.spec
        self.compiled, self.reads = compiled, reads
        self.names = tuple(sorted(set().union(*reads.values()))) if reads else \
            tuple(d.name for d in compiled.runtime.parameters)
        self.short = read_conventions(spec.user, has_method).without_xdot
        self._last: tuple[bytes, Numbers] | None = None

    @property
    def methods(self) -> tuple[str, ...]:
        return tuple(self.reads) if self.reads is not None else NUMERIC

    def numbers(self, runtime: np.ndarray) -> Numbers:
        """The numbers for the runtime values ``runtime`` (the runtime part of q)."""
        key = runtime[: self.compiled.runtime.n_parameters].tobytes()
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        numbers = self._read(runtime)
        self._last = (key, numbers)
        return numbers

    def _values(self, runtime: np.ndarray) -> dict[str, Any]:
        out = {}
        for d in self.compiled.runtime.parameters:
            if d.name in self.names:
                value = runtime[d.start: d.start + d.size].reshape(d.shape)
                out[d.name] = float(value) if d.shape == () else value.copy()
        return out

    def _read(self, runtime: np.ndarray) -> Numbers:
        compiled = self.compiled
        spec = compiled.spec
        values = self._values(runtime)
        with trace.bound_attributes(spec.user, values):
            numbers = read_numbers(spec.user, spec.n_d, spec.n_a, spec.n_u, spec.n_p, spec.T, spec.naming,
                                   self.short)
        new = dataclasses.replace(spec, **numbers)
        self._check_rows(spec, new, values)
        compiled_layout = compiled.nlp.transcription.layout
        # the compiled layout's FESD too: its element lengths are variables with their own bounds and guess
        layout = Layout(new, compiled_layout.scheme, compiled_layout.fesd)
        lbz, ubz = layout.bounds()
        for a in (lbz, ubz):
            a.setflags(write=False)
        rows = new.guess.copy()
        rows[:, : new.n_d] = state_candidates(new)[compiled.start.states]
        return Numbers.of(new, lbz, ubz, layout.guess(rows))

    def _check_rows(self, spec: Any, new: Any, values: dict[str, Any]) -> None:
        """The numbers the compiled NLP holds as rows must not move: xdot bounds and the pairs' bounds."""
        cols = [("xdot", spec.part("xdot"))]
        if spec.pairs is not None:
            for var in (spec.pairs.var1, spec.pairs.var2):
                cols += [(f"the complementarity bound of y[{int(v)}]", 2 * spec.n_d + int(v)) for v in var]
        for what, col in cols:
            for side in ("lb", "ub"):
                old, now = getattr(spec, side)[:, col], getattr(new, side)[:, col]
                differs = ~((old == now) | (np.isnan(old) & np.isnan(now)))
                if np.any(differs):
                    t = int(np.argwhere(differs)[0][0])
                    shown = ", ".join(f"{k} = {v!r}" for k, v in values.items())
                    raise ProblemDefinitionError(
                        f"bounds({t}) gives another {side} for {what} with {shown} than when compiled: the compiled "
                        "NLP holds it in its rows, not as a variable bound, so a re-solve cannot change it; compile "
                        "again for this value")
