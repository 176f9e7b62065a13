"""Complementarity reformulations (the paper's five choices and a homotopy)."""

from __future__ import annotations

from typing import Any

from ..errors import IncompatibleOptionsError
from ..protocol.spec import ProblemSpec
from .base import PairGaps, pair_gaps, products, residual

__all__ = ["PairGaps", "pair_gaps", "products", "residual", "resolve"]


def resolve(spec: ProblemSpec, option: Any) -> Any:
    """The reformulation strategy for ``spec``: None without pairs, else ``option`` or the default."""
    if spec.n_cc == 0:
        if option is not None:
            raise IncompatibleOptionsError(
                f"complementarity={option!r} was given but {spec.name} declares no complementarity pairs (n_cc = 0)"
            )
        return None
    raise IncompatibleOptionsError("complementarity reformulations are not available yet")
