"""Cart-pole swing-up: a force on the cart swings the pole from hanging down to upright and parks the cart.

Ported from the original PyRoboCOP's cart-pole example (docs/examples/core.md), written from its problem definition.
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example


class CartPoleSwingUp(Labelled):
    """Swing up a pole on a cart and bring the cart from x = 3 to x = 0.5, in a fixed 3.3 s.

    Model (point-mass pole on a massless rod, frictionless): with s = sin θ, c = cos θ,
    ``ẍ = (u + m_p s (l θ̇² + g c)) / (m_c + m_p s²)`` and
    ``θ̈ = (−u c − m_p l θ̇² c s − (m_c + m_p) g s) / (l (m_c + m_p s²))``,
    m_c = 1 kg, m_p = 1 kg, l = 0.75 m, g = 9.8.

    State x = (x [m], θ [rad], ẋ [m/s], θ̇ [rad/s]), θ = 0 pole hanging down; control u = horizontal force on the
    cart [N]; no algebraic variables, no parameters (n_d = 4, n_a = 0, n_u = 1, n_p = 0, n_cc = 0).

    Bounds: x ∈ [−5, 5], θ ∈ [−2π, 2π], ẋ, θ̇ ∈ [−10, 10]; ẋ-block (x', θ') ∈ [−10, 10], (ẍ, θ̈) ∈ [−100, 100];
    u ∈ [−20, 20]. x(0) = (3, 0, 0, 0); x(tf) = (0.5, π, 0, 0) exactly (``bounds_finaltime``).
    Initial guess x = (3, 0, 0, 0), ẋ = 0, u = 5.

    Objectives: minimise ``∫ (θ − π)² + 0.1 ẋ² + 0.1 θ̇² + 0.1 (x − 0.5)² + 0.01 u² dt`` subject to reaching the
    upright, parked final state.

    Grid: ``T`` elements of width ``dt``; by default ``dt = 3.3 / T`` (T = 100 gives the original's dt = 0.033).
    The original solves it with Radau-3. Note: the original's Radau-3 table stores the middle root as 0.6444949
    (true value 0.6449490); that quirk belongs to the collocation scheme, not to this class, so this class has no
    ``original`` switch and ``Radau(3)`` here means the exact scheme.
    """

    LABELS = {"x": ("cart position [m]", "pole angle θ [rad]", "cart velocity [m/s]", "θ rate [rad/s]"),
              "u": ("force [N]",)}

    HORIZON = 3.3

    def __init__(self, T: int = 100, dt: float | None = None) -> None:
        self.T = int(T)
        self.dt = self.HORIZON / self.T if dt is None else float(dt)
        self.mc = 1.0
        self.mp = 1.0
        self.l = 0.75
        self.g = 9.8
        self.x_start = np.array([3.0, 0.0, 0.0, 0.0])
        self.x_goal = np.array([0.5, np.pi, 0.0, 0.0])
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 0, 1, 0, 0
        self.times = self.dt * np.arange(self.T + 1)

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.array([-5.0, -2 * np.pi, -10.0, -10.0, -10.0, -10.0, -100.0, -100.0, -20.0])
        ub = np.array([5.0, 2 * np.pi, 10.0, 10.0, 10.0, 10.0, 100.0, 100.0, 20.0])
        return lb, ub

    def bounds_finaltime(self):
        return self.x_goal.copy(), self.x_goal.copy()

    def initialpoint(self, t):
        return self.x_start.copy(), np.zeros(self.n_d), np.zeros(self.n_a), np.array([5.0])

    def initialcondition(self):
        return self.x_start.copy()

    def objective(self, t, x, xdot, y, u, params):
        return (
            (x[1] - np.pi) ** 2
            + 0.1 * x[2] ** 2
            + 0.1 * x[3] ** 2
            + 0.1 * (x[0] - 0.5) ** 2
            + 0.01 * u[0] ** 2
        )

    def constraint(self, c, t, x, xdot, y, u, params):
        mc, mp, l, g = self.mc, self.mp, self.l, self.g
        s = np.sin(x[1])
        co = np.cos(x[1])
        den = mc + mp * s**2
        xdd = (u[0] + mp * s * (l * x[3] ** 2 + g * co)) / den
        thdd = (-u[0] * co - mp * l * x[3] ** 2 * co * s - (mc + mp) * g * s) / (l * den)
        c[0] = -xdot[0] + x[2]
        c[1] = -xdot[1] + x[3]
        c[2] = -xdot[2] + xdd
        c[3] = -xdot[3] + thdd



def _plots(solution, problem, out_dir, gif=False):
    """The swing-up animated (``gif``): the cart on its rail and the pole, θ = 0 hanging."""
    if not gif:
        return []
    from ..viz.mechanism import animate, cart_pole

    mech = cart_pole(solution.x[:, 0], problem.l, position=0, angle=1)
    return [animate(solution, mech, Path(out_dir) / "cartpole.gif")]


EXAMPLES = [
    Example(
        name="cartpole",
        description="Cart-pole swing-up to upright with the cart parked at x = 0.5 (3.3 s, Radau-3).",
        factory=CartPoleSwingUp,
        scheme=Radau(3),
        ipopt_options=MappingProxyType({}),
        coarse=MappingProxyType({"T": 30}),
        plots=_plots,
    ),
]
