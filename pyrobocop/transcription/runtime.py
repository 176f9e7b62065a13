"""Runtime values: attributes of the user's object that become NLP parameters instead of constants.

Two kinds, each named by an attribute of the user's object and declared with a default value whose shape it keeps:

* **parameters**: one value for the whole horizon (a mass, a friction coefficient, a goal pose);
* **references**: one value per collocation point (a reference path).

While ``constraint``, ``objective`` and ``objective_mayer`` are traced, each declared attribute holds CasADi symbols
of its shape (an SX scalar for shape ``()``, else a numpy object array); the original value is restored afterwards.
In ``objective_mayer`` and the optional methods' rows (boundary, path and point constraints) a reference holds its
value at the last collocation point.

The runtime part of the NLP parameter vector is ``r = (parameters, in declaration order, each flattened C-order;
references, per point: all references flattened, then point, then element)``. The mapped element function receives
them below its numeric input ``[t0, h]``: rows ``[parameters; references at the element's K points]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol.trace import object_array


@dataclass(frozen=True)
class Declared:
    """One runtime name: its default (a parameter's value, or a reference's value at one point) and its offset in
    one point's data vector ``w = (parameters, references at the point)``."""

    name: str
    default: np.ndarray
    start: int

    @property
    def size(self) -> int:
        return int(self.default.size)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.default.shape)


def _finite(value: Any, what: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ProblemDefinitionError(f"{what} is {type(value).__name__} {value!r}; expected numbers") from None
    if shape is not None and arr.shape != shape:
        raise ProblemDefinitionError(f"{what} has shape {arr.shape}; expected {shape}")
    if not np.isfinite(arr).all():  # one pass when all is well: a controller passes references every step
        bad = np.flatnonzero(~np.isfinite(arr.reshape(-1)))
        raise ProblemDefinitionError(
            f"{what} holds {arr.reshape(-1)[bad[0]]} (flat entry {int(bad[0])}); runtime values must be finite")
    return arr


def _part(v: Any, start: int, stop: int) -> Any:
    """Entries start..stop of the column v as a (stop - start, 1) column, also when empty (SX or MX)."""
    return ca.reshape(v[start:stop], stop - start, 1)


@dataclass(frozen=True, eq=False)
class RuntimeData:
    """The declared runtime names of one transcription, their symbols ``q`` and the packing of their values."""

    target: Any
    parameters: tuple[Declared, ...]
    references: tuple[Declared, ...]
    T: int
    K: int
    q: ca.SX

    @property
    def n_parameters(self) -> int:
        return sum(d.size for d in self.parameters)

    @property
    def n_reference(self) -> int:
        """Reference values per point."""
        return sum(d.size for d in self.references)

    @property
    def n(self) -> int:
        return self.n_parameters + self.T * self.K * self.n_reference

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.parameters + self.references)

    def point_data(self) -> ca.SX:
        """``(n_parameters + n_reference, T*K)``: the data vector w of every point (column t*K + k)."""
        n_p, n_r, TK = self.n_parameters, self.n_reference, self.T * self.K
        return ca.vertcat(ca.repmat(_part(self.q, 0, n_p), 1, TK), ca.reshape(_part(self.q, n_p, self.n), n_r, TK))

    def element_inputs(self, q: Any) -> Any:
        """The theta rows ``[parameters; references at the element's K points]`` (one column per element) from the
        runtime part ``q`` of the NLP parameters (SX or MX)."""
        n_p = self.n_parameters
        return ca.vertcat(ca.repmat(_part(q, 0, n_p), 1, self.T),
                          ca.reshape(_part(q, n_p, self.n), self.K * self.n_reference, self.T))

    def element_point_data(self, w: ca.SX) -> ca.SX:
        """``(n_parameters + n_reference, K)`` per-point data of one element from its theta rows ``w``."""
        n_p, n_r = self.n_parameters, self.n_reference
        return ca.vertcat(ca.repmat(_part(w, 0, n_p), 1, self.K),
                          ca.reshape(_part(w, n_p, n_p + self.K * n_r), n_r, self.K))

    def bind(self, w: ca.SX) -> dict[str, Any]:
        """The attribute values while tracing one point with data vector ``w``."""
        out = {}
        for d, offset in [(d, 0) for d in self.parameters] + [(d, self.n_parameters) for d in self.references]:
            # the same symbolic scalars user code gets for x, u, ... (protocol/scalar.py)
            entries = object_array(_part(w, offset + d.start, offset + d.start + d.size))
            out[d.name] = entries[0] if d.shape == () else entries.reshape(d.shape)
        return out

    def mayer_data(self) -> ca.SX:
        """The data vector of ``objective_mayer``: the parameters and the references at the last point."""
        n_p, n_r = self.n_parameters, self.n_reference
        return ca.vertcat(_part(self.q, 0, n_p), _part(self.q, self.n - n_r, self.n))

    def values(self, parameters: Mapping[str, Any] | None = None, references: Mapping[str, Any] | None = None,
               collocation_times: np.ndarray | None = None) -> np.ndarray:
        """The runtime part of q. Names not given take their declared defaults.

        A reference value is an array of shape ``(T, K, *shape)`` (per collocation point), ``(T, *shape)`` (held
        over each element's points), ``shape`` (constant), or a callable ``f(t) -> shape`` evaluated at
        ``collocation_times`` (T, K).
        """
        self._check_names("parameters", parameters, self.parameters)
        self._check_names("references", references, self.references)
        parameters, references = parameters or {}, references or {}
        par = [(_finite(parameters[d.name], f"parameters[{d.name!r}]", d.shape) if d.name in parameters
                else d.default).reshape(-1) for d in self.parameters]
        per_point = np.empty((self.T, self.K, self.n_reference))
        for d in self.references:
            value = references.get(d.name, d.default)
            per_point[:, :, d.start: d.start + d.size] = self._reference(d, value, collocation_times)
        return np.concatenate(par + [per_point.reshape(-1)])

    def _reference(self, d: Declared, value: Any, times: np.ndarray | None) -> np.ndarray:
        what = f"references[{d.name!r}]"
        if callable(value):
            if times is None:
                raise ProblemDefinitionError(f"{what} is a function of time but no collocation times are known")
            value = [[value(float(t)) for t in row] for row in times]
        arr = _finite(value, what)
        T, K, n = self.T, self.K, d.size
        if arr.shape == (T, K) + d.shape:
            return arr.reshape(T, K, n)
        if arr.shape == (T,) + d.shape:
            return np.repeat(arr.reshape(T, 1, n), K, axis=1)
        if arr.shape == d.shape:
            return np.broadcast_to(arr.reshape(1, 1, n), (T, K, n))
        raise ProblemDefinitionError(
            f"{what} has shape {arr.shape}; expected (T, K) + {d.shape} = {(T, K) + d.shape} (per collocation point), "
            f"(T,) + {d.shape} = {(T,) + d.shape} (per element), {d.shape} (constant) or a function of time")

    def _check_names(self, kind: str, given: Mapping[str, Any] | None, declared: tuple[Declared, ...]) -> None:
        if given is None:
            return
        if not isinstance(given, Mapping):
            raise ProblemDefinitionError(f"{kind} must be a mapping name -> value; got {type(given).__name__}")
        known = {d.name for d in declared}
        for name in given:
            if name not in known:
                listed = ", ".join(sorted(known)) or "none"
                raise ProblemDefinitionError(
                    f"{kind}[{name!r}]: {name!r} is not a declared runtime {kind[:-1]} of "
                    f"{type(self.target).__name__} (declared: {listed}); declare it when compiling")


