"""The pipeline of one solve, step by step: the named home of what ``solve``, ``compile``, ``check_derivatives`` and
the plants (through ``compile``) share.

1. ``check_tolerance`` -- the options that are numbers (``complementarity_tol``; ``nlp.ipopt.check_options`` the
   IPOPT options).
2. ``build`` -- wrap (collision avoidance), read (``read_problem`` -> ``ProblemSpec``), transcribe and reformulate:
   a ``Built`` (the problem as solved, the complementarity strategy, the NLP).
3. ``check_initial_point`` -- every row and the objective finite at the NLP's initial point, or a named error.
4. ``start`` -- the starting point: the state guess (``choose_initial_point``, ``transcription/initial.py``) packed
   into z0, and the IPOPT options the start rules set (``adapt_start``, ``nlp/start.py``), the warm ones beneath a
   homotopy's own (``with_warm_options``).
5. the solve itself: the strategy's ``run`` with a ``make_solver`` (``_solve.solve`` builds one IPOPT solver per
   option set; ``CompiledProblem`` caches them).
6. ``make_solution`` -- the last run unpacked into a ``Solution`` with its status, diagnostics and ``Stats``
   (``state_derivatives``, ``solve_stats``).
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from . import complementarity as cc
from ._validate import is_finite_real
from .collision import wrap as collision_pass
from .errors import IncompatibleOptionsError, ProblemDefinitionError
from .nlp.ipopt import IpoptResult
from .nlp.problem import NLP, build_nlp
from .nlp.start import StartOptions, start_options
from .nlp.status import Status
from .protocol.adapter import read_problem
from .protocol.declared import declarations
from .protocol.naming import naming_fields
from .results.diagnostics import largest_violations, max_violation
from .results.solution import Solution, Stats
from .results.switches import switch_report
from .transcription.assemble import Transcription, transcribe
from .transcription.fesd import FESD
from .transcription.initial import InitialPoint, StartChoice, choose_start
from .transcription.paths import Tracing
from .transcription.runtime import on_grid
from .transcription.schemes import Radau, Scheme, parse_scheme

log = logging.getLogger("pyrobocop")


# ---- 1. options ------------------------------------------------------------------------------------------------
def check_tolerance(value: Any) -> float:
    """``complementarity_tol`` as a float: a finite number >= 0 (NaN would make every residual pass)."""
    if not is_finite_real(value) or value < 0:
        raise IncompatibleOptionsError(f"complementarity_tol must be a finite number >= 0; got {value!r}")
    return float(value)


# ---- 2. build ---------------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Built:
    """What ``build`` returns: the problem as solved (collision-wrapped if it has objects), the complementarity
    strategy (None without pairs) and the NLP."""

    problem: Any
    strategy: Any
    nlp: NLP


def build(problem: Any, scheme: Scheme | str | None = None, *, complementarity: Any = None, collision: Any = None,
          parameters: Mapping[str, Any] | None = None, references: Mapping[str, Any] | None = None,
          tracing: Tracing | None = None, fesd: FESD | None = None) -> Built:
    """Wrap, read, transcribe and reformulate ``problem``: everything ``solve`` does before IPOPT.

    ``parameters`` / ``references``: attributes of ``problem`` traced as runtime NLP parameters (name -> default;
    see ``transcription/runtime.py``). ``fesd``: element lengths as variables and the switch-detection rows
    (``transcription/fesd.py``, ``complementarity/cross.py``)."""
    scheme = Radau(1) if scheme is None else scheme
    if isinstance(scheme, str):  # as the command line writes it: "radau:3"
        try:
            scheme = parse_scheme(scheme)
        except ValueError as exc:
            raise IncompatibleOptionsError(f"scheme {exc}") from None
    if not isinstance(scheme, Scheme):
        raise IncompatibleOptionsError(
            f"scheme must be Radau(K), Legendre(K) or ExplicitEuler() (or text such as 'radau:3'); got "
            f"{type(scheme).__name__} {scheme!r}"
        )
    declared = declarations(problem, parameters, references)
    problem = collision_pass.with_collision_avoidance(problem, collision_pass.resolve_options(collision), declared)
    spec = read_problem(problem)
    if fesd is not None and not isinstance(fesd, FESD):
        raise IncompatibleOptionsError(f"fesd={fesd!r}: expected pyrobocop.FESD(...) or None")
    if fesd is not None and spec.n_cc == 0:
        raise IncompatibleOptionsError(
            f"fesd={fesd!r} was given but {spec.name} declares no complementarity pairs (n_cc = 0): FESD detects "
            "switches of pairs")
    tr = transcribe(spec, scheme, tracing, on_grid(declared, spec.T, scheme.degree), fesd)
    strategy = cc.resolve(spec, cc.fesd_default() if fesd is not None and complementarity is None else complementarity)
    nlp = strategy.build(tr) if strategy is not None else build_nlp(tr)
    if fesd is not None:
        nlp = cc.with_fesd(nlp, fesd, relaxed=isinstance(strategy, (cc.PerPair, cc.PerElement, cc.Homotopy)))
    return Built(problem=problem, strategy=strategy, nlp=nlp)


# ---- 3. the initial point is finite ---------------------------------------------------------------------------
def check_initial_point(nlp: NLP) -> None:
    """Evaluate every row and the objective at the initial guess; NaN or inf is the user's, and named."""
    tr: Transcription = nlp.transcription
    fn = ca.Function("at_guess", [nlp.z, nlp.q], [nlp.g, tr.costs, tr.mayer])
    g, costs, mayer = (np.asarray(v, dtype=float).ravel() for v in fn(nlp.z0, nlp.q_value))
    bad = np.flatnonzero(~np.isfinite(g))
    if bad.size:
        i = int(bad[0])
        raise ProblemDefinitionError(
            f"{nlp.row_label(i)} is {g[i]} at the initial point: the residual must be finite "
            "(a math.* call or an assignment into a float array turns a symbolic value into NaN; use numpy "
            "functions and object arrays)"
        )
    bad = np.flatnonzero(~np.isfinite(costs))
    if bad.size:
        raise ProblemDefinitionError(
            f"objective (element {int(bad[0])}) is {costs[bad[0]]} at the initial point: the integrand must be finite"
        )
    if not np.all(np.isfinite(mayer)):
        raise ProblemDefinitionError(f"objective_mayer is {mayer[0]} at the initial point: it must be finite")


