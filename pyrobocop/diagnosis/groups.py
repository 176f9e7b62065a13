"""Constraint groups in the problem's own units, and every scalar constraint of the NLP assigned to one.

A *group* is what a person would relax as one decision: a variable's lower or upper bound over the horizon
(``u[0] (torque) upper bound``), one row of ``bounds_finaltime`` (``θ at t_f (bounds_finaltime row 2)``), the initial
state, the dynamics rows of one element, one row of ``boundary_constraints`` or ``path_constraints``, one point
constraint, one collision pair (its rows, its variables' bounds and its complementarity pairs) or one user
complementarity pair (its product rows and the bounds its gaps are measured from: relaxing ``y >= lb`` alone would
let a negative gap satisfy the product). Names and units come from ``get_variable_names`` / ``get_variable_units``.

``constraints(built)`` lists every scalar constraint ``lb <= e(z) <= ub`` of the transcription (rows of g and the
variable bounds, each bound source separately: an end state carries both ``bounds(t)`` and ``bounds_finaltime()``)
with its group, element and time. Groups of the kinds in ``hard`` are not relaxed (default: the dynamics and the
initial state, the model itself).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import casadi as ca
import numpy as np

from ..collision import wrap as collision_pass
from ..complementarity.base import pair_gaps
from ..transcription.layout import Layout

Kind = Literal["bound", "final", "initial", "parameter", "dynamics", "rate", "boundary", "path", "point",
               "control", "collision", "complementarity", "other"]
KINDS: tuple[str, ...] = Kind.__args__  # type: ignore[attr-defined]
#: the model: not relaxed unless asked for
DEFAULT_HARD: tuple[str, ...] = ("dynamics", "initial")


@dataclass(frozen=True)
class Group:
    """One relaxable unit: ``name`` as reports print it, ``kind`` (one of ``KINDS``) and the ``unit`` its violation
    is measured in (the variable's unit for bounds, ``""`` for rows, whose residual has the row's own units)."""

    name: str
    kind: str
    unit: str = ""


@dataclass(frozen=True, eq=False)
class Constraints:
    """Every scalar constraint ``lb <= expr <= ub`` of a transcription, with its group (index into ``groups``, -1:
    hard, never relaxed), element (-1: none) and time (NaN: none). ``bounds`` holds the variable bounds that stay
    bounds (hard); the relaxable ones are rows ``z_j`` of ``expr``."""

    groups: tuple[Group, ...]
    expr: ca.SX
    lb: np.ndarray
    ub: np.ndarray
    group: np.ndarray
    element: np.ndarray
    time: np.ndarray
    lbz: np.ndarray
    ubz: np.ndarray

    def __len__(self) -> int:
        return int(self.expr.shape[0])


def _var_name(spec, key: str, d: int) -> str:
    """``u[0] (torque)`` for a named variable, ``u[0]`` for an unnamed one."""
    name = spec.naming.names[key][d]
    return name if name == f"{key}[{d}]" else f"{key}[{d}] ({name})"


class _Registry:
    def __init__(self) -> None:
        self.groups: list[Group] = []
        self.index: dict[Group, int] = {}

    def __call__(self, name: str, kind: str, unit: str = "") -> int:
        g = Group(name, kind, unit)
        if g not in self.index:
            self.index[g] = len(self.groups)
            self.groups.append(g)
        return self.index[g]


def _z_entries(layout: Layout, times: np.ndarray, colloc: np.ndarray):
    """For every entry of z: its kind (``x``, ``y``, ``u``, ``p``, ``x0``), variable index, element and time."""
    s = layout.spec
    n = layout.n
    key = np.empty(n, dtype=object)
    var = np.zeros(n, int)
    elem = np.full(n, -1)
    time = np.full(n, np.nan)
    key[: s.n_d], var[: s.n_d], elem[: s.n_d], time[: s.n_d] = "x0", np.arange(s.n_d), 0, times[0]
    for t in range(s.T):
        base = s.n_d + t * layout.n_e
        for part, sl in layout.parts.items():
            size = {"S": s.n_d, "Y": s.n_a, "U": s.n_u, "B": s.n_d}[part]
            for j in range(sl.stop - sl.start):
                k, d = divmod(j, size) if size else (0, 0)
                i = base + sl.start + j
                key[i] = {"S": "x", "Y": "y", "U": "u", "B": "x"}[part]
                var[i], elem[i] = d, t
                time[i] = times[t + 1] if part == "B" else colloc[t, k]
    key[n - s.n_p:], var[n - s.n_p:] = "p", np.arange(s.n_p)
    return key, var, elem, time


def constraints(built, hard: Iterable[str] = DEFAULT_HARD) -> Constraints:
    """The grouped scalar constraints of ``built`` (``_solve.build``'s result) as described in the module
    docstring; the complementarity pairs enter as ``g1 * g2 <= 0`` with ``g1, g2 >= 0`` (the relaxation at delta 0)."""
    hard = frozenset(hard)
    nlp, problem = built.nlp, built.problem
    tr = nlp.transcription
    spec, layout = tr.spec, tr.layout
    times, _, colloc = tr.grid
    reg = _Registry()
    # collision pairs: which wrapped y/u columns and constraint rows belong to which pair
    col_pair: dict[tuple[str, int], str] = {}
    row_pair: dict[int, str] = {}
    if isinstance(problem, collision_pass.CollisionAvoidance):
        for p in problem.pairs:
            for c in range(p.y.start, p.y.stop):
                col_pair[("y", c)] = p.label
            for c in range(p.u.start, p.u.stop):
                col_pair[("u", c)] = p.label
            for r in range(p.rows.start, p.rows.stop):
                row_pair[r] = p.label
    pairs = spec.pairs
    pair_groups: list[int] = []
    gap_side: dict[tuple[int, str], int] = {}  # (y column, "lower"/"upper") -> group of the pair measured from it
    for i in range(spec.n_cc):
        label = col_pair.get(("y", int(pairs.var1[i])))
        g = reg(f"collision {label}", "collision") if label else reg(f"complementarity {pairs.label(i)}",
                                                                      "complementarity")
        pair_groups.append(g)
        for v, b in ((pairs.var1[i], pairs.bnd1[i]), (pairs.var2[i], pairs.bnd2[i])):
            gap_side[(int(v), "lower" if b == 0 else "upper")] = g

    exprs, lbs, ubs, grp, elem, tim = [], [], [], [], [], []

    def add(expr, lb, ub, g, e, t):
        exprs.append(expr)
        lbs.append(np.asarray(lb, float).reshape(-1))
        ubs.append(np.asarray(ub, float).reshape(-1))
        n = int(expr.shape[0])
        grp.append(np.broadcast_to(np.asarray(g), (n,)).astype(int))
        elem.append(np.broadcast_to(np.asarray(e), (n,)).astype(int))
        tim.append(np.broadcast_to(np.asarray(t, float), (n,)).astype(float))

    # ---- rows of g --------------------------------------------------------------------------------------------
    n_user_rows = spec.n_rows - len(row_pair)
    for block in tr.blocks + tr.extra_blocks:
        n = len(block)
        if not n:
            continue
        g = np.empty(n, int)
        for r in range(n):
            idx, e = int(block.index[r]), int(block.element[r])
            name = block.name
            if name == "constraint" and idx >= n_user_rows and idx in row_pair:
                g[r] = reg(f"collision {row_pair[idx]}", "collision")
            elif name in ("constraint", "continuity"):
                g[r] = reg(f"dynamics, element {e}", "dynamics")
            elif name == "bounds (xdot)":
                g[r] = reg(f"{spec.naming.rate_name(idx)} bounds", "rate", _rate_unit(spec, idx))
            elif name == "path_constraints":
                g[r] = reg(f"path_constraints {block.row_name(idx)}", "path")
            elif name == "boundary_constraints":
                g[r] = reg(f"boundary_constraints {block.row_name(idx)}", "boundary")
            elif name.startswith("point "):
                g[r] = reg(name, "point")
            elif "control" in name:
                g[r] = reg(name, "control")
            else:
                g[r] = reg(name, "other")
        pt = np.asarray(block.point, int)
        e = np.asarray(block.element, int)
        t = np.where(pt > 0, colloc[np.clip(e, 0, spec.T - 1), np.clip(pt - 1, 0, colloc.shape[1] - 1)], times[e])
        add(block.expr, block.lb, block.ub, g, e, t)
    if spec.n_cc:
        gaps = pair_gaps(tr)
        P = ca.vec(gaps.g1 * gaps.g2)  # pair fastest, then point, then element
        K = tr.scheme.degree
        idx = np.tile(np.arange(spec.n_cc), K * spec.T)
        e = np.repeat(np.arange(spec.T), spec.n_cc * K)
        add(P, np.full(idx.size, -np.inf), np.zeros(idx.size), np.asarray(pair_groups)[idx], e,
            colloc.reshape(-1)[np.repeat(np.arange(K * spec.T), spec.n_cc)])

    # ---- variable bounds, by source ---------------------------------------------------------------------------
    inf = np.full(spec.n_d, np.inf)
    element_only = Layout(dataclasses.replace(spec, lb_final=-inf, ub_final=inf), layout.scheme).bounds()
    lbz, ubz = layout.bounds()
    key, var, zel, ztime = _z_entries(layout, times, colloc)
    final = spec.n_d + (spec.T - 1) * layout.n_e + np.arange(layout.parts["B"].start, layout.parts["B"].stop)
    hard_lb, hard_ub = np.full(layout.n, -np.inf), np.full(layout.n, np.inf)
    z = tr.z
    for j in range(layout.n):
        k, d = key[j], int(var[j])
        sources = []
        if k == "x0":
            sources.append((lbz[j], ubz[j], reg(f"{_var_name(spec, 'x', d)} at t0 (initial state)", "initial",
                                                 spec.naming.units["x"][d])))
        else:
            lo, hi = element_only[0][j], element_only[1][j]
            nk = "x" if k == "x" else k
            unit = spec.naming.units[nk][d]
            for side, value in (("lower", lo), ("upper", hi)):
                if not np.isfinite(value):
                    continue
                if k == "p":
                    g = reg(f"{_var_name(spec, 'p', d)} {side} bound", "parameter", unit)
                elif (k, d) in col_pair:
                    g = reg(f"collision {col_pair[(k, d)]}", "collision")
                elif k == "y" and (d, side) in gap_side:
                    g = gap_side[(d, side)]
                else:
                    g = reg(f"{_var_name(spec, nk, d)} {side} bound", "bound", unit)
                sources.append((value, np.inf, g) if side == "lower" else (-np.inf, value, g))
            if j in final:
                r = int(np.flatnonzero(final == j)[0])
                if np.isfinite(spec.lb_final[r]) or np.isfinite(spec.ub_final[r]):
                    sources.append((spec.lb_final[r], spec.ub_final[r],
                                    reg(f"{_var_name(spec, 'x', r)} at t_f (bounds_finaltime row {r})", "final",
                                        spec.naming.units["x"][r])))
        for lo, hi, g in sources:
            if reg.groups[g].kind in hard:
                hard_lb[j], hard_ub[j] = max(hard_lb[j], lo), min(hard_ub[j], hi)
            else:
                add(z[j], lo, hi, g, zel[j], ztime[j])
    groups = tuple(reg.groups)
    group = np.concatenate(grp)
    group = np.where([groups[g].kind in hard for g in group], -1, group) if group.size else group
    return Constraints(groups=groups, expr=ca.vertcat(*exprs), lb=np.concatenate(lbs), ub=np.concatenate(ubs),
                       group=group, element=np.concatenate(elem), time=np.concatenate(tim), lbz=hard_lb, ubz=hard_ub)


def _rate_unit(spec, d: int) -> str:
    unit = spec.naming.units["x"][d]
    return f"{unit}/s" if unit else ""
