"""FATROP (an interior-point method with a Riccati-recursion linear solver, in the casadi wheel) on the stage-wise
form of the NLP: ``compile(..., solver=Fatrop())`` or ``CompiledProblem.solve(..., solver=Fatrop())``.

The IPOPT options a solve merges (the caller's, a reformulation's defaults, the warm-start set) are translated where
FATROP has the same option (``TRANSLATED``); IPOPT's own warm-start and strategy switches and its linear solver's
(``mumps_*``) are dropped (``IPOPT_ONLY``, FATROP has no such switch: it starts from the primal point and
``mu_init``, and factorizes with its own Riccati recursion); anything else is refused with an
``IncompatibleOptionsError``, so a budget is never silently lost (FATROP has no wall-time limit).

A homotopy's warm stages start FATROP from the previous stage's primal point only, without multipliers, so
IPOPT's warm barrier ``mu_init`` 1e-6 (right for a primal-dual warm start) is replaced by ``WARM_STAGE_MU_INIT``
(``Fatrop.warm_stage_options``, beneath the homotopy's ``warm_options`` and the user's ``ipopt_options``).
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from ..errors import IncompatibleOptionsError
from .backend import MappedSolver, option_items, reject_extras
from .ipopt import DEFAULT_OPTIONS, SolveInputs
from .problem import NLP
from .solver import SolverChoice
from .stagewise import stagewise
from .status import Status

#: IPOPT option -> FATROP option of the same meaning.
TRANSLATED: Mapping[str, str] = {
    "tol": "tol", "max_iter": "max_iter", "mu_init": "mu_init", "constr_viol_tol": "constr_viol_tol",
    "acceptable_tol": "tol_acceptable", "acceptable_iter": "acceptable_iter", "bound_push": "bound_push",
    "bound_frac": "bound_frac", "warm_start_bound_push": "bound_push", "warm_start_bound_frac": "bound_frac",
}
#: IPOPT options without a FATROP counterpart that only steer IPOPT's own start or strategy (dropped).
IPOPT_ONLY = frozenset({
    "print_level", "sb", "warm_start_init_point", "warm_start_slack_bound_push", "warm_start_slack_bound_frac",
    "warm_start_mult_bound_push", "mu_strategy", "bound_relax_factor",
})
#: IPOPT's linear solver's options (the homotopy's warm stages turn MUMPS' scaling off, the polish its threshold
#: pivoting): dropped too.
IPOPT_LINEAR_SOLVER_PREFIX = "mumps_"
#: ``mu_init`` of a homotopy's warm stages under FATROP (``Fatrop.warm_stage_options``). FATROP gets the previous
#: stage's primal point but no multipliers, so its bound multipliers start at mu / slack: with IPOPT's warm 1e-6 the
#: primal-dual start is far from the central path and FATROP's monotone barrier takes hundreds of iterations per
#: stage (VBP-1, T = 1000: 1385 iterations and a failed stage retried cold). Chosen from 1e-3, 1e-4, 1e-5 by
#: ``bench/bench_fatrop_warm.py`` (BENCHMARKS.md).
WARM_STAGE_MU_INIT = 1e-4


def ipopt_only(key: str) -> bool:
    """Whether the IPOPT option ``key`` is one FATROP drops (``IPOPT_ONLY`` or a linear solver's)."""
    return key in IPOPT_ONLY or key.startswith(IPOPT_LINEAR_SOLVER_PREFIX)


#: FATROP's return flags (``stats()["fatrop"]["return_flag"]``) in pyrobocop's terms.
RETURN_FLAGS: Mapping[int, Status] = {
    0: Status.SOLVE_SUCCEEDED, 1: Status.MAXIMUM_ITERATIONS_EXCEEDED, 2: Status.SOLVED_TO_ACCEPTABLE_LEVEL,
    3: Status.INFEASIBLE_PROBLEM_DETECTED, 4: Status.LINE_SEARCH_FAILED, 5: Status.ERROR_IN_STEP_COMPUTATION,
}


@dataclass(frozen=True)
class Fatrop(SolverChoice):
    """Solve with FATROP on the stage-wise reformulation (``nlp/stagewise.py``: rows and objective terms must each
    lie in one element; it says which one does not).

    ``options``: FATROP's own options by name (``(("mu_init", 1e-4),)`` or a mapping), applied over the translated
    IPOPT ones. Warm starts pass the primal point only (FATROP takes no multipliers): a re-solve from an
    ``initial_guess`` with IPOPT's warm-start ``mu_init`` and bound pushes translated, a homotopy's warm stages with
    ``warm_stage_options``.
    """

    options: tuple[tuple[str, Any], ...] = ()

    name = "Fatrop"

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", option_items("Fatrop(options=...)", self.options))

    def fatrop_options(self, ipopt_options: Mapping[str, Any], verbose: bool) -> dict[str, Any]:
        """FATROP's options for a solve whose merged IPOPT options are ``ipopt_options``."""
        out: dict[str, Any] = {"print_level": 5 if verbose else 0}
        for key, value in {**DEFAULT_OPTIONS, **ipopt_options}.items():
            if key in TRANSLATED:
                out[TRANSLATED[key]] = value
            elif not ipopt_only(key):
                raise IncompatibleOptionsError(
                    f"solver=Fatrop(): FATROP has no equivalent of the IPOPT option {key} = {value!r}"
                    + (" (use max_iter as the per-solve budget)" if key in ("max_wall_time", "max_cpu_time") else "")
                    + "; pass FATROP's own options as Fatrop(options={...})")
        out.update(self.options)
        return out

    def warm_stage_options(self, ipopt_warm: Mapping[str, Any]) -> dict[str, Any]:
        """IPOPT's warm-stage defaults ``ipopt_warm`` for FATROP: the options FATROP takes (the IPOPT-only ones
        left out) with ``mu_init`` = ``WARM_STAGE_MU_INIT``; the bound pushes (1e-9) stay: with FATROP's own 1e-2
        the warm stages of VBP-3 ran out of iterations."""
        kept = {k: v for k, v in ipopt_warm.items() if not ipopt_only(k)}
        return {**kept, "mu_init": WARM_STAGE_MU_INIT}

    def solver(self, nlp: NLP, ipopt_options: Mapping[str, Any], verbose: bool = False,
               inputs: SolveInputs | None = None, **kwargs: Any) -> FatropSolver:
        reject_extras("Fatrop()", kwargs)
        return FatropSolver(nlp, self.fatrop_options(ipopt_options, verbose), inputs=inputs, quiet=not verbose)


class FatropSolver(MappedSolver):
    """FATROP on ``stagewise(nlp)`` with the structure given explicitly (``structure_detection='manual'``)."""

    plugin = "fatrop"

    def __init__(self, nlp: NLP, fatrop_options: Mapping[str, Any], inputs: SolveInputs | None = None,
                 quiet: bool = True) -> None:
        #: the options FATROP was built with (what a solve's merged IPOPT options became)
        self.fatrop_options: Mapping[str, Any] = MappingProxyType(dict(fatrop_options))
        s = stagewise(nlp)
        opts = {"structure_detection": "manual", **s.structure(), "equality": s.equality,
                "fatrop": dict(fatrop_options)}
        super().__init__(nlp, opts, stage_wise=True, inputs=inputs, quiet=quiet)

    def run(self, p: np.ndarray, args: dict) -> Status | None:
        # FATROP reads its options when a solve starts; CasADi then raises for a name FATROP does not know
        try:
            return super().run(p, args)
        except RuntimeError as exc:
            found = re.search(r"Fatrop option not supported: (\w+)", str(exc))
            if found is None:
                raise
            raise IncompatibleOptionsError(f"solver=Fatrop(options=...): FATROP has no option {found.group(1)!r}") \
                from None

    def iterations_of(self, stats: Mapping[str, Any]) -> int:
        # FATROP counts the starting point as an iteration (max_iter = n reports n + 1); IPOPT counts steps
        return max(int(stats.get("iter_count", 0)) - 1, 0)

    def status_of(self, stats: Mapping[str, Any]) -> Status:
        flag = stats.get("fatrop", {}).get("return_flag")
        return RETURN_FLAGS.get(int(flag), Status.UNKNOWN) if flag is not None else Status.UNKNOWN
