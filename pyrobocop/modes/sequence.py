"""A fixed sequence of modes with unknown durations, built into a PyRoboCOP-protocol problem and solved.

A ``Mode`` states one phase: its explicit dynamics ``ẋ = f(x, y, u)`` and algebraic rows ``0 = g(x, y, u)`` in
physical time, optional bounds and running cost, and bounds on its duration. A ``ModeSequence`` chains modes from an
initial state to a final state. ``ModeSequence.problem`` constructs the problem of the protocol's recipe
(docs/reference/protocol.md): normalised time τ ∈ [0, M] with mode m on [m, m+1], one parameter per mode (its
duration d_m), rows ``−dx/dτ + d_m f_m(x, y, u) = 0``, running cost ``d_m L_m``, and the Mayer term
``time_weight · Σ d_m`` (minimum total time by default). The states are one continuous collocation trajectory over
[0, M], so they are continuous across mode switches; algebraic variables and controls may jump.

Each collocation point is assigned to a mode from its element's index range, not by comparing the float time with a
switch time: points inside (m, m+1) belong to mode m; a point exactly on a switch belongs to the mode whose element it
closes (Radau's end point) or opens (explicit Euler's start point), which is why the problem is built for a scheme.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .._solve import solve
from ..errors import ProblemDefinitionError
from ..protocol.extensions import PointConstraint
from ..transcription.schemes import Radau, Scheme
from .results import ModeSequenceSolution, physical_time, split_by_mode

log = logging.getLogger(__name__)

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
    arr = np.zeros(n) if value is None else np.asarray(value, dtype=float).reshape(-1)
    if arr.size != n:
        raise ProblemDefinitionError(f"{where}: {what} has length {arr.size}; expected {n}")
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
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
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
        if isinstance(elements, (int, np.integer)) and not isinstance(elements, bool):
            elements = (int(elements),) * len(modes)
        elements = tuple(elements)
        if len(elements) != len(modes):
            raise ValueError(f"{where}: elements has {len(elements)} entries for {len(modes)} modes")
        for m, n in zip(modes, elements, strict=True):
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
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


class ModeSequenceProblem:
    """The protocol class built from a ``ModeSequence`` (normalised time [0, M], p = the M durations).

    Per point: x (n_d), y (max n_a over modes), u (max n_u over modes). A mode with fewer algebraic variables gets
    rows ``y_j = 0`` for the extra ones; a mode with fewer controls has the extra ones fixed at 0 by its bounds.
    """

    def __init__(self, sequence: ModeSequence, scheme: Scheme) -> None:
        self.sequence = sequence
        self.scheme = scheme
        modes = sequence.modes
        self.M = len(modes)
        self.n_d = sequence.n_d
        self.n_a = max(m.n_a for m in modes)
        self.n_u = max(m.n_u for m in modes)
        self.T = sum(sequence.elements)
        self.times = np.concatenate(
            [m + np.arange(n) / n for m, n in enumerate(sequence.elements)] + [np.array([float(self.M)])]
        )
        self.element_mode = np.repeat(np.arange(self.M), sequence.elements)
        self._bounds = [self._mode_bounds(m) for m in modes]
        self._guess = [self._mode_guess(m) for m in modes]

    # ---- per-mode data -----------------------------------------------------------------------------------------
    def _mode_bounds(self, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        b = mode.bounds_array
        n_d = self.n_d
        rate = self.sequence.normalized_rate_bounds or (np.full(n_d, -np.inf), np.full(n_d, np.inf))
        out = []
        for side in (0, 1):
            y = np.full(self.n_a, -np.inf if side == 0 else np.inf)
            y[: mode.n_a] = b["y"][side]
            u = np.zeros(self.n_u)  # controls a mode does not have stay at 0
            u[: mode.n_u] = b["u"][side]
            out.append(np.concatenate([b["x"][side], rate[side], y, u]))
        return out[0], out[1]

    def _mode_guess(self, mode: Mode) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        g = mode.guess_array
        y = np.zeros(self.n_a)
        y[: mode.n_a] = g["y"]
        u = np.zeros(self.n_u)
        u[: mode.n_u] = g["u"]
        return g["x"], np.zeros(self.n_d), y, u

    def mode_at(self, t: float) -> int:
        """The mode of a collocation point at normalised time ``t`` (see the module docstring)."""
        if isinstance(t, (ca.SX, ca.MX)) or not isinstance(t, (float, int, np.floating, np.integer)):
            # The core tries a symbolic-time trace first; this makes it fall back to float times.
            raise TypeError("ModeSequenceProblem selects the mode from the float collocation time")
        eps = 1e-9
        m = math.floor(t + eps) if self.scheme.explicit else math.ceil(t - eps) - 1
        return min(max(m, 0), self.M - 1)

    # ---- the protocol ------------------------------------------------------------------------------------------
    def get_variable_names(self):
        names = {k: list(v) for k, v in (self.sequence.names or {}).items()}
        names["p"] = [f"duration {i + 1} ({m})" for i, m in enumerate(self.sequence.mode_names)]
        return names

    def get_variable_units(self):
        units = {k: list(v) for k, v in (self.sequence.units or {}).items()}
        units["p"] = ["s"] * self.M
        return units

    def boundary_constraints(self, x0, xf, params):
        """Σ d_m = total_duration when the sequence fixes its horizon (no rows otherwise)."""
        return [] if self.sequence.total_duration is None else [sum(params[m] for m in range(self.M))]

    def bounds_boundary_constraints(self):
        total = self.sequence.total_duration
        return ([], []) if total is None else ([float(total)], [float(total)])

    def get_point_constraints(self):
        """Each mode's guard at its switch out (normalised time m + 1)."""
        return [PointConstraint(time=float(m + 1), function=_Guard(mode.guard), name=f"guard of {mode.name!r} "
                                f"(position {m + 1})") for m, mode in enumerate(self.sequence.modes)
                if mode.guard is not None]

    def physical_time(self, t, params):
        """Seconds from the start of the sequence: mode m spans [m, m+1] in τ and lasts d_m = p[m]."""
        return physical_time(t, params[: self.M])

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.M, 0, self.T, self.times, 0, 0

    def bounds(self, t):
        lb, ub = self._bounds[self.element_mode[min(t, self.T - 1)]]
        return lb.copy(), ub.copy()

    def bounds_finaltime(self):
        lb, ub = self.sequence.final
        return lb.copy(), ub.copy()

    def initialpoint(self, t):
        x, xdot, y, u = (v.copy() for v in self._guess[self.element_mode[min(t, self.T - 1)]])
        if self.sequence.state_guess == "linear":
            x0 = self.sequence.initial_state
            lb, ub = self.sequence.final
            xf = np.where(np.isfinite(lb) & np.isfinite(ub), 0.5 * (lb + ub), x0)
            x = x0 + (xf - x0) * (t / self.T)
        return x, xdot, y, u

    def initialcondition(self):
        return self.sequence.initial_state.copy()

    def bounds_params(self):
        lo = np.concatenate([m.bounds_array["duration"][0] for m in self.sequence.modes])
        hi = np.concatenate([m.bounds_array["duration"][1] for m in self.sequence.modes])
        return lo, hi

    def initialpoint_params(self):
        return np.concatenate([m.guess_array["duration"] for m in self.sequence.modes])

    def objective(self, t, x, xdot, y, u, params):
        m = self.mode_at(t)
        mode = self.sequence.modes[m]
        if mode.objective is None:
            return 0.0
        return params[m][0] * mode.objective(x, y[: mode.n_a], u[: mode.n_u])  # ∫ L dt = ∫ d_m L dτ

    def objective_mayer(self, x0, xf, params):
        w = float(self.sequence.time_weight)
        total = w * sum(params[m][0] for m in range(self.M)) if w else 0.0
        if self.sequence.final_cost is not None:
            total = total + self.sequence.final_cost(xf[:, 0])
        return total

    def constraint(self, c, t, x, xdot, y, u, params):
        m = self.mode_at(t)
        mode = self.sequence.modes[m]
        ym, um = y[: mode.n_a], u[: mode.n_u]
        d = params[m][0]
        for i, f in enumerate(mode.rates(x, ym, um)):
            c[i] = -xdot[i] + d * f  # dx/dτ = d_m ẋ, written as the original's recipe
        for j, r in enumerate(mode.residuals(x, ym, um)):
            c[self.n_d + j] = r
        for j in range(mode.n_a, self.n_a):
            c[self.n_d + j] = y[j]


class _Guard:
    """A mode's guard as a point-constraint function (picklable, for enumeration workers)."""

    def __init__(self, guard: Callable[..., Any]) -> None:
        self.guard = guard

    def __call__(self, x, xdot, y, u, params):
        return self.guard(x)


def solve_mode_sequence(sequence: ModeSequence, scheme: Scheme | None = None, **solve_options: Any
                        ) -> ModeSequenceSolution:
    """Solve ``sequence`` with ``pyrobocop.solve`` and return the result per mode in physical time.

    ``solve_options`` are passed to ``pyrobocop.solve`` (``ipopt_options=...``, ``verbose=...``). A solve that does
    not converge returns its last iterate with ``success=False`` (and a logged warning), as ``solve`` does.
    """
    if not isinstance(sequence, ModeSequence):
        raise TypeError(f"solve_mode_sequence needs a ModeSequence; got {type(sequence).__name__}")
    scheme = Radau(1) if scheme is None else scheme
    problem = sequence.problem(scheme)
    solution = solve(problem, scheme, **solve_options)
    return split_by_mode(solution, sequence.mode_names, n_a=[m.n_a for m in sequence.modes],
                         n_u=[m.n_u for m in sequence.modes])
