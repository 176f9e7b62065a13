"""Runtime values: attributes of the user's object that become NLP parameters instead of constants.

Two kinds, each named by an attribute of the user's object and declared with a default value whose shape it keeps:

* **parameters**: one value for the whole horizon (a mass, a friction coefficient, a goal pose);
* **references**: one value per collocation point (a reference path).

While ``constraint``, ``objective`` and ``objective_mayer`` are traced, each declared attribute holds CasADi symbols
of its shape (an SX scalar for shape ``()``, else a numpy object array); the original value is restored afterwards.
``get_object_vertices`` sees the same symbols (``collision/objects.py``: the vertex functions take one point's data
vector), so obstacle geometry can be a runtime value.
In ``objective_mayer`` and the optional methods' rows (boundary, path and point constraints) a reference holds its
value at the last collocation point.

The runtime part of the NLP parameter vector is ``r = (parameters, in declaration order, each flattened C-order;
references, per point: all references flattened, then point, then element)``. The mapped element function receives
them below its numeric input ``[t0, h]``: rows ``[parameters; references at the element's K points]``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from ..errors import ProblemDefinitionError
from ..protocol.declared import Declarations, Declared, declarations, part
from ..protocol.declared import finite as _finite


@dataclass(frozen=True, eq=False)
class RuntimeData(Declarations):
    """The declared runtime names of one transcription, their symbols ``q`` and the packing of their values."""

    T: int
    K: int
    q: ca.SX

    @cached_property
    def n(self) -> int:
        return self.n_parameters + self.T * self.K * self.n_reference

    def point_data(self) -> ca.SX:
        """``(n_parameters + n_reference, T*K)``: the data vector w of every point (column t*K + k)."""
        n_p, n_r, TK = self.n_parameters, self.n_reference, self.T * self.K
        return ca.vertcat(ca.repmat(part(self.q, 0, n_p), 1, TK), ca.reshape(part(self.q, n_p, self.n), n_r, TK))

    def element_inputs(self, q: Any) -> Any:
        """The theta rows ``[parameters; references at the element's K points]`` (one column per element) from the
        runtime part ``q`` of the NLP parameters (SX or MX)."""
        n_p = self.n_parameters
        return ca.vertcat(ca.repmat(part(q, 0, n_p), 1, self.T),
                          ca.reshape(part(q, n_p, self.n), self.K * self.n_reference, self.T))

    def element_point_data(self, w: ca.SX) -> ca.SX:
        """``(n_parameters + n_reference, K)`` per-point data of one element from its theta rows ``w``."""
        n_p, n_r = self.n_parameters, self.n_reference
        return ca.vertcat(ca.repmat(part(w, 0, n_p), 1, self.K),
                          ca.reshape(part(w, n_p, n_p + self.K * n_r), n_r, self.K))

    def mayer_data(self) -> ca.SX:
        """The data vector of ``objective_mayer``: the parameters and the references at the last point."""
        n_p, n_r = self.n_parameters, self.n_reference
        return ca.vertcat(part(self.q, 0, n_p), part(self.q, self.n - n_r, self.n))

    def point_values(self, r: np.ndarray) -> np.ndarray:
        """``(T, K, n_point)``: the data vector w of every point from the runtime part ``r`` of q (numbers)."""
        n_p, shape = self.n_parameters, (self.T, self.K)
        return np.concatenate([np.broadcast_to(r[:n_p], shape + (n_p,)),
                               r[n_p:].reshape(shape + (self.n_reference,))], axis=2)

    def values(self, parameters: Mapping[str, Any] | None = None, references: Mapping[str, Any] | None = None,
               collocation_times: np.ndarray | None = None) -> np.ndarray:
        """The runtime part of q. Names not given take their declared defaults.

        A reference value is an array of shape ``(T, K, *shape)`` (per collocation point), ``(T, *shape)`` (held
        over each element's points), ``shape`` (constant), or a callable ``f(t) -> shape`` evaluated at
        ``collocation_times`` (T, K).
        """
        if parameters is not None:
            self._check_names("parameters", parameters, self.parameters)
        if references is not None:
            self._check_names("references", references, self.references)
        parameters, references = parameters or {}, references or {}
        par = [(_finite(parameters[d.name], f"parameters[{d.name!r}]", d.shape) if d.name in parameters
                else d.default).reshape(-1) for d in self.parameters]
        if len(self.references) == 1:  # a controller's usual case: the one reference's points are all of them
            d = self.references[0]
            per_point = self._reference(d, references.get(d.name, d.default), collocation_times)
        else:
            per_point = np.empty((self.T, self.K, self.n_reference))
            for d in self.references:
                value = references.get(d.name, d.default)
                per_point[:, :, d.start: d.start + d.size] = self._reference(d, value, collocation_times)
        return np.concatenate(par + [per_point.reshape(-1)]) if par else per_point.reshape(-1)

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
        if type(given) is not dict and not isinstance(given, Mapping):
            raise ProblemDefinitionError(f"{kind} must be a mapping name -> value; got {type(given).__name__}")
        known = {d.name for d in declared}
        if known.issuperset(given):
            return
        for name in given:
            if name not in known:
                listed = ", ".join(sorted(known)) or "none"
                raise ProblemDefinitionError(
                    f"{kind}[{name!r}]: {name!r} is not a declared runtime {kind[:-1]} of "
                    f"{type(self.target).__name__} (declared: {listed}); declare it when compiling")


def declare(target: Any, parameters: Mapping[str, Any] | None, references: Mapping[str, Any] | None,
            T: int, K: int) -> RuntimeData:
    """Validate the declarations against ``target`` (``protocol.declared.declarations``) and lay them out on T
    elements of K points."""
    return on_grid(declarations(target, parameters, references), T, K)


def on_grid(declared: Declarations, T: int, K: int) -> RuntimeData:
    """``declared`` on T elements of K points, with the symbols ``q`` of its runtime values."""
    n = declared.n_parameters + T * K * declared.n_reference
    return RuntimeData(target=declared.target, parameters=declared.parameters, references=declared.references,
                       T=T, K=K, q=ca.SX.sym("runtime", n))


def empty(target: Any, T: int, K: int) -> RuntimeData:
    """No runtime values (what ``solve`` uses)."""
    return declare(target, None, None, T, K)
