"""Pendulum swing-up: a damped pendulum driven by a bounded torque, from hanging down to upright.

Ported from the original PyRoboCOP's pendulum example (docs/examples/core.md), written from its problem definition.
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example


class PendulumSwingUp(Labelled):
    """Swing a damped pendulum from hanging down (θ = 0) to upright (θ = π) with a bounded torque.

    Model: ``θ̇ = ω``, ``I ω̇ = u − m g l sin θ − b ω`` with m = 1 kg, l = 1 m, b = 0.01, g = 9.81 and the point-mass
    inertia I = m l². The constraint rows are ``c[0] = −θ̇ + ω`` and ``c[1] = −ω̇ + (u − m g l sin θ − b ω)/I``.

    State x = (θ [rad], ω [rad/s]), θ = 0 hanging down; control u = torque [N m]; no algebraic variables, no
    parameters (n_d = 2, n_a = 0, n_u = 1, n_p = 0, n_cc = 0).

    Bounds: θ ∈ [−2π, 2π], ω ∈ [−10, 10], ẋ free, u ∈ [−10, 10]. x(0) = (0, 0), no final-state constraint;
    initial guess all zeros.

    Objectives: minimise ``∫ (θ − π)² + ω² + 0.01 u² dt`` over the fixed horizon of 7.5 s.

    Grid: ``T`` elements of width ``dt``; by default ``dt = 7.5 / T`` so the horizon stays 7.5 s whatever ``T``
    (T = 150 gives the original's dt = 0.05). The original solves it with Radau-1 (implicit Euler).

    Model quirk (docs/reference/original-quirks.md): the original sets the inertia to I = m g l² (g inside the
    inertia, I = 9.81 here instead of 1). ``original=True`` reproduces that definition so the original's numbers can
    be compared; the default ``original=False`` uses the physically correct I = m l².
    """

    LABELS = {"x": ("θ [rad]", "ω [rad/s]"), "u": ("torque [N m]",)}

    HORIZON = 7.5

    def __init__(self, T: int = 150, dt: float | None = None, *, original: bool = False) -> None:
        self.T = int(T)
        self.dt = self.HORIZON / self.T if dt is None else float(dt)
        self.original = bool(original)
        self.m = 1.0
        self.l = 1.0
        self.b = 0.01
        self.g = 9.81
        self.I = self.m * self.g * self.l**2 if self.original else self.m * self.l**2
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 2, 0, 1, 0, 0
        self.times = self.dt * np.arange(self.T + 1)

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.array([-2 * np.pi, -10.0, -np.inf, -np.inf, -10.0])
        ub = np.array([2 * np.pi, 10.0, np.inf, np.inf, 10.0])
        return lb, ub

    def initialpoint(self, t):
        return np.zeros(self.n_d), np.zeros(self.n_d), np.zeros(self.n_a), np.zeros(self.n_u)

    def initialcondition(self):
        return np.array([0.0, 0.0])

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - np.pi) ** 2 + x[1] ** 2 + 0.01 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        torque = u[0] - self.m * self.g * self.l * np.sin(x[0]) - self.b * x[1]
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + torque / self.I



def _plots(solution, problem, out_dir, gif=False):
    """The swing-up animated (``gif``): the rod from its pivot, θ = 0 hanging."""
    from ..viz.mechanism import Mechanism, animate, pendulum

    return [animate(solution, Mechanism(links=pendulum(problem.l)), Path(out_dir) / "pendulum.gif")] if gif else []


EXAMPLES = [
    Example(
        name="pendulum",
        description="Pendulum swing-up with a bounded torque (7.5 s, Radau-1, tracking cost to upright).",
        factory=PendulumSwingUp,
        scheme=Radau(1),
        ipopt_options=MappingProxyType({}),
        coarse=MappingProxyType({"T": 30}),
        plots=_plots,
    ),
]
