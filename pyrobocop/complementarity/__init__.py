"""Complementarity reformulations: the paper's five choices and a warm-started homotopy.

Every reformulation is a frozen object with ``build(tr) -> NLP`` and
``run(nlp, make_solver, z0=None, lam_z0=None, lam_g0=None, tol=1e-6) -> (results, history)`` (``tol``: ``solve``'s
``complementarity_tol``, which a multi-solve strategy may stop at): the contract of ``base.Reformulation``, which
the bundled ones derive from. ``solve(..., complementarity=...)`` takes one of them (``None`` picks ``default()``).
"""

from __future__ import annotations

import warnings

from ..errors import IncompatibleOptionsError
from ..protocol.spec import ProblemSpec
from .base import PairGaps, Reformulation, pair_gaps, products, residual
from .compat import from_original
from .cross import with_fesd
from .delta import BarrierLinked
from .homotopy import Homotopy
from .penalty import Penalty
from .relaxation import PerElement, PerPair
from .report import ComplementarityReport, build_report, complementarity_report
from .stall import StallGuard

__all__ = ["BarrierLinked", "ComplementarityReport", "Homotopy", "PairGaps", "Penalty", "PerElement", "PerPair",
           "Reformulation", "StallGuard", "build_report", "complementarity_report", "default", "from_original",
           "pair_gaps", "products", "residual", "resolve", "summary_report", "with_fesd"]


def summary_report(spec: ProblemSpec, y, u, collocation_times, tol: float) -> dict:
    """The JSON digest of the per-pair report that ``solve`` stores in ``Solution.report["complementarity"]``."""
    return build_report(spec, y, u, collocation_times, tol=tol).to_dict()


def default() -> Reformulation:
    """The reformulation used when ``complementarity=None``: ``Homotopy(per_element=True)``.

    Chosen on the bundled contact examples (bench/results_complementarity.md; the numbers in BENCHMARKS.md, "Numbers
    behind the code's choices"): like the per-pair homotopy it solved every example on every scheme tried, with the
    fewest iterations on pushing and ties elsewhere; the barrier link failed or found a worse local solution on
    VBP-3, fixed deltas end relaxed or take several times the iterations, and the penalty needs a weight per
    problem.
    """
    return Homotopy(per_element=True)


#: The homotopy FESD uses by default: from delta = 1 down by factors of 10 (a first delta of 1e-2, the default
#: homotopy's, left small problems locally infeasible: BENCHMARKS.md, "Numbers behind the code's choices").
FESD_DELTAS = (1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8)

#: Warm options of FESD's homotopy stages: the previous stage's primal point only, IPOPT's own mu_init (0.1). The
#: element lengths move between stages, so the previous multipliers are a poor start (measured: BENCHMARKS.md,
#: "Numbers behind the code's choices"). MUMPS' automatic scaling stays (``mumps_scaling`` 77, IPOPT's default, over
#: the fixed grid's warm 0): these starts are not the close primal-dual ones whose barrier diagonal spans many orders,
#: and without it the sliding-mode OCP took more iterations and time (BENCHMARKS.md §18).
FESD_WARM_OPTIONS = {"warm_start_init_point": "no", "mu_init": 0.1, "mumps_scaling": 77}


#: FESD's homotopy tries the polish after each stage from delta = 1e-4 on and stops at the first one that is
#: complementary: the same optima in a fraction of the iterations (BENCHMARKS.md, "Numbers behind the code's choices").
FESD_POLISH_FROM = 1e-4


def fesd_default() -> Reformulation:
    """The reformulation used with ``FESD`` when ``complementarity=None``: ``Homotopy(deltas=FESD_DELTAS,
    warm_options=FESD_WARM_OPTIONS, polish_from=FESD_POLISH_FROM)``."""
    return Homotopy(deltas=FESD_DELTAS, warm_options=FESD_WARM_OPTIONS, polish_from=FESD_POLISH_FROM)


def resolve(spec: ProblemSpec, option: object) -> Reformulation | None:
    """The reformulation strategy for ``spec``: None without pairs, else ``option`` or the default."""
    if spec.n_cc == 0:
        if getattr(option, "original", False):
            warnings.warn(f"complementarity={option!r} (the original's options) ignored: {spec.name} declares no "
                          "complementarity pairs (n_cc = 0); the original ignored them too", UserWarning, stacklevel=4)
            return None
        if option is not None:
            raise IncompatibleOptionsError(
                f"complementarity={option!r} was given but {spec.name} declares no complementarity pairs (n_cc = 0)"
            )
        return None
    if option is None:
        return default()
    if isinstance(option, BarrierLinked):
        raise IncompatibleOptionsError(
            "complementarity=BarrierLinked() is a choice of delta, not a reformulation: pass "
            "PerPair(delta=BarrierLinked()) or PerElement(delta=BarrierLinked())"
        )
    if not (callable(getattr(option, "build", None)) and callable(getattr(option, "run", None))):
        raise IncompatibleOptionsError(
            f"complementarity={option!r} is not a reformulation; use PerPair(...), PerElement(...), Penalty(...) "
            "or Homotopy(...)"
        )
    return option  # type: ignore[return-value]  # a duck-typed strategy with build and run is taken as one
