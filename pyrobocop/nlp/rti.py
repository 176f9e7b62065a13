"""Real-time iteration (RTI): one SQP step per solve (CasADi's ``sqpmethod`` with ``max_iter = 1``), for a
controller that re-linearises at the shifted previous plan every sample instead of converging.

The QP of the step is solved by qpOASES (active set, on the NLP as it is) or HPIPM (interior point with a Riccati
recursion, on the stage-wise form: ``stagewise.py``). The Lagrangian Hessian is exact and made positive definite
block by block (``convexify``), since both QP solvers need a convex QP. A step whose QP was solved ends with
``Status.REAL_TIME_ITERATION`` (not a success: the point is not an optimum; ``MPCController`` applies it by
design); a QP its solver did not solve (failed, or stopped at ``qp_max_iter``) gives ``Status.QP_FAILED`` with the
start as the last iterate. The IPOPT options of a solve are not used (one step, no tolerance),
except ``max_iter``, which RTI ignores too: its budget is one step by definition.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import IncompatibleOptionsError
from .backend import MappedSolver, option_items, reject_extras
from .problem import NLP
from .solver import SolveInputs, SolverChoice
from .stagewise import stagewise
from .status import Status

QP_SOLVERS = ("qpoases", "hpipm")
CONVEXIFY = ("regularize", "eigen-reflect", "eigen-clip")
#: HPIPM's iteration limit when ``RTI(qp_max_iter=None)`` (an interior-point method: iterations do not grow with the
#: horizon as an active set's do)
HPIPM_MAX_ITER = 200


@dataclass(frozen=True)
class RTI(SolverChoice):
    """One SQP step per solve. ``qpsol``: ``"qpoases"`` (default) or ``"hpipm"`` (needs the stage-wise layout).
    ``convexify``: how the Hessian is made positive definite (``sqpmethod``'s ``convexify_strategy``).
    ``qp_max_iter``: the QP solver's iteration limit (qpOASES: working-set changes, ``nWSR``); None: qpOASES's own
    rule, 5·(variables + rows) (a cold active-set start adds the equality rows one by one, so a fixed limit is too
    small for long horizons), HPIPM ``HPIPM_MAX_ITER``. ``qp_options``: more options of the QP solver's CasADi
    interface (a mapping or pairs, e.g. ``{"hpipm.mode": "balance"}``).
    What the QP solver prints (qpOASES's banner, CasADi's dump of a failed QP) goes to the log at DEBUG unless the
    solve is ``verbose``."""

    qpsol: str = "qpoases"
    convexify: str = "eigen-clip"
    qp_max_iter: int | None = None
    qp_options: tuple[tuple[str, Any], ...] = ()

    name = "RTI"

    def __post_init__(self) -> None:
        if self.qpsol not in QP_SOLVERS:
            raise IncompatibleOptionsError(f"RTI(qpsol={self.qpsol!r}): expected one of {QP_SOLVERS}")
        if self.convexify not in CONVEXIFY:
            raise IncompatibleOptionsError(f"RTI(convexify={self.convexify!r}): expected one of {CONVEXIFY}")
        limit = self.qp_max_iter
        if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
            raise IncompatibleOptionsError(f"RTI(qp_max_iter={limit!r}): expected None or an integer >= 1")
        object.__setattr__(self, "qp_options", option_items("RTI(qp_options=...)", self.qp_options))

    def solver(self, nlp: NLP, ipopt_options: Mapping[str, Any], verbose: bool = False,
               inputs: SolveInputs | None = None, **kwargs: Any) -> RTISolver:
        reject_extras(f"RTI(qpsol={self.qpsol!r})", kwargs)
        return RTISolver(nlp, self, verbose, inputs=inputs)


class RTISolver(MappedSolver):
    plugin = "sqpmethod"

    def __init__(self, nlp: NLP, rti: RTI, verbose: bool = False, inputs: SolveInputs | None = None) -> None:
        structured = rti.qpsol == "hpipm"
        limit = rti.qp_max_iter
        if structured:
            qp_options = {**stagewise(nlp).structure(), "hpipm.iter_max": HPIPM_MAX_ITER if limit is None else limit}
        else:
            qp_options = {"printLevel": "none" if not verbose else "medium"}
            if limit is not None:  # else CasADi's default, qpOASES's 5·(variables + rows)
                qp_options["nWSR"] = limit
        opts = {"max_iter": 1, "max_iter_ls": 0, "qpsol": rti.qpsol,
                "qpsol_options": {**qp_options, "error_on_fail": True, **dict(rti.qp_options)},
                "convexify_strategy": rti.convexify, "print_header": verbose, "print_iteration": verbose,
                "print_status": verbose}
        super().__init__(nlp, opts, stage_wise=structured, inputs=inputs, quiet=not verbose)

    def run(self, p: np.ndarray, args: dict) -> Status | None:
        # the QP solver raises when it fails or stops at its iteration limit (error_on_fail), so a step from an
        # unsolved QP is never taken for a real-time iteration
        try:
            return super().run(p, args)
        except RuntimeError as exc:
            if "conic" not in str(exc) and "qpsol" not in str(exc):
                raise
            return Status.QP_FAILED

    def status_of(self, stats: Mapping[str, Any]) -> Status:
        name = str(stats.get("return_status", ""))
        if name == "Maximum_Iterations_Exceeded":  # the one step was taken; sqpmethod's tests not yet met
            return Status.REAL_TIME_ITERATION
        return Status.from_ipopt(name)
