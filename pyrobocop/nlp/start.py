"""IPOPT options chosen from the NLP at its starting point: two measured rules, each triggered by a property of
the problem, never by its name.

* **Extreme curvature.** Rows whose second derivatives at the start exceed ``CURVATURE_LIMIT`` (1e6: a slope
  changes by 1 over 1e-6, the scale of IPOPT's tolerances; measured as the largest entry of the Hessian of the
  rows' sum, the Lagrangian's with unit multipliers) -- for instance a smoothed distance
  ``sqrt(d² + ε²)`` started at d = 0, whose curvature is 1/ε. IPOPT's least-squares estimate of the starting
  multipliers weights that curvature into the first Hessians (inertia corrections of 1e3-1e8, steps cut to a
  fraction of the Newton step), so the solve starts from zero constraint multipliers (``constr_mult_init_max``
  0); and the homotopy's warm-started solves, whose solutions approach the singular point, use IPOPT's monotone
  barrier from mu = 1e-5 (the adaptive one drives mu to its floor at once, where the row needs regularisations
  of 1e4-1e5 and backtracking in most iterations).
* **Affine rows.** A problem with complementarity pairs, solved by the homotopy, whose own rows (dynamics, path
  constraints: everything but the reformulation's rows) are all affine in the variables and violated at the
  start -- a linear complementarity system, where the only nonlinearity is the pairs' products. Then IPOPT's
  least-squares fit of the linearised rows (``least_square_init_primal``) satisfies every affine row before IPOPT
  moves the variables into their bounds, where the guess (zeros, or a line in the state) violates them. A start
  that satisfies the rows (to 1e-6) is kept; the barrier-linked and penalty reformulations keep IPOPT's start
  (on the biactive test MPCC a = b, 0 ≤ a ⊥ b the least-squares start a = b = 0 made both end relaxed).
  Warm-started solves are not affected (IPOPT starts them from the given point), but the homotopy's
  cold retry of a failed warm solve starts from the least-squares fit too.

Measured on every bundled example and original-compatible class (BENCHMARKS.md, defaults against the original's
settings, and "Numbers behind the code's choices"): the first rule fires on BDU subtask 1 only, far above every other
start, the second on the VBP examples only. The same options package-wide were measured worse on the pushing
examples (another local optimum, more iterations), hence rules instead of new defaults. A user's
``ipopt_options`` (and a homotopy's explicit ``warm_options``) override them;
``InitialPoint(adapt_options=False)`` turns them off.

The rules must never make a feasible problem fail: a solve that fails with their options (``retries_plain``: not for
an exhausted budget or a stop) is solved once more with IPOPT's plain start, by ``solve`` and by a compiled
problem's cold solves; the retry is kept when it succeeds, and ``report["start_options"]["plain_retry"]`` records
both outcomes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import casadi as ca
import numpy as np

from .problem import NLP
from .status import Status

#: Second derivatives of a row above this, at the start, count as extreme (see the module docstring).
CURVATURE_LIMIT = 1e6
#: The options of each rule: for every solve, and for a homotopy's warm-started solves.
ZERO_MULTIPLIERS: Mapping[str, Any] = MappingProxyType({"constr_mult_init_max": 0})
WARM_MONOTONE: Mapping[str, Any] = MappingProxyType({"mu_strategy": "monotone", "mu_init": 1e-5})
LEAST_SQUARES_PRIMAL: Mapping[str, Any] = MappingProxyType({"least_square_init_primal": "yes"})


@dataclass(frozen=True)
class StartOptions:
    """The options the rules chose: ``ipopt`` for every solve (beneath the user's ``ipopt_options``), ``warm`` for a
    homotopy's warm-started solves (beneath its ``warm_options``), and the measured properties behind them: the
    largest entry of the rows' summed Hessian at the start, and whether a problem with pairs has only affine rows
    of its own."""

    ipopt: Mapping[str, Any] = field(default_factory=dict)
    warm: Mapping[str, Any] = field(default_factory=dict)
    curvature: float = 0.0
    affine_rows: bool = False

    @property
    def changes(self) -> bool:
        """Whether a rule set any option (else the solve is IPOPT's plain start already)."""
        return bool(self.ipopt or self.warm)

    def report(self, retry: Mapping[str, Any] | None = None) -> dict[str, object]:
        """JSON-safe: the measured properties and the options they set; ``retry``: the ``plain_retry`` record of a
        solve that failed with these options and was solved again without them."""
        out: dict[str, object] = {"max_curvature": self.curvature, "affine_rows": self.affine_rows,
                                  "ipopt_options": dict(self.ipopt), "warm_options": dict(self.warm)}
        if retry is not None:
            out["plain_retry"] = dict(retry)
        return out


#: Failures a plain start cannot be expected to change: a budget the caller set, a stop the caller asked for.
NOT_RETRIED = frozenset({Status.MAXIMUM_ITERATIONS_EXCEEDED, Status.MAXIMUM_CPUTIME_EXCEEDED,
                         Status.MAXIMUM_WALLTIME_EXCEEDED, Status.USER_REQUESTED_STOP, Status.INTERRUPTED})


def retries_plain(status: Status) -> bool:
    """Whether a solve that ended with ``status`` under the rules' options is solved again with IPOPT's plain start
    (the rules must never make a feasible problem fail: measured, the least-squares start ends infeasible on
    y0 + y1 = 1, 0 <= y0 ⊥ y1 >= 0 where the plain one solves it). Budgets and stops are kept as they are."""
    return not status.success and status not in NOT_RETRIED


def plain_retry(status: Status, iterations: int, wall_solve_s: float) -> dict[str, Any]:
    """The start of a ``plain_retry`` record (``StartOptions.report``): the failed solve's status, iterations and
    solver time; the caller adds the retry's ``status`` and which result it ``kept``."""
    return {"adapted_status": status.name, "adapted_iterations": int(iterations),
            "adapted_wall_solve_s": float(wall_solve_s)}


def own_rows(nlp: NLP) -> int:
    """How many rows of ``nlp.g`` the transcription made (they come first; the reformulation's follow)."""
    tr = nlp.transcription
    return sum(len(b) for b in tr.blocks + tr.extra_blocks)


def max_curvature(nlp: NLP, z: np.ndarray) -> float:
    """The largest entry (in magnitude) of the Hessian of the rows' sum at ``z``: the Lagrangian's Hessian with unit
    multipliers, from the per-element derivatives IPOPT uses (``structured.py``, built once per NLP) where the
    transcription has them, else from the SX graph. NaN when a second derivative is not finite there."""
    ones = np.ones(int(nlp.g.shape[0]))
    fast = nlp.structure
    if fast is not None:
        values = fast.options["hess_lag"](z, nlp.q_value, 0.0, ones).nonzeros()
    else:
        lam = ca.SX.sym("lam", ones.size)
        hess = ca.Function("rows_hessian", [nlp.z, nlp.q, lam], [ca.hessian(ca.dot(lam, nlp.g), nlp.z)[0]])
        values = hess(z, nlp.q_value, ones).nonzeros()
    values = np.abs(np.asarray(values, dtype=float))
    return float(np.max(values, initial=0.0)) if np.all(np.isfinite(values)) else float("nan")


def own_rows_affine(nlp: NLP) -> bool:
    """Whether every row the transcription made is affine in z (symbolically: its Jacobian does not depend on z),
    checked on one element per element map where there are maps (cheap), else on the SX graph."""
    tr, z = nlp.transcription, nlp.z
    if tr.element_maps:
        for em in tr.element_maps:
            v, theta = em.rows.sx_in(0), em.rows.sx_in(1)
            if ca.depends_on(ca.jacobian(em.rows(v, theta), v), v):
                return False
        blocks = tr.extra_blocks
    else:
        blocks = tr.blocks + tr.extra_blocks
    rows = ca.vertcat(*[b.expr for b in blocks]) if blocks else ca.SX(0, 1)
    return not ca.depends_on(ca.jacobian(rows, z), z)


def start_options(nlp: NLP, z0: np.ndarray, *, homotopy: bool) -> StartOptions:
    """Measure ``nlp`` at ``z0`` (moved into the variable bounds) and apply the rules of the module docstring;
    ``homotopy``: the reformulation is a ``Homotopy`` (the affine-rows rule applies only then)."""
    z0 = np.clip(z0, nlp.lbz, nlp.ubz)
    curvature = max_curvature(nlp, z0)
    ipopt: dict[str, Any] = {}
    warm: dict[str, Any] = {}
    if not curvature <= CURVATURE_LIMIT:  # NaN counts as extreme too
        ipopt.update(ZERO_MULTIPLIERS)
        warm.update(WARM_MONOTONE)
    affine = nlp.transcription.spec.n_cc > 0 and own_rows_affine(nlp)
    if affine and homotopy and _violated(nlp, z0):
        ipopt.update(LEAST_SQUARES_PRIMAL)
    return StartOptions(ipopt=MappingProxyType(ipopt), warm=MappingProxyType(warm), curvature=curvature,
                        affine_rows=affine)


def _violated(nlp: NLP, z: np.ndarray) -> bool:
    """Whether some row of the transcription's own is violated by more than 1e-6 at ``z``."""
    n, fast = own_rows(nlp), nlp.structure
    rows = fast.options["jac_g"](z, nlp.q_value)[0] if fast is not None else nlp.functions()(z, nlp.q_value)[1]
    g = np.asarray(rows, dtype=float).ravel()[:n]
    return bool(np.max(np.maximum(nlp.lbg[:n] - g, 0.0) + np.maximum(g - nlp.ubg[:n], 0.0), initial=0.0) > 1e-6)
