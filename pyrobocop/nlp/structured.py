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

import casadi as ca
import numpy as np

from .problem import NLP


@dataclass(frozen=True, eq=False)
class StructuredNLP:
    """MX oracle and derivative functions for ``casadi.nlpsol`` (options ``grad_f``, ``jac_g``, ``hess_lag``)."""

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


def structured(nlp: NLP) -> StructuredNLP | None:
    """The structured formulation of ``nlp``, or None when its transcription has no element map."""
    tr = nlp.transcription
    em = tr.element_map
    if em is None:
        return None
    n, T = tr.layout.n, tr.spec.T
    m = int(nlp.g.shape[0])
    m_elem = sum(len(b) for b in tr.blocks)
    v_sym = em.rows.sx_in(0)
    th_sym = em.rows.sx_in(1)
    r_sym = em.rows(v_sym, th_sym)
    c_sym = em.cost(v_sym, th_sym)
    n_v, n_r = v_sym.shape[0], r_sym.shape[0]
    lam_e, sigma = ca.SX.sym("lam", n_r), ca.SX.sym("sigma")
    J_e = ca.jacobian(r_sym, v_sym)
    H_e = ca.triu(ca.hessian(sigma * c_sym + ca.dot(lam_e, r_sym), v_sym)[0])
    jac_map = ca.Function("element_jac", [v_sym, th_sym], [r_sym, J_e]).map(T)
    grad_map = ca.Function("element_grad", [v_sym, th_sym], [c_sym, ca.gradient(c_sym, v_sym)]).map(T)
    hess_map = ca.Function("element_hess", [v_sym, th_sym, sigma, lam_e], [H_e]).map(T)

    # the rest: rows added after transcription and objective terms outside the elements
    z_sx, q_sx = nlp.z, nlp.q
    g_rest = ca.vertcat(*[b.expr for b in nlp.blocks[len(tr.blocks):]]) if len(nlp.blocks) > len(tr.blocks) \
        else ca.SX(0, 1)
    f_rest = nlp.f - ca.sum2(tr.costs)
    lam_rest, sigma_r = ca.SX.sym("lam_rest", g_rest.shape[0]), ca.SX.sym("sigma")
    rest = ca.Function("rest", [z_sx, q_sx], [f_rest, ca.gradient(f_rest, z_sx), g_rest, ca.jacobian(g_rest, z_sx)])
    rest_hess = ca.Function("rest_hess", [z_sx, q_sx, sigma_r, lam_rest],
                            [ca.triu(ca.hessian(sigma_r * f_rest + ca.dot(lam_rest, g_rest), z_sx)[0])])

    # index maps
    var_index, row_index = em.var_index, em.row_index
    keep_rows = row_index.T.reshape(-1) >= 0  # element rows in map order (element-major)
    g_take = np.empty(m_elem, dtype=np.int64)
    g_take[row_index.T.reshape(-1)[keep_rows]] = np.flatnonzero(keep_rows)
    jr, jc = _triplets(J_e.sparsity())
    grow = row_index[jr, :].T.reshape(-1)  # element-major, local nonzero order inside
    gcol = var_index[jc, :].T.reshape(-1)
    keep = grow >= 0
    j_sp, j_sum = _scatter(m_elem, n, grow[keep], gcol[keep])
    j_pick = np.flatnonzero(keep)
    hr, hc = _triplets(H_e.sparsity())
    a, b = var_index[hr, :].T.reshape(-1), var_index[hc, :].T.reshape(-1)
    h_sp, h_sum = _scatter(n, n, np.minimum(a, b), np.maximum(a, b))
    grad_sp, g_sum = _scatter(n, 1, var_index.T.reshape(-1), np.zeros(n_v * T, dtype=np.int64))
    lam_pick = np.where(row_index.T.reshape(-1) >= 0, row_index.T.reshape(-1), m)  # m -> the appended zero

    z = ca.MX.sym("z", n)
    q = ca.MX.sym("q", q_sx.shape[0])
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", m)
    theta = ca.DM(em.theta)
    B = tr.layout
    E = ca.reshape(z[tr.spec.n_d: tr.spec.n_d + T * B.n_e], B.n_e, T)
    p = z[n - tr.spec.n_p:]
    V = ca.vertcat(ca.horzcat(z[: tr.spec.n_d], E[B.parts["B"], :])[:, :-1], E, ca.repmat(p, 1, T))

    R = em.rows.map(T)(V, theta)
    f_r, grad_r, g_r, jac_r = rest(z, q)
    f = ca.sum2(em.cost.map(T)(V, theta)) + f_r
    g = ca.vertcat(ca.vec(R)[g_take.tolist()], g_r)

    R_j, J_all = jac_map(V, theta)
    J_nz = _nonzeros(J_all)
    J_elem = ca.MX(j_sp, ca.mtimes(j_sum, J_nz[j_pick.tolist()])) if j_pick.size else ca.MX(m_elem, n)
    jac = ca.vertcat(J_elem, jac_r)
    g_j = ca.vertcat(ca.vec(R_j)[g_take.tolist()], g_r)

    C, G = grad_map(V, theta)
    grad = ca.MX(grad_sp, ca.mtimes(g_sum, ca.vec(G))) + grad_r
    f_g = ca.sum2(C) + f_r

    lam_e_all = ca.reshape(ca.vertcat(lam_g, 0)[lam_pick.tolist()], n_r, T)
    H_all = hess_map(V, theta, lam_f, lam_e_all)
    H_nz = _nonzeros(H_all)
    hess = ca.MX(h_sp, ca.mtimes(h_sum, H_nz)) + rest_hess(z, q, lam_f, lam_g[m_elem:])

    names_in = ["x", "p"]
    grad_f = ca.Function("nlp_grad_f", [z, q], [f_g, ca.densify(grad)], names_in, ["f", "grad_f_x"])
    jac_g = ca.Function("nlp_jac_g", [z, q], [g_j, jac], names_in, ["g", "jac_g_x"])
    hess_lag = ca.Function("nlp_hess_l", [z, q, lam_f, lam_g], [ca.triu(hess)],
                           names_in + ["lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    return StructuredNLP(problem={"x": z, "p": q, "f": f, "g": g},
                         options={"grad_f": grad_f, "jac_g": jac_g, "hess_lag": hess_lag})
