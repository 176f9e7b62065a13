"""Tiny MPCCs with known solutions, written as PyRoboCOP protocol classes, and the reformulations they are solved
with (shared by the complementarity tests).

Each has one dummy state (x' = 0, x(0) = 0) so the protocol's n_d >= 1 holds; the MPCC lives in y and u at every
collocation point, identical at every point, so its solution is known at every point whatever the scheme.
The objective integrand is integrated over t in [0, 1], so the NLP objective equals the pointwise one.
"""

from __future__ import annotations

import numpy as np

import pyrobocop as P

INF = np.inf

#: The reformulations the complementarity tests solve these problems with, by name.
FORMULATIONS = {
    "i per pair, fixed": P.PerPair(delta=1e-8),
    "ii per element, fixed": P.PerElement(delta=1e-8),
    "iii per pair, barrier-linked": P.PerPair(delta=P.BarrierLinked()),
    "iv per element, barrier-linked": P.PerElement(delta=P.BarrierLinked()),
    "v penalty": P.Penalty(weight=1e3),
    "homotopy per pair": P.Homotopy(),
    "homotopy per element": P.Homotopy(per_element=True),
    "default": None,
}


class Scholtes3:
    """MacMPEC ``scholtes3``: min ½((a − 1)² + (b − 1)²)  s.t.  0 ≤ a ⊥ b ≥ 0.

    Solutions (1, 0) and (0, 1), f* = 0.5; the guess (1, 0.2) leads to (1, 0). Relaxed (ab ≤ δ): b ≈ δ, rate 1.
    """

    solution = np.array([1.0, 0.0])
    f_star = 0.5

    def __init__(self, T: int = 1, guess=(1.0, 0.2)) -> None:
        self.T, self.guess = T, np.asarray(guess, dtype=float)

    def get_info(self):
        return 1, 2, 0, 0, 1, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-INF, -INF, 0.0, 0.0]), np.array([INF, INF, INF, INF])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), self.guess.copy(), np.zeros(0)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return 0.5 * ((y[0] - 1.0) ** 2 + (y[1] - 1.0) ** 2)

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0]
        c[1:, 0] = 0.0  # no algebraic equation: the pairs' variables are free (every row must be written)

    def get_complementarity_info(self):
        return np.array([0]), np.array([0]), np.array([1]), np.array([0])


class LCPControl:
    """Control of a linear complementarity constraint, one pair measured from an upper bound:

        min (u − 1)² + (S − s)²   s.t.   w = (S − s) + u − 2,   0 ≤ S − s ⊥ w ≥ 0,   s ≤ S = 5.

    With v = S − s: v = max(0, 2 − u), so f(u) = (u − 1)² + max(0, 2 − u)², minimised at u = 1.5 with v = 0.5,
    w = 0: s* = 4.5, u* = 1.5, f* = 0.5 (strictly complementary). Relaxed (v w ≤ δ): w ≈ 2δ, rate 1.
    """

    solution = np.array([4.5, 0.0, 1.5])  # s, w, u
    f_star = 0.5

    def __init__(self, T: int = 1) -> None:
        self.T = T

    def get_info(self):
        return 1, 2, 1, 0, 1, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-INF, -INF, -INF, 0.0, -10.0]), np.array([INF, INF, 5.0, INF, 10.0])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.array([4.0, 1.0]), np.array([0.0])

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return (u[0] - 1.0) ** 2 + (5.0 - y[0]) ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0]
        c[1] = -y[1] + (5.0 - y[0]) + u[0] - 2.0

    def get_complementarity_info(self):
        return np.array([0]), np.array([1]), np.array([1]), np.array([0])


