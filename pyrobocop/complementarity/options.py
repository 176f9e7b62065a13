"""IPOPT option sets the reformulations use as defaults (a user's ``ipopt_options`` override them)."""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

#: Every solve with relaxation rows: IPOPT's own test allows row violations up to ``tol`` (1e-6), which would let
#: products reach delta + 1e-6; 1e-7 keeps the final products below the default ``complementarity_tol``.
SOLVE_OPTIONS: Mapping[str, Any] = MappingProxyType({"constr_viol_tol": 1e-7})

#: Warm-started solves (homotopy steps, the barrier link's polish): start at the previous primal-dual point.
WARM_OPTIONS: Mapping[str, Any] = MappingProxyType({
    **SOLVE_OPTIONS,
    "warm_start_init_point": "yes",
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
    "mu_init": 1e-6,
    # adaptive mu cuts the warm solves' iterations several-fold; cold solves keep IPOPT's default (monotone), which
    # does better on pushing (BENCHMARKS.md, "Numbers behind the code's choices")
    "mu_strategy": "adaptive",
})

#: The homotopy's warm stages (``homotopy.py``; FESD's homotopy merges its own warm options over these):
#: ``WARM_OPTIONS`` with MUMPS' scaling off (``mumps_scaling`` 0 = MUMPS' ICNTL(8) 0; IPOPT's default 77 lets MUMPS
#: choose one). At a warm start the barrier diagonal spans many orders; the automatic choice scales by the
#: maximum-weight matching of the solve's first KKT matrix, with which MUMPS declared the later matrices singular,
#: and IPOPT raised its Hessian perturbation and refactorized with ever more delayed pivots, for minutes in one
#: iteration on large fixed grids (docs/fesd.md, "Warm stages without MUMPS' scaling"). Without the scaling every
#: warm stage converges and the bundled contact examples take the same iterations; ``mumps_permuting_scaling`` 0
#: and SPRAL were measured too (BENCHMARKS.md §18).
HOMOTOPY_WARM_OPTIONS: Mapping[str, Any] = MappingProxyType({**WARM_OPTIONS, "mumps_scaling": 0})

#: The polish (``polish.py``): MUMPS without threshold pivoting at first (IPOPT raises the pivot tolerance itself,
#: up to ``mumps_pivtolmax``, when a factorization is inaccurate). On a large, degenerate fixed problem the delayed
#: pivots of threshold pivoting filled the factor nearly dense, and MUMPS reallocated and refactorized for minutes
#: in the first iteration before the polish failed; without them it fails at once and the relaxed solution stays.
#: Not for the homotopy's warm stages: there it broke warm steps that pivoting solves (BENCHMARKS.md, "Numbers
#: behind the code's choices").
NO_DELAYED_PIVOTS: Mapping[str, Any] = MappingProxyType({"mumps_pivtol": 0.0})
