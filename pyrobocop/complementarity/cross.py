"""The rows that make finite elements detect switches (FESD, ``transcription/fesd.py``), added to a reformulation's NLP.

With the pairs' gaps ``g1, g2`` at point k of element t (``base.pair_gaps``):

* **interval lengths**: the lengths of the elements of each interval sum to its nominal length;
* **cross-complementarity**: ``g1_{t,k} * (sum_j g2_{t,j} + g2_{t-1,K}) <= (K + 1) * delta`` for every pair and
  point (and, with ``boundary="first"``/``"both"``, ``g2_{t,k} * g1_{t-1,K} <= delta``): a pair keeps one active side
  over a whole element, and where it changes side, at a boundary, the boundary point is biactive, which puts the
  switch exactly there. ``delta`` is the reformulation's own relaxation (the NLP parameter q[0]), so a homotopy
  tightens these rows with its own;
* **step equilibration**: with ``eta_{t,i} = sum_k g1_{t-1,k,i} sum_k g1_{t,k,i} + sum_k g2_{t-1,k,i} sum_k
  g2_{t,k,i}`` (zero exactly when pair i changes side between elements t-1 and t) and the switch indicator
  ``nu_t = prod_i eta_{t,i} / (1 + eta_{t,i})`` (in [0, 1)), the lengths of neighbouring elements of one interval
  are made equal where nothing switches (``FESD.equilibration``).
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np

from ..errors import IncompatibleOptionsError
from ..nlp.problem import NLP
from ..transcription.assemble import Transcription
from ..transcription.blocks import RowBlock, point_rows
from ..transcription.fesd import FESD
from .base import pair_gaps

#: Names of the blocks FESD adds (violation reports, ``relaxation_excess``).
CROSS, BOUNDARY, LENGTHS, EQUILIBRATION = ("fesd cross-complementarity", "fesd boundary complementarity",
                                          "fesd interval length", "fesd step equilibration")


#: The relaxation below which the equilibration weight is (nearly) ``FESD.rho``: ``rho * d / (d + delta)``.
EQUILIBRATION_DELTA = 1e-4


def boundary_side(fesd: FESD, user: object) -> str:
    """``FESD.boundary`` with ``"auto"`` resolved from the problem's ``fesd_boundary`` attribute."""
    if fesd.boundary != "auto":
        return fesd.boundary
    side = getattr(user, "fesd_boundary", "both")
    if side not in ("first", "second", "both"):
        raise IncompatibleOptionsError(
            f"{type(user).__name__}.fesd_boundary = {side!r}: expected 'first', 'second' or 'both'")
    return side


def initial_gaps(user: object, n_cc: int) -> np.ndarray | None:
    """The second gaps (n_cc) at the initial state when the problem states them (``fesd_initial_gaps()``, as the
    Filippov problems do): the first element is then complemented with them as the later ones are with their
    previous element's last point (without it the first element may slide spuriously). None otherwise."""
    method = getattr(user, "fesd_initial_gaps", None)
    if method is None:
        return None
    value = np.asarray(method(), dtype=float).reshape(-1)
    if value.shape != (n_cc,) or not np.all(np.isfinite(value)) or np.any(value < 0):
        raise IncompatibleOptionsError(
            f"{type(user).__name__}.fesd_initial_gaps() returned {value.tolist()}; expected {n_cc} finite values >= 0")
    return value


@dataclasses.dataclass(frozen=True, eq=False)
class CrossTerms:
    """The symbolic FESD complementarity terms of a transcription: ``inner`` (n_cc, K*T) the rows
    ``g1_{t,k} * (sum_j g2_{t,j} + g2_{t-1,K})``, ``outer`` (n_cc, K*(T-1)) ``g2_{t,k} * g1_{t-1,K}`` (t >= 1; empty
    unless the first gap is complemented at the boundary), ``nu`` (T-1,) the switch indicators of the boundaries
    1..T-1."""

    inner: ca.SX
    outer: ca.SX
    nu: ca.SX


def cross_terms(tr: Transcription, side: str) -> CrossTerms:
    spec, K, T = tr.spec, tr.scheme.degree, tr.spec.T
    start = initial_gaps(spec.user, spec.n_cc)
    gaps = pair_gaps(tr)
    n = spec.n_cc
    G1, G2 = (ca.reshape(g, n * K, T) for g in (gaps.g1, gaps.g2))  # column t: (pair, point) of element t

    def element(G, t):  # (n, K) of element t
        return ca.reshape(G[:, t], n, K)

    inner, outer, nu = [], [], []
    zero = ca.SX.zeros(n, 1)
    start2 = zero if start is None else ca.DM(start)
    for t in range(T):
        g1, g2 = element(G1, t), element(G2, t)
        end2 = zero
        if side in ("second", "both"):
            end2 = element(G2, t - 1)[:, K - 1] if t else start2
        inner.append(g1 * ca.repmat(ca.sum2(g2) + end2, 1, K))
        if t and side in ("first", "both"):
            outer.append(g2 * ca.repmat(element(G1, t - 1)[:, K - 1], 1, K))
        if t:
            eta = ca.sum2(element(G1, t - 1)) * ca.sum2(g1) + ca.sum2(element(G2, t - 1)) * ca.sum2(g2)
            indicator = 1.0
            for i in range(n):
                indicator = indicator * eta[i] / (1.0 + eta[i])
            nu.append(indicator)
    return CrossTerms(inner=ca.horzcat(*inner), outer=ca.horzcat(*outer) if outer else ca.SX(n, 0),
                      nu=ca.vertcat(*nu) if nu else ca.SX(0, 1))


