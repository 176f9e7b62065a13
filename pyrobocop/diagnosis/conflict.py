"""A minimal conflicting set of groups by a deletion filter over elastic solves.

Invariant: the working set S of relaxable groups is infeasible (its elastic optimum needs a positive slack). A test
leaves a chunk C out and re-solves the elastic problem over S \\ C:

* still infeasible: C is not needed for the conflict, S becomes S \\ C;
* feasible: C holds a member of every conflict inside S; a single group is kept, a larger chunk is split in two.

"Needed" stays true when S shrinks (a subset of a feasible set of constraints is feasible), "not needed" does not:
so each round tests up to ``round_size`` chunks against the same S (in parallel on the batch runner), keeps every
"needed" answer, applies the first "not needed" one and tests the other "not needed" chunks again. The result
depends on ``round_size`` and the order of the groups, never on how many workers ran the tests. The groups the
first elastic solve left unrelaxed are tried first as one chunk (usually most of them are not needed, and one solve
drops them all); the others one by one. The elastic problem is not convex: a test that finds a positive slack from
the first elastic solution is solved again from a point where the dynamics hold (``diagnose._Context.solve``), and
"not needed" takes both; a test therefore costs one or two solves. A solve that does not converge counts as
"needed" (the group is kept and the set is reported as not proven minimal). ``max_solves`` bounds the number of
solves; when it is reached the working set is still a conflicting set, reported as not proven minimal.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

#: tests of active masks of groups -> per mask (True: feasible, False: infeasible, None: undecided; solves made)
Tests = Callable[[Sequence[np.ndarray]], list[tuple[bool | None, int]]]


@dataclass(frozen=True)
class ConflictSearch:
    """The outcome of the filter: the groups of the conflicting set, whether it is proven minimal, the solves
    made (the first elastic solve excluded) and the rounds of tests."""

    members: tuple[int, ...]
    proven: bool
    solves: int
    rounds: int


def deletion_filter(relaxable: Sequence[int], first_violation: np.ndarray, n_groups: int, tests: Tests,
                    tol: float, max_solves: int, round_size: int) -> ConflictSearch:
    """Run the filter over the groups ``relaxable`` (indices into ``n_groups`` groups) from the violations of the
    first elastic solve; ``tests`` runs a list of active masks (the batch runner)."""
    S = {int(g) for g in relaxable}
    zero = [g for g in sorted(S) if not first_violation[g] > tol]
    rest = sorted((g for g in S if first_violation[g] > tol), key=lambda g: (first_violation[g], g))
    queue: list[tuple[int, ...]] = ([tuple(zero)] if zero else []) + [(g,) for g in rest]
    kept: set[int] = set()
    undecided = False
    solves = rounds = 0
    while queue:
        room = (max_solves - solves) // 2  # a test may cost two solves
        if room < 1:
            break
        batch = queue[: min(round_size, room)]
        masks = []
        for chunk in batch:
            mask = np.zeros(n_groups, bool)
            mask[sorted(S - set(chunk))] = True
            masks.append(mask)
        answers = tests(masks)
        solves += sum(n for _, n in answers)
        rounds += 1
        front: list[tuple[int, ...]] = []
        removed = False
        for chunk, (feasible, _) in zip(batch, answers, strict=True):
            if feasible is False:
                if not removed:
                    S -= set(chunk)
                    removed = True
                else:
                    front.append(chunk)  # tested against a set that has shrunk since: test again
                continue
            undecided |= feasible is None
            if len(chunk) == 1:
                kept.add(chunk[0])
            else:
                half = len(chunk) // 2
                front += [chunk[:half], chunk[half:]]
        queue = front + queue[len(batch):]
    proven = not queue and not undecided
    return ConflictSearch(members=tuple(sorted(S)), proven=proven, solves=solves, rounds=rounds)
