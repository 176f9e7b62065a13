"""The Goddard rocket as stated in the COPS benchmark set (problem 10), written with the optional methods.

Maximise the final altitude of a vertically ascending rocket (dimensionless units: h0 = m0 = g0 = 1):
ḣ = v, v̇ = (T − D(h, v))/m − g(h), ṁ = −T/c with drag D = D_c v² exp(−h_c (h − h0)/h0), D_c = ½ v_c m0/g0,
gravity g = g0 (h0/h)², c = ½ √(g0 h0), thrust T ∈ [0, T_max], T_max = 3.5 g0 m0, h_c = 500, v_c = 620,
m_c = 0.6. From rest at h = 1, m = 1 until the fuel is spent, m(t_f) = m_c m0; t_f free. COPS's published
optimum: h(t_f) = 1.0128.

Written on τ = t/t_f ∈ [0, 1], p = (t_f,). Uses: names and units, ``physical_time``, flat shapes (``Conventions``),
and the final mass through ``boundary_constraints``. The thrust has a singular arc; Radau(3) with 100 elements
gives h(t_f) = 1.01284.
"""

from __future__ import annotations

from types import MappingProxyType

import numpy as np

from ..protocol.extensions import Conventions
from ..transcription.schemes import Radau
from .registry import Example

H0 = M0 = G0 = 1.0
T_C, H_C, V_C, M_C = 3.5, 500.0, 620.0, 0.6
C = 0.5 * np.sqrt(G0 * H0)
D_C = 0.5 * V_C * M0 / G0
T_MAX = T_C * G0 * M0
M_F = M_C * M0


class GoddardRocket:
    """States (h, v, m), control thrust T, parameter t_f ∈ [0.01, 1] (guess 0.2); T elements (dimensionless)."""

    def __init__(self, T: int = 100) -> None:
        self.T = int(T)

    def get_conventions(self):
        return Conventions(flat_mayer=True, without_xdot=True)

    def get_variable_names(self):
        return {"x": ["h", "v", "m"], "u": ["thrust"], "p": ["t_f"]}

    def get_variable_units(self):
        return {"x": ["h0", "√(g0 h0)", "m0"], "u": ["m0 g0"], "p": ["√(h0/g0)"]}

    def get_info(self):
        return 3, 0, 1, 1, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([H0, 0.0, M_F, 0.0]), np.array([np.inf, np.inf, M0, T_MAX])

    def initialpoint(self, t):
        s = t / self.T
        return np.array([H0, s * (1 - s), M0 + s * (M_F - M0)]), [], np.array([T_MAX / 2])

    def initialcondition(self):
        return np.array([H0, 0.0, M0])

    def bounds_params(self):
        return np.array([0.01]), np.array([1.0])

    def initialpoint_params(self):
        return np.array([0.2])

    def boundary_constraints(self, x0, xf, params):
        return [xf[2]]  # all fuel burnt

    def bounds_boundary_constraints(self):
        return [M_F], [M_F]

    def physical_time(self, t, params):
        return t * params[0]

    def objective(self, t, x, xdot, y, u, params):
        return 0.0

    def objective_mayer(self, x0, xf, params):
        return -xf[0]

    def constraint(self, c, t, x, xdot, y, u, params):
        tf = params[0][0]
        h, v, m = x
        drag = D_C * v**2 * np.exp(-H_C * (h - H0) / H0)
        gravity = G0 * (H0 / h) ** 2
        c[0] = -xdot[0] + tf * v
        c[1] = -xdot[1] + tf * ((u[0] - drag) / m - gravity)
        c[2] = -xdot[2] - tf * u[0] / C


EXAMPLES = [
    Example(
        name="goddard",
        description="Goddard rocket (COPS): maximise the final altitude, free final time; h(t_f) = 1.0128.",
        factory=GoddardRocket,
        scheme=Radau(3),
        coarse=MappingProxyType({"T": 30}),
    ),
]
