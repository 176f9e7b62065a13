"""Small protocol classes shared by the core tests."""

import numpy as np


class ScalarODE:
    """x' = -(x - sin t)^2 + cos t, x(0) = 1: exact solution x = 1/(1+t) + sin t. No controls (square system)."""

    def __init__(self, T=10, tf=1.0):
        self.T, self.tf = T, tf

    def exact(self, t):
        return 1.0 / (1.0 + t) + np.sin(t)

    def get_info(self):
        return 1, 0, 0, 0, 0, self.T, np.linspace(0.0, self.tf, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(2, -np.inf), np.full(2, np.inf)

    def initialpoint(self, t):
        return np.ones(1), np.zeros(1), [], []

    def initialcondition(self):
        return 1.0

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] - (x[0] - np.sin(t)) ** 2 + np.cos(t)


class DoubleIntegratorLQR:
    """min ∫ x'Qx + r u² dt + x(tf)' S x(tf) for x1' = x2, x2' = u; Q = I, r = 0.5, S = diag(2, 1)."""

    Q = np.eye(2)
    r = 0.5
    S = np.diag([2.0, 1.0])
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    B = np.array([[0.0], [1.0]])

    def __init__(self, T=20, tf=2.0, x0=(1.0, -0.5)):
        self.T, self.tf, self.x0 = T, tf, np.array(x0)

    def get_info(self):
        return 2, 0, 1, 0, 0, self.T, np.linspace(0.0, self.tf, self.T + 1), 0, 0

    def bounds(self, t):
        return np.full(5, -1e30), np.full(5, 1e30)

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), np.array([0]), np.zeros(1)

    def initialcondition(self):
        return self.x0

    def objective(self, t, x, xdot, y, u, params):
        return x[0] ** 2 + x[1] ** 2 + self.r * u[0] ** 2

    def objective_mayer(self, x0, xf, params):
        return 2.0 * xf[0, 0] ** 2 + xf[1, 0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + u[0]


class MinTimeDoubleIntegrator:
    """Rest-to-rest in minimum time, |u| <= 1, from 0 to 1: t_f = 2 (bang-bang). The minimum-time
    recipe (docs/reference/protocol.md)."""

    def __init__(self, T=40):
        self.T = T

    def get_info(self):
        return 2, 0, 1, 1, 0, self.T, np.arange(self.T + 1) / self.T, 0, 0

    def bounds(self, t):
        return np.array([-10, -10, -np.inf, -np.inf, -1.0]), np.array([10, 10, np.inf, np.inf, 1.0])

    def bounds_finaltime(self):
        return np.array([1.0, 0.0]), np.array([1.0, 0.0])

    def bounds_params(self):
        return np.array([0.01]), np.array([100.0])

    def initialpoint_params(self):
        return np.array([10.0])

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), [], np.zeros(1)

    def initialcondition(self):
        return np.zeros(2)

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def objective_mayer(self, x0, xf, params):
        return params[0]

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + params[0] * x[1]
        c[1] = -xdot[1] + params[0] * u[0]


class Cart:
    """A cart of mass ``m`` pushed by u: m v' = u − c v, |u| ≤ 3; tracking ``ref`` over 2 s, T elements.
    ``traces`` counts the calls of ``constraint`` (one per trace)."""

    def __init__(self, T=20, m=2.0, x0=(0.0, 0.0)):
        self.T, self.m, self.c, self.x0 = T, m, 0.3, np.asarray(x0, float)
        self.ref = 0.0
        self.traces = 0

    def get_info(self):
        return 2, 0, 1, 0, 0, self.T, np.linspace(0.0, 2.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-5, -5, -np.inf, -np.inf, -3.0]), np.array([5, 5, np.inf, np.inf, 3.0])

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), [], np.zeros(1)

    def initialcondition(self):
        return self.x0

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - self.ref) ** 2 + 0.1 * x[1] ** 2 + 0.01 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        self.traces += 1
        c[0] = -xdot[0] + x[1]
        c[1] = -self.m * xdot[1] + u[0] - self.c * x[1]
