"""A learned model written the way the original's classes are written: numpy object arrays, one scalar operation per
element.

Three unit masses (positions q, rates v) driven by torques u, with a learned disturbance ``m(z)`` of the nine inputs
``z = (q, v, u)`` entering each acceleration with a fixed gain: ``v̇ = u − 0.2 v + g m(z)``. The model has the form of
a Gaussian-process posterior mean with a squared-exponential kernel, ``m(z) = Σ_i α_i exp(−½ Σ_j ((z_j − Z_ij) /
ℓ_j)²)`` over N training inputs Z; the weights α are those of a kernel smoother of smooth targets (how α was fitted
does not change the model's form or its cost). ``constraint`` evaluates it elementwise with numpy object arrays —
distances to every training point, the kernel, a dot product with α — about 40 N scalar operations per call, the
workload ``protocol/tape.py`` records and ``protocol/emit.py`` builds in bulk (``bench/bench_tape.py``).

The problem: from rest at the origin to rest at ``TARGET`` in ``HORIZON`` seconds, least ``∫ |u|² dt``, |u| ≤ 5.
"""

from __future__ import annotations

import numpy as np

#: final positions of the three masses
TARGET = np.array([0.5, -0.3, 0.4])
HORIZON = 3.0


def training_set(n_train: int, dim: int = 9, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inputs Z (n_train, dim) uniform in [−1, 1]^dim, length scales ℓ (dim,) and weights α (n_train,): a kernel
    smoother of the targets ``0.5 sin(2 z_0) cos(z_3) − 0.3 tanh(z_6)`` (each target divided by its row sum of the
    kernel matrix, computed in blocks of 500 rows)."""
    rng = np.random.default_rng(seed)
    Z = rng.uniform(-1.0, 1.0, (n_train, dim))
    ell = np.full(dim, 0.8)
    y = 0.5 * np.sin(2.0 * Z[:, 0]) * np.cos(Z[:, 3 % dim]) - 0.3 * np.tanh(Z[:, 6 % dim])
    a = Z / ell
    sq = (a * a).sum(1)
    rows = np.empty(n_train)
    for start in range(0, n_train, 500):
        block = a[start:start + 500]
        d2 = np.maximum(sq[start:start + 500, None] + sq[None, :] - 2.0 * block @ a.T, 0.0)
        rows[start:start + 500] = np.exp(-0.5 * d2).sum(1)
    return Z, ell, y / rows


class ElementwiseGPMasses:
    """Three masses with a learned disturbance (see the module docstring); ``n_train`` training points, T elements.

    State x = (q_0, q_1, q_2, v_0, v_1, v_2); control u (3); n_d = 6, n_u = 3, n_a = n_p = n_cc = 0.
    Rows: ``c[i] = −q̇_i + v_i``, ``c[3 + i] = −v̇_i + u_i − 0.2 v_i + gain_i m(q, v, u)``. Objective ``∫ |u|² dt``.
    Bounds: |q|, |v| ≤ 5, |u| ≤ 5. x(0) = 0; x(tf) = (TARGET, 0). Guess: zeros.
    """

    gain = np.array([1.0, 0.5, -0.5])

    def __init__(self, n_train: int = 5000, T: int = 90, seed: int = 0) -> None:
        self.T = int(T)
        self.Z, self.ell, self.alpha = training_set(n_train, seed=seed)

    def mean(self, z: np.ndarray):
        """m(z) for one input z (9,): numbers, or an object array of symbolic scalars."""
        d = (z - self.Z) / self.ell
        k = np.exp(-0.5 * np.sum(d * d, axis=1))
        return np.dot(k, self.alpha)

    def get_info(self):
        return 6, 0, 3, 0, 0, self.T, np.linspace(0.0, HORIZON, self.T + 1), 0, 0

    def bounds(self, t):
        return np.r_[np.full(6, -5.0), np.full(6, -np.inf), np.full(3, -5.0)], np.r_[np.full(6, 5.0),
                                                                                       np.full(6, np.inf),
                                                                                       np.full(3, 5.0)]

    def bounds_finaltime(self):
        final = np.r_[TARGET, np.zeros(3)]
        return final, final

    def initialpoint(self, t):
        return np.zeros(6), np.zeros(6), np.zeros(0), np.zeros(3)

    def initialcondition(self):
        return np.zeros(6)

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2 + u[2] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        m = self.mean(np.concatenate([x, u]))
        for i in range(3):
            c[i] = -xdot[i] + x[3 + i]
            c[3 + i] = -xdot[3 + i] + u[i] - 0.2 * x[3 + i] + self.gain[i] * m
