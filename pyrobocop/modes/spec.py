"""The user-facing description of a mode sequence: ``Mode`` (one phase) and ``ModeSequence`` (modes in order).

A ``Mode`` states one phase: its explicit dynamics ``ẋ = f(x, y, u)`` and algebraic rows ``0 = g(x, y, u)`` in
physical time, optional bounds and running cost, and bounds on its duration. A ``ModeSequence`` chains modes from an
initial state to a final state. Both validate their input when constructed; ``ModeSequence.problem`` builds the
protocol problem of the sequence (``modes/sequence.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .._validate import is_integer, vector
from ..errors import ProblemDefinitionError
from ..transcription.schemes import Radau, Scheme
from .sequence import ModeSequenceProblem

#: Default bounds on a mode's duration (seconds); the lower bound must be positive (time scaling divides by it).
DEFAULT_DURATION = (0.01, 100.0)


def _pair(value: Any, n: int, what: str, where: str) -> tuple[np.ndarray, np.ndarray]:
    """``(lb, ub)`` as two float vectors of length n (scalars broadcast); None means free."""
    if value is None:
        return np.full(n, -np.inf), np.full(n, np.inf)
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ProblemDefinitionError(f"{where}: {what} must be a pair (lb, ub); got {value!r}")
    out = []
    for side, v in zip(("lb", "ub"), value, strict=True):
        arr = np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() if np.ndim(v) == 0 else \
            np.asarray(v, dtype=float).reshape(-1)
        if arr.size != n:
            raise ProblemDefinitionError(f"{where}: {what} {side} has length {arr.size}; expected {n}")
        out.append(arr)
    lb, ub = out
    bad = np.flatnonzero(~(lb <= ub))
    if bad.size:
        i = int(bad[0])
        raise ProblemDefinitionError(f"{where}: {what} has lb[{i}] = {lb[i]!r} > ub[{i}] = {ub[i]!r} (or NaN)")
    return lb, ub


def _vector(value: Any, n: int, what: str, where: str) -> np.ndarray:
    """``value`` (None: zeros) as a finite float vector of length ``n`` (``_validate.vector``'s rule)."""
    arr = np.zeros(n) if value is None else vector(value, f"{where}: {what}", n)
    if not np.all(np.isfinite(arr)):
        raise ProblemDefinitionError(f"{where}: {what} has NaN or inf entries: {arr.tolist()}")
    return arr


@dataclass(frozen=True, eq=False)
class Mode:
    """One phase of a mode sequence, stated in physical time.

    ``dynamics(x, y, u)`` returns ẋ (n_d entries); ``algebraic(x, y, u)`` returns the n_a residuals of the algebraic
    rows (required when n_a > 0); ``objective(x, y, u)`` the running cost per second. ``x``, ``y``, ``u`` are 1-D
    numpy object arrays of symbolic scalars, as in the protocol: use numpy functions (``np.sin``, ``np.where``) or
    CasADi ones, never Python branches on them. ``x_bounds``, ``y_bounds``, ``u_bounds`` are ``(lb, ub)`` pairs
    (scalars broadcast, ``None`` free; ±inf free). ``duration`` bounds the mode's duration: 0 < lower <= upper.
    ``x_guess``, ``y_guess``, ``u_guess`` (default zeros) and ``duration_guess`` seed IPOPT.
    ``guard(x)``: values that vanish where the mode ends (a switching surface, e.g. ``x[0]``): imposed on the
    state at the switch out of the mode (exact with Radau and explicit Euler, whose points include the switch).

    The callables must be picklable (module-level functions or instances of module-level classes) for
    ``enumerate_mode_sequences(..., workers > 1)`` on platforms that start worker processes by spawning.
    """

    name: str
    n_d: int
    n_u: int
    dynamics: Callable[..., Any]
    n_a: int = 0
    algebraic: Callable[..., Any] | None = None
    objective: Callable[..., Any] | None = None
    x_bounds: Any = None
    y_bounds: Any = None
    u_bounds: Any = None
    duration: tuple[float, float] = DEFAULT_DURATION
    duration_guess: float | None = None
    x_guess: Any = None
    y_guess: Any = None
    u_guess: Any = None
    guard: Callable[..., Any] | None = None
    #: Filled in by ``__post_init__``: validated float arrays.
    bounds_array: dict[str, tuple[np.ndarray, np.ndarray]] = field(init=False, repr=False)
    guess_array: dict[str, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"a Mode needs a non-empty name; got {self.name!r}")
        where = f"mode {self.name!r}"
        for attr, least in (("n_d", 1), ("n_a", 0), ("n_u", 0)):
            value = getattr(self, attr)
            if not is_integer(value) or value < least:
                raise ProblemDefinitionError(f"{where}: {attr} must be an integer >= {least}; got {value!r}")
        if not callable(self.dynamics):
            raise ProblemDefinitionError(f"{where}: dynamics must be callable (x, y, u) -> ẋ; got {self.dynamics!r}")
        if self.n_a > 0 and not callable(self.algebraic):
            raise ProblemDefinitionError(
                f"{where} declares n_a = {self.n_a} algebraic variables but no algebraic(x, y, u) rows to fix them"
            )
        if self.guard is not None and not callable(self.guard):
            raise ProblemDefinitionError(f"{where}: guard must be callable x -> values that vanish at the switch")
        if self.objective is not None and not callable(self.objective):
            raise ProblemDefinitionError(f"{where}: objective must be callable (x, y, u) -> float or None")
        lo, hi = self._duration_bounds(where)
        guess = self.duration_guess
        if guess is None:
            guess = min(max(1.0, lo), hi)
        if not (lo <= float(guess) <= hi):
            raise ValueError(f"{where}: duration_guess = {guess!r} lies outside the duration bounds ({lo}, {hi})")
        sizes = {"x": self.n_d, "y": self.n_a, "u": self.n_u}
        bounds = {k: _pair(getattr(self, f"{k}_bounds"), n, f"{k}_bounds", where) for k, n in sizes.items()}
        guesses = {k: _vector(getattr(self, f"{k}_guess"), n, f"{k}_guess", where) for k, n in sizes.items()}
        bounds["duration"] = (np.array([lo]), np.array([hi]))
        guesses["duration"] = np.array([float(guess)])
        object.__setattr__(self, "bounds_array", bounds)
        object.__setattr__(self, "guess_array", guesses)

    def _duration_bounds(self, where: str) -> tuple[float, float]:
        try:
            lo, hi = (float(v) for v in self.duration)
        except (TypeError, ValueError):
            raise ValueError(f"{where}: duration must be a pair (lower, upper) of seconds; got {self.duration!r}") \
                from None
        if not (lo > 0 and math.isfinite(lo) and hi >= lo):
            raise ValueError(
                f"{where}: duration bounds must be positive with 0 < lower <= upper; got ({lo!r}, {hi!r}) "
                "(the dynamics are scaled by the duration, so a zero or negative duration is not a mode)"
            )
        return lo, hi

    def rates(self, x: np.ndarray, y: np.ndarray, u: np.ndarray) -> list:
        """ẋ = dynamics(x, y, u) as n_d entries, checked."""
        return _entries(self.dynamics(x, y, u), self.n_d, f"mode {self.name!r}: dynamics(x, y, u)", "n_d")

    def residuals(self, x: np.ndarray, y: np.ndarray, u: np.ndarray) -> list:
        """The n_a algebraic residuals, checked (empty without algebraic variables)."""
        if self.n_a == 0:
            return []
        return _entries(self.algebraic(x, y, u), self.n_a, f"mode {self.name!r}: algebraic(x, y, u)", "n_a")


def _entries(value: Any, n: int, method: str, size_name: str) -> list:
    if isinstance(value, (ca.SX, ca.MX, ca.DM)):
        items = [value[i] for i in range(value.numel())]
    else:
        items = list(np.asarray(value, dtype=object).reshape(-1))
    if len(items) != n:
        raise ProblemDefinitionError(f"{method} returned {len(items)} values; expected {size_name} = {n}")
    return items


@dataclass(frozen=True, eq=False)
class ModeSequence:
    """Modes in order, from ``initial_state`` to the final state, with their durations as decision variables.

    ``final_state`` pins x(tf) (lb = ub); ``final_bounds = (lb, ub)`` bounds it instead (give one or neither).
    ``elements``: finite elements per mode (an int for all, or one per mode). The objective is
    ``time_weight · Σ d_m + Σ_m ∫ L_m dt + final_cost(x(tf))``; the default is minimum total time.
    ``normalized_rate_bounds = (lb, ub)`` bounds dx/dτ = d_m·ẋ, the derivative with respect to each mode's
    normalised time, as the original's recipe does with its ``xdot`` bounds: the admissible physical rate then
    depends on the duration (|ẋ| <= ub/d_m). It exists to reproduce the original's results; leave it None otherwise.
    ``total_duration``: a fixed total horizon Σ d_m = total_duration (seconds), stated as a boundary condition on
    the durations (no clock state); with it the default objective (``time_weight``) is constant, so give running
    costs or a ``final_cost``.
    ``names`` / ``units``: optional ``{"x": [...], "y": [...], "u": [...]}`` for plots and reports (as the protocol's
    ``get_variable_names``); the durations are named ``duration <position> (<mode>)`` in seconds.
    ``state_guess``: ``"modes"`` seeds the states with each mode's ``x_guess``; ``"linear"`` interpolates them from
    ``initial_state`` to the final state (the middle of ``final_bounds`` where both bounds are finite) over the
    normalised time, which helps when the state travels far (a rotation by π seeded with θ = 0).
    """

    modes: tuple[Mode, ...]
    initial_state: Any
    final_state: Any = None
    final_bounds: Any = None
    elements: int | Sequence[int] = 50
    time_weight: float = 1.0
    final_cost: Callable[..., Any] | None = None
    normalized_rate_bounds: Any = None
    state_guess: str = "modes"
    name: str = "ModeSequence"
    names: Any = None
    units: Any = None
    total_duration: float | None = None
    #: Filled in by ``__post_init__``: (lb, ub) of x(tf) from ``final_state`` or ``final_bounds``.
    final: tuple[np.ndarray, np.ndarray] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        modes = tuple(self.modes) if isinstance(self.modes, (list, tuple)) else self.modes
        if not isinstance(modes, tuple):
            raise TypeError(f"modes must be a list or tuple of Mode; got {type(self.modes).__name__}")
        if not modes:
            raise ValueError("a mode sequence needs at least one mode; got an empty sequence")
        for i, m in enumerate(modes):
            if not isinstance(m, Mode):
                raise TypeError(f"modes[{i}] is {type(m).__name__} {m!r}; expected a pyrobocop.Mode")
        object.__setattr__(self, "modes", modes)
        first = modes[0]
        for i, m in enumerate(modes[1:], start=1):
            if m.n_d != first.n_d:
                raise ProblemDefinitionError(
                    f"mode {m.name!r} (position {i}) has n_d = {m.n_d} differential states but mode {first.name!r} "
                    f"(position 0) has {first.n_d}: every mode of a sequence must have the same states, which are "
                    "continuous across mode switches"
                )
        n_d = first.n_d
        where = f"sequence {self.name!r}"
        object.__setattr__(self, "initial_state", _vector(self.initial_state, n_d, "initial_state", where))
        if self.final_state is not None and self.final_bounds is not None:
            raise ProblemDefinitionError(f"{where}: give final_state or final_bounds, not both")
        if self.final_state is not None:
            xf = _vector(self.final_state, n_d, "final_state", where)
            final = (xf, xf.copy())
        else:
            final = _pair(self.final_bounds, n_d, "final_bounds", where)
        object.__setattr__(self, "final", final)
        elements = self.elements
        if is_integer(elements):
            elements = (int(elements),) * len(modes)
        elements = tuple(elements)
        if len(elements) != len(modes):
            raise ValueError(f"{where}: elements has {len(elements)} entries for {len(modes)} modes")
        for m, n in zip(modes, elements, strict=True):
            if not is_integer(n) or n < 1:
                raise ValueError(f"mode {m.name!r}: elements must be an integer >= 1; got {n!r}")
        object.__setattr__(self, "elements", tuple(int(n) for n in elements))
        if not (math.isfinite(float(self.time_weight)) and float(self.time_weight) >= 0):
            raise ValueError(f"{where}: time_weight must be finite and >= 0; got {self.time_weight!r}")
        if self.state_guess not in ("modes", "linear"):
            raise ValueError(f"{where}: state_guess must be 'modes' or 'linear'; got {self.state_guess!r}")
        if self.total_duration is not None:
            total = float(self.total_duration)
            lo = sum(m.bounds_array["duration"][0][0] for m in modes)
            hi = sum(m.bounds_array["duration"][1][0] for m in modes)
            if not (math.isfinite(total) and lo <= total <= hi):
                raise ProblemDefinitionError(
                    f"{where}: total_duration = {self.total_duration!r} s is outside what the modes' duration bounds "
                    f"allow, [{lo}, {hi}] s")
        if self.normalized_rate_bounds is not None:
            object.__setattr__(self, "normalized_rate_bounds",
                               _pair(self.normalized_rate_bounds, n_d, "normalized_rate_bounds", where))

    @property
    def n_d(self) -> int:
        return self.modes[0].n_d

    @property
    def mode_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modes)

    def problem(self, scheme: Scheme | None = None) -> ModeSequenceProblem:
        """The PyRoboCOP-protocol problem of this sequence, for ``scheme`` (default ``Radau(1)``)."""
        return ModeSequenceProblem(self, Radau(1) if scheme is None else scheme)
