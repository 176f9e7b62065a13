"""Filippov systems given by switching functions, written as protocol problems with complementarity pairs.

A system ``xdot = f_i(x, u)`` in the region ``R_i = {x : sign(c(x)) = S_i}`` (switching functions ``c(x)`` (n_c),
one sign vector ``S_i`` (n_c) of +-1 per mode) is, on its switching surfaces, the convex combination the Filippov
convention allows. Two classic reformulations turn it into a DAE with complementarity pairs (docs/fesd.md):

* **Stewart**: ``xdot = sum_i theta_i f_i``, ``sum_i theta_i = 1``, ``g_i(x) - mu - lambda_i = 0`` with the
  indicator functions ``g(x) = -S c(x)`` (the active mode minimises g) and the pairs ``0 <= theta_i ⊥ lambda_i >= 0``.
  ``y = (theta (n_f), lambda (n_f), mu)``.
* **Heaviside step**: one ``alpha_j in [0, 1]`` per switching function (1 where ``c_j > 0``), ``c_j(x) = lambda_p,j -
  lambda_n,j``, the pairs ``0 <= alpha_j ⊥ lambda_n,j >= 0`` and ``0 <= beta_j ⊥ lambda_p,j >= 0`` with ``beta_j =
  1 - alpha_j`` (a variable of its own: a variable belongs to one pair only), and ``xdot = sum_i w_i(alpha) f_i``,
  ``w_i = prod_j (alpha_j if S_ij = +1 else beta_j)``: every one of the 2^n_c sign vectors must be a mode.
  ``y = (alpha (n_c), beta (n_c), lambda_n (n_c), lambda_p (n_c))``.

In both, the second gap of every pair (lambda) is a function of the state, continuous across a switch, while the
first (theta, alpha, beta) jumps: ``fesd_boundary = "second"`` tells FESD which one meets the boundary point.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .errors import ProblemDefinitionError
from .protocol.base import Problem

Formulation = Literal["stewart", "heaviside"]


@dataclass(frozen=True, eq=False)
class FilippovSystem:
    """``modes(x, u)`` -> a sequence of n_f right-hand sides (each n_x values), ``switching(x)`` -> n_c values,
    ``signs`` (n_f, n_c) of +-1 (None: n_c = 1 gives ``[[-1], [+1]]``, mode 0 where c < 0; otherwise every sign
    vector in ``itertools.product((-1, 1), repeat=n_c)`` order). ``x`` and ``u`` are 1-D arrays of symbolic scalars:
    use numpy functions (``np.sin``), not ``math``."""

    modes: Callable[[Any, Any], Sequence[Any]]
    switching: Callable[[Any], Sequence[Any]]
    n_x: int
    n_u: int = 0
    signs: Any = None
    n_c: int = 1

    def sign_matrix(self) -> np.ndarray:
        if self.signs is None:
            return np.array(list(itertools.product((-1, 1), repeat=self.n_c)), dtype=float)
        S = np.asarray(self.signs, dtype=float)
        if S.ndim != 2 or S.shape[1] != self.n_c or not np.all(np.abs(S) == 1):
            raise ProblemDefinitionError(
                f"FilippovSystem(signs=...): expected an (n_f, n_c = {self.n_c}) array of +1/-1; got {S.tolist()}")
        return S


def _vector(value, n: int, what: str) -> list:
    items = list(np.asarray(value, dtype=object).ravel())
    if len(items) != n:
        raise ProblemDefinitionError(f"FilippovSystem: {what} returned {len(items)} values; expected {n}")
    return items


class FilippovProblem(Problem):
    """An optimal control (or simulation) problem over a Filippov system: the protocol class ``solve`` takes.

    ``x0`` the initial state, ``horizon`` the final time, ``elements`` the number T of elements (of equal nominal
    length), ``formulation`` ``"stewart"`` or ``"heaviside"``. Optional: ``objective(x, u)`` (Lagrange integrand),
    ``mayer(xf)`` (terminal cost), ``x_bounds``/``u_bounds``/``final_bounds`` pairs ``(lb, ub)``, ``u_guess``,
    ``controls_per_interval`` (hold the controls constant over that many elements: a control grid, which is also
    FESD's interval). Subclasses may override any protocol method.
    """

    fesd_boundary = "second"

    def __init__(self, system: FilippovSystem, x0: Sequence[float], horizon: float, elements: int, *,
                 formulation: Formulation = "stewart", objective: Callable | None = None,
                 mayer: Callable | None = None, x_bounds=None, u_bounds=None, final_bounds=None, u_guess=None,
                 controls_per_interval: int | None = None) -> None:
        if formulation not in ("stewart", "heaviside"):
            raise ProblemDefinitionError(f"FilippovProblem(formulation={formulation!r}): expected 'stewart' or "
                                         "'heaviside'")
        self.system, self.formulation = system, formulation
        self.S = system.sign_matrix()
        self.n_f, n_c, n_x = self.S.shape[0], system.n_c, system.n_x
        if formulation == "heaviside":
            full = {tuple(r) for r in itertools.product((-1.0, 1.0), repeat=n_c)}
            if {tuple(r) for r in self.S} != full or self.n_f != len(full):
                raise ProblemDefinitionError(
                    "FilippovProblem(formulation='heaviside'): every one of the 2^n_c sign vectors must be a mode "
                    f"exactly once; got signs {self.S.tolist()}")
        self.x0 = np.asarray(x0, dtype=float).reshape(-1)
        if self.x0.size != n_x:
            raise ProblemDefinitionError(f"FilippovProblem: x0 has {self.x0.size} entries; expected n_x = {n_x}")
        self.T = int(elements)
        self.times = np.linspace(0.0, float(horizon), self.T + 1)
        self.n_a = 2 * self.n_f + 1 if formulation == "stewart" else 4 * n_c
        self.n_cc = self.n_f if formulation == "stewart" else 2 * n_c
        self._objective, self._mayer = objective, mayer
        inf = np.inf
        self.x_bounds = _pair(x_bounds, n_x, "x_bounds") or (np.full(n_x, -inf), np.full(n_x, inf))
        self.u_bounds = _pair(u_bounds, system.n_u, "u_bounds") or (np.full(system.n_u, -inf),
                                                                    np.full(system.n_u, inf))
        self.final_bounds = _pair(final_bounds, n_x, "final_bounds")
        self.u_guess = np.zeros(system.n_u) if u_guess is None else np.asarray(u_guess, dtype=float).reshape(-1)
        self.controls_per_interval = controls_per_interval
        if mayer is not None:
            self.objective_mayer = self._objective_mayer
        if final_bounds is not None:
            self.bounds_finaltime = self._bounds_finaltime
        if controls_per_interval is not None and system.n_u:
            self.get_control_parameterisation = self._control_grid

    # ---- protocol --------------------------------------------------------------------------------------------------
    def get_info(self):
        return self.system.n_x, self.n_a, self.system.n_u, 0, self.n_cc, self.T, self.times, 0, 0

    def _y_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        n_f, n_c = self.n_f, self.system.n_c
        if self.formulation == "stewart":
            return (np.r_[np.zeros(2 * n_f), -np.inf], np.r_[np.ones(n_f), np.full(n_f, np.inf), np.inf])
        return np.zeros(4 * n_c), np.r_[np.ones(2 * n_c), np.full(2 * n_c, np.inf)]

    def bounds(self, t):
        n_x = self.system.n_x
        ylo, yhi = self._y_bounds()
        lb = np.r_[self.x_bounds[0], np.full(n_x, -np.inf), ylo, self.u_bounds[0]]
        ub = np.r_[self.x_bounds[1], np.full(n_x, np.inf), yhi, self.u_bounds[1]]
        return lb, ub

    def _bounds_finaltime(self):
        return self.final_bounds

    def initialcondition(self):
        return self.x0.copy()

    def initialpoint(self, t):
        """The initial state everywhere, the mode of x0 active with the indicator values of x0."""
        return self.x0.copy(), np.zeros(self.x0.size), self._start_values(), self.u_guess.copy()

    def _start_values(self) -> np.ndarray:
        """y at the initial state (the mode of x0 active, its indicator values)."""
        x = self.x0
        c = np.asarray([float(v) for v in _vector(self.system.switching(x), self.system.n_c, "switching(x)")])
        if self.formulation == "stewart":
            g = -self.S @ c
            theta = np.zeros(self.n_f)
            theta[int(np.argmin(g))] = 1.0
            return np.r_[theta, g - g.min(), g.min()]
        alpha = (c > 0).astype(float)
        return np.r_[alpha, 1.0 - alpha, np.maximum(-c, 0.0), np.maximum(c, 0.0)]

    def fesd_initial_gaps(self) -> np.ndarray:
        """lambda at the initial state: FESD complements the first element's theta (alpha, beta) with it."""
        y = self._start_values()
        return y[self.get_complementarity_info()[2]]

    def get_complementarity_info(self):
        n = self.n_cc
        zeros = np.zeros(n, dtype=int)
        if self.formulation == "stewart":  # theta_i ⊥ lambda_i
            return np.arange(n), zeros, self.n_f + np.arange(n), zeros
        n_c = self.system.n_c  # alpha ⊥ lambda_n, beta ⊥ lambda_p
        return np.arange(2 * n_c), zeros, 2 * n_c + np.arange(2 * n_c), zeros

    def weights(self, y) -> list:
        """The weight of every mode in xdot at one point's y (theta, or the Heaviside products of alpha, beta)."""
        if self.formulation == "stewart":
            return [y[i] for i in range(self.n_f)]
        n_c = self.system.n_c
        out = []
        for row in self.S:
            w = 1.0
            for j, s in enumerate(row):
                w = w * (y[j] if s > 0 else y[n_c + j])
            out.append(w)
        return out

    def constraint(self, c, t, x, xdot, y, u, params):
        sys, n_x, n_f, n_c = self.system, self.system.n_x, self.n_f, self.system.n_c
        fs = [_vector(f, n_x, f"modes(x, u)[{i}]") for i, f in enumerate(_modes(sys, x, u, n_f))]
        w = self.weights(y)
        for d in range(n_x):
            c[d] = -xdot[d] + sum(w[i] * fs[i][d] for i in range(n_f))
        cx = _vector(sys.switching(x), n_c, "switching(x)")
        r = n_x
        if self.formulation == "stewart":
            for i in range(n_f):  # g_i(x) - mu - lambda_i = 0, g = -S c
                g_i = sum(-self.S[i, j] * cx[j] for j in range(n_c))
                c[r + i] = g_i - y[2 * n_f] - y[n_f + i]
            c[r + n_f] = sum(y[i] for i in range(n_f)) - 1.0
            return
        for j in range(n_c):  # c_j = lambda_p - lambda_n, alpha + beta = 1
            c[r + j] = cx[j] - y[3 * n_c + j] + y[2 * n_c + j]
            c[r + n_c + j] = y[j] + y[n_c + j] - 1.0

    def objective(self, t, x, xdot, y, u, params):
        return 0.0 if self._objective is None else self._objective(x, u)

    def _objective_mayer(self, x0, xf, params):
        return self._mayer(np.asarray(xf, dtype=object).ravel())

    def _control_grid(self):
        from .protocol.extensions import ControlGrid

        return ControlGrid(piecewise_constant=tuple(range(self.system.n_u)),
                           elements_per_interval=int(self.controls_per_interval))

    def get_variable_names(self):
        n_x, n_f, n_c = self.system.n_x, self.n_f, self.system.n_c
        if self.formulation == "stewart":
            y = [f"θ{i}" for i in range(n_f)] + [f"λ{i}" for i in range(n_f)] + ["μ"]
        else:
            y = ([f"α{j}" for j in range(n_c)] + [f"β{j}" for j in range(n_c)] + [f"λn{j}" for j in range(n_c)]
                 + [f"λp{j}" for j in range(n_c)])
        return {"x": [f"x{d}" for d in range(n_x)], "y": y, "u": [f"u{k}" for k in range(self.system.n_u)],
                "p": []}

    def active_modes(self, y: np.ndarray) -> np.ndarray:
        """The mode with the largest weight at every point of a solution's ``y`` (T, K, n_a): (T, K) indices."""
        y = np.asarray(y, dtype=float)
        if self.formulation == "stewart":
            return np.argmax(y[..., : self.n_f], axis=-1)
        n_c = self.system.n_c
        alpha, beta = y[..., :n_c], y[..., n_c: 2 * n_c]
        weights = np.stack([np.prod(np.where(row > 0, alpha, beta), axis=-1) for row in self.S], axis=-1)
        return np.argmax(weights, axis=-1)


def _modes(system: FilippovSystem, x, u, n_f: int) -> list:
    fs = list(system.modes(x, u))
    if len(fs) != n_f:
        raise ProblemDefinitionError(f"FilippovSystem: modes(x, u) returned {len(fs)} right-hand sides; the sign "
                                     f"matrix has {n_f} modes")
    return fs


def _pair(value, n: int, what: str):
    if value is None:
        return None
    lb, ub = (np.broadcast_to(np.asarray(v, dtype=float), (n,)).copy() for v in value)
    if np.any(lb > ub):
        raise ProblemDefinitionError(f"FilippovProblem({what}=...): lb > ub at {np.flatnonzero(lb > ub).tolist()}")
    return lb, ub


__all__ = ["FilippovProblem", "FilippovSystem", "Formulation"]
