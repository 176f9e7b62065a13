"""Belt drive unit (BDU) assembly with a keypoint belt model (Jin et al., arXiv 2106.00898; docs/examples/bdu.md).

The belt, held by a robot, is modelled by two keypoints joined by a spring that pulls only when stretched (a
complementarity pair: force ⊥ slack). Subtask 1 (``bdu_hook``) hooks the lower keypoint under pulley 1; subtask 2
(``bdu_stretch``) keeps the lower end on pulley 1 and moves the gripped keypoint over pulley 2, stretching the belt.

Written from the problem definition (docs/examples/bdu.md), not from the original's code.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import ClassVar

import numpy as np

from ..complementarity import Penalty
from .labels import Labelled
from .registry import Example

G = 10.0  # gravity [m/s²] along −z, as the original
K_BELT = 63.34  # belt stiffness [N/m] (the original's comment mentions 168.07)
K_DAMP = 4.613  # belt damping [N s/m]
M1 = M2 = 0.042  # keypoint masses [kg]
E_Z = np.array([0.0, 0.0, 1.0])
PULLEY_RADIUS = 0.03


def _norm(v):
    """‖v‖ of a length-3 (object or float) array, written with numpy so it traces."""
    return np.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)


def _scaled(s, v):
    """The object array (s v_i): a symbolic scalar times a vector, elementwise (``s * v`` would go through CasADi)."""
    return np.array([s * vi for vi in v], dtype=object)


def _sq(v):
    return v[0] ** 2 + v[1] ** 2 + v[2] ** 2


def _scenario(value, allowed):
    key = str(value)
    if key not in allowed:
        raise ValueError(f"scenario must be one of {', '.join(map(repr, allowed))}; got {value!r}")
    return key


class BDUHook(Labelled):
    """Subtask 1: hook the belt on pulley 1 by moving the gripped keypoint p1 (force u), the lower keypoint p2
    hanging from it on the belt.

    Model (g = 10, k = 63.34 N/m, k_d = 4.613 N s/m, m1 = m2 = 0.042 kg):
    ``ṗ1 = v1, ṗ2 = v2, F = y0 (p1 − p2)/‖p1 − p2‖``,
    ``m1 v̇1 = u − F − k_d (v1 − v2) − m1 g e_z``, ``m2 v̇2 = F + k_d (v1 − v2) − y1 e_z − m2 g e_z``;
    belt: ``y2 = y0/k + L0 − ‖p1 − p2‖``, 0 ≤ y0 ⊥ y2 ≥ 0 (a force only when taut, stretch y0/k);
    pulley: ``y3 = k4 √(‖p2 − pb‖² + ε²)`` (k4 = 1, ε = 1e-8), 0 ≤ y1 ⊥ y3 − ε ≥ 0 (the pulley's force −y1 e_z
    only with p2 at the pulley bottom pb = (0.55, 0.23, 0.34));
    pulley-1 ellipsoid ``y4 = (p2x − 0.55)²/20² + (p2y − 0.21)²/2² + (p2z − 0.37)²/8² − 1e-4 ≥ 0``.

    State x = (p1, p2 [m], v1, v2 [m/s]); algebraic y = (belt force [N], pulley force [N], belt slack [m],
    distance to pb [m], ellipsoid value); control u = force on p1 [N]. n_d = 12, n_a = 5, n_u = 3, n_p = 0,
    n_cc = 2 (pairs y0 ⊥ y2, y1 ⊥ y3, lower bounds).

    Bounds: positions ±0.7, velocities ±0.12, ẋ free, y ≥ (0, 0, 0, ε, 0), u ∈ [−20, 20]³.
    Scenario "123": L0 = 0.1418 m, p1(0) = (0.55, 0, 0.4825), p2(0) = (0.55, 0, 0.34), targets
    p1* = (0.55, 0.23, 0.5325), p2* = (0.55, 0.23, 0.34); scenario "4": L0 = 0.2418 m, p1z 0.5825 at the start
    and 0.6325 at the target. Velocities start at 0; no final-state bounds.

    Objective: ``∫ k1 (‖p1 − p1*‖² + ‖p2 − p2*‖²) + k2 (‖v1‖² + ‖v2‖²) + k3 ‖u − u*‖² dt`` over 6 s with
    k1 = 1000, k2 = 10, k3 = 1e-5, u* = (0, 0, (p1z* − p2z* − L0) k) (the original's k5 term has k5 = 0).
    Guess: p1 = (0.55, 0.23, p1z(0)), p2 = pb, velocities, y, u = 0 (‖p1 − p2‖ = 0.1425 ≠ 0 there).

    Grid: ``T`` elements over the fixed 6 s horizon (T = 200 gives the original's dt = 0.03). The original
    solved it with Radau-1, the penalty (compl 2, weight 1/compleps = 1e4), ``mu_strategy monotone``, ``tol 1e-5``,
    which stops with p2 hanging 2.2 cm above pb (objective 78.03 at T = 200); the bundled example uses the
    warm-started homotopy, which hooks p2 on the pulley (74.44; bench/results_bdu.md).
    """

    HORIZON = 6.0
    PB = np.array([0.55, 0.23, 0.34])
    ELLIPSOID_CENTRE = np.array([0.55, 0.21, 0.37])  # pulley-1 keep-out region for p2: semi-axes 0.01 * (20, 2, 8)
    ELLIPSOID_AXES = np.array([20.0, 2.0, 8.0])
    ELLIPSOID_LEVEL = 1e-4
    EPS = 1e-8
    K4 = 1.0
    K1, K2, K3 = 1000.0, 10.0, 1e-5
    SCENARIOS: ClassVar[dict[str, dict]] = {
        "123": {"L0": 0.1418, "p1z0": 0.4825, "p1z_target": 0.5325},
        "4": {"L0": 0.2418, "p1z0": 0.5825, "p1z_target": 0.6325},
    }

    def __init__(self, T: int = 200, scenario: str | int = "123") -> None:
        self.T = int(T)
        self.scenario = _scenario(scenario, tuple(self.SCENARIOS))
        s = self.SCENARIOS[self.scenario]
        self.dt = self.HORIZON / self.T
        self.times = self.dt * np.arange(self.T + 1)
        self.L0 = s["L0"]
        self.k, self.kd, self.m1, self.m2 = K_BELT, K_DAMP, M1, M2
        self.x0 = np.array([0.55, 0.0, s["p1z0"], 0.55, 0.0, 0.34] + [0.0] * 6)
        self.p1_target = np.array([0.55, 0.23, s["p1z_target"]])
        self.p2_target = np.array([0.55, 0.23, 0.34])
        self.u_target = np.array([0.0, 0.0, (self.p1_target[2] - self.p2_target[2] - self.L0) * self.k])
        self.guess = np.array([0.55, 0.23, s["p1z0"], *self.PB] + [0.0] * 6)
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 12, 5, 3, 0, 2

    def labels(self):
        return _HOOK_LABELS

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        lb = np.concatenate([np.full(6, -0.7), np.full(6, -0.12), np.full(12, -np.inf),
                             [0.0, 0.0, 0.0, self.EPS, 0.0], np.full(3, -20.0)])
        ub = np.concatenate([np.full(6, 0.7), np.full(6, 0.12), np.full(12, np.inf), np.full(5, np.inf),
                             np.full(3, 20.0)])
        return lb, ub

    def initialpoint(self, t):
        return self.guess.copy(), np.zeros(12), np.zeros(5), np.zeros(3)

    def initialcondition(self):
        return self.x0.copy()

    def get_complementarity_info(self):
        return np.array([0, 1]), np.array([0, 0]), np.array([2, 3]), np.array([0, 0])

    def objective(self, t, x, xdot, y, u, params):
        p1, p2, v1, v2 = x[0:3], x[3:6], x[6:9], x[9:12]
        return (self.K1 * (_sq(p1 - self.p1_target) + _sq(p2 - self.p2_target))
                + self.K2 * (_sq(v1) + _sq(v2)) + self.K3 * _sq(u - self.u_target))

    def constraint(self, c, t, x, xdot, y, u, params):
        p1, p2, v1, v2 = x[0:3], x[3:6], x[6:9], x[9:12]
        d = p1 - p2
        length = _norm(d)
        force = _scaled(y[0] / length, d)
        damping = self.kd * (v1 - v2)
        c[0:3, 0] = -xdot[0:3] + v1
        c[3:6, 0] = -xdot[3:6] + v2
        c[6:9, 0] = -xdot[6:9] + (u - force - damping) / self.m1 - G * E_Z
        c[9:12, 0] = -xdot[9:12] + (force + damping - _scaled(y[1], E_Z)) / self.m2 - G * E_Z
        c[12, 0] = -y[2] + y[0] / self.k + self.L0 - length
        c[13, 0] = -y[3] + self.K4 * np.sqrt(_sq(p2 - self.PB) + self.EPS**2)
        e = (p2 - self.ELLIPSOID_CENTRE) / self.ELLIPSOID_AXES
        c[14, 0] = -y[4] + _sq(e) - self.ELLIPSOID_LEVEL

    def complementarity_names(self):
        return ["belt: force ⊥ slack", "pulley 1: force ⊥ distance"]

    def complementarity_modes(self, y, u, tol=1e-6):
        """'slack', 'taut' or 'taut, on pulley' (or 'slack, on pulley') per point (T, K)."""
        taut = y[..., 2] <= tol
        on = y[..., 3] - self.EPS <= tol
        return np.where(taut, np.where(on, "taut, on pulley", "taut"), np.where(on, "slack, on pulley", "slack"))


class BDUStretch(Labelled):
    """Subtask 2: with the lower end of the belt held by pulley 1 at pc = (0.55, 0.23, 0.37), move and turn the
    gripped keypoint p1 to stretch the belt over pulley 2.

    Model (constants as subtask 1): ``ṗ1 = v1``, ``m1 v̇1 = u[0:3] − y0 (p1 − pc)/‖p1 − pc‖ − k_d v1 − m1 g e_z``;
    p2 is a dummy keypoint with ``v̇2 = 0`` (v2 starts at 0, so p2 is frozen); the gripper's Euler angles α follow
    ``α̈ = u[3:6]``. Belt: ``y1 = y0/k + L0 − ‖p1 − pc‖`` with ``y0 − y0*/2 ⊥ y1`` (the belt force's lower bound is
    y0*/2 > 0, the pair is on the gap to it); ``y2 = (p1x − (c_x − 1))²/2² + (p1y − c_y)²/1² + (p1z − c_z)²/2² −
    1e-4 ≥ 0`` (as the original; with its centre 1 m from pulley 2 the constraint is never active).

    State x = (p1, p2 [m], v1, v2 [m/s], α [rad], α̇ [rad/s]); algebraic y = (belt force [N], belt slack [m],
    ellipsoid value); control u = (force on p1 [N], angular acceleration [rad/s²]). n_d = 18, n_a = 3, n_u = 6,
    n_p = 0, n_cc = 1.

    Scenarios (target p1*, pulley-2 centre c): 1 (0.39, 0.23, 0.35), (0.42, 0.23, 0.37); 2 (0.41807, 0.23, 0.4719),
    (0.45807, 0.23, 0.4619); 3 (0.45, 0.23, 0.255), (0.45484, 0.23, 0.305); 4 (0.285, 0.23, 0.35), (0.32, 0.23, 0.37).
    L0 = 0.1418 − 0.03 (scenario 4: 0.2418 − 0.03; 0.03 = pulley radius); α* = (0, −π/2, 3π/8);
    y0* = (‖p1* − pc‖ − L0) k. x(0) = (p1, p2) = (0.55, 0.23, 0.5325, 0.55, 0.23, 0.34) (scenario 4: p1z 0.6325, the
    final keypoints of subtask 1), everything else 0.

    Bounds: positions ±0.7, velocities ±0.27, angles and rates ±10, ẋ free, y ≥ (y0*/2, 0, 0), forces ±10, angular
    accelerations 0 (axis 1, fixed), ±10 (axis 2), ±200 (axis 3).
    Objective: ``∫ 1000 ‖p1 − p1*‖² + ‖v1‖² + 1e-5 ‖u‖² + 100 ‖α − α*‖² + ‖α̇‖² + 100 (y0 − y0*)²
    + 1e4 (p1y − p1y*)² dt`` over 1 s. Guess: x = (p1*, (0.55, 0.23, 0.3), 0, α*, 0), y = u = 0.

    Grid: ``T`` elements over the fixed 1 s horizon (T = 50 gives the original's dt = 0.02). The original solved it
    with Radau-1, the penalty (compl 2, weight 1e4), ``mu_strategy monotone``, ``tol 1e-5``, L-BFGS Hessians and
    ``max_iter 3000``; the bundled example keeps the penalty with exact Hessians (30 instead of ≈ 2500 iterations).
    Scenarios 3 and 4 cannot reach p1* within 1 s at |v1z| ≤ 0.27 m/s and stop short.
    """

    HORIZON = 1.0
    PC = np.array([0.55, 0.23, 0.37])
    ELLIPSOID_AXES = np.array([2.0, 1.0, 2.0])
    ELLIPSOID_LEVEL = 1e-4
    ALPHA_TARGET = np.array([0.0, -np.pi / 2, 3 * np.pi / 8])
    P2_TARGET = np.array([0.55, 0.23, 0.3])  # unused by the cost, only the guess
    SCENARIOS: ClassVar[dict[str, dict]] = {
        "1": {"p1": (0.39, 0.23, 0.35), "c": (0.42, 0.23, 0.37), "L0": 0.1418 - PULLEY_RADIUS, "p1z0": 0.5325},
        "2": {"p1": (0.41807, 0.23, 0.4719), "c": (0.45807, 0.23, 0.4619), "L0": 0.1418 - PULLEY_RADIUS,
              "p1z0": 0.5325},
        "3": {"p1": (0.45, 0.23, 0.255), "c": (0.45484, 0.23, 0.305), "L0": 0.1418 - PULLEY_RADIUS, "p1z0": 0.5325},
        "4": {"p1": (0.285, 0.23, 0.35), "c": (0.32, 0.23, 0.37), "L0": 0.2418 - PULLEY_RADIUS, "p1z0": 0.6325},
    }

    def __init__(self, T: int = 50, scenario: str | int = 1) -> None:
        self.T = int(T)
        self.scenario = _scenario(scenario, tuple(self.SCENARIOS))
        s = self.SCENARIOS[self.scenario]
        self.dt = self.HORIZON / self.T
        self.times = self.dt * np.arange(self.T + 1)
        self.k, self.kd, self.m1 = K_BELT, K_DAMP, M1
        self.L0 = s["L0"]
        self.p1_target = np.array(s["p1"])
        self.centre = np.array(s["c"])
        self.ellipsoid_centre = self.centre - np.array([1.0, 0.0, 0.0])  # as the original: 1 m off pulley 2
        self.y0_target = (float(np.linalg.norm(self.p1_target - self.PC)) - self.L0) * self.k
        self.x0 = np.concatenate([[0.55, 0.23, s["p1z0"], 0.55, 0.23, 0.34], np.zeros(12)])
        self.guess = np.concatenate([self.p1_target, self.P2_TARGET, np.zeros(6), self.ALPHA_TARGET, np.zeros(3)])
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 18, 3, 6, 0, 1

    def labels(self):
        return _STRETCH_LABELS

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        x_lb = np.concatenate([np.full(6, -0.7), np.full(6, -0.27), np.full(6, -10.0)])
        u_lb = np.array([-10.0, -10.0, -10.0, 0.0, -10.0, -200.0])
        lb = np.concatenate([x_lb, np.full(18, -np.inf), [self.y0_target / 2, 0.0, 0.0], u_lb])
        ub = np.concatenate([-x_lb, np.full(18, np.inf), np.full(3, np.inf), -u_lb])
        return lb, ub

    def initialpoint(self, t):
        return self.guess.copy(), np.zeros(18), np.zeros(3), np.zeros(6)

    def initialcondition(self):
        return self.x0.copy()

    def get_complementarity_info(self):
        return np.array([0]), np.array([0]), np.array([1]), np.array([0])

    def objective(self, t, x, xdot, y, u, params):
        p1, v1, alpha, rate = x[0:3], x[6:9], x[12:15], x[15:18]
        return (1000.0 * _sq(p1 - self.p1_target) + _sq(v1) + 1e-5 * (_sq(u[0:3]) + _sq(u[3:6]))
                + 100.0 * _sq(alpha - self.ALPHA_TARGET) + _sq(rate) + 100.0 * (y[0] - self.y0_target) ** 2
                + 1e4 * (p1[1] - self.p1_target[1]) ** 2)

    def constraint(self, c, t, x, xdot, y, u, params):
        p1, v1, v2, rate = x[0:3], x[6:9], x[9:12], x[15:18]
        d = p1 - self.PC
        length = _norm(d)
        c[0:3, 0] = -xdot[0:3] + v1
        c[3:6, 0] = -xdot[3:6] + v2
        c[6:9, 0] = -xdot[6:9] + (u[0:3] - _scaled(y[0] / length, d) - self.kd * v1) / self.m1 - G * E_Z
        c[9:12, 0] = -xdot[9:12]
        c[12:15, 0] = -xdot[12:15] + rate
        c[15:18, 0] = -xdot[15:18] + u[3:6]
        c[18, 0] = -y[1] + y[0] / self.k + self.L0 - length
        e = (p1 - self.ellipsoid_centre) / self.ELLIPSOID_AXES
        c[19, 0] = -y[2] + _sq(e) - self.ELLIPSOID_LEVEL

    def complementarity_names(self):
        return ["belt: force above y0*/2 ⊥ slack"]

    def complementarity_modes(self, y, u, tol=1e-6):
        """'taut' (slack 0) or 'minimum force' per point (T, K)."""
        return np.where(y[..., 1] <= tol, "taut", "minimum force")


def belt_scene(solution, problem):
    """What the belt figures draw for ``problem`` (a ``BDUHook`` or a ``BDUStretch``) and its solution."""
    from ..viz.bdu import P1_COLOUR, P2_COLOUR, PULLEY_COLOUR, BeltScene

    x = np.asarray(solution.x, dtype=float)
    p1 = ("p1 (gripped keypoint)", x[:, 0:3], P1_COLOUR)
    common = dict(pulley_radius=PULLEY_RADIUS, rest_length=problem.L0, stiffness=problem.k)
    if isinstance(problem, BDUHook):
        return BeltScene(
            title="hook the belt on pulley 1", belt_label="belt p1 to p2 (every few steps)",
            paths=(p1, ("p2 (lower keypoint)", x[:, 3:6], P2_COLOUR)),
            targets=(("p1 target", problem.p1_target, P1_COLOUR), ("p2 target", problem.p2_target, P2_COLOUR)),
            pulleys=(("pulley 1", problem.PB + np.array([0.0, 0.0, PULLEY_RADIUS])),),
            points=(("pulley bottom pb", problem.PB, PULLEY_COLOUR),),
            ellipsoids=(("pulley-1 keep-out (p2)", problem.ELLIPSOID_CENTRE,
                         problem.ELLIPSOID_AXES * np.sqrt(problem.ELLIPSOID_LEVEL)),),
            plane=(1, 2), pulley_bottom=problem.PB, **common)
    return BeltScene(
        title=f"stretch the belt over pulley 2 (scenario {problem.scenario})",
        belt_label="belt p1 to pc (every few steps)",
        paths=(p1, ("belt anchor pc", np.repeat(problem.PC[None, :], len(x), axis=0), P2_COLOUR)),
        targets=(("p1 target", problem.p1_target, P1_COLOUR),), pulleys=(("pulley 1", problem.PC),
                                                                          ("pulley 2", problem.centre)),
        points=(("belt anchor pc (pulley-1 centre)", problem.PC, P2_COLOUR),),
        ellipsoids=(),  # the original's ellipsoid sits 1 m from pulley 2, far outside the workspace
        plane=(0, 2), anchor=problem.PC, force_floor=problem.y0_target / 2, **common)


def _plots(solution, problem, out_dir, gif=False):
    from ..viz.bdu import bdu_plots

    return bdu_plots(solution, belt_scene(solution, problem), out_dir, gif=gif)


_HOOK_LABELS = {
    "x": ("p1x [m]", "p1y [m]", "p1z [m]", "p2x [m]", "p2y [m]", "p2z [m]",
          "v1x [m/s]", "v1y [m/s]", "v1z [m/s]", "v2x [m/s]", "v2y [m/s]", "v2z [m/s]"),
    "y": ("belt force [N]", "pulley force [N]", "belt slack [m]", "distance to pb [m]", "ellipsoid value"),
    "u": ("force x [N]", "force y [N]", "force z [N]"),
}
_STRETCH_LABELS = {
    "x": ("p1x [m]", "p1y [m]", "p1z [m]", "p2x [m]", "p2y [m]", "p2z [m]",
          "v1x [m/s]", "v1y [m/s]", "v1z [m/s]", "v2x [m/s]", "v2y [m/s]", "v2z [m/s]",
          "α1 [rad]", "α2 [rad]", "α3 [rad]", "α1 rate [rad/s]", "α2 rate [rad/s]", "α3 rate [rad/s]"),
    "y": ("belt force [N]", "belt slack [m]", "ellipsoid value"),
    "u": ("force x [N]", "force y [N]", "force z [N]", "α1 accel [rad/s²]", "α2 accel [rad/s²]",
          "α3 accel [rad/s²]"),
}

#: Measured (bench/results_bdu.md): the default warm-started homotopy (per element, deltas 1e-2 … 1e-8) is the only
#: reformulation that hooks the belt on pulley 1 (p2 reaches the pulley bottom, objective 74.44 at T = 200); the
#: original's penalty and fixed deltas stop with p2 hanging 2.2 cm above it (78.03 / 78.92). The class guess puts
#: p2 exactly at pb, where the distance row's curvature is 1/ε = 1e8: the package's start rules
#: (``pyrobocop/nlp/start.py``) then start IPOPT from zero multipliers and give the warm-started solves the monotone
#: barrier from mu = 1e-5 (194 iterations instead of 374 at T = 200; BENCHMARKS.md §12), so subtask 1 needs no
#: options of its own.
#: Measured: with exact Hessians every reformulation reaches the same solution; the original's penalty weight 1e4
#: needs the fewest iterations (23-31 on scenarios 1-4, against 32-44 for PerPair(1e-8) and 45-65 for the
#: homotopy); weights <= 2e3 leave products up to 1e-2 (scenario 3), so 1e4 keeps a 3x margin. L-BFGS (the
#: original's choice) takes 2531 iterations for the same optimum.
_STRETCH_SOLVE = MappingProxyType({"complementarity": Penalty(weight=1e4)})
_STRETCH_IPOPT = MappingProxyType({"mu_strategy": "monotone"})

EXAMPLES = [
    Example(
        name="bdu_hook",
        description="Belt drive unit, subtask 1: hook a two-keypoint elastic belt on pulley 1 (belt tautness and "
                    "pulley contact as complementarity; 6 s, T = 200).",
        factory=BDUHook, coarse=MappingProxyType({"T": 40}), plots=_plots,
    ),
    Example(
        name="bdu_stretch",
        description="Belt drive unit, subtask 2: stretch the belt from pulley 1 over pulley 2 (belt tautness as "
                    "complementarity; 1 s, T = 50).",
        factory=BDUStretch, coarse=MappingProxyType({"T": 20}), ipopt_options=_STRETCH_IPOPT,
        solve_kwargs=_STRETCH_SOLVE, plots=_plots,
    ),
]
