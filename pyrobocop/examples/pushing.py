"""Planar pushing with slipping: a point pusher on the left face of a square slider, quasi-static, with Coulomb
friction at the contact as complementarity (docs/examples/pushing.md; the paper's "optimal pushing sequences").

Written from the problem definition (docs/examples/pushing.md), not from the original's code.
"""

from __future__ import annotations

import functools
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example

HALF_SIDE = 0.045
GRAVITY = 9.81
#: mean distance of the square's points from its centre: (1/(2a)^2) * integral of sqrt(x^2 + y^2) over [-a, a]^2
MCOEFF = 2 * HALF_SIDE * (np.sqrt(2.0) + np.log(1.0 + np.sqrt(2.0))) / 6.0
F_MAX = 0.5 * GRAVITY
#: ellipsoidal limit surface: body twist = L J^T (f_n, f_t)
LIMIT_SURFACE = (2.0 / F_MAX) ** 2 * np.array([1.0, 1.0, 1.0 / MCOEFF**2])
MU = 0.3
PUSHER_RADIUS = 0.005


class PlanarPushing(Labelled):
    """Push a square slider from the origin to ``goal = (x, y, θ)`` in a fixed 10 s, sticking or slipping.

    Model (quasi-static, ellipsoidal limit surface; Hogan & Rodriguez 2018): half-side a = 0.045 m; the pusher
    touches the left face at the body-frame point (p_x, p_y) = (−a, a·s) where s = x[3] is the contact coordinate
    normalised by a. With J = [[1, 0, −p_y], [0, 1, p_x]] and L = (2/f_max)²·diag(1, 1, 1/c²) (f_max = 0.5 g,
    c = 0.0344 m), the body twist is v = L Jᵀ (f_n, f_t) and ``ẋ, ẏ = R(θ) v[0:2]``, ``θ̇ = v[2]``, ``ṡ = ṗ⁺ − ṗ⁻``.

    Coulomb friction at the pusher (μ = 0.3) as two complementarity pairs, with slacks y0 = μ f_n + f_t ≥ 0 and
    y1 = μ f_n − f_t ≥ 0 (inside the friction cone):  ``0 ≤ ṗ⁺ ⊥ μ f_n − f_t ≥ 0`` and ``0 ≤ ṗ⁻ ⊥ μ f_n + f_t ≥ 0``.
    The contact point slides (ṡ ≠ 0) only on the edge of the cone, in the direction of the tangential force.

    State x = (x [m], y [m], θ [rad], s = p_y/a); algebraic y = (μf_n + f_t, μf_n − f_t, ṗ⁺, ṗ⁻) (ṗ in a/s);
    control u = (f_n, f_t) [N]; n_d = 4, n_a = 4, n_u = 2, n_p = 0, n_cc = 2 (pairs y1 ⊥ y2, y0 ⊥ y3, lower bounds).

    Bounds: x, y ∈ [−5, 5], θ ∈ [−2π, 2π], s ∈ [−1, 1]; ẋ, ẏ, θ̇ ∈ [−5, 5], ṡ ∈ [−0.5, 0.5]; y0, y1 ≥ 0,
    ṗ⁺, ṗ⁻ ∈ [0, 0.5]; f_n ∈ [0, 0.5], f_t ∈ [−1, 1]. x(0) = 0 (slider at the origin, pusher at the face centre);
    x(tf) = goal exactly with s(tf) ∈ [−0.5, 0.5]. Initial guess all zeros.

    Objectives: minimise ``∫ (x − x_g)² + (y − y_g)² + (θ − θ_g)² + s² dt`` while reaching the goal pose.

    Grid: ``T`` elements of width ``dt``; by default dt = 10/T (T = 100 gives the original's dt = 0.1). Radau-1.

    Model quirk (⚑, docs/reference/original-quirks.md): the original evaluates the wrench at a one-step look-ahead
    contact point p_y = (s + dt·(ṗ⁺ − ṗ⁻))·a. ``original=True`` reproduces that; the default uses the contact point
    of the current state, p_y = s·a (with implicit Euler that already is the element's end point, so the look-ahead
    applies the slip twice).
    """

    LABELS = {"x": ("x [m]", "y [m]", "θ [rad]", "s = p_y/a"),
              "y": ("μ f_n + f_t [N]", "μ f_n − f_t [N]", "ṗ⁺ [1/s]", "ṗ⁻ [1/s]"), "u": ("f_n [N]", "f_t [N]")}

    HORIZON = 10.0

    def __init__(self, goal=(0.0, 0.0, np.pi), T: int = 100, dt: float | None = None, *,
                 original: bool = False) -> None:
        self.goal = np.asarray(goal, dtype=float).reshape(3)
        self.T = int(T)
        self.dt = self.HORIZON / self.T if dt is None else float(dt)
        self.original = bool(original)
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 4, 4, 2, 0, 2
        self.times = self.dt * np.arange(self.T + 1)

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.array([-5, -5, -2 * np.pi, -1, -5, -5, -5, -0.5, 0, 0, 0, 0, 0, -1.0])
        ub = np.array([5, 5, 2 * np.pi, 1, 5, 5, 5, 0.5, np.inf, np.inf, 0.5, 0.5, 0.5, 1.0])
        return lb, ub

    def bounds_finaltime(self):
        return np.append(self.goal, -0.5), np.append(self.goal, 0.5)

    def initialpoint(self, t):
        return np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(2)

    def initialcondition(self):
        return np.zeros(4)

    def get_complementarity_info(self):
        # y1 = μ f_n − f_t ⊥ ṗ⁺ (y2),  y0 = μ f_n + f_t ⊥ ṗ⁻ (y3), all against their lower bounds
        return np.array([1, 0]), np.array([0, 0]), np.array([2, 3]), np.array([0, 0])

    def objective(self, t, x, xdot, y, u, params):
        g = self.goal
        return (x[0] - g[0]) ** 2 + (x[1] - g[1]) ** 2 + (x[2] - g[2]) ** 2 + x[3] ** 2

    def twist(self, x, y, u):
        """World-frame velocity (ẋ, ẏ, θ̇) for state x, slip rates y[2:4] and forces u (numpy or SX entries)."""
        s = x[3] + self.dt * (y[2] - y[3]) if self.original else x[3]
        px, py = -HALF_SIDE, s * HALF_SIDE
        fn, ft = u[0], u[1]
        L = LIMIT_SURFACE
        vx, vy, w = L[0] * fn, L[1] * ft, L[2] * (-py * fn + px * ft)
        c, sn = np.cos(x[2]), np.sin(x[2])
        return c * vx - sn * vy, sn * vx + c * vy, w

    def constraint(self, c, t, x, xdot, y, u, params):
        vx, vy, w = self.twist(x, y, u)
        c[0] = -xdot[0] + vx
        c[1] = -xdot[1] + vy
        c[2] = -xdot[2] + w
        c[3] = -xdot[3] + (y[2] - y[3])
        c[4] = y[0] - u[1] - MU * u[0]
        c[5] = y[1] + u[1] - MU * u[0]

    # ---- pyrobocop extras (not part of the protocol): names used by complementarity_report ---------------------
    def complementarity_names(self):
        return ["μ f_n − f_t ⊥ ṗ⁺ (slip left)", "μ f_n + f_t ⊥ ṗ⁻ (slip right)"]

    def complementarity_modes(self, y, u, tol=1e-4):
        """Contact mode per point, (T, K) strings: 'no force', 'sticking', 'slipping left' (ṗ_y > 0, the pusher
        slides towards +y of the slider, to the left seen from the pusher) or 'slipping right' (ṗ_y < 0)."""
        rate = y[..., 2] - y[..., 3]
        modes = np.where(rate > tol, "slipping left", np.where(rate < -tol, "slipping right", "sticking"))
        return np.where(u[..., 0] < tol * MU, "no force", modes)


