"""The paper's choice (v): complementarity products added to the objective, no rows.

    J  +=  weight * sum_t h_t sum_k w_k sum_i g1_{t,k,i} * g2_{t,k,i}

with the scheme's quadrature weights w_k, so the penalty is the integral of the summed products (the original uses
h_t without w_k, quirk 7, which only matters for K > 1). ``weight`` is an NLP parameter: it is the number given
here, in force at every evaluation (the original froze 1/compleps, or 10 with compladapt, at construction: quirk 6).
With ``linked=BarrierLinked(...)`` the weight is ``1/delta`` with delta following IPOPT's mu (``delta.py``), as the
original's ``autodiff=0`` path recomputed it at every evaluation; the NLP parameter is then delta.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._validate import is_finite_real
from ..errors import IncompatibleOptionsError
from ..nlp.problem import NLP, build_nlp
from ..transcription.assemble import Transcription
from .base import OneRunHistory, Reformulation, pair_gaps
from .delta import BarrierLinked
from .relaxation import MakeSolver, Run


def penalty_term(tr: Transcription, weight: ca.SX, original: bool = False) -> ca.SX:
    """``weight * sum_t h_t sum_k w_k sum_i P`` (``original``: w_k replaced by 1)."""
    K = tr.scheme.degree
    gaps = pair_gaps(tr)
    per_point = ca.sum1(gaps.g1 * gaps.g2)  # (1, K*T): point fastest, then element
    h = np.diff(np.asarray(tr.spec.times, dtype=float))
    w = np.ones(K) if original else np.asarray(tr.scheme.coefficients.w, dtype=float)
    quadrature = (h[:, None] * w[None, :]).reshape(-1)
    return weight * ca.mtimes(per_point, ca.DM(quadrature))


@dataclass(frozen=True)
class Penalty(Reformulation):
    """Choice (v): ``weight * integral of sum_i g1_i g2_i`` added to the objective; no complementarity rows.

    ``weight`` > 0 (default 1e3): exact for large enough weights at well-behaved solutions (the products go to zero),
    otherwise a trade-off between objective and complementarity; ``complementarity_tol`` then decides the status.
    ``original=True`` drops the quadrature weights w_k (quirk 7). To reproduce the original's frozen weights
    (quirk 6) pass them: ``Penalty(weight=1 / compleps)`` (compladapt 0) or ``Penalty(weight=10.0)`` (compladapt 1).
    ``linked=BarrierLinked(...)``: weight ``1/delta`` with delta following mu (``weight`` is then unused).
    """

    weight: float = 1e3
    original: bool = False
    linked: BarrierLinked | None = None

    def __post_init__(self) -> None:
        w = self.weight
        if not is_finite_real(w) or w <= 0:
            raise IncompatibleOptionsError(f"Penalty(weight=...) must be a finite number > 0; got {w!r}")
        object.__setattr__(self, "weight", float(w))
        if self.linked is not None and not isinstance(self.linked, BarrierLinked):
            raise IncompatibleOptionsError(f"Penalty(linked=...) must be None or BarrierLinked(); got {self.linked!r}")

    def build(self, tr: Transcription) -> NLP:
        if self.linked is not None:
            q = ca.SX.sym("delta")
            return build_nlp(tr, objective=penalty_term(tr, 1.0 / q, self.original), q=q,
                             q_value=np.array([self.linked.first]))
        q = ca.SX.sym("weight")
        return build_nlp(tr, objective=penalty_term(tr, q, self.original), q=q, q_value=np.array([self.weight]))

    def run(self, nlp: NLP, make_solver: MakeSolver, z0=None, lam_z0=None, lam_g0=None, tol: float = 1e-6) -> Run:
        if self.linked is not None:
            from .barrier import barrier_linked_run

            results, history = barrier_linked_run(nlp, make_solver, self.linked, z0=z0, lam_z0=lam_z0, lam_g0=lam_g0)
            return results, {**history, "weight": 1.0 / history["delta"]}
        # IPOPT relaxes bounds by 1e-8 by default; a gap slightly below zero would *lower* a heavily weighted
        # penalty below the true optimum (BENCHMARKS.md, "Numbers behind the code's choices"), so bounds stay exact.
        solver = make_solver(defaults={"bound_relax_factor": 0.0})
        result = solver.solve(z0=z0, q=np.array([self.weight]), lam_z0=lam_z0, lam_g0=lam_g0)
        return [result], OneRunHistory(result, "weight", self.weight)
