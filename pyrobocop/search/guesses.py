"""Starting guesses that need no hand-tuning, selectable by name (docs/guesses.md).

* ``"class"``: ``pyrobocop.solve`` as it is (the class's guess, or a measurably less infeasible state candidate,
  ``transcription/initial.py``);
* ``"linear"``: the straight line in time from x(t0) to the final-state bounds (``InitialPoint(states="linear")``);
* ``"rollout"``: the DAE simulated from x(t0) under the guessed controls, on the problem's own grid and scheme:
  one IPOPT solve of the collocation rows (and the complementarity pairs, ``g1 g2 <= 0``) with the controls and
  parameters held at their guesses and the states free of their bounds. The result is dynamically consistent;
  the optimisation then starts there;
* ``"continuation"``: solve the same problem on a grid ``factor`` times coarser (``Coarse``), interpolate its
  solution to the full grid with the scheme's collocation polynomials and solve the full problem from there.

``solve_guessed(problem, guesses=(...))`` (default: class, linear, rollout, continuation) tries the strategies in
order and returns the first success (every attempt is in ``solution.report["guesses"]``, its iterations count in
``solution.iterations``): with ``"class"`` first it is exactly ``solve`` whenever ``solve`` succeeds, and adds the
others only when it fails.
``replaced_guess(problem, "zeros" | "midpoints")`` wraps a problem with its guesses replaced (how bench/ measures
the strategies on guesses nobody tuned).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import casadi as ca
import numpy as np

from .. import _solve
from ..complementarity.base import pair_gaps
from ..errors import IncompatibleOptionsError, PyRoboCOPError
from ..parametric import WarmStart
from ..results.solution import Solution
from ..transcription.coefficients import _lagrange_values
from ..transcription.initial import InitialPoint

log = logging.getLogger("pyrobocop")

Guess = Literal["class", "linear", "rollout", "continuation"]
GUESSES: tuple[str, ...] = Guess.__args__  # type: ignore[attr-defined]
#: the primal start is given as a ``WarmStart`` with zero multipliers: IPOPT starts from it as from a cold guess
PRIMAL_START = {"warm_start_init_point": "no"}


# ---- guesses nobody tuned --------------------------------------------------------------------------------------
class ReplacedGuess:
    """``problem`` with ``initialpoint`` (and ``initialpoint_params``) replaced by zeros or by the bounds'
    midpoints (one finite bound: that bound; none: 0); everything else is the problem's own."""

    def __init__(self, problem: Any, how: Literal["zeros", "midpoints"]) -> None:
        if how not in ("zeros", "midpoints"):
            raise IncompatibleOptionsError(f"replaced_guess(how={how!r}): expected 'zeros' or 'midpoints'")
        self._problem, self._how = problem, how

    def __getattr__(self, name: str) -> Any:
        return getattr(self._problem, name)

    def _fill(self, parts: Sequence[Any], lb: Any, ub: Any) -> list[np.ndarray]:
        shapes = [np.shape(np.asarray(p, dtype=float)) for p in parts]
        if self._how == "zeros":
            return [np.zeros(s) for s in shapes]
        lb, ub = np.asarray(lb, float).reshape(-1), np.asarray(ub, float).reshape(-1)
        lo_ok, hi_ok = np.isfinite(lb), np.isfinite(ub)
        mid = np.zeros(lb.size)
        both = lo_ok & hi_ok
        mid[both] = 0.5 * (lb[both] + ub[both])
        mid[lo_ok & ~hi_ok], mid[hi_ok & ~lo_ok] = lb[lo_ok & ~hi_ok], ub[hi_ok & ~lo_ok]
        out, start = [], 0
        for s in shapes:
            n = int(np.prod(s)) if s else 1
            out.append(mid[start: start + n].reshape(s) if mid.size >= start + n else np.zeros(s))
            start += n
        return out

    def initialpoint(self, t):
        parts = self._problem.initialpoint(t)
        lb, ub = self._problem.bounds(t)
        return tuple(self._fill(parts, lb, ub))

    def initialpoint_params(self):
        p = self._problem.initialpoint_params()
        if hasattr(self._problem, "bounds_params"):
            lb, ub = self._problem.bounds_params()
        else:
            lb = ub = np.full(np.size(p), np.nan)
        return self._fill([p], lb, ub)[0]


def replaced_guess(problem: Any, how: Literal["zeros", "midpoints"]) -> ReplacedGuess:
    return ReplacedGuess(problem, how)