# ---- 4. the starting point -------------------------------------------------------------------------------------
def check_guess_finite(nlp: NLP, guess: Any) -> None:
    """The starting point of ``guess`` (``z``, ``lam_z``, ``lam_g`` of a Solution, LeanSolution or WarmStart) holds
    only finite numbers; else an error naming the array, the entry and the variable or row it belongs to (IPOPT would
    start from it and stop with INVALID_NUMBER_DETECTED, blaming the functions)."""
    layout = nlp.transcription.layout
    for name, label in (("z", layout.label), ("lam_z", layout.label), ("lam_g", nlp.row_label)):
        values = np.asarray(getattr(guess, name), dtype=float).reshape(-1)
        if not np.isfinite(values.sum()):  # one reduction when all is well
            bad = np.flatnonzero(~np.isfinite(values))
            if bad.size:
                i = int(bad[0])
                raise IncompatibleOptionsError(
                    f"initial_guess.{name}[{i}] is {values[i]} ({label(i)}; {bad.size} entries NaN or inf): a "
                    "starting point must be finite")


@dataclass(frozen=True, eq=False)
class Start:
    """Where a cold solve starts (``start``): the chosen state guess (``choice``), its packed ``z0``, the start
    rules' options (``adapted``, None when ``InitialPoint(adapt_options=False)``) and the strategy with their warm
    options beneath its own."""

    choice: StartChoice
    z0: np.ndarray
    adapted: StartOptions | None
    strategy: Any


