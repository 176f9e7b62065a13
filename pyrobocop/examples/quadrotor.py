"""Quadrotor point-to-point flight: a rigid-body quadrotor flies from the origin to rest at (2, 2, 3).

Ported from the original PyRoboCOP's quadrotor example (docs/examples/core.md), written from its problem definition.
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..transcription.schemes import Radau
from .labels import Labelled
from .registry import Example


class QuadrotorFlight(Labelled):
    """Fly a quadrotor from rest at the origin to rest at (2, 2, 3) in a fixed 6.6 s.

    Model: rigid body with Z-Y-X Euler angles (yaw ψ, pitch θ, roll φ), thrust u1 along the body's −z axis, world
    z axis pointing down (gravity +g on z̈); m = 0.468 kg, g = 9.8, Ix = Iy = 4.856e-3, Iz = 8.801e-3 kg m².
    With s = sin, c = cos, t = tan:
    ``ψ̇ = q sφ/cθ + r cφ/cθ``, ``θ̇ = q cφ − r sφ``, ``φ̇ = p + q sφ tθ + r cφ tθ``;
    ``ẍ = −(sφ sψ + cφ cψ sθ) u1/m``, ``ÿ = −(cψ sφ − cφ sψ sθ) u1/m``, ``z̈ = g − cφ cθ u1/m``;
    ``ṗ = (Iy − Iz)/Ix q r + u2/Ix``, ``q̇ = (Iz − Ix)/Iy p r + u3/Iy``, ``ṙ = (Ix − Iy)/Iz p q + u4/Iz``.
    The ÿ row keeps the original's sign; it is a consistent Z-Y-X model read with the world y axis mirrored
    (y → −y), which, by the mirror symmetry of the vehicle, changes neither feasibility nor the optimal cost.

    State x = (x, y, z [m], ψ, θ, φ [rad], ẋ, ẏ, ż [m/s], p, q, r [rad/s] body rates); control
    u = (u1 total thrust [N], u2, u3, u4 body torques [N m]); no algebraic variables, no parameters
    (n_d = 12, n_a = 0, n_u = 4, n_p = 0, n_cc = 0).

    Bounds: states and ẋ free; u ∈ [−10, 10]⁴. x(0) = 0; x(tf) = (2, 2, 3, 0, …, 0) exactly
    (``bounds_finaltime``). Initial guess: states zero, hover thrust u = (m g, 0, 0, 0); with ``original=True`` all
    zeros, as the original. (With the corrected, ten times smaller inertias the all-zero guess is fragile: IPOPT
    fails or stalls on some grids, e.g. T = 100 and T = 200, while the hover guess reaches the same optimum on every
    grid tried, in about 10 iterations.)

    Objectives: minimise ``∫ (x − 2)² + (y − 2)² + (z − 3)² + Σ u_i² dt`` subject to arriving at rest at the goal.

    Grid: ``T`` elements of width ``dt``; by default ``dt = 6.6 / T`` (T = 200 gives the original's dt = 0.033).
    The original solves it with Radau-1 and IPOPT ``mu_strategy monotone``.

    Model quirk (docs/reference/original-quirks.md): the original writes the inertias as ``4.856*10e-3`` and
    ``8.801*10e-3``, i.e. Ix = Iy = 0.04856 and Iz = 0.08801 (ten times the intended 4.856e-3, 8.801e-3).
    ``original=True`` reproduces those values (and the all-zero guess) so the original's numbers can be compared;
    the default ``original=False`` uses 4.856e-3 and 8.801e-3.
    """

    LABELS = {"x": ("x [m]", "y [m]", "z [m]", "ψ [rad]", "θ [rad]", "φ [rad]", "vx [m/s]", "vy [m/s]", "vz [m/s]",
                    "p [rad/s]", "q [rad/s]", "r [rad/s]"),
              "u": ("thrust [N]", "τx [N m]", "τy [N m]", "τz [N m]")}

    HORIZON = 6.6

    def __init__(self, T: int = 200, dt: float | None = None, *, original: bool = False) -> None:
        self.T = int(T)
        self.dt = self.HORIZON / self.T if dt is None else float(dt)
        self.original = bool(original)
        self.m = 0.468
        self.g = 9.8
        if self.original:
            self.Ix = self.Iy = 4.856 * 10e-3  # the original's literal: 0.04856
            self.Iz = 8.801 * 10e-3  # 0.08801
        else:
            self.Ix = self.Iy = 4.856e-3
            self.Iz = 8.801e-3
        self.x_goal = np.zeros(12)
        self.x_goal[0:3] = (2.0, 2.0, 3.0)
        self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc = 12, 0, 4, 0, 0
        self.times = self.dt * np.arange(self.T + 1)

    def get_info(self):
        return self.n_d, self.n_a, self.n_u, self.n_p, self.n_cc, self.T, self.times, 0, 0

    def bounds(self, t):
        free = np.full(2 * self.n_d, np.inf)
        lb = np.concatenate([-free, np.full(self.n_u, -10.0)])
        ub = np.concatenate([free, np.full(self.n_u, 10.0)])
        return lb, ub

    def bounds_finaltime(self):
        return self.x_goal.copy(), self.x_goal.copy()

    def initialpoint(self, t):
        u0 = np.zeros(self.n_u)
        if not self.original:
            u0[0] = self.m * self.g  # hover thrust
        return np.zeros(self.n_d), np.zeros(self.n_d), np.zeros(self.n_a), u0

    def initialcondition(self):
        return np.zeros(self.n_d)

    def objective(self, t, x, xdot, y, u, params):
        return (
            (x[0] - 2.0) ** 2
            + (x[1] - 2.0) ** 2
            + (x[2] - 3.0) ** 2
            + u[0] ** 2
            + u[1] ** 2
            + u[2] ** 2
            + u[3] ** 2
        )

    def constraint(self, c, t, x, xdot, y, u, params):
        m, g, Ix, Iy, Iz = self.m, self.g, self.Ix, self.Iy, self.Iz
        spsi, cpsi = np.sin(x[3]), np.cos(x[3])
        sth, cth = np.sin(x[4]), np.cos(x[4])
        sphi, cphi = np.sin(x[5]), np.cos(x[5])
        tth = sth / cth
        p, q, r = x[9], x[10], x[11]
        thrust = u[0] / m
        for i in range(3):
            c[i] = -xdot[i] + x[6 + i]
        c[3] = -xdot[3] + (q * sphi + r * cphi) / cth
        c[4] = -xdot[4] + q * cphi - r * sphi
        c[5] = -xdot[5] + p + (q * sphi + r * cphi) * tth
        c[6] = -xdot[6] - (sphi * spsi + cphi * cpsi * sth) * thrust
        c[7] = -xdot[7] - (cpsi * sphi - cphi * spsi * sth) * thrust
        c[8] = -xdot[8] + g - cphi * cth * thrust
        c[9] = -xdot[9] + (Iy - Iz) / Ix * q * r + u[1] / Ix
        c[10] = -xdot[10] + (Iz - Ix) / Iy * p * r + u[2] / Iy
        c[11] = -xdot[11] + (Ix - Iy) / Iz * p * q + u[3] / Iz



def _plots(solution, problem, out_dir, gif=False):
    """The flight animated (``gif``), seen from the side: x against height −z (the model's z points down), the
    frame turned by the pitch θ, the goal marked."""
    if not gif:
        return []
    from ..viz.mechanism import Mechanism, animate, box

    arm = 0.17

    def rotors(s):
        c, sn = np.cos(s[4]), np.sin(s[4])
        centre = np.array([s[0], -s[2]])
        return [np.array([centre - arm * np.array([c, sn]), centre + arm * np.array([c, sn])])]

    goal = np.array([2.0, -3.0])
    mark = np.array([goal + (-0.1, 0.0), goal + (0.1, 0.0), goal, goal + (0.0, -0.1), goal + (0.0, 0.1)])
    mech = Mechanism(links=rotors, bodies=lambda s: [box((s[0], -s[2]), 0.05, 0.03, s[4])],
                     scenery=((mark, "goal (x = 2 m, z = 3 m)"),))
    return [animate(solution, mech, Path(out_dir) / "quadrotor.gif", title="side view")]


EXAMPLES = [
    Example(
        name="quadrotor",
        description="Quadrotor flight from the origin to rest at (2, 2, 3) (6.6 s, Radau-1).",
        factory=QuadrotorFlight,
        scheme=Radau(1),
        ipopt_options=MappingProxyType({"mu_strategy": "monotone"}),
        coarse=MappingProxyType({"T": 40}),
        plots=_plots,
    ),
]
