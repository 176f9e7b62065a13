"""The original PyRoboCOP's integer options mapped onto reformulation objects, quirks included (for comparisons)."""

from __future__ import annotations

from typing import Any

from ..errors import IncompatibleOptionsError
from .delta import BarrierLinked
from .penalty import Penalty
from .relaxation import PerElement, PerPair


def from_original(compl: int = 0, compladapt: int = 0, compleps: float = 1e-4, autodiff: int = 1) -> Any:
    """The reformulation the original builds for ``OCP2NLP(..., compl, compladapt, compleps, autodiff)``.

    compl 0 per pair, 1 summed per element (with the original's K*n_cc**2 scaling, quirk 5), 2 penalty (no
    quadrature weights, quirk 7); compladapt 1 links delta to mu with the original's rule (floor 1e-6, quirk 8).
    ``autodiff`` changes only the penalty: with 1 (ADOL-C tapes) its weight is frozen at 1/compleps, or 10 with
    compladapt (quirk 6); with 0 (hand-written derivatives) the original recomputes 1/delta at every evaluation, so
    with compladapt the weight follows 1/delta(mu), up to 1e6 (``Penalty(linked=BarrierLinked(original=True))``).
    The objects carry ``original=True``: a problem without pairs ignores them with a warning, as the original did.
    """
    if compl not in (0, 1, 2) or compladapt not in (0, 1) or autodiff not in (0, 1):
        raise IncompatibleOptionsError(
            f"original options compl = {compl!r}, compladapt = {compladapt!r}, autodiff = {autodiff!r}: expected "
            "compl in {0, 1, 2}, compladapt in {0, 1} and autodiff in {0, 1}"
        )
    if compl == 2:
        if compladapt and not autodiff:
            return Penalty(original=True, linked=BarrierLinked(original=True))
        return Penalty(weight=10.0 if compladapt else 1.0 / compleps, original=True)
    delta = BarrierLinked(original=True) if compladapt else compleps
    return PerPair(delta=delta, original=True) if compl == 0 else PerElement(delta=delta, original=True)