def start(built: Built, initial_point: InitialPoint | None, announce: bool = False) -> Start:
    """Step 4: the state guess chosen on the NLP as built, packed into z0, and the options the start rules set.
    ``announce``: log the choice when it is not the class's own guess (``solve`` does)."""
    choice = choose_initial_point(built, initial_point)
    z0 = built.nlp.transcription.layout.guess(choice.guess)
    if announce and choice.states != "user":
        log.info("%s: starting from the %r state guess (initial infeasibility %s)", built.nlp.transcription.spec.name,
                 choice.states, ", ".join(f"{k} {v:.3g}" for k, v in choice.infeasibility.items()))
    adapted = adapt_start(built.nlp, built.strategy, z0, initial_point)
    strategy = built.strategy if adapted is None else with_warm_options(built.strategy, adapted.warm)
    return Start(choice=choice, z0=z0, adapted=adapted, strategy=strategy)


def choose_initial_point(built: Built, options: InitialPoint | None) -> StartChoice:
    """The state guess to start from (``transcription.initial``), measured on the NLP as built: each candidate's
    primal infeasibility is the 2-norm of the row violations at its z, moved into the variable bounds."""
    if options is not None and not isinstance(options, InitialPoint):
        raise IncompatibleOptionsError(f"initial_point={options!r}: expected InitialPoint(states=..., keep_ratio=...)")
    nlp, problem = built.nlp, built.problem
    wrapped = isinstance(problem, collision_pass.CollisionAvoidance)
    user_spec = problem.spec if wrapped else nlp.transcription.spec
    layout = nlp.transcription.layout
    rows_fn = ca.Function("rows_at_start", [nlp.z, nlp.q], [nlp.g])
    lbg, ubg = nlp.lbg, nlp.ubg

    def infeasibility(rows: np.ndarray) -> float:
        g = np.asarray(rows_fn(np.clip(layout.guess(rows), nlp.lbz, nlp.ubz), nlp.q_value), dtype=float).ravel()
        norm = float(np.linalg.norm(np.maximum(lbg - g, 0.0) + np.maximum(g - ubg, 0.0)))
        return norm if np.isfinite(norm) else np.inf

    options = options or InitialPoint()
    keeps_clear = wrapped and options.states == "auto" and problem.keeps_clear(user_spec.guess)
    return choose_start(user_spec, options, problem.extend_guess if wrapped else np.copy, infeasibility, keeps_clear)


def adapt_start(nlp: NLP, strategy: Any, z0: np.ndarray, initial_point: InitialPoint | None) -> StartOptions | None:
    """The start rules' options for ``nlp`` started at ``z0`` (``nlp/start.py``); None when ``initial_point`` turns
    them off."""
    if not (initial_point or InitialPoint()).adapt_options:
        return None
    adapted = start_options(nlp, z0, homotopy=isinstance(strategy, cc.Homotopy))
    if adapted.ipopt:
        log.info("%s: IPOPT options from the start point: %s", nlp.transcription.spec.name,
                 ", ".join(f"{k} = {v}" for k, v in {**adapted.ipopt, **adapted.warm}.items()))
    return adapted


def with_warm_options(strategy: Any, warm: Mapping[str, Any]) -> Any:
    """``strategy`` with the start rules' ``warm`` options beneath its own ``warm_options`` (a homotopy only: the
    other reformulations make no warm-started solves)."""
    if not warm or not isinstance(strategy, cc.Homotopy):
        return strategy
    return dataclasses.replace(strategy, warm_options={**warm, **(strategy.warm_options or {})})


