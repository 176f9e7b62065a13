"""The PyRoboCOP-protocol problem built from a ``ModeSequence`` (its solve: ``modes/solve.py``).

``ModeSequence.problem`` constructs the problem of the protocol's recipe (docs/reference/protocol.md): normalised
time τ ∈ [0, M] with mode m on [m, m+1], one parameter per mode (its duration d_m), rows
``−dx/dτ + d_m f_m(x, y, u) = 0``, running cost ``d_m L_m``, and the Mayer term ``time_weight · Σ d_m`` (minimum
total time by default). The states are one continuous collocation trajectory over [0, M], so they are continuous
across mode switches; algebraic variables and controls may jump.

Each collocation point is assigned to a mode from its element's index range, not by comparing the float time with a
switch time: points inside (m, m+1) belong to mode m; a point exactly on a switch belongs to the mode whose element it
closes (Radau's end point) or opens (explicit Euler's start point), which is why the problem is built for a scheme.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from ..protocol.extensions import PointConstraint
from ..transcription.schemes import Scheme
from .results import physical_time

if TYPE_CHECKING:  # only for annotations: ``ModeSequence.problem`` (spec.py) builds the class of this module
    from .spec import Mode, ModeSequence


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
