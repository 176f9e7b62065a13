"""Complementarity reformulations: the paper's five choices and a warm-started homotopy.

Every reformulation is a frozen object with ``build(tr) -> NLP`` and
``run(nlp, make_solver, z0=None, lam_z0=None, lam_g0=None) -> (results, history)``; ``solve(...,
complementarity=...)`` takes one of them (``None`` picks ``default()``).
"""

from __future__ import annotations

from typing import Any

from ..errors import IncompatibleOptionsError
from ..protocol.spec import ProblemSpec
from .base import PairGaps, pair_gaps, products, residual
from .delta import BarrierLinked
from .relaxation import PerElement, PerPair

__all__ = ["BarrierLinked", "PairGaps", "PerElement", "PerPair", "default", "pair_gaps", "products", "residual",
           "resolve"]


def default() -> Any:
    """The reformulation used when ``complementarity=None``."""
    return PerPair(delta=BarrierLinked())


def resolve(spec: ProblemSpec, option: Any) -> Any:
    """The reformulation strategy for ``spec``: None without pairs, else ``option`` or the default."""
    if spec.n_cc == 0:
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
    return option
