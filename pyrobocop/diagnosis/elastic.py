"""The elastic problem: every relaxable constraint gets nonnegative slacks, their weighted L1 norm is minimised.

For the grouped constraints ``lb_i <= e_i(z) <= ub_i`` of ``groups.constraints`` the elastic problem is

    min  sum_i w_{g(i)} (s_lo_i + s_hi_i) + rho |z - z_ref|^2
    s.t. lb_i <= e_i(z) + s_lo_i - s_hi_i <= ub_i,   s >= 0   (s_lo only where lb is finite, s_hi where ub is),
         the hard rows and bounds as they are,

started from ``z_ref`` (a failed solve's iterate or the problem's starting point). ``rho`` (tiny) makes the point
unique where only feasibility is asked for; it does not change which groups must be relaxed. One CasADi
``nlpsol`` serves every subset of groups: a group left out has its rows unbounded and its slacks fixed at 0 (IPOPT
removes fixed variables), so a deletion filter re-solves without rebuilding.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .groups import Constraints

#: IPOPT settings of the elastic solves: tight, quiet; the slacks are measured against ``feasibility_tol``
ELASTIC_OPTIONS = {"tol": 1e-9, "acceptable_iter": 0, "max_iter": 3000, "print_level": 0, "sb": "yes"}


@dataclass(frozen=True, eq=False)
class ElasticResult:
    """One elastic solve: per group its largest slack (``violation``, in the group's unit; 0 for groups left out),
    the slacks of every constraint (``slack``), the point ``z``, the weighted L1 norm (``objective``), IPOPT's
    return status, iterations and wall time."""

    violation: np.ndarray
    slack: np.ndarray
    z: np.ndarray
    objective: float
    status: str
    iterations: int
    wall_s: float

    @property
    def converged(self) -> bool:
        return self.status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")


class ElasticProblem:
    """The elastic NLP of ``cons`` (``groups.Constraints``: the hard constraints are its rows of group -1 and its
    bounds) over the transcription's ``z``; ``q``/``q_value``: the runtime NLP parameters and their values;
    ``weights``: one per group."""

    def __init__(self, z: ca.SX, cons: Constraints, q: ca.SX, q_value: np.ndarray, weights: np.ndarray,
                 rho: float = 1e-8,
                 ipopt_options: dict[str, Any] | None = None) -> None:
        self.cons, self.n_z, self.q_value = cons, int(z.shape[0]), np.asarray(q_value, float)
        relaxed = np.flatnonzero(cons.group >= 0)
        hard = np.flatnonzero(cons.group < 0)
        self.relaxed = relaxed
        m = relaxed.size
        s_lo, s_hi = ca.SX.sym("s_lo", m), ca.SX.sym("s_hi", m)
        z_ref = ca.SX.sym("z_ref", self.n_z)
        e = cons.expr[relaxed.tolist()] if m else ca.SX(0, 1)
        w = weights[cons.group[relaxed]] if m else np.zeros(0)
        f = ca.dot(ca.DM(w), s_lo + s_hi) + rho * ca.sumsqr(z - z_ref)
        rows = ca.vertcat(cons.expr[hard.tolist()] if hard.size else ca.SX(0, 1), e + s_lo - s_hi)
        self._lbg_hard, self._ubg_hard = cons.lb[hard], cons.ub[hard]
        x = ca.vertcat(z, s_lo, s_hi)
        p = ca.vertcat(q, z_ref)
        self.solver = ca.nlpsol("elastic", "ipopt", {"x": x, "f": f, "g": rows, "p": p},
                                {"ipopt": {**ELASTIC_OPTIONS, **(ipopt_options or {})}, "print_time": False})
        self._lo_finite = np.isfinite(cons.lb[relaxed])
        self._hi_finite = np.isfinite(cons.ub[relaxed])
        self._g_fn = ca.Function("elastic_rows", [z, q], [e])

    def solve(self, active: np.ndarray, z_ref: np.ndarray) -> ElasticResult:
        """Solve with the groups where ``active`` (bool per group) is True relaxed and the others left out,
        starting at ``z_ref`` (slacks start at the violations there)."""
        cons, relaxed = self.cons, self.relaxed
        on = np.asarray(active, bool)[cons.group[relaxed]] if relaxed.size else np.zeros(0, bool)
        z_ref = np.asarray(z_ref, float).reshape(-1)
        lbz = np.minimum(cons.lbz, cons.ubz)
        z0 = np.clip(z_ref, lbz, cons.ubz)
        e0 = np.asarray(self._g_fn(z0, self.q_value), float).reshape(-1) if relaxed.size else np.zeros(0)
        lb, ub = cons.lb[relaxed], cons.ub[relaxed]
        s_lo0 = np.where(on & self._lo_finite, np.maximum(lb - e0, 0.0) + 1e-3, 0.0)
        s_hi0 = np.where(on & self._hi_finite, np.maximum(e0 - ub, 0.0) + 1e-3, 0.0)
        s_lo_ub = np.where(on & self._lo_finite, np.inf, 0.0)
        s_hi_ub = np.where(on & self._hi_finite, np.inf, 0.0)
        lbg = np.concatenate([self._lbg_hard, np.where(on, lb, -np.inf)])
        ubg = np.concatenate([self._ubg_hard, np.where(on, ub, np.inf)])
        start = time.perf_counter()
        out = self.solver(x0=np.concatenate([z0, s_lo0, s_hi0]),
                          lbx=np.concatenate([cons.lbz, np.zeros(2 * relaxed.size)]),
                          ubx=np.concatenate([cons.ubz, s_lo_ub, s_hi_ub]),
                          lbg=lbg, ubg=ubg, p=np.concatenate([self.q_value, z_ref]))
        wall = time.perf_counter() - start
        stats = self.solver.stats()
        x = np.asarray(out["x"], float).reshape(-1)
        n, m = self.n_z, relaxed.size
        slack = np.zeros(len(cons))
        slack[relaxed] = np.maximum(x[n: n + m], 0.0) + np.maximum(x[n + m:], 0.0)
        violation = np.zeros(len(cons.groups))
        np.maximum.at(violation, cons.group[relaxed], slack[relaxed])
        return ElasticResult(violation=violation, slack=slack, z=x[:n], objective=float(out["f"]),
                             status=str(stats["return_status"]),
                             iterations=int(stats["iter_count"]), wall_s=wall)
