"""The original PyRoboCOP's integer options mapped onto reformulation objects, quirks included (for comparisons)."""

from __future__ import annotations

from typing import Any

from ..errors import IncompatibleOptionsError
from .delta import BarrierLinked
from .penalty import Penalty
from .relaxation import PerElement, PerPair


def from_original(compl: int = 0, compladapt: int = 0, compleps: float = 1e-4) -> Any:
    """The reformulation the original builds for ``OCP2NLP(..., compl, compladapt, compleps)``.

    compl 0 per pair, 1 summed per element (with the original's K*n_cc**2 scaling, quirk 5), 2 penalty (weight
    frozen at 1/compleps, or 10 with compladapt, and no quadrature weights: quirks #6, #7); compladapt 1 links delta
    to mu with the original's rule (floor 1e-6, quirk 8).
    """
    if compl not in (0, 1, 2) or compladapt not in (0, 1):
        raise IncompatibleOptionsError(
            f"original options compl = {compl!r}, compladapt = {compladapt!r}: expected compl in {{0, 1, 2}} and "
            "compladapt in {0, 1}"
        )
    if compl == 2:
        return Penalty(weight=10.0 if compladapt else 1.0 / compleps, original=True)
    delta = BarrierLinked(original=True) if compladapt else compleps
    return PerPair(delta=delta) if compl == 0 else PerElement(delta=delta, original=True)
