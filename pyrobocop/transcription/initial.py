"""The starting point: which state guess IPOPT starts from, chosen by a measured criterion.

xdot is not a variable of the NLP (it is ``X·D/h``), so the class's ``initialpoint`` x guess alone fixes the
derivatives at the start. A poor x guess (all zeros with a pinned final pose, or a guess written for another time
axis) then starts IPOPT far from feasibility, where it may need many iterations or settle in a worse local optimum.
Three state guesses are candidates, each with the class's own y, u and p guesses:

* ``"user"``: the class's x guess, unchanged;
* ``"xdot"``: the class's xdot guess integrated from x(t0) (the state guess whose derivatives *are* the xdot guess);
* ``"linear"``: the straight line in time from x(t0) to the class's final guess moved into the final-state bounds
  (``bounds_finaltime``).

Every candidate is clipped to the state bounds. ``InitialPoint(states="auto")`` (the default) measures each one's
primal infeasibility at the start (the 2-norm of the row violations after the variables are moved into their
bounds, as IPOPT does — the collision variables are computed from each candidate's geometry) and starts from the
user's guess unless another candidate is at least ``keep_ratio`` times less infeasible; then from the least
infeasible one. The user's guess carries information the norm does not see (the shape of a manoeuvre), hence the
ratio; and a guess that keeps every pair of objects at least the margin apart is always kept: which side of each
obstacle it passes is what decides the local optimum (the line to the goal through an obstacle reaches a much worse
final time on the minimum-time pushing scenario), while a class guess that already collides is replaced when a
candidate is measurably less infeasible (the original's car; both in BENCHMARKS.md, "Numbers behind the code's
choices").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import IncompatibleOptionsError
from ..protocol.spec import ProblemSpec

STATE_GUESSES = ("auto", "user", "xdot", "linear")


@dataclass(frozen=True)
class InitialPoint:
    """How the state guess is chosen (see the module docstring).

    ``states``: ``"auto"`` (default: measured choice), or one candidate forced: ``"user"`` (the class's x guess, as
    the original does), ``"xdot"``, ``"linear"``. ``keep_ratio``: how much less infeasible (2-norm) another
    candidate must be for ``"auto"`` to replace the user's guess (≥ 1; 1 picks the least infeasible candidate).
    ``adapt_options``: let IPOPT options follow from measured properties of the start (``nlp/start.py``: zero
    starting multipliers where a row's curvature is extreme, a least-squares primal start for linear
    complementarity systems); False starts IPOPT with its own defaults, as the original does.
    """

    states: str = "auto"
    keep_ratio: float = 2.0
    adapt_options: bool = True

    def __post_init__(self) -> None:
        if self.states not in STATE_GUESSES:
            raise IncompatibleOptionsError(f"InitialPoint(states={self.states!r}): expected one of {STATE_GUESSES}")
        if not (np.isfinite(self.keep_ratio) and self.keep_ratio >= 1.0):
            raise IncompatibleOptionsError(
                f"InitialPoint(keep_ratio={self.keep_ratio!r}): expected a finite number >= 1")
        if not isinstance(self.adapt_options, bool):
            raise IncompatibleOptionsError(
                f"InitialPoint(adapt_options={self.adapt_options!r}): expected True or False")


@dataclass(frozen=True)
class StartChoice:
    """The chosen candidate, its guess rows (T+1, n_w of the problem as solved) and each candidate's measured
    infeasibility (empty when a candidate was forced)."""

    states: str
    guess: np.ndarray
    infeasibility: dict[str, float]

    def report(self) -> dict[str, object]:
        """JSON-safe: a candidate whose rows are not finite at the start is reported as None."""
        return {"states": self.states,
                "infeasibility": {k: (v if np.isfinite(v) else None) for k, v in self.infeasibility.items()}}


def state_candidates(spec: ProblemSpec) -> dict[str, np.ndarray]:
    """The candidate state guesses, (T+1, n_d) each, in the guess rows' convention: row t is the state of element
    t, taken at the element's end time (row T at the final time); clipped to the state bounds of each row."""
    n_d, T = spec.n_d, spec.T
    times = np.asarray(spec.times, dtype=float)
    user = spec.guess[:, :n_d]
    ends = np.append(times[1:], times[-1])  # row t -> time of its state
    h = np.diff(times)
    # xdot: x(t_{k+1}) = x(t_k) + h_k xdot_k, the state whose backward differences are the class's xdot guess
    steps = h[:, None] * spec.guess[:T, n_d:2 * n_d]
    xdot = spec.x_init[None, :] + np.cumsum(steps, axis=0)
    xdot = np.vstack([xdot, xdot[-1:]])
    target = np.clip(user[T - 1], spec.lb_final, spec.ub_final)
    tau = (ends - times[0]) / (times[-1] - times[0])
    linear = spec.x_init[None, :] + tau[:, None] * (target - spec.x_init)[None, :]
    lo, hi = spec.lb[:, :n_d], spec.ub[:, :n_d]
    return {"user": user.copy(), "xdot": np.clip(xdot, lo, hi), "linear": np.clip(linear, lo, hi)}


def choose_start(spec: ProblemSpec, options: InitialPoint, extend: Callable[[np.ndarray], np.ndarray],
                 infeasibility: Callable[[np.ndarray], float], keeps_clear: bool = False) -> StartChoice:
    """Pick the starting guess rows.

    ``spec`` is the *user's* problem; ``extend(rows)`` turns its guess rows (T+1, n_w) into the rows of the problem
    as solved (for a collision-wrapped problem: appends the collision variables computed from those states);
    ``infeasibility(rows)`` measures the start those rows give (the 2-norm of the row violations); ``keeps_clear``:
    the user's guess keeps every pair of objects apart (then ``"auto"`` keeps it).
    """
    candidates = state_candidates(spec)
    names = list(candidates) if options.states == "auto" else [options.states]
    rows, measured = {}, {}
    for name in names:
        r = spec.guess.copy()
        r[:, : spec.n_d] = candidates[name]
        rows[name] = extend(r)
        if options.states == "auto":
            measured[name] = float(infeasibility(rows[name]))
    chosen = names[0]
    if options.states == "auto" and not keeps_clear:
        best = min(measured, key=measured.__getitem__)
        if measured[best] * options.keep_ratio < measured["user"]:
            chosen = best
    return StartChoice(states=chosen, guess=rows[chosen], infeasibility=measured)