# ---- coarse grid -------------------------------------------------------------------------------------------------
class Coarse:
    """``problem`` on every ``factor``-th point of its grid (the last point always kept): ``bounds(t)`` and
    ``initialpoint(t)`` of coarse element t are the problem's at the fine element the coarse one starts at."""

    def __init__(self, problem: Any, factor: int) -> None:
        self._problem = problem
        info = problem.get_info()
        T, times = int(info[5]), np.asarray(info[6], float)
        self._index = np.unique(np.append(np.arange(0, T + 1, factor), T))
        self._info = (*info[:5], len(self._index) - 1, times[self._index], *info[7:])

    def __getattr__(self, name: str) -> Any:
        return getattr(self._problem, name)

    def get_info(self):
        return self._info

    def bounds(self, t):
        return self._problem.bounds(int(self._index[t]))

    def initialpoint(self, t):
        return self._problem.initialpoint(int(self._index[t]))


def interpolate(coarse: Solution, layout, scheme, times: np.ndarray) -> np.ndarray:
    """The decision vector on ``layout``'s grid (``times``, T+1) from ``coarse``: states by each coarse element's
    collocation polynomial (nodes ``0, tau_1..tau_K``), y and u by the polynomial through the K points."""
    tc, K = np.asarray(coarse.times, float), scheme.degree
    tau = np.asarray(scheme.coefficients.tau, float)
    spec = layout.spec
    T = spec.T
    h = np.diff(times)
    fine_colloc = times[:-1, None] + h[:, None] * tau[None, :]

    def locate(t: np.ndarray):
        e = np.clip(np.searchsorted(tc, t, side="right") - 1, 0, tc.size - 2)
        return e, (t - tc[e]) / (tc[e + 1] - tc[e])

    def states(t: np.ndarray) -> np.ndarray:
        e, s = locate(t.reshape(-1))
        if scheme.explicit:
            x = coarse.x[e] + s[:, None] * (coarse.x[e + 1] - coarse.x[e])
        else:
            aug = np.concatenate(([0.0], tau))
            nodes_x = np.concatenate([coarse.x[:-1, None, :], coarse.x_points], axis=1)  # (Tc, K+1, n_d)
            L = _lagrange_values(aug, s)  # (n, K+1)
            x = np.einsum("nj,njd->nd", L, nodes_x[e])
        return x.reshape(*t.shape, -1)

    def points(values: np.ndarray, t: np.ndarray) -> np.ndarray:
        e, s = locate(t.reshape(-1))
        L = _lagrange_values(tau, s) if K > 1 else np.ones((s.size, 1))
        v = np.einsum("nk,nkd->nd", L, values[e])
        return v.reshape(*t.shape, -1)

    xb = states(times)
    xb[0] = coarse.x[0]
    xc = states(fine_colloc)  # (T, K, n_d)
    S = xc[:, : layout.K_s] if not scheme.explicit else np.zeros((T, layout.K_s, spec.n_d))
    y = points(coarse.y, fine_colloc) if spec.n_a else np.zeros((T, K, 0))
    u = points(coarse.u, fine_colloc) if spec.n_u else np.zeros((T, K, 0))
    z = layout.pack(xb, S, y, u, coarse.p)
    lbz, ubz = layout.bounds()
    return np.clip(z, lbz, ubz)


# ---- rollout -----------------------------------------------------------------------------------------------------
def rollout(built: Any, z_guess: np.ndarray, ipopt_options: Mapping[str, Any] | None = None) -> np.ndarray | None:
    """The states (and algebraic variables) that satisfy the collocation rows from x(t0) with the user's controls
    and the parameters at ``z_guess``; None when the simulation does not converge."""
    nlp = built.nlp
    tr = nlp.transcription
    spec, layout = tr.spec, tr.layout
    rows = [b.expr for b in tr.blocks if b.name in ("constraint", "continuity") and len(b)]
    lbg = [np.zeros(int(r.shape[0])) for r in rows]
    ubg = list(lbg)
    if spec.n_cc:
        gaps = pair_gaps(tr)
        rows.append(ca.vec(gaps.g1 * gaps.g2))
        lbg.append(np.full(int(rows[-1].shape[0]), -np.inf))
        ubg.append(np.zeros(int(rows[-1].shape[0])))
    lbz, ubz = layout.bounds()
    z_index = layout.unpack(np.arange(layout.n, dtype=float))
    free = np.ones(layout.n, bool)
    n_u_user = spec.n_u - spec.naming.added.get("u", 0)
    fixed = np.concatenate([z_index.u[:, :, :n_u_user].reshape(-1), z_index.p.reshape(-1)]).astype(int)
    free[fixed] = False
    free[: spec.n_d] = False
    lo = np.where(free, -np.inf, z_guess)
    hi = np.where(free, np.inf, z_guess)
    y_cols = z_index.y.reshape(-1).astype(int)  # the algebraic variables keep their bounds (the pairs' gaps)
    lo[y_cols], hi[y_cols] = lbz[y_cols], ubz[y_cols]
    lo[: spec.n_d], hi[: spec.n_d] = lbz[: spec.n_d], ubz[: spec.n_d]
    z = tr.z
    q = tr.runtime.q
    problem = {"x": z, "f": 1e-8 * ca.sumsqr(z - ca.DM(z_guess)), "g": ca.vertcat(*rows), "p": q}
    options = {"print_level": 0, "sb": "yes", "max_iter": 500, "tol": 1e-8, **(ipopt_options or {})}
    solver = ca.nlpsol("rollout", "ipopt", problem, {"ipopt": options, "print_time": False})
    out = solver(x0=np.clip(z_guess, lo, hi), lbx=lo, ubx=hi, lbg=np.concatenate(lbg), ubg=np.concatenate(ubg),
                 p=tr.runtime.values())
    status = solver.stats()["return_status"]
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        log.info("%s: the rollout did not converge (%s)", spec.name, status)
        return None
    return np.clip(np.asarray(out["x"], float).reshape(-1), lbz, ubz)


