"""Runtime names: attributes of the user's object declared as NLP parameters, before any grid is known.

Two kinds, each named by an attribute and declared with a default value whose shape it keeps: **parameters** (one
value for the whole horizon) and **references** (one value per collocation point; the default is the value at one
point). One point's data vector is ``w = (parameters, references at the point)``, each name flattened C-order in
declaration order. While user code is traced, ``bind(w)`` gives each attribute the symbolic entries of its part of
``w``; ``read()`` gives ``w`` back from the attributes as they are (what code that runs inside that trace, such as
the collision wrapper's rows, passes on to functions taking ``w``). ``transcription/runtime.py`` adds the grid.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import numpy as np

from .._validate import real_array
from ..errors import ProblemDefinitionError
from .trace import object_array, to_sx


@dataclass(frozen=True)
class Declared:
    """One runtime name: its default (a parameter's value, or a reference's value at one point) and its offset
    among the names of its kind."""

    name: str
    default: np.ndarray
    start: int

    @property
    def size(self) -> int:
        return int(self.default.size)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(self.default.shape)


def finite(value: Any, what: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as a float array of ``shape`` (if given) with only finite entries; else an error naming ``what``."""
    arr = real_array(value, what)  # None, strings and complex numbers are named, not converted
    if shape is not None and arr.shape != shape:
        raise ProblemDefinitionError(f"{what} has shape {arr.shape}; expected {shape}")
    # one reduction when all is well (a controller passes references every step): a sum of finite numbers is
    # finite unless it overflows, and then the entries are checked one by one
    if not (math.isfinite(arr.sum()) or np.isfinite(arr).all()):
        bad = np.flatnonzero(~np.isfinite(arr.reshape(-1)))
        raise ProblemDefinitionError(
            f"{what} holds {arr.reshape(-1)[bad[0]]} (flat entry {int(bad[0])}); runtime values must be finite")
    return arr


def part(v: Any, start: int, stop: int) -> Any:
    """Entries start..stop of the column v as a (stop - start, 1) column, also when empty (SX or MX)."""
    return ca.reshape(v[start:stop], stop - start, 1)


@dataclass(frozen=True, eq=False)
class Declarations:
    """The declared runtime names of ``target`` and the layout of one point's data vector ``w``."""

    target: Any
    parameters: tuple[Declared, ...]
    references: tuple[Declared, ...]

    # cached: a re-solve reads them to pack its runtime values
    @cached_property
    def n_parameters(self) -> int:
        return sum(d.size for d in self.parameters)

    @cached_property
    def n_reference(self) -> int:
        """Reference values per point."""
        return sum(d.size for d in self.references)

    @cached_property
    def n_point(self) -> int:
        """Entries of one point's data vector ``w``."""
        return self.n_parameters + self.n_reference

    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(d.name for d in self.parameters + self.references)

    def _placed(self) -> list[tuple[Declared, int]]:
        """Every name with its offset in ``w``."""
        return [(d, d.start) for d in self.parameters] + [(d, self.n_parameters + d.start) for d in self.references]

    def bind(self, w: ca.SX) -> dict[str, Any]:
        """The attribute values while tracing one point with data vector ``w``."""
        out = {}
        for d, offset in self._placed():
            # the same symbolic scalars user code gets for x, u, ... (protocol/scalar.py)
            entries = object_array(part(w, offset, offset + d.size))
            out[d.name] = entries[0] if d.shape == () else entries.reshape(d.shape)
        return out

    def read(self, where: str) -> ca.SX:
        """``w`` from the target's attributes as they are now: inside a trace the symbols ``bind`` set, else the
        attributes' numbers (checked against the declared shapes; ``where`` names the reader in errors)."""
        entries = []
        for d, _ in self._placed():
            value = np.asarray(getattr(self.target, d.name), dtype=object)
            if value.shape != d.shape:
                raise ProblemDefinitionError(
                    f"{where}: {type(self.target).__name__}.{d.name} has shape {value.shape}; declared {d.shape}")
            entries += [to_sx(v, where, f"{d.name}{list(np.unravel_index(i, d.shape)) if d.shape else ''}")
                        for i, v in enumerate(value.reshape(-1))]
        return ca.vertcat(*entries) if entries else ca.SX(0, 1)

    def defaults(self) -> np.ndarray:
        """``w`` at the declared defaults (n_point,)."""
        return np.concatenate([d.default.reshape(-1) for d, _ in self._placed()] + [np.zeros(0)])


def declarations(target: Any, parameters: Mapping[str, Any] | None,
                 references: Mapping[str, Any] | None) -> Declarations:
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
                    "attributes of the problem object that constraint/objective/objective_mayer/get_object_vertices "
                    "read")
            if callable(getattr(target, name)):
                raise ProblemDefinitionError(f"{kind}[{name!r}]: {type(target).__name__}.{name} is a method, "
                                             "not a value")
            arr = finite(default, f"{kind}[{name!r}] (the default)")
            current = getattr(target, name)
            if current is not None and np.shape(current) != arr.shape:
                raise ProblemDefinitionError(
                    f"{kind}[{name!r}]: the default has shape {arr.shape} but {type(target).__name__}.{name} has "
                    f"shape {np.shape(current)}; a runtime value takes the place of the attribute while the "
                    f"methods are traced, so declare a default of the attribute's shape"
                    + (" (a reference's default is its value at one point)" if kind == "references" else ""))
            declared[kind].append(Declared(name, arr.copy(), start))
            start += arr.size
    return Declarations(target=target, parameters=tuple(declared["parameters"]),
                        references=tuple(declared["references"]))
