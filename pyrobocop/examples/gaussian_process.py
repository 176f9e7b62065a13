"""Gaussian-process regression with a squared-exponential kernel: fit on data, evaluate the mean on CasADi values.

The posterior mean at z is ``m(z) = Σ_i α_i s² exp(−½ Σ_j ((z_j − Z_ij)/ℓ_j)²)``, ``α = (K + σ² I)⁻¹ y`` over the
N training inputs Z; evaluating it costs one kernel per training point, so an element of a learned model holds
O(N) operations (the size that ``Tracing.inline_limit`` measures).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.linalg import cho_factor, cho_solve
from scipy.optimize import minimize


@dataclass(frozen=True, eq=False)
class Hyperparameters:
    """Length scales ℓ (one per input), signal std s and noise std σ."""

    lengthscales: np.ndarray
    signal: float
    noise: float


@dataclass(frozen=True, eq=False)
class GaussianProcess:
    """The posterior mean of a GP fitted to (inputs Z (N, d), targets y (N,)); ``mean`` works on floats and SX."""

    inputs: np.ndarray
    alpha: np.ndarray
    hyper: Hyperparameters

    @property
    def n_points(self) -> int:
        return int(self.inputs.shape[0])

    def mean(self, z) -> ca.SX | np.ndarray:
        """m(z) for one input z (d,) of numbers or CasADi scalars; an SX when z is symbolic."""
        scale = 1.0 / self.hyper.lengthscales
        zs = ca.vertcat(*[z[j] * scale[j] for j in range(len(scale))])
        diff = ca.DM(self.inputs * scale) - ca.repmat(zs.T, self.n_points, 1)
        k = ca.exp(-0.5 * ca.sum2(diff * diff))
        out = ca.dot(k, ca.DM(self.alpha * self.hyper.signal**2))
        return out if isinstance(out, ca.SX) else float(out)

    def mean_numeric(self, Z: np.ndarray) -> np.ndarray:
        """m at many inputs Z (M, d) at once (for accuracy checks)."""
        return _kernel(Z, self.inputs, self.hyper) @ self.alpha


def _kernel(A: np.ndarray, B: np.ndarray, hyper: Hyperparameters) -> np.ndarray:
    a, b = A / hyper.lengthscales, B / hyper.lengthscales
    out = a @ b.T  # in place from here on: one (M, N) array (200 MB at N = M = 5000)
    out *= -2.0
    out += (a * a).sum(1)[:, None]
    out += (b * b).sum(1)[None, :]
    np.maximum(out, 0.0, out=out)
    out *= -0.5
    np.exp(out, out=out)
    out *= hyper.signal**2
    return out


def fit_hyperparameters(Z: np.ndarray, y: np.ndarray, subset: int = 600, seed: int = 0) -> Hyperparameters:
    """Maximise the log marginal likelihood on a random subset of the data (L-BFGS-B over log ℓ, log s, log σ)."""
    rng = np.random.default_rng(seed)
    pick = rng.choice(Z.shape[0], size=min(subset, Z.shape[0]), replace=False)
    Zs, ys = Z[pick], y[pick]
    d = Z.shape[1]

    def unpack(w):
        return Hyperparameters(np.exp(w[:d]), float(np.exp(w[d])), float(np.exp(w[d + 1])))

    def negative_log_likelihood(w):
        h = unpack(w)
        K = _kernel(Zs, Zs, h) + (h.noise**2 + 1e-10) * np.eye(len(ys))
        try:
            c = cho_factor(K, lower=True)
        except np.linalg.LinAlgError:
            return 1e10
        return 0.5 * ys @ cho_solve(c, ys) + np.log(np.diag(c[0])).sum()

    w0 = np.concatenate([np.log(Z.std(0) + 1e-3), [np.log(y.std() + 1e-3), np.log(0.05 * y.std() + 1e-6)]])
    result = minimize(negative_log_likelihood, w0, method="L-BFGS-B")
    return unpack(result.x)


def fit(Z: np.ndarray, y: np.ndarray, hyper: Hyperparameters | None = None) -> GaussianProcess:
    """The GP posterior mean on all N points (one Cholesky factorisation of the N x N kernel matrix, in place)."""
    Z, y = np.asarray(Z, dtype=float), np.asarray(y, dtype=float)
    hyper = fit_hyperparameters(Z, y) if hyper is None else hyper
    K = _kernel(Z, Z, hyper)
    K[np.diag_indices_from(K)] += hyper.noise**2 + 1e-10
    alpha = cho_solve(cho_factor(K, lower=True, overwrite_a=True), y)
    return GaussianProcess(inputs=Z, alpha=alpha, hyper=hyper)
