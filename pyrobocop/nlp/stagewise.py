"""The transcribed NLP re-ordered and lifted into the stage-wise layout of optimal-control solvers (FATROP, HPIPM).

Stage-wise solvers factorise the KKT system by a Riccati recursion and accept only this layout::

    w = (x_0, u_0, x_1, u_1, ..., u_{T-1}, x_T),     rows per stage k: x_{k+1} - F_k(x_k, u_k) = 0, then c_k(x_k, u_k),

with every row and objective term of stage k a function of (x_k, u_k) alone (cross-stage Hessian entries would be
dropped without a word). The transcription's z = (B_0, e_0, ..., e_{T-1}, p) with e_t = (S_t, Y_t, U_t, B_{t+1})
is almost that: here ``x_k = (B_k, p_k)`` and ``u_k = e_k``, whose last part becomes a *copy* ``C_k`` of the next
boundary state. The rows of element k then use ``C_k`` where they used ``B_{k+1}`` (the implicit Euler and
collocation states are lifted into u_k), the gap rows are exactly ``x_{k+1} - (C_k, p_k)``, and the global unknowns
p (a free final time, ``bounds_params``) are constant states, one copy per stage.

Which stage a row or objective term belongs to is read from its Jacobian sparsity: the interior variables of element
t and the boundary states B_t, B_{t+1} make stage t; rows on boundary states only go to the earlier one. A row or
term reaching further (a boundary row linking x(t0) and x(tf), a Mayer term on both ends, an objective on two
elements) cannot be written stage-wise: ``stagewise`` raises ``IncompatibleOptionsError`` naming it. The objective
is split into its additive terms first (sums, differences and constant factors are followed down the expression).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import IncompatibleOptionsError
from .problem import NLP


@dataclass(frozen=True, eq=False)
class StagewiseNLP:
    """The stage-wise NLP ``min f(w; q) s.t. lbg <= g(w; q) <= ubg`` of one ``NLP`` and the maps between the two.

    ``nx``, ``nu``, ``ng`` (length T+1): states, controls and non-gap rows per stage (FATROP's and HPIPM's
    ``structure_detection='manual'`` sizes); ``equality``: per row of g, lbg == ubg. ``w_src``: w = z[w_src];
    ``z_src``: z = w[z_src] (the state copies x_k carry B_k and the bounds); ``row_of``: row i of the original g is
    row ``row_of[i]`` of g; ``bounded``: the entries of w that carry the bounds of their z entry (copies of a fixed
    z entry do not, so a fixed initial state is fixed once).
    """

    nlp: NLP
    w: ca.SX
    f: ca.SX
    g: ca.SX
    lbg: np.ndarray
    ubg: np.ndarray
    nx: tuple[int, ...]
    nu: tuple[int, ...]
    ng: tuple[int, ...]
    w_src: np.ndarray
    z_src: np.ndarray
    row_of: np.ndarray
    bounded: np.ndarray

    def __post_init__(self) -> None:
        # the per-row flags (``equality``) and the sizes handed to FATROP/HPIPM are read from lbg, ubg and ng: they
        # must describe g row for row (CasADi only checks the count, and a wrong row order would pass unseen)
        n_g, n_gap = self.g.shape[0], sum(self.nx[1:])
        if not (self.g.shape[1] == 1 and self.lbg.shape == self.ubg.shape == (n_g,) and n_g == sum(self.ng) + n_gap
                and self.row_of.size == self.nlp.g.shape[0] == sum(self.ng)):
            raise RuntimeError(f"stagewise: g is {self.g.shape[0]}x{self.g.shape[1]} with {self.lbg.size} lower and "
                               f"{self.ubg.size} upper bounds; expected {sum(self.ng)} rows of the NLP's "
                               f"{self.nlp.g.shape[0]} plus {n_gap} gap rows (a bug in stagewise)")

    @property
    def N(self) -> int:
        return len(self.nx) - 1

    @property
    def equality(self) -> list[bool]:
        return [bool(e) for e in self.lbg == self.ubg]

    def structure(self) -> dict:
        """The ``N, nx, nu, ng`` options of CasADi's FATROP and HPIPM interfaces."""
        return {"N": self.N, "nx": list(self.nx), "nu": list(self.nu), "ng": list(self.ng)}

    def bounds(self, lbz: np.ndarray, ubz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Variable bounds of w from those of z."""
        lbw, ubw = np.asarray(lbz, dtype=float)[self.w_src], np.asarray(ubz, dtype=float)[self.w_src]
        lbw[~self.bounded], ubw[~self.bounded] = -np.inf, np.inf
        return lbw, ubw

    def lam_w(self, lam_z: np.ndarray) -> np.ndarray:
        """Bound multipliers of w from those of z (on the copies that carry the bounds)."""
        out = np.zeros(self.w_src.size)
        out[self.bounded] = np.asarray(lam_z, dtype=float)[self.w_src[self.bounded]]
        return out

    def lam_z(self, lam_w: np.ndarray) -> np.ndarray:
        """Bound multipliers of z: the sum over the copies of each entry (the gradient of z_i reaches every copy)."""
        out = np.zeros(self.z_src.size)
        np.add.at(out, self.w_src, np.asarray(lam_w, dtype=float))
        return out

    def lam_g(self, lam_gw: np.ndarray) -> np.ndarray:
        """Multipliers of the original rows from those of g (the gap rows' are dropped)."""
        return np.asarray(lam_gw, dtype=float)[self.row_of]

    def lam_gw(self, lam_g: np.ndarray) -> np.ndarray:
        """Multipliers of g from those of the original rows (zero on the linear gap rows)."""
        out = np.zeros(self.g.shape[0])
        out[self.row_of] = lam_g
        return out


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def stagewise(nlp: NLP) -> StagewiseNLP:
    """The stage-wise form of ``nlp`` (computed once per NLP), or ``IncompatibleOptionsError`` naming the row or
    objective term that couples stages."""
    if nlp not in _CACHE:
        _CACHE[nlp] = _build(nlp)
    return _CACHE[nlp]


@dataclass(frozen=True, eq=False)
class _Stages:
    """Where each entry of z lives: ``element[i]`` (its element for interior variables, else -1) and ``boundary[i]``
    (j for the boundary state B_j, else -1); the parameters have both -1."""

    element: np.ndarray
    boundary: np.ndarray

    def of(self, cols: np.ndarray) -> int | None:
        """The stage of a row or term depending on the z entries ``cols``; None when it couples stages."""
        el = self.element[cols]
        el = el[el >= 0]
        bs = self.boundary[cols]
        bs = bs[bs >= 0]
        if el.size:
            t = int(el[0])
            return t if (el == t).all() and ((bs == t) | (bs == t + 1)).all() else None
        if bs.size:
            lo = int(bs.min())
            return lo if int(bs.max()) - lo <= 1 else None
        return 0


def _build(nlp: NLP) -> StagewiseNLP:
    tr = nlp.transcription
    spec, layout = tr.spec, tr.layout
    T, n_d, n_p, n_e, n = spec.T, spec.n_d, spec.n_p, layout.n_e, layout.n
    b = layout.parts["B"]
    element, boundary = np.full(n, -1), np.full(n, -1)
    boundary[:n_d] = 0
    for t in range(T):
        start = n_d + t * n_e
        element[start: start + b.start] = t
        boundary[start + b.start: start + b.stop] = t + 1
    stages = _Stages(element, boundary)

    n_x, stride = n_d + n_p, n_d + n_p + n_e
    x_at = lambda k: k * stride + np.arange(n_x)  # noqa: E731 - the state copy x_k = (B_k, p_k) in w
    u_at = lambda k: k * stride + n_x + np.arange(n_e)  # noqa: E731
    n_w = T * stride + n_x
    w = ca.SX.sym("w", n_w)
    p_z = np.arange(n - n_p, n)
    # the primary copy of each z entry: B_j -> x_j, interior -> u_t, p -> x_0
    z_src = np.empty(n, dtype=np.int64)
    z_src[:n_d] = x_at(0)[:n_d]
    for t in range(T):
        start = n_d + t * n_e
        z_src[start: start + b.start] = u_at(t)[: b.start]
        z_src[start + b.start: start + b.stop] = x_at(t + 1)[:n_d]
    z_src[p_z] = x_at(0)[n_d:]
    w_src = np.empty(n_w, dtype=np.int64)
    for k in range(T + 1):
        w_src[x_at(k)] = np.concatenate([z_src[:n_d] if k == 0 else n_d + (k - 1) * n_e + np.arange(b.start, b.stop),
                                         p_z])
        if k < T:
            w_src[u_at(k)] = n_d + k * n_e + np.arange(n_e)
    lbz, ubz = nlp.lbz, nlp.ubz
    fixed = lbz == ubz
    bounded = np.zeros(n_w, dtype=bool)
    bounded[z_src] = True
    bounded |= ~fixed[w_src]

    def local(k: int) -> tuple[list[int], ca.SX]:
        """The z entries stage k's rows and terms may use (B_k, e_k, p) and their stage-k copies in w: B_{k+1} is
        the copy C_k inside u_k, p is the copy p_k."""
        src = z_src.copy()
        if k < T:
            start = n_d + k * n_e
            src[start + b.start: start + b.stop] = u_at(k)[b.start: b.stop]
            block = np.arange(start, start + n_e)
        else:
            block = np.zeros(0, dtype=np.int64)
        src[p_z] = x_at(k)[n_d:]
        own = np.concatenate([(n_d + (k - 1) * n_e + np.arange(b.start, b.stop)) if k else np.arange(n_d), block, p_z])
        return own.tolist(), w[src[own].tolist()]

    index = {nlp.z[i].element_hash(): i for i in range(n)}

    def dependencies(expr: ca.SX) -> np.ndarray:
        return np.array(sorted(index[h] for h in (v.element_hash() for v in ca.symvar(expr)) if h in index),
                        dtype=np.int64)

    # ---- rows ---------------------------------------------------------------------------------------------------
    g = nlp.g
    J = ca.jacobian_sparsity(g, nlp.z)
    rows_of_stage: list[list[int]] = [[] for _ in range(T + 1)]
    j_rows, j_cols = (np.asarray(a, dtype=np.int64) for a in J.get_triplet())
    order = np.argsort(j_rows, kind="stable")
    starts = np.searchsorted(j_rows[order], np.arange(g.shape[0] + 1))
    for i in range(g.shape[0]):
        cols = j_cols[order[starts[i]: starts[i + 1]]]
        k = stages.of(cols)
        if k is None:
            raise IncompatibleOptionsError(_coupling(nlp, f"row {nlp.row_label(i)}", cols, stages))
        rows_of_stage[k].append(i)

    # ---- objective ----------------------------------------------------------------------------------------------
    terms_of_stage: list[list[ca.SX]] = [[] for _ in range(T + 1)]
    for term in _terms(nlp.f, index):
        cols = dependencies(term)
        k = stages.of(cols)
        if k is None:
            raise IncompatibleOptionsError(_coupling(nlp, "an objective term (objective, objective_mayer or a "
                                                          "reformulation's penalty)", cols, stages))
        terms_of_stage[k].append(term)

    g_rows = ca.vertsplit(g)
    parts, lbg, ubg, row_of, ng = [], [], [], np.empty(g.shape[0], dtype=np.int64), []
    f = ca.SX(0.0)
    offset = 0
    for k in range(T + 1):
        own, copies = local(k)
        own_z = nlp.z[own]
        if k < T:
            # one index list, no SX slices: a 1x1 SX sliced [n_d:] is 1x0, which vertcat turns into an extra row
            nxt = np.concatenate([u_at(k)[b.start: b.stop], x_at(k)[n_d:]])
            parts.append(w[x_at(k + 1).tolist()] - w[nxt.tolist()])
            lbg.append(np.zeros(n_x))
            ubg.append(np.zeros(n_x))
            offset += n_x
        rows = rows_of_stage[k]
        if rows:
            parts.append(ca.substitute([ca.vertcat(*[g_rows[i] for i in rows])], [own_z], [copies])[0])
            lbg.append(nlp.lbg[rows])
            ubg.append(nlp.ubg[rows])
            row_of[rows] = offset + np.arange(len(rows))
            offset += len(rows)
        ng.append(len(rows))
        if terms_of_stage[k]:
            f += ca.substitute([ca.sum1(ca.vertcat(*terms_of_stage[k]))], [own_z], [copies])[0]
    return StagewiseNLP(nlp=nlp, w=w, f=f, g=ca.vertcat(*parts), lbg=np.concatenate(lbg), ubg=np.concatenate(ubg),
                        nx=(n_x,) * (T + 1), nu=(n_e,) * T + (0,), ng=tuple(ng), w_src=w_src, z_src=z_src,
                        row_of=row_of, bounded=bounded)


def _terms(f: ca.SX, index: dict) -> list[ca.SX]:
    """The objective's additive terms: sums, differences and negations are split, and factors that do not depend on
    z (numbers, NLP parameters such as a penalty weight) stay on their terms. Each term must then lie in one stage;
    nothing is split further (a product or power of a sum spanning stages is an error)."""
    out, todo = [], [(f, None)]
    while todo:
        expr, factor = todo.pop()
        if expr.is_op(ca.OP_ADD) or expr.is_op(ca.OP_SUB):
            todo.append((expr.dep(0), factor))
            todo.append((expr.dep(1), factor if expr.is_op(ca.OP_ADD) else _times(factor, -1.0)))
        elif expr.is_op(ca.OP_NEG):
            todo.append((expr.dep(0), _times(factor, -1.0)))
        elif expr.is_op(ca.OP_MUL) and _free_of(expr.dep(0), index):
            todo.append((expr.dep(1), _times(factor, expr.dep(0))))
        elif expr.is_op(ca.OP_MUL) and _free_of(expr.dep(1), index):
            todo.append((expr.dep(0), _times(factor, expr.dep(1))))
        elif not (expr.is_constant() and float(expr) == 0.0):
            out.append(expr if factor is None else factor * expr)
    return out


def _times(factor, value):
    return value if factor is None else factor * value


def _free_of(expr: ca.SX, index: dict) -> bool:
    """True when ``expr`` does not depend on z (cheap tests first: a number, a parameter symbol)."""
    if expr.is_constant():
        return True
    if expr.is_symbolic():
        return expr.element_hash() not in index
    return not any(v.element_hash() in index for v in ca.symvar(expr))


def _coupling(nlp: NLP, what: str, cols: np.ndarray, stages: _Stages) -> str:
    layout = nlp.transcription.layout
    el, bs = stages.element[cols], stages.boundary[cols]
    reach = sorted({int(e) for e in el if e >= 0} | {int(j) for j in bs if j >= 0})
    names = ", ".join(layout.label(int(c)) for c in cols[:4]) + (", ..." if cols.size > 4 else "")
    return (f"the stage-wise solvers (FATROP, HPIPM) need every row and objective term to depend on one element "
            f"(its interior variables and its two boundary states) or on two neighbouring boundary states; {what} "
            f"depends on {names} (elements / boundaries {reach}); solve with IPOPT (solver=None)")
