"""The brachistochrone (dymos's gallery problem), written with the optional methods.

A bead slides without friction from (0, 10) m to (10, 5) m under gravity g = 9.80665 m/s²; the control is the
angle θ of the wire from the downward vertical: ẋ = v sin θ, ẏ = −v cos θ, v̇ = g cos θ, v(0) = 0. Minimise the
time t_f. dymos's published optimum: t_f = 1.8016 s (the cycloid's).

Written on the normalised horizon τ = t/t_f ∈ [0, 1] with p = (t_f,). Uses: names and units, ``physical_time``
(plots in seconds), the final position as ``boundary_constraints`` (v(t_f) is free), flat shapes
(``Conventions``: ``objective_mayer`` receives ``params[0]``; bounds and guesses without xdot).
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..protocol.extensions import Conventions
from ..transcription.schemes import Radau
from .registry import Example

G = 9.80665
START, GOAL = np.array([0.0, 10.0]), np.array([10.0, 5.0])


class Brachistochrone:
    """States (x, y [m], v [m/s]); control θ [rad] ∈ [0, π]; parameter t_f [s] ∈ [0.5, 10] (guess 2); T elements."""

    def __init__(self, T: int = 20) -> None:
        self.T = int(T)

    def get_conventions(self):
        return Conventions(flat_mayer=True, without_xdot=True)

    def get_variable_names(self):
        return {"x": ["x", "y", "v"], "u": ["θ"], "p": ["t_f"]}

    def get_variable_units(self):
        return {"x": ["m", "m", "m/s"], "u": ["rad"], "p": ["s"]}

    def get_info(self):
        return 3, 0, 1, 1, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-20.0, -20.0, 0.0, 0.0]), np.array([20.0, 20.0, 50.0, np.pi])

    def initialpoint(self, t):
        s = t / self.T
        return np.array([*(START + s * (GOAL - START)), 9.9 * s]), [], np.array([np.pi / 2])

    def initialcondition(self):
        return np.array([*START, 0.0])

    def bounds_params(self):
        return np.array([0.5]), np.array([10.0])

    def initialpoint_params(self):
        return np.array([2.0])

    def boundary_constraints(self, x0, xf, params):
        return [xf[0], xf[1]]

    def bounds_boundary_constraints(self):
        return GOAL.copy(), GOAL.copy()

    def physical_time(self, t, params):
        return t * params[0]

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def objective_mayer(self, x0, xf, params):
        return params[0]

    def constraint(self, c, t, x, xdot, y, u, params):
        tf = params[0][0]
        c[0] = -xdot[0] + tf * x[2] * np.sin(u[0])
        c[1] = -xdot[1] - tf * x[2] * np.cos(u[0])
        c[2] = -xdot[2] + tf * G * np.cos(u[0])


EXAMPLES = [
    Example(
        name="brachistochrone",
        description="Brachistochrone (dymos gallery): minimum time from (0, 10) to (10, 5) m; t_f = 1.8016 s.",
        factory=Brachistochrone,
        scheme=Radau(3),
        coarse=MappingProxyType({"T": 10}),
    ),
]
