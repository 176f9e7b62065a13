"""Names, units and physical time: the optional protocol methods that describe a problem to people.

* ``get_variable_names()`` -> ``{"x": [...], "y": [...], "u": [...], "p": [...]}`` (every key optional) names the
  differential states, algebraic variables, controls and parameters; ``get_variable_units()`` gives their units in
  the same shape (``""`` for none). Missing keys get ``x[0]``, ``y[2]``... and no unit.
* ``physical_time(t, params)`` maps normalised times (a numpy array) and the solved parameters (a flat vector) to
  seconds, for problems written on a normalised horizon (minimum time, mode sequences). Default: the identity.
* ``get_added_variables()`` is the hook of the package's own wrappers (collision avoidance): how many trailing
  columns of y and u they appended, so that plots and reports show them apart from the user's variables;
  ``get_added_rows()`` names the trailing ``constraint`` rows they appended (violations then name them, e.g. the
  object pair, instead of ``row 9``).

Every value is validated once, when the problem is read; errors name the method, what was expected and what came
back.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ProblemDefinitionError

KEYS = ("x", "y", "u", "p")
_KINDS = {"x": "differential states n_d", "y": "algebraic variables n_a", "u": "controls n_u", "p": "parameters n_p"}


@dataclass(frozen=True, eq=False)
class Naming:
    """Names and units of every variable (defaults filled in), the physical-time map and the package's columns.

    ``names[key][i]`` / ``units[key][i]`` for key in ``x``, ``y``, ``u``, ``p``; ``added[key]`` (key ``y`` or ``u``)
    counts the trailing columns the package appended (they follow the user's own).
    """

    names: Mapping[str, tuple[str, ...]]
    units: Mapping[str, tuple[str, ...]]
    added: Mapping[str, int]
    time_map: Any = None  # the user's bound ``physical_time`` method, or None for the identity
    added_rows: tuple[str, ...] = ()  # names of the trailing constraint rows a wrapper appended

    def row_name(self, r: int, n_rows: int) -> str:
        """Name of constraint row ``r`` of ``n_rows``: ``row r`` for the user's rows, the wrapper's name for its own."""
        k = r - (n_rows - len(self.added_rows))
        return self.added_rows[k] if k >= 0 else f"row {r}"

    def label(self, key: str, i: int) -> str:
        """``name [unit]`` of variable i of ``key`` (the unit only when there is one)."""
        unit = self.units[key][i]
        return f"{self.names[key][i]} [{unit}]" if unit else self.names[key][i]

    def rate_name(self, i: int) -> str:
        """Name of the derivative of state i: ``xdot[i]`` for an unnamed state, ``d/dt θ`` for a named one."""
        name = self.names["x"][i]
        return f"xdot[{i}]" if name == f"x[{i}]" else f"d/dt {name}"

    def physical(self, t: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Physical times of the normalised times ``t`` (any shape) for the parameters ``p``."""
        t = np.asarray(t, dtype=float)
        if self.time_map is None:
            return t.copy()
        return _mapped(self.time_map, t, p)


def default_naming(sizes: Mapping[str, int]) -> Naming:
    """``x[i]``-style names, no units, identity time: what a class without the optional methods gets."""
    return Naming(names={k: tuple(f"{k}[{i}]" for i in range(sizes[k])) for k in KEYS},
                  units={k: ("",) * sizes[k] for k in KEYS}, added={"y": 0, "u": 0})


def read_naming(user: Any, sizes: Mapping[str, int], has_method) -> Naming:
    """Validate the optional naming methods of ``user``; ``sizes`` maps x, y, u, p to n_d, n_a, n_u, n_p.
    The time map is checked by ``check_time_map`` once the parameters' guess is known."""
    base = default_naming(sizes)
    names = dict(base.names)
    units = dict(base.units)
    if has_method(user, "get_variable_names"):
        names.update(_read_labels(user.get_variable_names(), "get_variable_names()", sizes))
        seen: dict[str, str] = {}
        for key in KEYS:
            for i, name in enumerate(names[key]):
                where = f"{key}[{i}]"
                if name in seen:
                    raise ProblemDefinitionError(
                        f"get_variable_names(): the name {name!r} is used twice ({seen[name]} and {where}); "
                        "every variable needs its own name"
                    )
                if not name.strip():
                    raise ProblemDefinitionError(f"get_variable_names(): {where} has an empty name")
                seen[name] = where
    if has_method(user, "get_variable_units"):
        units.update(_read_labels(user.get_variable_units(), "get_variable_units()", sizes))
    added = {"y": 0, "u": 0}
    if has_method(user, "get_added_variables"):
        added.update({k: int(v) for k, v in user.get_added_variables().items()})
    time_map = user.physical_time if has_method(user, "physical_time") else None
    added_rows = tuple(str(n) for n in user.get_added_rows()) if has_method(user, "get_added_rows") else ()
    return Naming(names=names, units=units, added=added, time_map=time_map, added_rows=added_rows)


def _read_labels(value: Any, method: str, sizes: Mapping[str, int]) -> dict[str, tuple[str, ...]]:
    if not isinstance(value, Mapping):
        raise ProblemDefinitionError(
            f"{method} returned {type(value).__name__}; expected a dict with keys among {list(KEYS)} mapping to "
            "lists of str"
        )
    unknown = sorted(set(value) - set(KEYS), key=str)
    if unknown:
        raise ProblemDefinitionError(f"{method} returned the keys {unknown}; expected some of {list(KEYS)}")
    out = {}
    for key, entries in value.items():
        if isinstance(entries, str):
            raise ProblemDefinitionError(f"{method}[{key!r}] is the string {entries!r}; expected a list of str")
        entries = list(entries)
        if len(entries) != sizes[key]:
            raise ProblemDefinitionError(
                f"{method}[{key!r}] has {len(entries)} entries; expected {_KINDS[key]} = {sizes[key]}"
            )
        for i, entry in enumerate(entries):
            if not isinstance(entry, str):
                raise ProblemDefinitionError(
                    f"{method}[{key!r}][{i}] is {type(entry).__name__} {entry!r}; expected a str"
                )
        out[key] = tuple(entries)
    return out


def _mapped(fn: Any, t: np.ndarray, p: np.ndarray) -> np.ndarray:
    try:
        value = np.asarray(fn(t.copy(), np.asarray(p, dtype=float).copy()), dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProblemDefinitionError(f"physical_time(t, params) failed on a numpy array t: {exc}") from None
    if value.shape != t.shape:
        raise ProblemDefinitionError(
            f"physical_time(t, params) returned shape {value.shape} for t of shape {t.shape}; expected the shape of "
            "t (it is called with a numpy array of normalised times)"
        )
    return value


def check_time_map(naming: Naming, times: np.ndarray, params_guess: np.ndarray) -> None:
    """The map must give finite, non-decreasing times on the grid at the parameters' guess."""
    if naming.time_map is None:
        return
    value = naming.physical(times, params_guess)
    if not np.all(np.isfinite(value)):
        raise ProblemDefinitionError(
            f"physical_time(times, initialpoint_params()) returned NaN or inf: {value.tolist()[:8]}"
        )
    steps = np.diff(value)
    if np.any(steps < 0):
        i = int(np.flatnonzero(steps < 0)[0])
        raise ProblemDefinitionError(
            f"physical_time(times, initialpoint_params()) decreases between times[{i}] = {float(times[i])!r} "
            f"({float(value[i])!r} s) and times[{i + 1}] = {float(times[i + 1])!r} ({float(value[i + 1])!r} s); "
            "expected non-decreasing"
        )


def naming_fields(naming: Naming, times: np.ndarray, collocation_times: np.ndarray, p: np.ndarray) -> dict:
    """The ``Solution`` fields that come from the naming methods, at the solved parameters ``p``."""
    return {"names": {k: list(v) for k, v in naming.names.items()},
            "units": {k: list(v) for k, v in naming.units.items()}, "added": dict(naming.added),
            "physical_times": naming.physical(times, p),
            "physical_collocation_times": naming.physical(collocation_times, p)}
