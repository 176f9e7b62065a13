"""Classes written for the original's ADOL-C scalars run unchanged: numpy arrays times symbolic scalars stay
elementwise object arrays, norms of slices, ``@``, in-place slices of the 2-D ``c``; ufuncs delegate to CasADi."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import pyrobocop
from pyrobocop import ProblemDefinitionError
from pyrobocop.protocol.scalar import Scalar, wrap_array


class TetheredMass:
    """A unit mass at p in 3-D on an elastic tether to ``anchor`` (rest length L0, stiffness k), damped by D, pushed
    along the fixed direction B by u; y = (tension, length). ADOL-C style: numpy arrays times scalars, norms of
    slices, ``@`` and slices of the 2-D ``c``. Minimise ∫ |p − target|² + 0.1 u² from rest at p0."""

    anchor = np.array([0.0, 0.0, 1.0])
    target = np.array([0.3, -0.2, 0.2])
    B = np.array([1.0, 0.5, -0.25])
    D = np.diag([0.5, 0.4, 0.3])
    k, L0 = 4.0, 0.8

    def __init__(self, T=10):
        self.T = T

    def get_info(self):
        return 6, 2, 1, 0, 0, self.T, np.linspace(0.0, 2.0, self.T + 1), 0, 0

    def bounds(self, t):
        lb = np.r_[np.full(12, -1e30), 0.0, 0.01, -5.0]
        ub = np.r_[np.full(12, 1e30), 1e30, 1e30, 5.0]
        return lb, ub

    def initialpoint(self, t):
        p0 = np.array([0.5, 0.5, 0.2])
        L = np.linalg.norm(p0 - self.anchor)
        return np.r_[p0, np.zeros(3)], np.zeros(6), np.array([self.k * (L - self.L0), L]), np.zeros(1)

    def initialcondition(self):
        return np.array([0.5, 0.5, 0.2, 0.0, 0.0, 0.0])

    def objective(self, t, x, xdot, y, u, params):
        return np.sum((x[0:3] - self.target) ** 2) + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        d = x[0:3] - self.anchor
        c[0:3, 0] = -xdot[0:3] + x[3:6]
        c[3:6, 0] = -xdot[3:6] - d / np.linalg.norm(d) * y[0] - self.D @ x[3:6] - self.B * (-u[0]) \
            + np.array([0.0, 0.0, -1.0])
        c[6, 0] = y[0] - self.k * (y[1] - self.L0)
        c[7, 0] = y[1] - np.linalg.norm(x[0:3] - self.anchor)


class TetheredMassScalar(TetheredMass):
    """The same model written scalar by scalar (no numpy broadcasting): the reference."""

    def objective(self, t, x, xdot, y, u, params):
        return sum((x[i] - self.target[i]) ** 2 for i in range(3)) + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        d = [x[i] - self.anchor[i] for i in range(3)]
        L = ca.sqrt(sum(ca.SX(v) ** 2 for v in d))
        for i in range(3):
            c[i] = -xdot[i] + x[3 + i]
            damping = sum(self.D[i, j] * x[3 + j] for j in range(3))
            c[3 + i] = -xdot[3 + i] - ca.SX(d[i]) / L * y[0] - damping + self.B[i] * u[0] - (1.0 if i == 2 else 0.0)
        c[6] = y[0] - self.k * (y[1] - self.L0)
        c[7] = y[1] - L


def test_adolc_style_class_solves_like_its_scalar_reference():
    sol = pyrobocop.solve(TetheredMass(), ipopt_options={"tol": 1e-10})
    ref = pyrobocop.solve(TetheredMassScalar(), ipopt_options={"tol": 1e-10})
    assert sol.success and ref.success, (sol.status, ref.status)
    assert sol.objective == pytest.approx(ref.objective, rel=1e-9)
    np.testing.assert_allclose(sol.x, ref.x, atol=1e-8)
    np.testing.assert_allclose(sol.u, ref.u, atol=1e-7)
    # the tether length is the distance to the anchor at every point
    L = np.linalg.norm(sol.x_points[..., 0:3] - TetheredMass.anchor, axis=-1)
    np.testing.assert_allclose(sol.y[..., 1], L, atol=1e-9)


def _numeric(expr_fn, values):
    """Evaluate ``expr_fn(*scalars)`` on Scalars of fresh symbols, then numerically at ``values``."""
    syms = ca.SX.sym("s", len(values))
    scalars = wrap_array(syms)
    out = expr_fn(*scalars)
    flat = np.asarray(out, dtype=object).ravel()
    fn = ca.Function("f", [syms], [ca.vertcat(*[ca.SX(v) for v in flat])])
    return np.asarray(fn(values), dtype=float).ravel()


@pytest.mark.parametrize("expr, reference", [
    (lambda a, b: np.array([1.0, 2.0, 3.0]) * a, lambda a, b: np.array([1.0, 2.0, 3.0]) * a),
    (lambda a, b: np.array([1.0, 2.0]) * (-b), lambda a, b: np.array([1.0, 2.0]) * (-b)),
    (lambda a, b: a * np.eye(2) @ np.array([b, 1.0]), lambda a, b: a * np.eye(2) @ np.array([b, 1.0])),
    (lambda a, b: np.linalg.norm(np.array([a, b]) - np.array([1.0, 0.0])),
     lambda a, b: np.linalg.norm(np.array([a, b]) - np.array([1.0, 0.0]))),
    (lambda a, b: np.sin(a) + np.cos(b) + np.sqrt(a) * np.exp(b),
     lambda a, b: np.sin(a) + np.cos(b) + np.sqrt(a) * np.exp(b)),
    (lambda a, b: np.arctan2(a, b), np.arctan2),
    (lambda a, b: np.fmax(a, 2.0) + np.fmin(b, 0.0), lambda a, b: max(a, 2.0) + min(b, 0.0)),
    (lambda a, b: np.where(a > b, a, b), lambda a, b: max(a, b)),
    (lambda a, b: np.sin(np.array([a, b])), lambda a, b: np.sin([a, b])),
    (lambda a, b: np.abs(-a) ** 2 - 2 ** b + a / b, lambda a, b: a ** 2 - 2 ** b + a / b),
    (lambda a, b: np.dot(np.array([a, b]), np.array([3.0, 4.0])), lambda a, b: 3 * a + 4 * b),
])
def test_numpy_on_symbolic_scalars_matches_numpy_on_floats(expr, reference):
    np.testing.assert_allclose(_numeric(expr, [1.5, 0.7]), np.ravel(reference(1.5, 0.7)), rtol=1e-14)


def test_numpy_array_times_scalar_stays_an_elementwise_object_array():
    a = Scalar(ca.SX.sym("a"))
    for out in (np.array([1.0, 2.0, 3.0]) * a, a * np.array([1.0, 2.0, 3.0]), np.ones((2, 3)) / a):
        assert isinstance(out, np.ndarray) and out.dtype == object
        assert all(isinstance(v, Scalar) for v in out.ravel())
    c = np.empty((4, 1), dtype=object)
    c[0:3, 0] = np.array([1.0, 2.0, 3.0]) * a  # the in-place slice of the original's 2-D residual array
    assert isinstance(c[2, 0], Scalar)


def test_user_exceptions_pass_through_and_casadi_failures_name_the_line():
    from .toys import DoubleIntegratorLQR

    class Raises(DoubleIntegratorLQR):
        def constraint(self, c, t, x, xdot, y, u, params):
            raise RuntimeError("my symbolic model is not ready")

    with pytest.raises(RuntimeError, match="^my symbolic model is not ready$"):
        pyrobocop.solve(Raises(T=3))

    class BadShape(DoubleIntegratorLQR):
        def constraint(self, c, t, x, xdot, y, u, params):
            c[0] = -xdot[0] + x[1]
            c[1] = -xdot[1] + ca.mtimes(ca.SX.sym("w", 2, 3), ca.vertcat(u[0], u[0]))[0]

    with pytest.raises(ProblemDefinitionError, match=r"(?s)constraint.*RuntimeError on symbolic values at "
                                                     r".*test_adolc_style\.py:\d+: .*incompatible dimensions"):
        pyrobocop.solve(BadShape(T=3))
