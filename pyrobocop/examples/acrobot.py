"""Acrobot swing-up: a two-link pendulum actuated only at the elbow, from hanging down to upright.

Ported from the original PyRoboCOP's acrobot example (docs/examples/core.md), written from its problem definition.
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example


class AcrobotSwingUp(Labelled):
    """Swing an acrobot (torque at the elbow only) from hanging down to the upright position in a fixed 5 s.

    Model: manipulator equation ``M(q) q̈ + C(q, q̇) q̇ + G(q) = B u``, B = (0, 1)ᵀ, q = (q1, q2), q2 relative to
    link 1, q = 0 hanging down; m1 = m2 = 0.5 kg, l1 = l2 = 0.5 m, lc1 = lc2 = 0.2 m (joint to centre of mass),
    I1 = I2 = 0.5 kg m² (about the joints), g = 9.81. With a = m2 l1 lc2:
    ``M11 = I1 + I2 + m2 l1² + 2 a cos q2``, ``M12 = M21 = I2 + a cos q2``, ``M22 = I2``;
    ``C11 = −2 a sin q2 q̇2``, ``C12 = −a sin q2 q̇2``, ``C21 = a sin q2 q̇1``, ``C22 = 0``;
    ``G1 = (m1 lc1 + m2 l1) g sin q1 + m2 g lc2 sin(q1 + q2)``, ``G2 = m2 g lc2 sin(q1 + q2)``.
    The rows are written explicitly, ``c[2:4] = −q̈ + M⁻¹(B u − C q̇ − G)`` (closed-form 2×2 inverse).

    State x = (q1, q2 [rad], q̇1, q̇2 [rad/s]); control u = elbow torque [N m]; no algebraic variables, no
    parameters (n_d = 4, n_a = 0, n_u = 1, n_p = 0, n_cc = 0).

    Bounds: angles ∈ [−2π, 2π]; velocities, the whole ẋ block and u ∈ [−40, 40]. x(0) = 0;
    x(tf) = (π, 0, 0, 0) exactly (``bounds_finaltime``). Initial guess all zeros.

    Objectives: minimise ``∫ (q1 − π)² + q2² + 0.1 q̇1² + 0.1 q̇2² + 0.1 u² dt`` subject to reaching the upright rest.

    Grid: ``T`` elements of width ``dt``; by default ``dt = 5 / T`` (T = 100 gives the original's dt = 0.05).
    The original solves it with Radau-1 and IPOPT ``mu_strategy monotone``, ``max_iter 1000``.

    Model quirk (docs/reference/original-quirks.md): the original's gravity terms use the link length l2 where the
    centre-of-mass distance lc2 belongs (``m2 g l2 sin(q1 + q2)``). ``original=True`` reproduces that definition so
    the original's numbers can be compared; the default ``original=False`` uses lc2.
    """

    LABELS = {"x": ("q1 [rad]", "q2 [rad]", "q1 rate [rad/s]", "q2 rate [rad/s]"), "u": ("elbow torque [N m]",)}

    HORIZON = 5.0

    def __init__(self, T: int = 100, dt: float | None = None, *, original: bool = False) -> None:
        self.T = int(T)
        self.dt = self.HORIZON / self.T if dt is None else float(dt)
        self.original = bool(original)
        self.m1 = self.m2 = 0.5
        self.l1 = self.l2 = 0.5
        self.lc1 = self.lc2 = 0.2
        self.I1 = self.I2 = 0.5
        self.g = 9.81
        # Lever arm of link 2's weight about the elbow.
        self.lg2 = self.l2 if self.original else self.lc2
        self.x_goal = np.array([np.pi, 0.0, 0.0, 0.0])
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 0, 1, 0, 0
        self.times = self.dt * np.arange(self.T + 1)

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.array([-2 * np.pi, -2 * np.pi] + [-40.0] * 7)
        ub = np.array([2 * np.pi, 2 * np.pi] + [40.0] * 7)
        return lb, ub

    def bounds_finaltime(self):
        return self.x_goal.copy(), self.x_goal.copy()

    def initialpoint(self, t):
        return np.zeros(self.n_d), np.zeros(self.n_d), np.zeros(self.n_a), np.zeros(self.n_u)

    def initialcondition(self):
        return np.zeros(self.n_d)

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - np.pi) ** 2 + x[1] ** 2 + 0.1 * x[2] ** 2 + 0.1 * x[3] ** 2 + 0.1 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        m1, m2, l1, lc1, I1, I2, g = self.m1, self.m2, self.l1, self.lc1, self.I1, self.I2, self.g
        a = m2 * l1 * self.lc2
        c2 = np.cos(x[1])
        s2 = np.sin(x[1])
        m11 = I1 + I2 + m2 * l1**2 + 2 * a * c2
        m12 = I2 + a * c2
        m22 = I2
        # Right-hand side B u − C q̇ − G.
        s12 = np.sin(x[0] + x[1])
        g1 = (m1 * lc1 + m2 * l1) * g * np.sin(x[0]) + m2 * g * self.lg2 * s12
        g2 = m2 * g * self.lg2 * s12
        r1 = 2 * a * s2 * x[3] * x[2] + a * s2 * x[3] * x[3] - g1
        r2 = u[0] - a * s2 * x[2] * x[2] - g2
        det = m11 * m22 - m12 * m12
        c[0] = -xdot[0] + x[2]
        c[1] = -xdot[1] + x[3]
        c[2] = -xdot[2] + (m22 * r1 - m12 * r2) / det
        c[3] = -xdot[3] + (m11 * r2 - m12 * r1) / det



def _plots(solution, problem, out_dir, gif=False):
    """The swing-up animated (``gif``): two links from the fixed shoulder, q = 0 hanging."""
    from ..viz.mechanism import Mechanism, animate, chain

    mech = Mechanism(links=chain((problem.l1, problem.l2), (0, 1), relative=True))
    return [animate(solution, mech, Path(out_dir) / "acrobot.gif")] if gif else []


EXAMPLES = [
    Example(
        name="acrobot",
        description="Acrobot swing-up to the upright rest, torque at the elbow only (5 s, Radau-1).",
        factory=AcrobotSwingUp,
        scheme=Radau(1),
        ipopt_options=MappingProxyType({"mu_strategy": "monotone", "max_iter": 1000}),
        coarse=MappingProxyType({"T": 50}),
        plots=_plots,
    ),
]
