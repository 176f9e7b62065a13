"""Finite elements with switch detection (FESD): the option object and the grid it moves.

With ``FESD(...)`` the element lengths ``h_t`` become decision variables (one per element, the last entry of the
element block, see ``layout.py``), bounded to ``step_bounds`` times the nominal length. The elements are grouped
into *intervals* whose total length is fixed (the control grid's intervals, or the whole horizon): inside an
interval the boundaries move so that a change of the active set of the complementarity pairs happens exactly at an
element boundary (the cross-complementarity rows of ``complementarity/cross.py``), and *step equilibration* fixes
the lengths where nothing switches. Nurkanović, Sperl, Albrecht and Diehl, "Finite elements with switch detection
for direct optimal control of nonsmooth systems" (Numer. Math. 2024); docs/fesd.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import IncompatibleOptionsError

Equilibration = Literal["direct", "l2_relaxed_scaled", "heuristic_delta", "heuristic_mean"]


@dataclass(frozen=True)
class FESD:
    """Element lengths as variables, switches at element boundaries.

    ``step_bounds``: ``(lo, hi)`` with ``0 < lo <= 1 <= hi``: ``lo * h_nominal <= h_t <= hi * h_nominal``.
    ``elements_per_interval``: elements whose lengths sum to their nominal total (None: the control grid's
    ``elements_per_interval`` when the problem holds controls piecewise constant, else the whole horizon).
    ``equilibration``: how lengths are fixed where nothing switches (the switch indicator ``nu_t`` of the boundary
    between elements t-1 and t is zero exactly when a pair changes its active side there):
    ``"direct"`` the rows ``nu_t (h_t - h_{t-1}) = 0``; ``"l2_relaxed_scaled"`` the cost
    ``rho * tanh(nu_t / sigma) (h_t - h_{t-1})^2``; ``"heuristic_delta"`` the cost ``rho (h_t - h_{t-1})^2``;
    ``"heuristic_mean"`` the cost ``rho (h_t - h_nominal)^2``. ``rho``, ``sigma``: their weight and scale.
    ``boundary``: which gap of a pair ``g1 ⊥ g2`` is also complemented at the previous element's last point (the
    boundary point): ``"second"`` (``g1_{t,k} g2_{t-1,K}``; right when g2 is a function of the state, as Stewart's
    lambda or a contact gap, and g1 a multiplier that may jump), ``"first"``, ``"both"``, or ``"auto"``: the
    problem's ``fesd_boundary`` attribute when it has one (the Filippov problems of ``pyrobocop.filippov`` do), else
    ``"both"``. Inside an element every point's g1 is complemented with every point's g2 (one relaxed row per
    pair and point: ``g1_{t,k} * (sum_j g2_{t,j} + g2_{t-1,K})``).
    """

    step_bounds: tuple[float, float] = (0.1, 2.0)
    elements_per_interval: int | None = None
    equilibration: Equilibration = "l2_relaxed_scaled"
    rho: float = 100.0
    sigma: float = 0.1
    boundary: Literal["auto", "first", "second", "both"] = "auto"

    def __post_init__(self) -> None:
        try:
            lo, hi = (float(v) for v in self.step_bounds)
        except (TypeError, ValueError):
            raise IncompatibleOptionsError(
                f"FESD(step_bounds={self.step_bounds!r}): expected a pair (lo, hi) of numbers") from None
        if not (0 < lo <= 1 <= hi < math.inf):
            raise IncompatibleOptionsError(
                f"FESD(step_bounds={self.step_bounds!r}): expected 0 < lo <= 1 <= hi < inf (factors of the nominal "
                "element length)")
        object.__setattr__(self, "step_bounds", (lo, hi))
        n = self.elements_per_interval
        if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
            raise IncompatibleOptionsError(f"FESD(elements_per_interval={n!r}): expected an integer >= 1 or None")
        if self.equilibration not in ("direct", "l2_relaxed_scaled", "heuristic_delta", "heuristic_mean"):
            raise IncompatibleOptionsError(
                f"FESD(equilibration={self.equilibration!r}): expected 'direct', 'l2_relaxed_scaled', "
                "'heuristic_delta' or 'heuristic_mean'")
        if self.boundary not in ("auto", "first", "second", "both"):
            raise IncompatibleOptionsError(
                f"FESD(boundary={self.boundary!r}): expected 'auto', 'first', 'second' or 'both'")
        for name in ("rho", "sigma"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (0 < value < math.inf):
                raise IncompatibleOptionsError(f"FESD({name}={value!r}): expected a finite number > 0")

    def intervals(self, T: int, control_elements: int | None) -> np.ndarray:
        """Interval index of each of the T elements (``control_elements``: the control grid's interval length, if
        any)."""
        n = self.elements_per_interval or control_elements or T
        return np.arange(T) // n
