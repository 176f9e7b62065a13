"""Polishing a relaxed solution on its identified active sets: complementarity to the accuracy asked for.

A relaxed solve ends with products of the order of its last delta (and IPOPT's ``constr_viol_tol`` on top), so a
``complementarity_tol`` below that cannot be reached by relaxing further without ill-conditioning. Instead the
active side of every pair is read from the relaxed solution — at every point the smaller gap; with FESD
(``cross.py``) one side per pair and element (the smaller sum of gaps over the element's points), and the other
gap of the previous element's last point where the side changes — and fixed at its bound. The remaining NLP is
smooth (every product is identically zero) and IPOPT solves it to its own tolerance from the relaxed point. The
polished solve is kept only if it converges; the complementarity residual is then exactly 0 up to the fixed
variables, which IPOPT holds at their bounds.
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from .._logging import detail_level
from ..nlp.ipopt import IpoptResult
from ..nlp.problem import NLP
from .base import gap_values
from .cross import boundary_side, initial_gaps
from .options import NO_DELAYED_PIVOTS, WARM_OPTIONS
from .relaxation import MakeSolver

log = logging.getLogger(__name__)


def fixed_sides(nlp: NLP, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Masks (T, K, n_cc) of the gaps g1 and g2 to fix at their bounds, read from ``z``."""
    tr = nlp.transcription
    spec, layout = tr.spec, tr.layout
    g1, g2 = gap_values(spec, layout.unpack(z).y)
    if tr.fesd is None:
        first = g1 <= g2
        return first, ~first
    side1 = g1.sum(axis=1) <= g2.sum(axis=1)  # (T, n_cc): g1 vanishes on the element
    K = g1.shape[1]
    fix1 = np.repeat(side1[:, None, :], K, axis=1)
    fix2 = ~fix1
    side = boundary_side(tr.fesd, spec.user)
    s1, s2 = g1.sum(axis=1), g2.sum(axis=1)
    start = initial_gaps(spec.user, spec.n_cc)
    # an element's free gap is complemented with the other gap at the boundary point before it: that one is fixed
    # too where it is the smaller (a switch into the element), else the element's free gap (an element that is
    # biactive itself, as a Radau(1) element ending on a switching surface)
    for t in range(g1.shape[0]):
        for i in range(spec.n_cc):
            if not side1[t, i] and side in ("second", "both"):
                if t == 0:
                    fix1[0, :, i] |= start is not None and start[i] > 0
                elif g2[t - 1, K - 1, i] <= s1[t, i]:
                    fix2[t - 1, K - 1, i] = True
                else:
                    fix1[t, :, i] = True
            if side1[t, i] and side in ("first", "both") and t > 0:
                if g1[t - 1, K - 1, i] <= s2[t, i]:
                    fix1[t - 1, K - 1, i] = True
                else:
                    fix2[t, :, i] = True
    return fix1, fix2


def polish(nlp: NLP, make_solver: MakeSolver, last: IpoptResult, q: np.ndarray) -> IpoptResult:
    """One warm-started IPOPT solve of ``nlp`` from ``last`` with every identified active gap fixed at its bound
    (the reformulation's parameters ``q`` as in the last solve)."""
    tr = nlp.transcription
    spec, layout = tr.spec, tr.layout
    fix1, fix2 = fixed_sides(nlp, last.z)
    index = layout.unpack(np.arange(layout.n, dtype=float)).y.astype(int)  # (T, K, n_a) positions in z
    # the smooth rest is solved to tight feasibility: the switch times follow the rows' residuals
    solver = make_solver(defaults={**WARM_OPTIONS, **NO_DELAYED_PIVOTS, "constr_viol_tol": 1e-10})
    before = solver.inputs
    lbz, ubz = before.bounds()
    lbz, ubz = lbz.copy(), ubz.copy()
    pairs = spec.pairs
    assert pairs is not None  # the polish runs only on problems with complementarity pairs
    for mask, var, bnd in ((fix1, pairs.var1, pairs.bnd1), (fix2, pairs.var2, pairs.bnd2)):
        for i in range(spec.n_cc):
            at = index[:, :, var[i]][mask[:, :, i]]
            value = (lbz if bnd[i] == 0 else ubz)[at]
            if not np.all(np.isfinite(value)):
                raise ValueError(f"pair {i}: a gap without a finite bound cannot be fixed")
            lbz[at] = ubz[at] = value
    lbz.setflags(write=False)
    ubz.setflags(write=False)
    solver.inputs = dataclasses.replace(before, lbz=lbz, ubz=ubz, x0=None)
    try:
        # the relaxed point, moved onto the fixed bounds
        result = solver.solve(z0=np.clip(last.z, lbz, ubz), q=q, lam_z0=last.lam_z, lam_g0=last.lam_g)
    finally:
        solver.inputs = before
    log.log(detail_level(), "polish on the active sets: %d gaps fixed, %d iterations (%s)",
            int(fix1.sum() + fix2.sum()), result.iterations, result.status.name)
    return result
