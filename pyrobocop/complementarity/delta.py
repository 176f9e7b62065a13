"""How the relaxation parameter delta is chosen: a fixed number, or ``BarrierLinked`` (delta follows IPOPT's mu).

``BarrierLinked`` is the paper's choices (iii)/(iv): within one IPOPT run, after every iteration k,

    delta_k = max(floor, min(delta_{k-1}, scale * mu_k)),        delta_{-1} = initial,

so delta is non-increasing and never below ``floor``; IPOPT evaluates the constraints of iteration k+1 (its line
search trial points) with ``delta_k``. ``Solution.stats.history["delta"][k]`` is ``delta_k``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .._validate import is_finite_real
from ..errors import IncompatibleOptionsError


@dataclass(frozen=True)
class BarrierLinked:
    """delta tied to IPOPT's barrier parameter mu, iteration by iteration, inside one IPOPT run.

    ``floor`` (> 0): the smallest delta. The default 1e-9 lets the final products fall below the default
    ``complementarity_tol`` of 1e-6; the original used 1e-6 (``original=True``).
    ``scale`` (> 0): delta follows ``scale * mu``.
    ``initial``: delta before IPOPT's first iteration (default 0.1 = IPOPT's default ``mu_init``).
    ``polish``: when IPOPT stops at an iterate that violates the rows with the last delta (see below), run one short
    warm-started solve with delta fixed at that value (``history["solve"]`` is 1 for its iterations).
    ``original=True`` reproduces the original's rule (quirk 8 in docs/reference/original-quirks.md): floor 1e-6,
    delta_prev = 1.0 and mu = 0.1 before the first iteration, IPOPT's own ``constr_viol_tol``, no polish.

    With IPOPT's default ``mu_strategy monotone``, mu (hence delta) changes only between barrier subproblems, where
    IPOPT also resets its filter; with ``mu_strategy adaptive`` delta changes at every iteration. Either way IPOPT
    keeps the constraint values of the current iterate computed with the previous delta (it caches them by x), so
    the final products are bounded by the delta of the last-but-one iteration only (hence ``polish``); pyrobocop also
    tightens ``constr_viol_tol`` to 1e-7 by default (IPOPT's own test would allow products of delta + 1e-6).
    """

    floor: float = 1e-9
    scale: float = 1.0
    initial: float = 0.1
    polish: bool = True
    original: bool = False

    def __post_init__(self) -> None:
        for name in ("floor", "scale", "initial"):
            value = getattr(self, name)
            if not is_finite_real(value) or value <= 0:
                raise IncompatibleOptionsError(f"BarrierLinked({name}=...) must be a finite number > 0; got {value!r}")
        if self.original:
            object.__setattr__(self, "floor", 1e-6)
            object.__setattr__(self, "scale", 1.0)
            object.__setattr__(self, "initial", 0.1)
            object.__setattr__(self, "polish", False)

    def update(self, previous: float, mu: float) -> float:
        """The delta after an iteration whose barrier parameter is ``mu``."""
        return max(self.floor, min(previous, self.scale * mu))

    @property
    def first(self) -> float:
        """delta in force before IPOPT's first iteration."""
        return self.update(1.0, self.initial) if self.original else max(self.floor, self.initial)


def check_delta(owner: str, delta: object) -> float | BarrierLinked:
    """``delta`` validated: a finite number >= 0 or a ``BarrierLinked``; else an error naming ``owner``."""
    if isinstance(delta, BarrierLinked):
        return delta
    if not is_finite_real(delta) or delta < 0:
        raise IncompatibleOptionsError(
            f"{owner}(delta=...) must be a finite number >= 0 or BarrierLinked(); got {delta!r}"
        )
    return float(delta)
