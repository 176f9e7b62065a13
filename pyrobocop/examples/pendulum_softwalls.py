"""Pendulum with soft walls: a torque-driven pendulum balanced upright between two stiff walls that push on its tip,
the wall contacts written as complementarity (docs/examples/lcs.md).

Written from the problem definition (docs/examples/lcs.md), not from the original's code.
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import ExplicitEuler
from .labels import Labelled
from .registry import Example


class PendulumSoftWalls(Labelled):
    """Keep a pendulum upright (θ = π) between two soft walls at x = ±d, starting 0.2 rad from upright against the
    right wall, with a bounded torque.

    Model: θ = 0 hanging down, tip at (l sin θ, −l cos θ); walls at x = −d (left) and x = +d (right) push on the
    tip with horizontal forces λ_L = y0 ≥ 0 (towards +x) and λ_R = y1 ≥ 0 (towards −x), each a stiff spring:
    gaps ``y2 = l sin θ + d + λ_L/k1 ≥ 0 ⊥ λ_L`` and ``y3 = d − l sin θ + λ_R/k2 ≥ 0 ⊥ λ_R`` (a force only in
    contact, penetration λ/k). Dynamics ``θ̇ = ω``, ``I ω̇ = u − m g l sin θ − b ω + l cos θ (λ_L − λ_R)`` (the
    moment of the horizontal tip force), I = m l². m = 0.1 kg, l = 0.5 m, b = 0, g = 9.81, d = 0.1 m,
    k1 = k2 = 1e5 N/m.

    State x = (θ [rad], ω [rad/s]); algebraic y = (λ_L, λ_R [N], gap_L, gap_R [m]); control u = torque [N m];
    n_d = 2, n_a = 4, n_u = 1, n_p = 0, n_cc = 2 (pairs y0 ⊥ y2, y1 ⊥ y3, lower bounds).

    Bounds: θ ∈ [−2π, 2π], ω ∈ [−10, 10], ẋ free, y ≥ 0, u ∈ [−10, 10]. x(0) = (π − 0.2, 0) (tip 0.7 mm from the
    right wall). Guess x = (π − 0.2, 0), y = 0, u = 2.

    Objectives: minimise ``∫ (θ − π)² + ω² + 0.01 u² dt`` over 7.5 s.

    Grid: ``T`` elements, dt = 7.5/T by default (T = 150 gives the original's dt = 0.05). The original solves it with
    explicit Euler and the penalty (choice v).

    Model quirks (⚑): the original uses I = m g l² and the wall term ``+(y0 − y1)/(l m)`` on the right of
    ``I ω̇ = …`` — not a moment (units N/(m kg)) and of the opposite sign to the tip force's moment
    ``l cos θ (λ_L − λ_R) ≈ −l (λ_L − λ_R)`` near upright, so its walls pull the tip in instead of pushing it back.
    ``original=True`` reproduces both; the default is the physical model above.
    """

    LABELS = {"x": ("θ [rad]", "ω [rad/s]"), "y": ("λ_L [N]", "λ_R [N]", "gap_L [m]", "gap_R [m]"),
              "u": ("torque [N m]",)}

    HORIZON = 7.5

    def __init__(self, T: int = 150, dt: float | None = None, *, original: bool = False) -> None:
        self.T = int(T)
        self.dt = self.HORIZON / self.T if dt is None else float(dt)
        self.original = bool(original)
        self.m, self.l, self.b, self.g, self.d = 0.1, 0.5, 0.0, 9.81, 0.1
        self.k1 = self.k2 = 1e5
        self.I = self.m * self.g * self.l**2 if self.original else self.m * self.l**2
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 2, 4, 1, 0, 2
        self.times = self.dt * np.arange(self.T + 1)

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.array([-2 * np.pi, -10.0, -np.inf, -np.inf, 0.0, 0.0, 0.0, 0.0, -10.0])
        ub = np.array([2 * np.pi, 10.0, np.inf, np.inf, np.inf, np.inf, np.inf, np.inf, 10.0])
        return lb, ub

    def initialpoint(self, t):
        return np.array([np.pi - 0.2, 0.0]), np.zeros(2), np.zeros(4), np.array([2.0])

    def initialcondition(self):
        return np.array([np.pi - 0.2, 0.0])

    def get_complementarity_info(self):
        return np.array([0, 1]), np.array([0, 0]), np.array([2, 3]), np.array([0, 0])

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - np.pi) ** 2 + x[1] ** 2 + 0.01 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        m, length, g, b = self.m, self.l, self.g, self.b
        if self.original:
            walls = y[0] / (length * m) - y[1] / (length * m)
        else:
            walls = length * np.cos(x[0]) * (y[0] - y[1])
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + (u[0] - m * g * length * np.sin(x[0]) - b * x[1] + walls) / self.I
        c[2] = -y[2] + length * np.sin(x[0]) + y[0] / self.k1 + self.d
        c[3] = -y[3] - length * np.sin(x[0]) + y[1] / self.k2 + self.d

    def complementarity_names(self):
        return ["left wall: force ⊥ gap", "right wall: force ⊥ gap"]

    def complementarity_modes(self, y, u, tol=1e-6):
        """'free', 'left wall' or 'right wall' per point (T, K): which wall touches the tip."""
        left, right = y[..., 2] <= tol, y[..., 3] <= tol
        return np.where(left, "left wall", np.where(right, "right wall", "free"))



def _plots(solution, problem, out_dir, gif=False):
    """The balance animated (``gif``): the rod, the two walls at x = ±d, and each wall's force on the tip while it
    acts (λ_L pushes towards +x, λ_R towards −x)."""
    if not gif:
        return []
    from ..viz.mechanism import Mechanism, animate, pendulum

    lam = np.asarray(solution.y[:, -1, :2], dtype=float)  # (T, 2) at each element's last point
    length, d = problem.l, problem.d
    walls = tuple((np.array([[side * d, 0.2 * length], [side * d, 1.1 * length]]), label)
                  for side, label in ((-1, "walls"), (1, "")))

    def forces(i):
        e = min(i, len(lam) - 1)
        q = float(solution.x[i, 0])
        tip = length * np.array([np.sin(q), -np.cos(q)])
        return [(tip, np.array([sign * f, 0.0])) for sign, f in ((1.0, lam[e, 0]), (-1.0, lam[e, 1])) if f > 1e-6]

    scale = max(float(lam.max()), 1e-9) / (0.5 * length)
    mech = Mechanism(links=pendulum(length), scenery=walls, forces=forces, force_scale=scale,
                     force_label=f"wall force on the tip (largest {lam.max():.2g} N)")
    return [animate(solution, mech, Path(out_dir) / "pendulum_softwalls.gif")]


EXAMPLES = [
    Example(
        name="pendulum_softwalls",
        description="Pendulum held upright between two soft walls, wall contact as complementarity (7.5 s, "
                    "explicit Euler).",
        factory=PendulumSoftWalls, scheme=ExplicitEuler(), coarse=MappingProxyType({"T": 50}),
        plots=_plots,
    ),
]