class Biactive:
    """A degenerate MPCC: min ½((a − 1)² + (b − 1)²)  s.t.  a = b,  0 ≤ a ⊥ b ≥ 0.

    The only feasible point is a = b = 0 (biactive), f* = 1. Relaxed (ab ≤ δ): a = b = √δ, rate 1/2.
    """

    solution = np.array([0.0, 0.0])
    f_star = 1.0

    def __init__(self, T: int = 1) -> None:
        self.T = T

    def get_info(self):
        return 1, 2, 0, 0, 1, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-INF, -INF, 0.0, 0.0]), np.array([INF, INF, INF, INF])

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.array([0.5, 0.5]), np.zeros(0)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return 0.5 * ((y[0] - 1.0) ** 2 + (y[1] - 1.0) ** 2)

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0]
        c[1] = y[0] - y[1]

    def get_complementarity_info(self):
        return np.array([0]), np.array([0]), np.array([1]), np.array([0])


class BiactiveCorner:
    """n degenerate pairs, each  min ½(g1² + g2²)  s.t.  0 ≤ g1 ⊥ g2 ≥ 0, the gaps measured from a lower bound 0
    (g = y) or an upper bound 1 (g = 1 − y) as ``upper`` says for the two sides.

    The solution g1 = g2 = 0 is biactive with zero bound multipliers (as at a touch-down: gap and force both vanish),
    f* = 0. An interior-point solve relaxed with a loose delta stops with products of 1e-6 to 1e-5, below the next
    delta but above the default tolerance. ``guess``: the gap of the initial point (0: at the bound).
    """

    f_star = 0.0

    def __init__(self, n: int = 1, upper=(False, False), guess: float = 0.0, T: int = 1) -> None:
        self.n, self.upper, self.guess, self.T = n, tuple(upper), guess, T

    def get_info(self):
        return 1, 2 * self.n, 0, 0, self.n, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        lb = np.tile([-INF if up else 0.0 for up in self.upper], self.n)
        ub = np.tile([1.0 if up else INF for up in self.upper], self.n)
        return np.r_[-INF, -INF, lb], np.r_[INF, INF, ub]

    def gaps(self, y):
        """(g1, g2) of every pair from y (..., 2n)."""
        g = np.where(np.tile(self.upper, self.n), 1.0 - y, y)
        return g[..., 0::2], g[..., 1::2]

    def initialpoint(self, t):
        y = np.tile([1.0 - self.guess if up else self.guess for up in self.upper], self.n)
        return np.zeros(1), np.zeros(1), y, np.zeros(0)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        g = [(1.0 - y[k]) if self.upper[k % 2] else y[k] for k in range(2 * self.n)]
        return 0.5 * sum(v ** 2 for v in g)

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0]
        c[1:, 0] = 0.0  # no algebraic equation: the pairs' variables are free (every row must be written)

    def get_complementarity_info(self):
        i = np.arange(self.n)
        return 2 * i, np.full(self.n, int(self.upper[0])), 2 * i + 1, np.full(self.n, int(self.upper[1]))


class TwoPairs:
    """Two independent pairs, both against lower bounds:  min (a − 2)² + (b − 1)² + (c − 1)² + (d − 3)²  with
    0 ≤ a ⊥ b ≥ 0 and 0 ≤ c ⊥ d ≥ 0. Global solution a = 2, b = 0, c = 0, d = 3, f* = 2 (from the guess below)."""

    solution = np.array([2.0, 0.0, 0.0, 3.0])
    f_star = 2.0

    def __init__(self, T: int = 1) -> None:
        self.T = T

    def get_info(self):
        return 1, 4, 0, 0, 2, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-INF, -INF, 0.0, 0.0, 0.0, 0.0]), np.full(6, INF)

    def initialpoint(self, t):
        return np.zeros(1), np.zeros(1), np.array([1.5, 0.2, 0.2, 2.0]), np.zeros(0)

    def initialcondition(self):
        return np.zeros(1)

    def objective(self, t, x, xdot, y, u, params):
        return (y[0] - 2.0) ** 2 + (y[1] - 1.0) ** 2 + (y[2] - 1.0) ** 2 + (y[3] - 3.0) ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0]
        c[1:, 0] = 0.0  # no algebraic equation: the pairs' variables are free (every row must be written)

    def get_complementarity_info(self):
        return np.array([0, 2]), np.array([0, 0]), np.array([1, 3]), np.array([0, 0])