def with_fesd(nlp: NLP, fesd: FESD, relaxed: bool) -> NLP:
    """``nlp`` (a reformulation's NLP of a transcription with FESD) with the FESD rows and costs; ``relaxed``: the
    reformulation's q[0] is a complementarity relaxation delta (the relaxation and homotopy reformulations)."""
    tr = nlp.transcription
    spec, K, T = tr.spec, tr.scheme.degree, tr.spec.T
    if not relaxed:
        raise IncompatibleOptionsError(
            "FESD needs a relaxation reformulation (PerPair, PerElement or Homotopy): its delta relaxes the "
            "cross-complementarity rows")
    delta = nlp.q[0]
    H = tr.variables.H
    h_nom = tr.layout.nominal_h
    control = spec.extensions.controls
    per = control.elements_per_interval if control is not None and control.piecewise_constant else None
    interval = fesd.intervals(T, per)
    blocks: list[RowBlock] = []
    starts = np.flatnonzero(np.r_[True, interval[1:] != interval[:-1]])
    sums = ca.vertcat(*[ca.sum2(H[:, np.flatnonzero(interval == i).tolist()]) for i in np.unique(interval)])
    nominal = np.array([h_nom[interval == i].sum() for i in np.unique(interval)])
    lengths = point_rows(LENGTHS, sums, 1, 1, len(nominal), lb=nominal, ub=nominal,
                         row_name=lambda _: "sum of the interval's element lengths", per_element=True)
    lengths = dataclasses.replace(lengths, element=starts)
    blocks.append(lengths)
    side = boundary_side(fesd, spec.user)
    terms = cross_terms(tr, side)
    assert spec.pairs is not None  # FESD is resolved only for problems with complementarity pairs
    label = spec.pairs.label
    blocks.append(point_rows(CROSS, ca.vec(terms.inner) - (K + 1) * delta, spec.n_cc, K, T, lb=-np.inf, ub=0.0,
                             row_name=label))
    if terms.outer.numel():
        outer = point_rows(BOUNDARY, ca.vec(terms.outer) - delta, spec.n_cc, K, T - 1, lb=-np.inf, ub=0.0,
                           row_name=label)
        blocks.append(dataclasses.replace(outer, element=outer.element + 1))
    # equilibration between neighbouring elements of one interval
    same = np.flatnonzero(interval[1:] == interval[:-1]) + 1  # boundaries t (between t-1 and t) inside an interval
    objective = 0.0
    if same.size:
        dh = ca.vertcat(*[(H[0, int(t)] - H[0, int(t) - 1]) / float(h_nom[t]) for t in same])
        nu = terms.nu[(same - 1).tolist()]
        mode = fesd.equilibration
        # the weight grows as the relaxation tightens: a loosely relaxed switch has nu > 0, where a full weight
        # would fight it (measured: restoration phases and hundreds of iterations in the early stages)
        rho = fesd.rho * EQUILIBRATION_DELTA / (EQUILIBRATION_DELTA + delta)
        if mode == "direct":
            rows = point_rows(EQUILIBRATION, ca.vertcat(nu * dh - delta, nu * dh + delta), 1, 1, 2 * same.size,
                              lb=np.r_[np.full(same.size, -np.inf), np.zeros(same.size)],
                              ub=np.r_[np.zeros(same.size), np.full(same.size, np.inf)],
                              row_name=lambda _: "switch indicator x (h_t - h_{t-1}) / h_nominal", per_element=True)
            blocks.append(dataclasses.replace(rows, element=np.r_[same, same]))
        elif mode == "l2_relaxed_scaled":
            objective = rho * ca.sum1(ca.tanh(nu / fesd.sigma) * dh ** 2)
        elif mode == "heuristic_delta":
            objective = rho * ca.sumsqr(dh)
    if fesd.equilibration == "heuristic_mean":
        rho = fesd.rho * EQUILIBRATION_DELTA / (EQUILIBRATION_DELTA + delta)
        objective = rho * ca.sumsqr((H - ca.DM(h_nom).T) / ca.DM(h_nom).T)
    return dataclasses.replace(nlp, f=nlp.f + objective, blocks=nlp.blocks + tuple(blocks),
                               extra_objective=nlp.extra_objective + objective,
                               cross=ca.vertcat(ca.vec(terms.inner), ca.vec(terms.outer)))
