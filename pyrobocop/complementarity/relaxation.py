"""Relaxed complementarity rows: the paper's choices (i)-(iv).

With the gaps ``g1, g2 >= 0`` of every pair i at every collocation point k of element t (``base.pair_gaps``) and the
products ``P = g1 * g2``:

* ``PerPair(delta)``     (3a): ``P_{t,k,i} <= delta`` for every pair and point: n_cc rows per point.
* ``PerElement(delta)``  (3b): ``sum_k sum_i P_{t,k,i} <= K * n_cc * delta``: one row per element. delta is the mean
  budget per product, so both forms allow the same total relaxation; each single product may reach K*n_cc*delta.

``delta`` is a number (choices i, ii: fixed, an NLP parameter so a homotopy changes it without rebuilding) or
``BarrierLinked()`` (choices iii, iv: delta follows IPOPT's mu inside one run, see ``delta.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..nlp.problem import NLP, build_nlp
from ..transcription.assemble import Transcription
from ..transcription.blocks import RowBlock, point_rows
from .barrier import barrier_linked_run
from .base import BLOCK, MakeSolver, OneRunHistory, Reformulation, Run, pair_gaps
from .base import relaxation_excess as relaxation_excess
from .delta import BarrierLinked, check_delta


def relaxation_block(tr: Transcription, delta: ca.SX, per_element: bool, original: bool = False) -> RowBlock:
    """The rows ``P - delta <= 0`` (per pair and point) or ``sum P - scale * delta <= 0`` (per element)."""
    spec, K, T = tr.spec, tr.scheme.degree, tr.spec.T
    gaps = pair_gaps(tr)
    P = gaps.g1 * gaps.g2  # (n_cc, K*T): point fastest, then element
    if not per_element:
        return point_rows(BLOCK, ca.vec(P) - delta, spec.n_cc, K, T, lb=-np.inf, ub=0.0,
                          row_name=spec.pairs.label)
    # The original subtracts n_cc*delta per pair and point (sum <= K n_cc^2 delta, quirk 5); pyrobocop: K n_cc.
    scale = K * spec.n_cc * (spec.n_cc if original else 1)
    total = ca.sum1(ca.reshape(P, spec.n_cc * K, T)).T  # (T, 1)
    return point_rows(BLOCK, total - scale * delta, 1, 1, T, lb=-np.inf, ub=0.0,
                      row_name=lambda _: f"sum over {spec.n_cc} pair(s) x {K} point(s)", per_element=True)


def fixed_run(nlp: NLP, make_solver: MakeSolver, delta: float, z0=None, lam_z0=None, lam_g0=None,
              overrides: dict[str, Any] | None = None) -> Run:
    """One IPOPT run with delta fixed at ``delta`` (the NLP parameter q)."""
    result = make_solver(overrides).solve(z0=z0, q=np.array([delta]), lam_z0=lam_z0, lam_g0=lam_g0)
    return [result], OneRunHistory(result, "delta", delta)


@dataclass(frozen=True)
class _Relaxation(Reformulation):
    delta: float | BarrierLinked = 1e-4
    original: bool = False

    per_element = False

    def __post_init__(self) -> None:
        object.__setattr__(self, "delta", check_delta(type(self).__name__, self.delta))

    def build(self, tr: Transcription) -> NLP:
        q = ca.SX.sym("delta")
        first = self.delta.first if isinstance(self.delta, BarrierLinked) else self.delta
        block = relaxation_block(tr, q, self.per_element, self.original)
        return build_nlp(tr, blocks=(block,), q=q, q_value=np.array([first]))

    def run(self, nlp: NLP, make_solver: MakeSolver, z0=None, lam_z0=None, lam_g0=None, tol: float = 1e-6) -> Run:
        if isinstance(self.delta, BarrierLinked):
            return barrier_linked_run(nlp, make_solver, self.delta, z0=z0, lam_z0=lam_z0, lam_g0=lam_g0)
        return fixed_run(nlp, make_solver, self.delta, z0=z0, lam_z0=lam_z0, lam_g0=lam_g0)


@dataclass(frozen=True)
class PerPair(_Relaxation):
    """Paper (3a): ``g1 * g2 <= delta`` for every pair at every collocation point (n_cc rows per point).

    ``delta``: a number >= 0 (choice i, default 1e-4) or ``BarrierLinked()`` (choice iii). The relaxed solution has
    products up to delta; a fixed delta above ``complementarity_tol`` can therefore end as COMPLEMENTARITY_VIOLATED.
    ``original`` changes nothing in the rows (kept for symmetry with ``PerElement``); like every ``original=True``
    reformulation it is ignored with a warning for a problem without pairs, as the original ignored its options.
    """


@dataclass(frozen=True)
class PerElement(_Relaxation):
    """Paper (3b): ``sum_k sum_i g1 * g2 <= K * n_cc * delta`` per element (one row per element).

    ``delta``: a number >= 0 (choice ii, default 1e-4) or ``BarrierLinked()`` (choice iv).
    ``original=True`` reproduces the original's scaling ``K * n_cc**2 * delta`` (quirk 5).
    """

    per_element = True