def _pushing(goal):
    return functools.partial(PlanarPushing, goal=goal)  # a partial keeps the signature (the CLI reads it)


def scene(problem: PlanarPushing, **obstacles):
    """What the pushing figures draw besides the solution: this slider, pusher and goal (``obstacles``: the
    ``PushingScene`` fields ``obstacles``, ``obstacle_names``, ``margin``)."""
    from ..viz.pushing import PushingScene

    return PushingScene(half_side=HALF_SIDE, pusher_radius=PUSHER_RADIUS, mu=MU, goal=problem.goal, **obstacles)


def _plots(solution, problem, out_dir, gif=False):
    from ..viz.pushing import plot_pushing

    return plot_pushing(solution, scene(problem), out_dir, gif=gif)


EXAMPLES = [
    Example(
        name="pushing",
        description="Planar pushing with slipping: rotate the slider in place to (0, 0, π) (10 s, Radau-1).",
        factory=_pushing((0.0, 0.0, np.pi)), scheme=Radau(1), coarse=MappingProxyType({"T": 40}), plots=_plots,
    ),
    Example(
        name="pushing_goal_0_0.5_pi",
        description="Planar pushing with slipping to the paper's goal (0, 0.5, π) (10 s, Radau-1).",
        factory=_pushing((0.0, 0.5, np.pi)), scheme=Radau(1), coarse=MappingProxyType({"T": 40}), plots=_plots,
    ),
    Example(
        name="pushing_goal_0_0_pi",
        description="Planar pushing with slipping to the paper's goal (0, 0, π): the repo's problem under the paper's "
                    "name (10 s, Radau-1).",
        factory=_pushing((0.0, 0.0, np.pi)), scheme=Radau(1), coarse=MappingProxyType({"T": 40}), plots=_plots,
    ),
]
