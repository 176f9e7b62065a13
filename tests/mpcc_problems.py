"""Tiny MPCCs with known solutions, written as PyRoboCOP protocol classes (shared by the complementarity tests).

Each has one dummy state (x' = 0, x(0) = 0) so the protocol's n_d >= 1 holds; the MPCC lives in y and u at every
collocation point, identical at every point, so its solution is known at every point whatever the scheme.
The objective integrand is integrated over t in [0, 1], so the NLP objective equals the pointwise one.
"""

from __future__ import annotations

import numpy as np

INF = np.inf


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
