"""Switch times and active sides of the complementarity pairs, read from a solved trajectory.

A pair ``g1 ⊥ g2`` has *side* 1 where ``g1 = 0`` (``g1 <= g2``) and side 2 where ``g2 = 0``. On a fixed grid the
side is read per collocation point and a switch is placed where the difference ``g1 - g2`` crosses zero between two
neighbouring points, by linear interpolation in time (first-order accurate, as the fixed grid itself). With FESD
(``transcription/fesd.py``) a pair keeps one side over each element (the sums of its gaps over the element decide)
and a switch is the element boundary where the side changes: exact up to the complementarity residual.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..complementarity.base import gap_values
from ..protocol.spec import ProblemSpec


@dataclass(frozen=True)
class Switch:
    """Pair ``pair`` changes from side ``before`` to side ``after`` at ``time`` (between elements ``element - 1``
    and ``element`` with FESD; inside or at the end of element ``element`` on a fixed grid)."""

    pair: int
    label: str
    time: float
    element: int
    before: int
    after: int


@dataclass(frozen=True)
class Switches:
    """Every switch in time order, the side of every pair per element (T, n_cc) and whether the times are exact
    element boundaries (FESD) or interpolated (fixed grid)."""

    switches: tuple[Switch, ...]
    element_sides: np.ndarray
    exact: bool

    def times(self, pair: int | None = None) -> np.ndarray:
        """The switch times (of one pair, or of all)."""
        return np.array([s.time for s in self.switches if pair is None or s.pair == pair])

    def to_dict(self) -> dict:
        return {"exact": self.exact, "times": [s.time for s in self.switches],
                "switches": [vars(s).copy() for s in self.switches],
                "element_sides": self.element_sides.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> Switches:
        return cls(switches=tuple(Switch(**s) for s in d["switches"]),
                   element_sides=np.asarray(d["element_sides"], dtype=int).reshape(-1, 0 if not d["element_sides"]
                                                                                   else len(d["element_sides"][0])),
                   exact=bool(d["exact"]))


def find_switches(spec: ProblemSpec, y: np.ndarray, times: np.ndarray, collocation_times: np.ndarray,
                  exact: bool) -> Switches:
    """The switches of every pair (``exact``: the trajectory comes from FESD, see the module docstring)."""
    g1, g2 = gap_values(spec, y)
    K, n = g1.shape[1:]
    element_sides = np.where(g1.sum(axis=1) <= g2.sum(axis=1), 1, 2)
    found: list[Switch] = []
    pairs = spec.pairs
    assert pairs is not None  # switches are asked for only with complementarity pairs
    for i in range(n):
        label = pairs.label(i)
        if exact:
            for t in np.flatnonzero(element_sides[1:, i] != element_sides[:-1, i]) + 1:
                found.append(Switch(i, label, float(times[t]), int(t), int(element_sides[t - 1, i]),
                                    int(element_sides[t, i])))
            continue
        d = (g1[:, :, i] - g2[:, :, i]).reshape(-1)
        tk = collocation_times.reshape(-1)
        side = np.where(d <= 0, 1, 2)
        for j in np.flatnonzero(side[1:] != side[:-1]):
            a, b = d[j], d[j + 1]
            frac = a / (a - b) if a != b else 0.5
            time = float(tk[j] + frac * (tk[j + 1] - tk[j]))
            found.append(Switch(i, label, time, int((j + 1) // K), int(side[j]), int(side[j + 1])))
    found.sort(key=lambda s: (s.time, s.pair))
    return Switches(tuple(found), element_sides, exact)


def switch_report(spec: ProblemSpec, y: np.ndarray, times: np.ndarray, collocation_times: np.ndarray,
                  exact: bool) -> dict:
    """``find_switches`` as the JSON digest ``solve`` stores in ``Solution.report["switches"]``."""
    return find_switches(spec, y, times, collocation_times, exact).to_dict()