# ---- solving from a strategy -------------------------------------------------------------------------------------
def solve_from(problem: Any, guess: str, scheme: Any = None, *, factor: int = 4,
               **solve_kwargs: Any) -> Solution:
    """``pyrobocop.solve`` started from the named ``guess`` (one of ``GUESSES``). ``factor``: how much coarser the
    continuation's grid is. The other arguments are ``solve``'s."""
    if guess not in GUESSES:
        raise IncompatibleOptionsError(f"guess={guess!r}: expected one of {GUESSES}")
    if guess == "class":
        return _solve.solve(problem, scheme, **solve_kwargs)
    if guess == "linear":
        return _solve.solve(problem, scheme, initial_point=InitialPoint(states="linear"), **solve_kwargs)
    options = {**dict(solve_kwargs.pop("ipopt_options", None) or {})}
    build_keys = ("complementarity", "collision", "tracing")
    built = _solve.build(problem, scheme, **{k: solve_kwargs[k] for k in build_keys if k in solve_kwargs})
    layout = built.nlp.transcription.layout
    before = 0
    if guess == "rollout":
        z = rollout(built, layout.guess(_solve.choose_initial_point(built, None).guess))
        if z is None:
            raise _NotApplicable("the rollout did not converge")
    else:
        info = problem.get_info()
        if int(info[5]) < 2 * factor:
            raise _NotApplicable(f"T = {info[5]} is too short for a grid {factor} times coarser")
        coarse = _solve.solve(Coarse(problem, factor), scheme, ipopt_options=options, **solve_kwargs)
        if not coarse.success:
            raise _NotApplicable(f"the coarse solve failed ({coarse.status.name})")
        before = coarse.iterations
        z = interpolate(coarse, layout, built.nlp.transcription.scheme, np.asarray(layout.spec.times, float))
    start = WarmStart(z=z, lam_z=np.zeros_like(z), lam_g=np.zeros(int(built.nlp.g.shape[0])))
    sol = _solve.solve(problem, scheme, initial_guess=start, ipopt_options={**PRIMAL_START, **options},
                       **solve_kwargs)
    return dataclasses.replace(sol, iterations=sol.iterations + before) if before else sol


class _NotApplicable(PyRoboCOPError):
    """A strategy that cannot start here (the rollout diverged, the grid is too short to coarsen)."""


def solve_guessed(problem: Any, scheme: Any = None, *,
                  guesses: Sequence[str] = ("class", "linear", "rollout", "continuation"),
                  factor: int = 4, **solve_kwargs: Any) -> Solution:
    """Try ``guesses`` in order (``GUESSES``); return the first solution that succeeds, else the last attempt's.
    ``solution.iterations`` counts every attempt's iterations; ``solution.report["guesses"]`` lists the attempts
    (name, status, iterations)."""
    unknown = [g for g in guesses if g not in GUESSES]
    if unknown or not guesses:
        raise IncompatibleOptionsError(f"guesses={tuple(guesses)!r}: expected a non-empty sequence of {GUESSES}")
    attempts: list[dict[str, Any]] = []
    total = 0
    last: Solution | None = None
    for name in guesses:
        try:
            sol = solve_from(problem, name, scheme, factor=factor, **solve_kwargs)
        except _NotApplicable as exc:
            attempts.append({"guess": name, "status": "not applicable", "reason": str(exc), "iterations": 0})
            continue
        total += sol.iterations
        attempts.append({"guess": name, "status": sol.status.name, "iterations": int(sol.iterations)})
        last = sol
        if sol.success:
            break
    if last is None:
        raise IncompatibleOptionsError(f"no strategy of {tuple(guesses)} could start: {attempts}")
    return dataclasses.replace(last, iterations=total, report={**last.report, "guesses": attempts})
