"""Build-path options and the record of which path a transcription took (``Stats.build_path``).

Three paths (DEVELOPERS.md, "Build paths"):

* ``symbolic-time``: user code traced once with a symbolic ``t``; one element function mapped over all elements;
* ``grouped``: user code needs a float ``t``; every point is traced with its float time (recorded on a tape,
  ``protocol/tape.py``, or, where that is not possible, traced with SX scalars), the traces are grouped by
  expression structure (``grouping.py``) and each group's element function is mapped over its elements, with the
  constants that differ between elements as numeric per-element inputs;
* ``per-point``: what cannot be grouped; every element is expanded separately and CasADi differentiates the whole
  graph (no element maps).

On the first two paths an element larger than ``Tracing.inline_limit`` SX instructions stays a function call
(``map`` not expanded into one SX graph per element), so the build grows with one element plus T.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from ..errors import IncompatibleOptionsError


class PathKind(Enum):
    SYMBOLIC_TIME = "symbolic-time"
    GROUPED = "grouped"
    PER_POINT = "per-point"


@dataclass(frozen=True)
class Tracing:
    """How ``transcribe`` traces user code and assembles the element functions.

    ``symbolic_time``: try one trace with a symbolic time first. ``grouping``: group float-time traces by
    structure (False: per-point). ``max_groups``: more distinct structures than this go per-point (each group
    costs one element derivative build). ``inline_limit``: SX instructions of one element's rows and cost above
    which the mapped element stays a function call instead of being expanded per element (default 5,000: the
    bundled examples' elements have 30-310, a GP model over 1,000 points 19,500; expanding T = 100 copies of that
    one costs seconds of build, and the evaluations are as fast either way). ``map_threads``: threads
    evaluating a non-expanded map (CasADi ``map(n, "thread", k)``; 1 = serial). ``recording``: record calls of user
    code on tapes (``protocol/tape.py``) and build their SX graphs in bulk (``protocol/emit.py``): the symbolic-time
    trace and, on the grouped path, each float-time call (False: ``Scalar`` traces only, one SX node per operation
    from Python; the same expressions, built much slower: BENCHMARKS.md §17).
    """

    symbolic_time: bool = True
    grouping: bool = True
    recording: bool = True
    max_groups: int = 32
    inline_limit: int = 5_000
    map_threads: int = 1

    def __post_init__(self) -> None:
        if self.max_groups < 1 or self.inline_limit < 0 or self.map_threads < 1:
            raise IncompatibleOptionsError(
                f"Tracing needs max_groups >= 1, inline_limit >= 0, map_threads >= 1; got {self}")


@dataclass(frozen=True)
class BuildPath:
    """Which path ``transcribe`` took and why: ``str(path)`` is e.g. ``grouped (2 structures, 3 data columns;
    recorded, 2 calls of user code for 40 points; needs a float t: SymbolicTruthError)``.

    ``reason``: why not the symbolic-time path (and, per-point, why not grouped); ``traces``: on the grouped path,
    how the float-time points were traced (``recorded``, or ``SX traces (why not recorded)``) and how many calls of
    user code that took."""

    kind: PathKind
    reason: str = ""
    n_groups: int = 0
    n_data: int = 0  # data columns summed over the groups
    inlined: bool = True  # False: the mapped element functions stay function calls
    traces: str = ""

    def __str__(self) -> str:
        if self.kind is PathKind.PER_POINT:
            return f"per-point ({self.reason})"
        details = []
        if self.kind is PathKind.GROUPED:
            details += [f"{self.n_groups} structure{'s' * (self.n_groups != 1)}",
                        f"{self.n_data} data column{'s' * (self.n_data != 1)}"]
        if not self.inlined:
            details.append("element kept as a call")
        text = ", ".join(details)
        if self.kind is PathKind.GROUPED:
            text = "; ".join(part for part in (text, self.traces, self.reason) if part)
        return self.kind.value + (f" ({text})" if text else "")
