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

import numpy as np

from ..errors import IncompatibleOptionsError
from ..nlp.callback import IterationCallback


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


class Watch(IterationCallback):
    """IPOPT's iteration callback: times the iterations of one run and requests a stop after one that exceeds the
    guard's limit. ``reset()`` before every run; ``record`` then describes the stop, or is None."""

    def __init__(self, guard: StallGuard, nx: int, ng: int, npar: int) -> None:
        self.guard = guard
        self.reset()
        super().__init__("stall_guard", nx, ng, npar)

    def reset(self) -> None:
        self.last: float | None = None
        self.durations: list[float] = []
        self.record: dict[str, Any] | None = None

    def after_iteration(self) -> bool:
        now = time.perf_counter()
        if self.last is None:  # iteration 0: IPOPT's initialization ends here
            self.last = now
            return False
        took, earlier = now - self.last, self.durations
        self.last = now
        # the limit is never below the floor: its median is needed only for an iteration above it
        if took > self.guard.floor_s and took > (limit := self.guard.limit(earlier)):
            self.record = {"iteration": len(earlier) + 1, "iteration_s": took, "limit_s": limit,
                           "median_earlier_s": float(np.median(earlier)) if earlier else None}
            return True
        earlier.append(took)
        return False