# ---- 6. the result ----------------------------------------------------------------------------------------------
def make_solution(nlp: NLP, results: list[IpoptResult], history: Mapping[str, np.ndarray], build_s: float,
                  complementarity_tol: float, extra_build_s: float = 0.0,
                  bounds: tuple[np.ndarray, np.ndarray] | None = None, diagnostics: bool = True,
                  runtime: np.ndarray | None = None) -> Solution:
    """Unpack the last IPOPT result into a ``Solution`` with diagnostics; ``bounds``: the variable bounds of the
    solve when they are not the NLP's own (a compiled problem's new initial state); ``runtime``: its runtime values
    when they are not the declared defaults. ``diagnostics=False`` skips the named violations of a successful
    solve and the complementarity report (status, residual and the largest violation are always computed).
    ``objective`` is the problem's own; a ``Penalty``'s or FESD's equilibration term is ``penalty``."""
    tr = nlp.transcription
    spec, scheme, layout = tr.spec, tr.scheme, tr.layout
    last = results[-1]
    traj = layout.unpack(last.z)
    times, colloc = element_times(tr, traj.h)
    xdot = state_derivatives(tr, traj.x, traj.x_points, traj.h)
    residual = cc.residual(spec, traj.y)
    if nlp.cross is not None:
        residual = residual if np.isnan(residual) else max(residual, nlp.cross_residual(last.z))
    status = last.status
    if status.success and spec.n_cc and not residual <= complementarity_tol:  # NaN fails
        status = Status.COMPLEMENTARITY_VIOLATED
    named = diagnostics or not status.success
    violations = largest_violations(nlp, last.z, last.g, bounds=bounds) if named else ()
    if not status.success:  # a controller's re-solve (no diagnostics) reports its failures itself
        level = logging.WARNING if diagnostics else logging.INFO
        log.log(level, "%s did not solve: %s", spec.name, status)
        for v in violations:
            log.log(level, "  %s", v)
    stats = solve_stats(nlp, results, history, build_s + extra_build_s)
    objective, penalty = nlp.split_objective(last.z, last.f, runtime)
    report: dict[str, Any] = ({"complementarity": cc.summary_report(spec, traj.y, traj.u, colloc, complementarity_tol),
                               "switches": switch_report(spec, traj.y, times, colloc, exact=traj.h is not None)}
                              if spec.n_cc and diagnostics else {})
    stalls = [dict(r.record) for r in results if r.record is not None and r.status is Status.STALLED]
    if stalls:  # the homotopy's warm stages stopped by its stall guard (and retried cold)
        report["homotopy_stalls"] = stalls
    return Solution(
        success=status.success, status=status, objective=objective,
        penalty=penalty if nlp.has_extra_objective else None, iterations=sum(r.iterations for r in results),
        times=times, x=traj.x, x_points=traj.x_points, xdot=xdot, y=traj.y, u=traj.u, collocation_times=colloc,
        p=traj.p, complementarity_residual=residual, stats=stats,
        max_violation=max_violation(nlp, last.z, last.g, bounds),
        violations=violations, problem=spec.name, scheme=repr(scheme), z=last.z, lam_z=last.lam_z, lam_g=last.lam_g,
        report=report,
        **naming_fields(spec.naming, times, colloc, traj.p),
    )


def element_times(tr: Transcription, h: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The element boundaries (T+1,) and collocation times (T, K): the nominal grid's, or with FESD those of the
    solved element lengths ``h`` (T,) from the same start."""
    times, _, colloc = tr.grid
    if h is None:
        return times.copy(), colloc.copy()
    times = times[0] + np.concatenate([[0.0], np.cumsum(h)])
    return times, times[:-1, None] + h[:, None] * tr.scheme.coefficients.tau[None, :]


def state_derivatives(tr: Transcription, x: np.ndarray, x_points: np.ndarray,
                      h: np.ndarray | None = None) -> np.ndarray:
    """ẋ (T, K, n_d) at the collocation points, from the boundary states ``x`` and the points' states (``h``: the
    element lengths with FESD, else the grid's)."""
    if h is None:
        _, h, _ = tr.grid
    X_aug = np.concatenate([x[:-1, None, :], x_points], axis=1)  # (T, K+1, n_d)
    return np.einsum("tjd,jk->tkd", X_aug, tr.scheme.coefficients.D) / h[:, None, None]


def solve_stats(nlp: NLP, results: list[IpoptResult], history: Mapping[str, np.ndarray], build_s: float) -> Stats:
    """The ``Stats`` of a solve made of the IPOPT runs ``results``."""
    tr = nlp.transcription
    return Stats(
        wall_build_s=build_s, wall_solve_s=sum(r.wall_s for r in results),
        ipopt_internal_s=sum(r.internal_s for r in results), ipopt_eval_s=sum(r.eval_s for r in results),
        n_variables=tr.layout.n, n_constraints=int(nlp.g.shape[0]), symbolic_time=tr.symbolic_time,
        build_path=str(tr.build_path), solves=len(results), history=dict(history),
    )
