"""dymos's cart-pole swing-up, written with the optional methods.

A cart (m_c = 1 kg) with a pole (m_p = 0.3 kg, length l = 0.5 m, point mass at its tip, g = 9.81 m/s²) pushed by a
force f ∈ [−20, 20] N; θ = 0 hangs down. In 2 s, move from rest (x = 0, θ = 0) to rest at x = 1 m with the pole
upright (θ = π), with x ∈ [−2, 2] m, minimising ∫ f² dt. dymos ends with f(t_f) = 0 N, a condition on the control
at the final time: here a ``PointConstraint`` at t = 2 s (with Radau the last collocation point is t_f). dymos's
optimum: J ≈ 58.83 N² s with Radau, 40 segments × 3 nodes (58.84 in its Gauss-Lobatto test); Radau(3) with 40
elements gives 58.8286 here.

Uses: names and units, the final state through ``boundary_constraints``, a point constraint on the control at t_f,
bounds without xdot (``Conventions``).
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..protocol.extensions import Conventions, PointConstraint
from ..transcription.schemes import Radau
from .registry import Example

M_CART, M_POLE, L_POLE, G = 1.0, 0.3, 0.5, 9.81
HORIZON = 2.0
GOAL = np.array([1.0, 0.0, np.pi, 0.0])


def accelerations(theta, omega, f):
    """(ẍ, θ̈) of the cart-pole (point mass at the pole's tip)."""
    s, c = np.sin(theta), np.cos(theta)
    det = M_POLE * L_POLE * c**2 - L_POLE * (M_CART + M_POLE)
    xdd = (-M_POLE * L_POLE * G * s * c - L_POLE * (f + M_POLE * L_POLE * omega**2 * s)) / det
    tdd = ((M_CART + M_POLE) * G * s + c * (f + M_POLE * L_POLE * omega**2 * s)) / det
    return xdd, tdd


class DymosCartPole:
    """States (x [m], ẋ [m/s], θ [rad], θ̇ [rad/s]), control f [N]; T elements over 2 s."""

    def __init__(self, T: int = 40) -> None:
        self.T = int(T)

    def get_conventions(self):
        return Conventions(without_xdot=True)

    def get_variable_names(self):
        return {"x": ["x", "ẋ", "θ", "θ̇"], "u": ["f"]}

    def get_variable_units(self):
        return {"x": ["m", "m/s", "rad", "rad/s"], "u": ["N"]}

    def get_info(self):
        return 4, 0, 1, 0, 0, self.T, np.linspace(0.0, HORIZON, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-2.0, -np.inf, -np.inf, -np.inf, -20.0]), np.array([2.0, np.inf, np.inf, np.inf, 20.0])

    def initialpoint(self, t):
        s = t / self.T
        return s * GOAL, [], np.array([1.0 - s])

    def initialcondition(self):
        return np.zeros(4)

    def boundary_constraints(self, x0, xf, params):
        return list(xf)

    def bounds_boundary_constraints(self):
        return GOAL.copy(), GOAL.copy()

    def get_point_constraints(self):
        return [PointConstraint(time=HORIZON, function=lambda x, xdot, y, u, p: u[0], name="f(t_f) = 0")]

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        xdd, tdd = accelerations(x[2], x[3], u[0])
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + xdd
        c[2] = -xdot[2] + x[3]
        c[3] = -xdot[3] + tdd



def _plots(solution, problem, out_dir, gif=False):
    """The swing-up animated (``gif``): cart and pole, state (x, ẋ, θ, θ̇), θ = 0 hanging."""
    if not gif:
        return []
    from ..viz.mechanism import animate, cart_pole

    return [animate(solution, cart_pole(solution.x[:, 0], L_POLE, position=0, angle=2), Path(out_dir) / "cartpole.gif")]


EXAMPLES = [
    Example(
        name="cartpole_dymos",
        description="dymos's cart-pole: 2 s swing-up to x = 1 m, min ∫f², f(t_f) = 0; J ≈ 58.83 (Radau 40 × 3).",
        factory=DymosCartPole,
        scheme=Radau(3),
        coarse=MappingProxyType({"T": 15}),
        plots=_plots,
    ),
]
