"""Compare CasADi's exact Jacobian and Lagrangian Hessian with central finite differences."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..pipeline import build
from ..transcription.schemes import Scheme


@dataclass(frozen=True)
class DerivativeCheck:
    """Worst relative error of the AD Jacobian and Hessian against finite differences, with the entry's names."""

    jacobian_error: float
    jacobian_worst: str
    hessian_error: float
    hessian_worst: str
    step: float

    def ok(self, tol: float = 1e-5) -> bool:
        return self.jacobian_error <= tol and self.hessian_error <= tol

    def __str__(self) -> str:
        return (f"jacobian: max rel. error {self.jacobian_error:.2e} at {self.jacobian_worst}\n"
                f"hessian:  max rel. error {self.hessian_error:.2e} at {self.hessian_worst}")


def check_derivatives(problem: Any, scheme: Scheme | None = None, *, complementarity: Any = None,
                      step: float = 1e-6, perturbation: float = 1e-2, seed: int = 0,
                      collision: Any = None) -> DerivativeCheck:
    """Check derivatives of the transcribed NLP at the (perturbed) initial guess.

    The Jacobian of g is compared with central differences of g; the Hessian of the Lagrangian
    ``f + lam' g`` (random ``lam``) with central differences of its AD gradient. Errors are relative,
    ``|ad - fd| / max(1, |fd|)``.
    """
    nlp = build(problem, scheme, complementarity=complementarity, collision=collision).nlp
    tr = nlp.transcription
    rng = np.random.default_rng(seed)
    z0 = nlp.z0 + perturbation * rng.standard_normal(nlp.z0.size)
    lam = rng.standard_normal(nlp.g.shape[0])
    z, q = nlp.z, nlp.q
    lam_sym = ca.SX.sym("lam", nlp.g.shape[0])
    lagrangian = nlp.f + ca.dot(lam_sym, nlp.g)
    grad = ca.gradient(lagrangian, z)
    fn = ca.Function("derivs", [z, q, lam_sym],
                     [nlp.g, ca.jacobian(nlp.g, z), grad, ca.hessian(lagrangian, z)[0]])
    _, J, _, H = fn(z0, nlp.q_value, lam)
    J, H = J.full(), H.full()
    g_fn = ca.Function("g", [z, q], [nlp.g])
    grad_fn = ca.Function("grad", [z, q, lam_sym], [grad])
    J_fd = np.zeros_like(J)
    H_fd = np.zeros_like(H)
    for i in range(z0.size):
        e = np.zeros(z0.size)
        e[i] = step
        J_fd[:, i] = (np.asarray(g_fn(z0 + e, nlp.q_value)).ravel()
                      - np.asarray(g_fn(z0 - e, nlp.q_value)).ravel()) / (2 * step)
        H_fd[:, i] = (np.asarray(grad_fn(z0 + e, nlp.q_value, lam)).ravel()
                      - np.asarray(grad_fn(z0 - e, nlp.q_value, lam)).ravel()) / (2 * step)
    label = tr.layout.label

    def worst(ad: np.ndarray, fd: np.ndarray, row_name) -> tuple[float, str]:
        if ad.size == 0:
            return 0.0, "-"
        err = np.abs(ad - fd) / np.maximum(1.0, np.abs(fd))
        r, col = np.unravel_index(int(np.argmax(err)), err.shape)
        return float(err[r, col]), f"d[{row_name(r)}]/d[{label(col)}]"

    je, jw = worst(J, J_fd, nlp.row_label)
    he, hw = worst(H, H_fd, label)
    return DerivativeCheck(jacobian_error=je, jacobian_worst=jw, hessian_error=he, hessian_worst=hw, step=step)
