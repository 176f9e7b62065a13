"""Exact sparse derivatives assembled from per-element derivative functions.

CasADi differentiates one element symbolically (a few dozen variables), the element's Jacobian, gradient and
Lagrangian Hessian are ``map``-ped over all elements, and numeric index maps scatter them into the global sparse
matrices (summing where neighbouring elements share the boundary state or the parameters). Rows added after
transcription (complementarity, penalties, the Mayer term) are differentiated as SX expressions over z. Building
this costs milliseconds per thousand elements, where differentiating the expanded SX graph costs seconds, and the
evaluations stay in SX.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..protocol.hessian import Unsupported, recorded
from ..protocol.hessian import derivatives as tape_derivatives
from ..protocol.tape import constant_column
from ..transcription.assemble import ElementMap, ElementSplit, element_theta

if TYPE_CHECKING:  # only for annotations: ``NLP.structure`` calls this module
    from .problem import NLP


@dataclass(frozen=True, eq=False)
class StructuredNLP:
    """The oracle and derivative functions for ``casadi.nlpsol`` (options ``jac_g``, ``hess_lag``)."""

    problem: dict
    options: dict


def _scatter(n_rows: int, n_cols: int, rows: np.ndarray, cols: np.ndarray) -> tuple[ca.Sparsity, ca.DM]:
    """Sparsity of the entries (rows, cols) with duplicates merged, and the 0/1 matrix summing the given values
    into its nonzeros (CasADi's column-major nonzero order)."""
    keys = cols.astype(np.int64) * n_rows + rows
    unique, inverse = np.unique(keys, return_inverse=True)
    u_cols, u_rows = np.divmod(unique, n_rows)
    colind = np.searchsorted(u_cols, np.arange(n_cols + 1))
    sparsity = ca.Sparsity(n_rows, n_cols, colind.tolist(), u_rows.tolist())
    # sum matrix: (nnz_unique x len(keys)), column j has a single 1 in row inverse[j]
    sum_sp = ca.Sparsity(unique.size, keys.size, np.arange(keys.size + 1).tolist(), inverse.tolist())
    return sparsity, ca.DM(sum_sp, 1.0)


def _triplets(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = sp.get_triplet()
    return np.asarray(rows, dtype=np.int64), np.asarray(cols, dtype=np.int64)


def _nonzeros(M: ca.MX) -> ca.MX:
    """The nonzeros of M as a dense column, in CasADi's column-major order."""
    return ca.sparsity_cast(M, ca.Sparsity.dense(M.nnz(), 1))


@dataclass(frozen=True, eq=False)
class _MapDerivatives:
    """One element map's mapped Jacobian and Hessian functions and the positions of their entries in g and z."""

    em: ElementMap
    jac: ca.Function  # (V, theta) -> (rows, Jacobian nonzeros), mapped
    hess: ca.Function  # (V, theta, sigma, lam) -> (triu Hessian nonzeros), mapped
    flat_rows: np.ndarray  # position in g of each mapped row value (element-major), -1: not a row
    jac_rows: np.ndarray  # row in g / column in z of each mapped Jacobian nonzero
    jac_cols: np.ndarray
    hess_a: np.ndarray  # the two variables of each mapped Hessian nonzero
    hess_b: np.ndarray


# elements with more instructions than this get their Jacobian and Hessian from one forward sweep (see
# ``element_derivatives``; BENCHMARKS.md, "Numbers behind the code's choices")
ONE_SWEEP = 20_000


def element_derivatives(r: ca.SX, c: ca.SX, v: ca.SX, lam: ca.SX, sigma: ca.SX,
                        one_sweep: bool) -> tuple[ca.SX, ca.SX]:
    """The Jacobian dr/dv and the upper triangle of the Hessian of ``sigma * c + lam . r`` in v.

    ``one_sweep``: the two come from one Jacobian of ``[r; gradient]``, whose forward sweep carries the tangents
    of r once for both (separately, the Jacobian of r repeats that part of the Hessian's sweep); the same
    expressions either way, only built faster for large elements.
    """
    L = sigma * c + ca.dot(lam, r)
    if not one_sweep:
        return ca.jacobian(r, v), ca.triu(ca.hessian(L, v)[0])
    JH = ca.jacobian(ca.vertcat(r, ca.gradient(L, v)), v)
    n_r = int(r.shape[0])
    return JH[:n_r, :], ca.triu(JH[n_r:, :])


def _full(upper: ca.SX) -> ca.SX:
    """The symmetric matrix of an upper triangle."""
    return upper + upper.T - ca.diag(ca.diag(upper))


def split_derivatives(split: ElementSplit, lam: ca.SX, sigma: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX] | None:
    """The element's rows, their Jacobian in v and the upper triangle of the Hessian of ``sigma * cost + lam .
    rows``, from its points' tapes (``protocol/hessian.py``) and the chain rule through the collocation; None
    where the collocation is not linear in the points' outputs with coefficients free of v and those outputs, or
    not affine from v to the points' inputs (FESD: h is a variable), or a tape has an operation without a rule.

    With f_k point k's outputs at w_k = A_k v + b_k: rows = G(v, f), L = sigma * cost + lam . rows, mu_k = dL/df_k,
    J = dG/dv + sum_k dG/df_k J_k A_k and H = d2L/dv2 + sum_k A_k^T H_k(mu_k) A_k, exactly (the conditions above
    make the other terms of the chain rule zero)."""
    v = split.v
    f_all = ca.vertcat(*split.f)
    L = sigma * split.cost + ca.dot(lam, split.rows)
    free = ca.vertcat(v, f_all)
    jac, hess = ca.jacobian(split.rows, v), ca.hessian(L, v)[0]
    if ca.depends_on(ca.vertcat(ca.vec(jac), ca.vec(hess)), f_all):
        return None
    values = []
    for f_k, w_k, point in zip(split.f, split.w, split.points):
        mu = ca.gradient(L, f_k)
        B_k, A_k = ca.jacobian(split.rows, f_k), ca.jacobian(w_k, v)
        if ca.depends_on(ca.vertcat(mu, ca.vec(B_k)), free) or ca.depends_on(A_k, v):
            return None
        tape, constants = recorded(point)
        if tape.n_inputs != w_k.shape[0]:  # runtime values are not on the tape's inputs
            return None
        try:
            d = tape_derivatives(tape.schedule, tape.outputs, w_k, constant_column(constants), mu)
        except Unsupported:
            return None
        values.append(d.values)
        jac = jac + ca.mtimes(ca.mtimes(B_k, d.jacobian), A_k)
        hess = hess + ca.mtimes(ca.mtimes(A_k.T, _full(d.hessian)), A_k)
    # the rows themselves: the collocation of the points' outputs (the substitution walks only the collocation)
    return ca.substitute(split.rows, f_all, ca.vertcat(*values)), jac, ca.triu(hess)


def _map_derivatives(em: ElementMap) -> _MapDerivatives:
    v_sym, th_sym = em.rows.sx_in(0), em.rows.sx_in(1)
    one_sweep = em.rows.n_instructions() + em.cost.n_instructions() > ONE_SWEEP
    split = em.split() if one_sweep and em.split is not None else None
    derived = None
    if split is not None:
        v_sym, th_sym = split.v, split.theta
        lam_e, sigma = ca.SX.sym("lam", split.rows.shape[0]), ca.SX.sym("sigma")
        derived = split_derivatives(split, lam_e, sigma)
    if derived is not None:
        r_sym, J_e, H_e = derived
    else:
        r_sym, c_sym = em.rows(v_sym, th_sym), em.cost(v_sym, th_sym)
        lam_e, sigma = ca.SX.sym("lam", r_sym.shape[0]), ca.SX.sym("sigma")
        J_e, H_e = element_derivatives(r_sym, c_sym, v_sym, lam_e, sigma, one_sweep)
    jr, jc = _triplets(J_e.sparsity())
    hr, hc = _triplets(H_e.sparsity())
    return _MapDerivatives(
        em=em, jac=em.map(ca.Function("element_jac", [v_sym, th_sym], [r_sym, J_e])),
        hess=em.map(ca.Function("element_hess", [v_sym, th_sym, sigma, lam_e], [H_e])),
        flat_rows=em.row_index.T.reshape(-1), jac_rows=em.row_index[jr, :].T.reshape(-1),
        jac_cols=em.var_index[jc, :].T.reshape(-1), hess_a=em.var_index[hr, :].T.reshape(-1),
        hess_b=em.var_index[hc, :].T.reshape(-1))


def structured(nlp: NLP) -> StructuredNLP | None:
    """The structured derivatives of ``nlp``, or None when its transcription has no element maps.

    f and g themselves stay the expanded SX expressions (the fastest to evaluate), and CasADi builds the gradient
    of f from them; the Jacobian of g and the Hessian of the Lagrangian come from the element maps (one per group
    of elements sharing an element function, see ``transcription/grouping.py``).
    """
    tr = nlp.transcription
    if not tr.element_maps:
        return None
    n, T = tr.layout.n, tr.spec.T
    m = int(nlp.g.shape[0])
    m_elem = sum(len(b) for b in tr.blocks)
    parts = [_map_derivatives(em) for em in tr.element_maps]

    # the rest: rows added after transcription and objective terms outside the elements (not nlp.f minus the
    # element costs: CasADi does not cancel the two sums, and the whole objective would be differentiated again)
    z_sx, q_sx = nlp.z, nlp.q
    rest_blocks = nlp.blocks[len(tr.blocks):]
    g_rest = ca.vertcat(*[b.expr for b in rest_blocks]) if rest_blocks else ca.SX(0, 1)
    f_rest = ca.SX(tr.mayer) + nlp.extra_objective
    lam_rest, sigma_r = ca.SX.sym("lam_rest", g_rest.shape[0]), ca.SX.sym("sigma")
    rest_jac = ca.Function("rest_jac", [z_sx, q_sx], [g_rest, ca.jacobian(g_rest, z_sx)])
    rest_hess = ca.Function("rest_hess", [z_sx, q_sx, sigma_r, lam_rest],
                            [ca.triu(ca.hessian(sigma_r * f_rest + ca.dot(lam_rest, g_rest), z_sx)[0])])

    # index maps over all groups (their mapped values concatenated in group order): element rows -> g, element
    # Jacobian nonzeros -> a permutation of the global ones (rows of different elements never coincide), element
    # Hessian nonzeros -> summed where elements share variables
    flat_rows = np.concatenate([d.flat_rows for d in parts])
    keep_rows = flat_rows >= 0
    g_take = np.empty(m_elem, dtype=np.int64)
    g_take[flat_rows[keep_rows]] = np.flatnonzero(keep_rows)
    grow = np.concatenate([d.jac_rows for d in parts])
    gcol = np.concatenate([d.jac_cols for d in parts])
    keep = grow >= 0
    j_sp, _ = _scatter(m_elem, n, grow[keep], gcol[keep])
    j_pick = np.flatnonzero(keep)
    j_perm = j_pick[np.argsort(gcol[keep].astype(np.int64) * m_elem + grow[keep], kind="stable")]
    a = np.concatenate([d.hess_a for d in parts])
    b = np.concatenate([d.hess_b for d in parts])
    h_sp, h_sum = _scatter(n, n, np.minimum(a, b), np.maximum(a, b))

    z = ca.MX.sym("z", n)
    q = ca.MX.sym("q", q_sx.shape[0])
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", m)
    layout = tr.layout
    E = ca.reshape(z[tr.spec.n_d: tr.spec.n_d + T * layout.n_e], layout.n_e, T)
    p = z[n - tr.spec.n_p:]
    V = ca.vertcat(ca.horzcat(z[: tr.spec.n_d], E[layout.parts["B"], :])[:, :-1], E, ca.repmat(p, 1, T))
    lam_ext = ca.vertcat(lam_g, 0)  # index m -> the appended zero (xdot entries that are not rows)
    R_parts, J_parts, H_parts = [], [], []
    for d in parts:
        em = d.em
        V_g = V if em.elements.size == T else V[:, em.elements.tolist()]
        theta = element_theta(tr.runtime, em, q[nlp.n_strategy_q:q.shape[0]])
        R_j, J_all = d.jac(V_g, theta)
        R_parts.append(ca.vec(R_j))
        J_parts.append(_nonzeros(J_all))
        lam_pick = np.where(d.flat_rows >= 0, d.flat_rows, m)
        lam_e_all = ca.reshape(lam_ext[lam_pick.tolist()], em.row_index.shape[0], em.elements.size)
        H_parts.append(_nonzeros(d.hess(V_g, theta, lam_f, lam_e_all)))
    g_r, jac_r = rest_jac(z, q)
    J_elem = ca.MX(j_sp, ca.vertcat(*J_parts)[j_perm.tolist()]) if j_pick.size else ca.MX(m_elem, n)
    g_j = ca.vertcat(ca.vertcat(*R_parts)[g_take.tolist()], g_r)
    hess = ca.MX(h_sp, ca.mtimes(h_sum, ca.vertcat(*H_parts))) + rest_hess(z, q, lam_f, lam_g[m_elem:])

    names_in = ["x", "p"]
    jac_g = ca.Function("nlp_jac_g", [z, q], [g_j, ca.vertcat(J_elem, jac_r)], names_in, ["g", "jac_g_x"])
    hess_lag = ca.Function("nlp_hess_l", [z, q, lam_f, lam_g], [ca.triu(hess)],
                           names_in + ["lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    # nlp_grad serves only calc_lam_x / calc_lam_p (unused: IPOPT returns the multipliers) and would differentiate
    # the whole expanded graph, so it is not built
    return StructuredNLP(problem={"x": z_sx, "p": q_sx, "f": nlp.f, "g": nlp.g},
                         options={"jac_g": jac_g, "hess_lag": hess_lag, "no_nlp_grad": True, "calc_lam_p": False})
