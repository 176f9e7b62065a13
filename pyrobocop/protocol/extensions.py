"""Optional protocol methods beyond the paper's box bounds, read and validated once.

* ``bounds_initialcondition()`` -> ``(lb, ub)`` on x(t0): a free or partly free initial state
  (``initialcondition()`` is then the guess of x(t0)).
* ``boundary_constraints(x0, xf, params)`` -> values g, with ``bounds_boundary_constraints()`` -> ``(lb, ub)``:
  ``lb <= g(x(t0), x(tf), p) <= ub`` (periodicity, a final condition on a function of the state...).
* ``path_constraints(t, x, xdot, y, u, params)`` -> values h, with ``bounds_path_constraints()`` -> ``(lb, ub)``:
  ``lb <= h <= ub`` at every collocation point, without slack variables.
* ``get_point_constraints()`` -> a list of ``PointConstraint`` / ``PointBounds``: constraints or bounds at the
  collocation point nearest a chosen time, or at one point of one element.
* ``get_control_parameterisation()`` -> a ``ControlGrid``: piecewise-constant controls on a coarser grid,
  continuity of controls or of their rates across elements.
* ``get_conventions()`` -> a ``Conventions``: flat vectors for ``objective_mayer``, bounds and guesses without the
  (ignored) xdot entries.

New methods receive flat 1-D object arrays (``x0[0]``, ``params[0]``), never (n, 1) columns.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validate import is_integer
from ..errors import ProblemDefinitionError


@dataclass(frozen=True)
class Conventions:
    """Shapes a class asks for (returned by its ``get_conventions()``).

    ``flat_mayer``: ``objective_mayer(x0, xf, params)`` receives flat (n,) arrays instead of the original's (n, 1)
    columns (``params[0]`` instead of ``params[0][0]``). ``without_xdot``: ``bounds(t)`` returns vectors of length
    n_d + n_a + n_u in order [x, y, u] (xdot free) and ``initialpoint(t)`` returns ``(x0, y0, u0)``.
    """

    flat_mayer: bool = False
    without_xdot: bool = False


@dataclass(frozen=True)
class PointConstraint:
    """``lb <= function(x, xdot, y, u, params) <= ub`` at the collocation point nearest ``time`` (ties: the later).

    ``function`` receives flat object arrays and returns a value or a sequence of values; ``lb``/``ub`` are scalars
    or one entry per value. With Radau the point nearest an element boundary is the end point of the element
    before it, where x is the boundary state; at t0 it is the first collocation point.
    """

    time: float
    function: Callable[..., Any]
    lb: Any = 0.0
    ub: Any = 0.0
    name: str = ""


@dataclass(frozen=True)
class PointBounds:
    """Bounds ``lb <= w <= ub`` on one point's ``w = [x, xdot, y, u]`` (free entries ±inf), at the collocation point
    nearest ``time`` or at point ``point`` (1..K) of element ``element``; they add to ``bounds(t)``."""

    lb: Any
    ub: Any
    time: float | None = None
    element: int | None = None
    point: int | None = None
    name: str = ""


@dataclass(frozen=True)
class ControlGrid:
    """How controls are parameterised over the elements.

    ``piecewise_constant``: indices of the controls held constant over intervals of ``elements_per_interval``
    elements (a coarser grid; the last interval may be shorter). ``continuous`` / ``rate_continuous``: indices of
    the controls whose collocation polynomial (degree K−1) is continuous / has a continuous time derivative across
    element boundaries (needs K >= 2, and K >= 3 for a rate that is not constant per element).
    """

    piecewise_constant: Sequence[int] = ()
    elements_per_interval: int = 1
    continuous: Sequence[int] = ()
    rate_continuous: Sequence[int] = ()


@dataclass(frozen=True, eq=False)
class Extensions:
    """What the optional methods declared (numeric parts validated; traced functions kept for transcription)."""

    conventions: Conventions = field(default_factory=Conventions)
    lb_init: np.ndarray | None = None  # None: x(t0) = initialcondition()
    ub_init: np.ndarray | None = None
    boundary: Callable[..., Any] | None = None
    boundary_bounds: tuple[np.ndarray, np.ndarray] | None = None
    path: Callable[..., Any] | None = None
    path_bounds: tuple[np.ndarray, np.ndarray] | None = None
    points: tuple[PointConstraint | PointBounds, ...] = ()
    controls: ControlGrid | None = None


def read_conventions(user: Any, has_method) -> Conventions:
    if not has_method(user, "get_conventions"):
        return Conventions()
    value = user.get_conventions()
    if not isinstance(value, Conventions):
        raise ProblemDefinitionError(
            f"get_conventions() returned {type(value).__name__} {value!r}; expected pyrobocop.Conventions(...)")
    return value


def bound_pair(value: Any, method: str, n: int | None, labels: Callable[[int], str] | None = None
               ) -> tuple[np.ndarray, np.ndarray]:
    """``(lb, ub)`` as float vectors of length n (None: any, scalars broadcast), checked: no NaN, lb <= ub."""
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ProblemDefinitionError(f"{method} returned {type(value).__name__} {value!r}; expected a pair (lb, ub)")
    out = []
    for side, v in zip(("lb", "ub"), value):
        try:
            arr = np.asarray(v, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ProblemDefinitionError(f"{method}: {side} = {v!r} is not numeric") from None
        if np.ndim(v) == 0 and n is not None and n != 1:  # a scalar bound applies to every entry
            arr = np.full(n, float(arr[0]))
        if n is not None and arr.size != n:
            raise ProblemDefinitionError(f"{method}: {side} has length {arr.size}; expected {n}")
        arr = np.where(arr >= 1e19, np.inf, np.where(arr <= -1e19, -np.inf, arr))
        out.append(arr)
    lb, ub = out
    if lb.size != ub.size:
        raise ProblemDefinitionError(f"{method}: lb has length {lb.size} but ub has length {ub.size}")
    name = labels or (lambda i: f"entry {i}")
    nan = np.flatnonzero(np.isnan(lb) | np.isnan(ub))
    if nan.size:
        raise ProblemDefinitionError(f"{method}: NaN bound for {name(int(nan[0]))}")
    bad = np.flatnonzero(lb > ub)
    if bad.size:
        i = int(bad[0])
        raise ProblemDefinitionError(
            f"{method}: lower bound above upper bound for {name(i)}: lb = {lb[i]!r} > ub = {ub[i]!r}")
    return lb, ub


def _indices(value: Sequence[int], n_u: int, what: str) -> tuple[int, ...]:
    out = []
    for i in value:
        if isinstance(i, bool) or not float(i).is_integer() or not 0 <= int(i) < n_u:
            raise ProblemDefinitionError(
                f"get_control_parameterisation(): {what} has the index {i!r}; expected controls 0..{n_u - 1}")
        if int(i) in out:
            raise ProblemDefinitionError(f"get_control_parameterisation(): {what} lists u[{int(i)}] twice")
        out.append(int(i))
    return tuple(out)


def _read_controls(value: Any, n_u: int, T: int) -> ControlGrid:
    if not isinstance(value, ControlGrid):
        raise ProblemDefinitionError(
            f"get_control_parameterisation() returned {type(value).__name__}; expected pyrobocop.ControlGrid(...)")
    pc = _indices(value.piecewise_constant, n_u, "piecewise_constant")
    cont = _indices(value.continuous, n_u, "continuous")
    rate = _indices(value.rate_continuous, n_u, "rate_continuous")
    n = value.elements_per_interval
    if not is_integer(n) or not 1 <= n <= T:
        raise ProblemDefinitionError(
            f"get_control_parameterisation(): elements_per_interval = {n!r}; expected an integer in 1..T = {T}")
    both = sorted(set(pc) & (set(cont) | set(rate)))
    if both:
        raise ProblemDefinitionError(
            f"get_control_parameterisation(): u[{both[0]}] is both piecewise constant and continuous; choose one")
    return ControlGrid(pc, int(n), cont, rate)


def _read_points(value: Any, times: np.ndarray, n_w: int) -> tuple[PointConstraint | PointBounds, ...]:
    method = "get_point_constraints()"
    if not isinstance(value, (list, tuple)):
        raise ProblemDefinitionError(f"{method} returned {type(value).__name__}; expected a list of "
                                     "PointConstraint / PointBounds")
    t0, tf = float(times[0]), float(times[-1])
    names: dict[str, int] = {}
    out = []
    for i, item in enumerate(value):
        where = f"{method}[{i}]"
        if not isinstance(item, (PointConstraint, PointBounds)):
            raise ProblemDefinitionError(f"{where} is {type(item).__name__}; expected PointConstraint or PointBounds")
        if item.name:
            if item.name in names:
                raise ProblemDefinitionError(
                    f"{method}: the name {item.name!r} is used twice (entries {names[item.name]} and {i})")
            names[item.name] = i
        at_time = item.time is not None
        if isinstance(item, PointBounds) and at_time == (item.element is not None or item.point is not None):
            raise ProblemDefinitionError(f"{where}: give time=... or element=... and point=..., not both or neither")
        if at_time:
            t = float(item.time)
            if not (np.isfinite(t) and t0 - 1e-12 <= t <= tf + 1e-12):
                raise ProblemDefinitionError(f"{where}: time = {item.time!r} lies outside the horizon [{t0}, {tf}]")
        if isinstance(item, PointConstraint):
            if not callable(item.function):
                raise ProblemDefinitionError(f"{where}: function must be callable (x, xdot, y, u, params)")
            bound_pair((item.lb, item.ub), f"{where} (lb, ub)", None)
        else:
            if not at_time and (item.element is None or item.point is None):
                raise ProblemDefinitionError(f"{where}: element=... needs point=... (1..K) too")
            bound_pair((item.lb, item.ub), f"{where} (lb, ub)", n_w)
        out.append(item)
    return tuple(out)


def read_extensions(user: Any, has_method, *, n_d: int, n_u: int, n_w: int, T: int, times: np.ndarray,
                    labels: Sequence[str]) -> Extensions:
    """Validate what the optional methods of ``user`` return (see the module docstring)."""
    found: dict[str, Any] = {"conventions": read_conventions(user, has_method)}
    if has_method(user, "bounds_initialcondition"):
        found["lb_init"], found["ub_init"] = bound_pair(user.bounds_initialcondition(), "bounds_initialcondition()",
                                                        n_d, lambda i: labels[i])
    for name in ("boundary", "path"):
        fn, bnd = f"{name}_constraints", f"bounds_{name}_constraints"
        if has_method(user, fn) != has_method(user, bnd):
            have, lack = (fn, bnd) if has_method(user, fn) else (bnd, fn)
            raise ProblemDefinitionError(f"{type(user).__name__} defines {have}() but not {lack}(); give both")
        if has_method(user, fn):
            found[name] = getattr(user, fn)
            found[f"{name}_bounds"] = bound_pair(getattr(user, bnd)(), f"{bnd}()", None)
    if has_method(user, "get_point_constraints"):
        found["points"] = _read_points(user.get_point_constraints(), times, n_w)
    if has_method(user, "get_control_parameterisation"):
        found["controls"] = _read_controls(user.get_control_parameterisation(), n_u, T)
    return Extensions(**found)
