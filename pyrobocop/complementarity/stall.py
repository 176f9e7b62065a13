"""The stall guard of the homotopy's warm stages: stop a warm stage whose latest iteration took far longer than its
earlier ones, so that the homotopy retries it cold at once.

The known cause (docs/fesd.md, BENCHMARKS.md §18): at a warm start whose barrier diagonal spans many orders, MUMPS'
threshold pivoting delays pivots until the factor is nearly dense, and IPOPT reallocates MUMPS' workspace and
refactorizes for minutes inside one iteration, then often fails in the restoration phase. IPOPT calls CasADi's
``iteration_callback`` only between iterations, so the guard cannot cut the slow iteration itself: it stops the
stage after it (CasADi's ``User_Requested_Stop``), before the next slow iteration, and the homotopy runs the stage
and every later one cold (a stage that stalled once stalls again warm from the next stage's start).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..errors import IncompatibleOptionsError


@dataclass(frozen=True)
class StallGuard:
    """Stop a warm stage after an iteration that took more than ``max(floor_s, factor * median)`` seconds, where
    ``median`` is the median wall time of the stage's earlier iterations (the first iteration, with no earlier one,
    is measured against ``floor_s`` alone; the time up to IPOPT's iteration 0, its initialization, is not an
    iteration). ``floor_s`` > 0, ``factor`` >= 1."""

    floor_s: float = 5.0
    factor: float = 20.0

    def __post_init__(self) -> None:
        for name, value, low in (("floor_s", self.floor_s, 0.0), ("factor", self.factor, 1.0)):
            if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) \
                    or value < low or (name == "floor_s" and value == low):
                raise IncompatibleOptionsError(
                    f"StallGuard({name}=...) must be a finite number {'>' if name == 'floor_s' else '>='} {low:g}; "
                    f"got {value!r}")

    def limit(self, earlier: list[float]) -> float:
        """The longest an iteration may take after the ``earlier`` iterations' wall times (seconds)."""
        return max(self.floor_s, self.factor * float(np.median(earlier))) if earlier else self.floor_s


class Watch(ca.Callback):
    """IPOPT's iteration callback: times the iterations of one run and requests a stop (returns 1) after one that
    exceeds the guard's limit. ``reset()`` before every run; ``record`` then describes the stop, or is None."""

    def __init__(self, guard: StallGuard, nx: int, ng: int, npar: int) -> None:
        ca.Callback.__init__(self)
        self.guard = guard
        self.sizes = {"x": nx, "f": 1, "g": ng, "lam_x": nx, "lam_g": ng, "lam_p": npar}
        self.reset()
        self.construct("stall_guard", {})

    def reset(self) -> None:
        self.last: float | None = None
        self.durations: list[float] = []
        self.record: dict[str, Any] | None = None

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.sizes[ca.nlpsol_out(i)], 1)

    def eval(self, arg: Any) -> list[ca.DM]:
        now = time.perf_counter()
        if self.last is None:  # iteration 0: IPOPT's initialization ends here
            self.last = now
            return [ca.DM(0)]
        took, earlier = now - self.last, self.durations
        self.last = now
        limit = self.guard.limit(earlier)
        if took > limit:
            self.record = {"iteration": len(earlier) + 1, "iteration_s": took, "limit_s": limit,
                           "median_earlier_s": float(np.median(earlier)) if earlier else None}
            return [ca.DM(1)]
        earlier.append(took)
        return [ca.DM(0)]