def declare(target: Any, parameters: Mapping[str, Any] | None, references: Mapping[str, Any] | None,
            T: int, K: int) -> RuntimeData:
    """Validate the declarations against ``target`` (each name an existing attribute, defaults finite numbers)."""
    parameters, references = dict(parameters or {}), dict(references or {})
    both = set(parameters) & set(references)
    if both:
        raise ProblemDefinitionError(f"{sorted(both)[0]!r} is declared both as a runtime parameter and a reference")
    declared: dict[str, list[Declared]] = {"parameters": [], "references": []}
    for kind, given in (("parameters", parameters), ("references", references)):
        start = 0
        for name, default in given.items():
            if not isinstance(name, str) or not name.isidentifier():
                raise ProblemDefinitionError(f"{kind}: {name!r} is not an attribute name")
            if not hasattr(target, name):
                raise ProblemDefinitionError(
                    f"{kind}[{name!r}]: {type(target).__name__} has no attribute {name!r}; runtime values replace "
                    "attributes of the problem object that constraint/objective/objective_mayer read")
            if callable(getattr(target, name)):
                raise ProblemDefinitionError(f"{kind}[{name!r}]: {type(target).__name__}.{name} is a method, "
                                             "not a value")
            arr = _finite(default, f"{kind}[{name!r}] (the default)")
            declared[kind].append(Declared(name, arr.copy(), start))
            start += arr.size
    n_p = sum(d.size for d in declared["parameters"])
    n_r = sum(d.size for d in declared["references"])
    q = ca.SX.sym("runtime", n_p + T * K * n_r)
    return RuntimeData(target=target, parameters=tuple(declared["parameters"]),
                       references=tuple(declared["references"]), T=T, K=K, q=q)


def empty(target: Any, T: int, K: int) -> RuntimeData:
    """No runtime values (what ``solve`` uses)."""
    return declare(target, None, None, T, K)
