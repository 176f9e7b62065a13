"""The paper's Monte Carlo study of the cart-pole-with-soft-walls estimation (docs/examples/estimation.md):
parameter sets sampled uniformly, Gaussian noise of several levels, N realisations each, solved in parallel and
warm-started from the noise-free estimate; a typed result with a table and box plots of the relative errors.

Every estimate of a parameter set has the same sample times, input and unknowns, only the measured values differ:
each worker compiles the set's estimation problem once (``pyrobocop.estimation.compile_estimation``, cached by
``pyrobocop.batch.worker_cache``) and re-solves it with each draw's data as runtime values.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from .._solve import solve
from ..batch import FAILED, SOLVED, Outcome, Store, Task, outcome_from_solution, run_batch, worker_cache
from ..complementarity import Homotopy
from ..complementarity.options import WARM_OPTIONS
from ..errors import IncompatibleOptionsError
from ..estimation import CompiledEstimation, Measurements, compile_estimation
from ..results.solution import Solution
from ..transcription.schemes import Radau
from .cartpole_softwalls import (
    IPOPT_OPTIONS,
    CartPoleSoftWallsEstimation,
    relative_error,
)
from .lcs_cartpole import HORIZON, STATE_NAMES, Trajectory, observe, simulate

#: the study's sampling ranges (uniform): m_p [kg], k1 [N/m], k2 [N/m]
SAMPLING_RANGES = ((0.05, 0.2), (5.0, 20.0), (5.0, 20.0))
#: the paper's noise levels (std of the Gaussian noise on the observed states)
NOISE_LEVELS = (1e-4, 1e-3, 1e-2, 5e-2)
#: the study's name in a store's identity (``pyrobocop batch show`` recognises it)
STUDY_NAME = "cartpole_softwalls_estimation"


# ---- the Monte Carlo study ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EstimationRecord:
    """One estimate: parameter set index, noise std, realisation index (−1 = the noise-free solve), the truth and the
    estimate (m_p, k1, k2), |p̂ − p|/p, solver outcome, IPOPT iterations and wall time of ``solve`` [s]."""

    set_index: int
    noise_std: float
    realisation: int
    truth: tuple[float, float, float]
    estimate: tuple[float, float, float]
    rel_error: tuple[float, float, float]
    success: bool
    status: str
    iterations: int
    wall_s: float
    objective: float


@dataclass(frozen=True, eq=False)
class EstimationStudy:
    """The outcome of ``estimation_study``: the true parameter sets (n_sets, 3), the noise levels, and one record
    per (set, noise level, realisation) in ``records`` (plus each set's noise-free solve in ``noise_free``).
    ``records`` and ``noise_free`` hold the tasks that ended with an estimate (solved or failed in IPOPT);
    ``tasks`` every task's batch record, including those that raised, crashed or ran out of time."""

    params: np.ndarray
    noise_levels: tuple[float, ...]
    n_realisations: int
    records: tuple[EstimationRecord, ...]
    noise_free: tuple[EstimationRecord, ...]
    wall_s: float
    workers: int
    settings: dict = field(default_factory=dict)
    tasks: tuple = ()

    @classmethod
    def from_records(cls, identity: dict, rows, *, wall_s: float, workers: int) -> EstimationStudy:
        """The study from its batch records (``TaskRecord`` rows of ``estimate_draw`` tasks) and its identity."""
        rows = tuple(rows)
        records = [_record(r) for r in rows if r.status in (SOLVED, FAILED)]  # a raising or crashed task has none
        settings = identity["settings"]
        return cls(np.asarray(identity["params"], dtype=float), tuple(settings["noise_levels"]),
                   int(settings["n_realisations"]), tuple(r for r in records if r.realisation >= 0),
                   tuple(r for r in records if r.realisation < 0), wall_s, workers, settings, rows)

    @classmethod
    def from_store(cls, path: str | Path) -> EstimationStudy:
        """The study as far as a store holds it (the ``store`` of ``estimation_study``), without solving: the store
        is opened read-only. A damaged row or identity raises ``IncompatibleOptionsError``."""
        with Store(path, readonly=True) as store:
            identity = store.get_meta("study")
            if not isinstance(identity, dict) or identity.get("study") != STUDY_NAME:
                held = identity.get("study") if isinstance(identity, dict) else "no study"
                raise IncompatibleOptionsError(f"store {path} does not hold the estimation study (it holds {held})")
            rows = store.records()
        estimates = [r for r in rows if r.status in (SOLVED, FAILED)]
        try:
            estimates.sort(key=lambda r: (r.values["set_index"], r.values["noise_std"] > 0,
                                          r.values["noise_std"], r.values["realisation"]))
            study = cls.from_records(identity, estimates, wall_s=float("nan"), workers=0)
        except (KeyError, TypeError, ValueError) as exc:
            raise IncompatibleOptionsError(f"store {path}: a row or the identity of the estimation study is damaged "
                                           f"({type(exc).__name__}: {exc})") from None
        others = tuple(r for r in rows if r.status not in (SOLVED, FAILED))
        return replace(study, tasks=study.tasks + others)

    def errors(self, set_index: int, noise_std: float) -> np.ndarray:
        """(N, 3) relative errors of the successful estimates of one set at one noise level."""
        rows = [r.rel_error for r in self.records
                if r.set_index == set_index and r.noise_std == noise_std and r.success]
        return np.array(rows, dtype=float).reshape(-1, 3)

    def solved(self, set_index: int, noise_std: float) -> tuple[int, int]:
        rows = [r for r in self.records if r.set_index == set_index and r.noise_std == noise_std]
        return sum(r.success for r in rows), len(rows)

    def figure(self, title: str | None = None):
        """Box plots of the relative errors per parameter, set and noise level (``viz.estimation.plot_study``)."""
        from ..viz.estimation import plot_study

        errors = {(i, s): self.errors(i, s) for i in range(len(self.params)) for s in self.noise_levels}
        labels = [f"set {i + 1}\n({p[0]:.3g}, {p[1]:.3g}, {p[2]:.3g})" for i, p in enumerate(self.params)]
        return plot_study(errors, self.noise_levels, len(self.params), ("m_p", "k1", "k2"), title=title,
                          set_labels=labels)

    def signed_errors(self, noise_std: float) -> np.ndarray:
        """(n, 3) signed relative errors (p̂ − p)/p of the successful estimates at one noise level, all sets."""
        rows = [(np.array(r.estimate) - np.array(r.truth)) / np.array(r.truth) for r in self.records
                if r.noise_std == noise_std and r.success]
        return np.array(rows, dtype=float).reshape(-1, 3)

    def table(self) -> str:
        """Markdown: per set and noise level the median and max relative error of each parameter [%], solved count,
        median iterations and wall time."""
        head = ("| set | m_p, k1, k2 (true) | noise std | solved | median rel. error m_p / k1 / k2 [%] "
                "| max rel. error m_p / k1 / k2 [%] | median iter | median wall [s] |")
        lines = [head, "|" + "---|" * 8]
        for i, p in enumerate(self.params):
            for s in self.noise_levels:
                e = 100 * self.errors(i, s)
                rows = [r for r in self.records if r.set_index == i and r.noise_std == s]
                if not rows:  # a partial study (read from an interrupted store)
                    continue
                ok, n = self.solved(i, s)
                med = " / ".join(f"{v:.3g}" for v in np.median(e, axis=0)) if e.size else "-"
                mx = " / ".join(f"{v:.3g}" for v in e.max(axis=0)) if e.size else "-"
                it = np.median([r.iterations for r in rows])
                wall = np.median([r.wall_s for r in rows])
                lines.append(f"| {i + 1} | {p[0]:.4f}, {p[1]:.3f}, {p[2]:.3f} | {s:g} | {ok}/{n} | {med} | {mx} "
                             f"| {it:.0f} | {wall:.2f} |")
        return "\n".join(lines)

    def pooled_table(self) -> str:
        """Markdown: per noise level, all sets pooled, the median / 90th percentile / max relative error [%]."""
        lines = ["| noise std | solved | median m_p / k1 / k2 [%] | 90th percentile [%] | max [%] |",
                 "|---|---|---|---|---|"]
        for s in self.noise_levels:
            e = 100 * np.vstack([self.errors(i, s) for i in range(len(self.params))])
            ok = sum(self.solved(i, s)[0] for i in range(len(self.params)))
            n = sum(self.solved(i, s)[1] for i in range(len(self.params)))

            def fmt(v, e=e):
                return " / ".join(f"{x:.3g}" for x in v) if e.size else "-"

            lines.append(f"| {s:g} | {ok}/{n} | {fmt(np.median(e, 0) if e.size else e)} "
                         f"| {fmt(np.percentile(e, 90, 0) if e.size else e)} | {fmt(e.max(0) if e.size else e)} |")
        return "\n".join(lines)


def sample_parameter_sets(n_sets: int = 4, seed: int = 0,
                          ranges: Sequence[tuple[float, float]] = SAMPLING_RANGES) -> np.ndarray:
    """(n_sets, 3) parameter sets (m_p, k1, k2), each entry uniform in its range, independently."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(ranges, dtype=float).T
    return lo + (hi - lo) * rng.random((int(n_sets), 3))


def _settings_key(settings: dict) -> str:
    return json.dumps({k: repr(v) if k == "scheme" else v for k, v in settings.items()}, sort_keys=True)


#: The noisy estimates start at their set's noise-free solution, which is complementary already (products <= 1e-8):
#: their homotopy relaxes it to 1e-6 only, not to 1e-2, before tightening to 1e-8 (measured on the full study: 20
#: instead of 84 IPOPT iterations per estimate). Solving at 1e-8 at once takes 7, but once in 800 it ended in
#: another local minimum at noise std 0.05. An estimate that fails is solved again with the full homotopy from the
#: same start.
WARM_COMPLEMENTARITY = Homotopy(per_element=True, deltas=(1e-6, 1e-8))
#: IPOPT options of the warm-started estimates over the study's: at tol 1e-8 an estimate stops up to 1e-4 (relative)
#: away from the optimum it converges to (at noise std 1e-4 the misfit itself is ~1e-7), at 1e-10 within 3e-5
WARM_IPOPT_OPTIONS = MappingProxyType({"tol": 1e-10})


@dataclass(frozen=True, eq=False)
class SetSolver:
    """What every estimate of one parameter set shares in a worker: the simulated experiment, its estimation
    problem compiled for the noise-free solve (the default homotopy, ``full``) and for the warm-started noisy ones
    (``WARM_COMPLEMENTARITY``, ``warm``), and the noise-free estimate with the wall time of its solve [s].
    ``full`` and ``warm`` are None when the study builds every estimate (``compiled=False``)."""

    trajectory: Trajectory
    problem: CartPoleSoftWallsEstimation
    full: CompiledEstimation | None
    warm: CompiledEstimation | None
    noise_free: Solution
    noise_free_wall: float


def set_solver(truth: tuple[float, float, float], settings: dict) -> SetSolver:
    """The set's ``SetSolver``, built once per worker (``pyrobocop.batch.worker_cache``, keyed by the truth and the
    settings: deterministic, so every worker builds the same one)."""
    return worker_cache((STUDY_NAME, truth, _settings_key(settings)), lambda: _build_set(truth, settings))


def _options(settings: dict, warm: bool) -> dict:
    """The IPOPT options of a solve; the user's ``ipopt_options`` override the study's."""
    return {**IPOPT_OPTIONS, **(WARM_IPOPT_OPTIONS if warm else {}), **(settings["ipopt_options"] or {})}


def _build_set(truth, settings) -> SetSolver:
    traj = simulate(truth, T=settings["T"], horizon=settings["horizon"])
    problem = CartPoleSoftWallsEstimation(traj.times, traj.x, traj.u, guess=settings["guess"], truth=truth)
    full = warm = None
    start = time.perf_counter()
    if settings["compiled"]:
        full = compile_estimation(problem, settings["scheme"], ipopt_options=_options(settings, False))
        warm = compile_estimation(problem, settings["scheme"], ipopt_options=_options(settings, False),
                                  complementarity=WARM_COMPLEMENTARITY)
        sol = full.estimate().solution
    else:
        sol = solve(problem, settings["scheme"], ipopt_options=_options(settings, False))
    return SetSolver(traj, problem, full, warm, sol, time.perf_counter() - start)


def warm_estimate(s: SetSolver, observed: np.ndarray, settings: dict,
                  complementarity: Any = WARM_COMPLEMENTARITY) -> Solution:
    """One noisy estimate from the observed states, warm-started from the set's noise-free solution: a re-solve of
    the compiled problem with the new data, or (``compiled=False``) a new problem built and solved the same way (the
    compiled re-solve's warm-start options, ``WARM_IPOPT_OPTIONS``). ``complementarity``: ``WARM_COMPLEMENTARITY``
    or None (the full homotopy)."""
    if settings["compiled"]:
        compiled = s.warm if complementarity is WARM_COMPLEMENTARITY else s.full
        return compiled.estimate(Measurements(s.trajectory.times, observed, names=STATE_NAMES),
                                 initial_guess=s.noise_free, ipopt_options=_options(settings, True)).solution
    problem = CartPoleSoftWallsEstimation(s.trajectory.times, observed, s.trajectory.u, guess=settings["guess"])
    return solve(problem, settings["scheme"], ipopt_options={**WARM_OPTIONS, **_options(settings, True)},
                 initial_guess=s.noise_free, complementarity=complementarity)


def estimate_draw(set_index: int, truth: Sequence[float], noise_std: float, realisation: int,
                  settings: dict) -> Outcome:
    """One task of the study: the estimate of parameter set ``set_index`` from one noise draw (``realisation``
    = −1: the noise-free data), warm-started from the set's noise-free solution when ``settings["warm_start"]``.
    The draw is seeded by (seed, set, noise level, realisation), and every estimate of a set starts from the same
    point: results do not depend on the process layout or the order of the tasks."""
    truth = tuple(float(v) for v in truth)
    s = set_solver(truth, settings)
    sol, wall, full = s.noise_free, s.noise_free_wall, True
    if realisation >= 0:
        level = settings["noise_levels"].index(noise_std) + 1
        observed = observe(s.trajectory, noise_std, np.random.default_rng([settings["seed"], set_index, level,
                                                                           realisation + 1]))
        start = time.perf_counter()
        if settings["warm_start"] and s.noise_free.success:
            sol, full = warm_estimate(s, observed, settings), False
            if not sol.success:
                sol, full = warm_estimate(s, observed, settings, None), True
        else:
            problem = CartPoleSoftWallsEstimation(s.trajectory.times, observed, s.trajectory.u,
                                                  guess=settings["guess"])
            sol = solve(problem, settings["scheme"], ipopt_options=_options(settings, False))
        wall = time.perf_counter() - start
    p_hat = s.problem.physical(sol.p)
    values = {"set_index": int(set_index), "noise_std": float(noise_std), "realisation": int(realisation),
              "truth": list(truth), "estimate": p_hat.tolist(), "rel_error": relative_error(p_hat, truth).tolist(),
              "solve_wall_s": wall, "full_homotopy": full}
    return outcome_from_solution(sol, values=values, arrays={"p": np.asarray(sol.p)}, payload=None)


def _record(row) -> EstimationRecord:
    v = row.values
    return EstimationRecord(int(v["set_index"]), float(v["noise_std"]), int(v["realisation"]),
                            tuple(map(float, v["truth"])), tuple(map(float, v["estimate"])),
                            tuple(map(float, v["rel_error"])), row.success, row.solver_status, int(row.iterations),
                            float(v["solve_wall_s"]), float(row.objective))


def study_tasks(n_realisations: int = 10, noise_levels: Sequence[float] = NOISE_LEVELS, *, n_sets: int = 4,
                params: np.ndarray | None = None, seed: int = 0, T: int = 200, horizon: float = HORIZON,
                guess: Sequence[float] = (0.125, 12.5, 12.5), warm_start: bool = True, scheme=None,
                ipopt_options: dict | None = None, compiled: bool = True) -> tuple[list[Task], dict]:
    """The study's tasks (per set: the noise-free estimate, then every noise level and realisation) and its
    identity for a store (``{"study": ..., "params": ..., "settings": ...}``); arguments as ``estimation_study``."""
    if params is None:
        params = sample_parameter_sets(n_sets, seed)
    params = np.asarray(params, dtype=float)
    if params.ndim != 2 or params.shape[1] != 3 or np.any(params <= 0):
        raise ValueError(f"params must be an (n_sets, 3) array of positive (m_p, k1, k2); got shape {params.shape}")
    if int(n_realisations) < 1:
        raise ValueError(f"n_realisations must be >= 1; got {n_realisations!r}")
    noise_levels = tuple(float(s) for s in noise_levels)
    if any(not np.isfinite(s) or s <= 0 for s in noise_levels):
        raise ValueError(f"noise levels must be finite and > 0; got {noise_levels!r}")
    settings = {"T": int(T), "horizon": float(horizon), "guess": tuple(float(g) for g in guess),
                "warm_start": bool(warm_start), "scheme": scheme if scheme is not None else Radau(1),
                "ipopt_options": dict(ipopt_options) if ipopt_options else None, "noise_levels": noise_levels,
                "n_realisations": int(n_realisations), "seed": int(seed), "compiled": bool(compiled)}
    tasks = []
    for i, p in enumerate(params):
        truth = tuple(map(float, p))
        draws = [(0.0, -1)] + [(s, r) for s in noise_levels for r in range(int(n_realisations))]
        for s, r in draws:
            label = f"set {i + 1}, noise-free" if r < 0 else f"set {i + 1}, noise std {s:g}, realisation {r}"
            tasks.append(Task.call(estimate_draw, {"set_index": i, "truth": truth, "noise_std": s, "realisation": r,
                                                   "settings": settings}, label=label))
    identity = {"study": STUDY_NAME, "params": params.tolist(),
                "settings": json.loads(_settings_key(settings))}
    return tasks, identity


def estimation_study(n_realisations: int = 10, noise_levels: Sequence[float] = NOISE_LEVELS, *,
                     n_sets: int = 4, params: np.ndarray | None = None, seed: int = 0, T: int = 200,
                     horizon: float = HORIZON, guess: Sequence[float] = (0.125, 12.5, 12.5), warm_start: bool = True,
                     workers: int | None = 2, scheme=None, ipopt_options: dict | None = None, compiled: bool = True,
                     store=None, scheduler=None, retry_failed: bool = False, progress: bool | None = None,
                     quiet: bool = False, task_timeout_s: float | None = None) -> EstimationStudy:
    """The paper's Monte Carlo: ``n_sets`` parameter sets (m_p, k1, k2) sampled uniformly from ``SAMPLING_RANGES``
    (or the given ``params``, (n_sets, 3)), each simulated once; for every noise std in ``noise_levels``,
    ``n_realisations`` independent Gaussian noise draws on the observed states, each estimated from ``guess``.
    The paper used N = 50; the default is 10.

    ``warm_start``: start every noisy solve from the set's noise-free solution (primal and dual), with a short
    homotopy (``WARM_COMPLEMENTARITY``, ``WARM_IPOPT_OPTIONS``); otherwise from the noisy data and ``guess``, with
    the full homotopy.
    ``compiled``: each worker compiles a set's estimation problem once and re-solves it with every draw's data
    (``compile_estimation``); False builds the NLP of every warm-started estimate anew (the same solves, slower).
    Every estimate is one task of ``pyrobocop.batch.run_batch``: ``workers`` local
    processes (``1`` = this process), or a Dask cluster with ``scheduler=``; ``store`` a SQLite file that makes
    the study resumable (``pyrobocop batch show STORE`` redraws its table and figure). Noise draws are seeded by
    (seed, set, noise level, realisation), so results do not depend on the workers or on interruptions.
    ``task_timeout_s``: each estimate's time limit (``run_batch``; with it, ``workers=1`` is one worker process).
    """
    tasks, identity = study_tasks(n_realisations, noise_levels, n_sets=n_sets, params=params, seed=seed, T=T,
                                  horizon=horizon, guess=guess, warm_start=warm_start, scheme=scheme,
                                  ipopt_options=ipopt_options, compiled=compiled)
    in_process = workers == 1 and task_timeout_s is None  # one worker: this process, unless tasks may be stopped
    result = run_batch(tasks, store=store, workers=0 if in_process else workers, scheduler=scheduler,
                       retry_failed=retry_failed, study=identity, progress=progress, quiet=quiet,
                       task_timeout_s=task_timeout_s)
    return EstimationStudy.from_records(identity, result.records, wall_s=result.wall_s, workers=result.workers)
