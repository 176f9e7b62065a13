"""nosnoc's sliding-mode OCP (Nurkanović et al.): two switching surfaces, sliding on each and on their crossing.

States ``(x1, x2, v1, v2)``, controls ``(u1, u2)`` in [-10, 10], on [0, 4] from ``(2π/3, π/3, 0, 0)`` to
``x1 = -π/6, x2 = -π/4``; minimise ``∫ v1² + v2²``. Two layers, each a Filippov system of its own switching
function: ``x1' = v1 - sign(c1)``, ``x2' = v2 - sign(c2)``, ``c1 = x1 + 0.15 x2²``, ``c2 = x2 - 0.05 x1³``, and
``v' = 2 u`` (nosnoc sums the layers' right-hand sides, both of which carry ``u``). Here the layers are written
as one system with the four sign vectors of ``(c1, c2)``: a mode's right-hand side is the sum of its layers' modes,
and on the surfaces Filippov's convex combination is the same. The controls are held constant over
``controls_per_interval`` elements (6 intervals, nosnoc's stages).

``miss(u)`` measures the computed controls in an accurate simulation: the 6 control values (one per interval) are
applied to the system with ``sign`` smoothed as ``tanh(c / eps)`` (eps = 1e-7: on a surface the smoothed system
slides within O(eps) of Filippov's sliding mode), integrated by SciPy's stiff Radau IIA at rtol 1e-12, and the
distance of ``(x1, x2)(4)`` from the target is returned. ``miss`` changes by under 1e-6 from eps = 1e-6 to 1e-8
on the solutions of both pyrobocop and nosnoc.
"""

from __future__ import annotations

import numpy as np

from ..filippov import FilippovProblem, FilippovSystem

A, B = 0.15, -0.05
X0 = np.array([2 * np.pi / 3, np.pi / 3, 0.0, 0.0])
TARGET = np.array([-np.pi / 6, -np.pi / 4])
HORIZON = 4.0
INTERVALS = 6
U_MAX = 10.0


def _modes(x, u):
    # sign vectors in itertools.product((-1, 1), repeat=2) order, the FilippovSystem default
    return [[-s1 + x[2], -s2 + x[3], 2 * u[0], 2 * u[1]] for s1 in (-1, 1) for s2 in (-1, 1)]


SYSTEM = FilippovSystem(modes=_modes, switching=lambda x: [x[0] + A * x[1] ** 2, x[1] + B * x[0] ** 3], n_x=4,
                        n_u=2, n_c=2)


def sliding_mode_ocp(elements_per_interval: int = 6, formulation: str = "stewart") -> FilippovProblem:
    """The OCP with ``INTERVALS`` control intervals of ``elements_per_interval`` elements each."""
    inf = np.inf
    return FilippovProblem(SYSTEM, x0=X0, horizon=HORIZON, elements=INTERVALS * elements_per_interval,
                           formulation=formulation, objective=lambda x, u: x[2] ** 2 + x[3] ** 2,
                           u_bounds=(np.full(2, -U_MAX), np.full(2, U_MAX)),
                           final_bounds=(np.r_[TARGET, -inf, -inf], np.r_[TARGET, inf, inf]),
                           controls_per_interval=elements_per_interval)


def simulate(controls, eps: float = 1e-7) -> np.ndarray:
    """The state at ``HORIZON`` under ``controls`` ((INTERVALS, 2): one value per interval), sign smoothed by
    ``tanh(c / eps)``, SciPy's Radau at rtol 1e-12."""
    from scipy.integrate import solve_ivp

    u = np.asarray(controls, dtype=float).reshape(INTERVALS, 2)
    x = X0.copy()
    dt = HORIZON / INTERVALS
    for k in range(INTERVALS):
        uk = u[k]

        def rhs(t, x, uk=uk):
            c1, c2 = x[0] + A * x[1] ** 2, x[1] + B * x[0] ** 3
            return [x[2] - np.tanh(c1 / eps), x[3] - np.tanh(c2 / eps), 2 * uk[0], 2 * uk[1]]

        def jac(t, x):
            c1, c2 = x[0] + A * x[1] ** 2, x[1] + B * x[0] ** 3
            d1, d2 = (1 - np.tanh(c1 / eps) ** 2) / eps, (1 - np.tanh(c2 / eps) ** 2) / eps
            return [[-d1, -2 * A * x[1] * d1, 1, 0], [-3 * B * x[0] ** 2 * d2, -d2, 0, 1], [0] * 4, [0] * 4]

        out = solve_ivp(rhs, (k * dt, (k + 1) * dt), x, method="Radau", jac=jac, rtol=1e-12, atol=1e-13)
        if not out.success:
            raise RuntimeError(f"sliding_mode.simulate: interval {k}: {out.message}")
        x = out.y[:, -1]
    return x


def interval_controls(solution) -> np.ndarray:
    """The (INTERVALS, 2) control values of a pyrobocop ``Solution`` of ``sliding_mode_ocp`` (the first point of
    each interval's first element: the controls are constant over the interval)."""
    u = np.asarray(solution.u, dtype=float)
    per = u.shape[0] // INTERVALS
    return u[::per, 0, :]


def miss(controls, eps: float = 1e-7) -> float:
    """|(x1, x2)(HORIZON) - TARGET| in the accurate simulation of ``controls`` ((INTERVALS, 2))."""
    return float(np.linalg.norm(simulate(controls, eps)[:2] - TARGET))


__all__ = ["HORIZON", "INTERVALS", "SYSTEM", "TARGET", "X0", "interval_controls", "miss", "simulate",
           "sliding_mode_ocp"]
