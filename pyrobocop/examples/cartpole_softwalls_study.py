"""The paper's Monte Carlo study of the cart-pole-with-soft-walls estimation (docs/examples/estimation.md):
parameter sets sampled uniformly, Gaussian noise of several levels, N realisations each, solved in parallel and warm-started from
the noise-free estimate; a typed result with a table and box plots of the relative errors.
"""

from __future__ import annotations

import logging
import os
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from ..transcription.schemes import Radau
from .cartpole_softwalls import IPOPT_OPTIONS, CartPoleSoftWallsEstimation, relative_error
from .lcs_cartpole import HORIZON, observe, simulate

log = logging.getLogger(__name__)

#: the study's sampling ranges (uniform): m_p [kg], k1 [N/m], k2 [N/m]
SAMPLING_RANGES = ((0.05, 0.2), (5.0, 20.0), (5.0, 20.0))
#: the paper's noise levels (std of the Gaussian noise on the observed states)
NOISE_LEVELS = (1e-4, 1e-3, 1e-2, 5e-2)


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
    per (set, noise level, realisation) in ``records`` (plus each set's noise-free solve in ``noise_free``)."""

    params: np.ndarray
    noise_levels: tuple[float, ...]
    n_realisations: int
    records: tuple[EstimationRecord, ...]
    noise_free: tuple[EstimationRecord, ...]
    wall_s: float
    workers: int
    settings: dict = field(default_factory=dict)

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
                ok, n = self.solved(i, s)
                med = " / ".join(f"{v:.3g}" for v in np.median(e, axis=0)) if e.size else "-"
                mx = " / ".join(f"{v:.3g}" for v in e.max(axis=0)) if e.size else "-"
                it = np.median([r.iterations for r in rows])
                wall = np.median([r.wall_s for r in rows])
                lines.append(f"| {i + 1} | {p[0]:.4f}, {p[1]:.3f}, {p[2]:.3f} | {s:g} | {ok}/{n} | {med} | {mx} "
                             f"| {it:.0f} | {wall:.2f} |")
        return "\n".join(lines)


def sample_parameter_sets(n_sets: int = 4, seed: int = 0,
                          ranges: Sequence[tuple[float, float]] = SAMPLING_RANGES) -> np.ndarray:
    """(n_sets, 3) parameter sets (m_p, k1, k2), each entry uniform in its range, independently."""
    rng = np.random.default_rng(seed)
    lo, hi = np.array(ranges, dtype=float).T
    return lo + (hi - lo) * rng.random((int(n_sets), 3))


def _record(set_index, noise_std, realisation, truth, problem, sol, wall) -> EstimationRecord:
    p_hat = problem.physical(sol.p)
    return EstimationRecord(set_index, float(noise_std), realisation, tuple(map(float, truth)),
                            tuple(map(float, p_hat)), tuple(map(float, relative_error(p_hat, truth))),
                            bool(sol.success), sol.status.name, int(sol.iterations), wall, float(sol.objective))


def _study_set(job: dict) -> tuple[EstimationRecord, list[EstimationRecord]]:
    """One parameter set: the noise-free estimate, then every (noise level, realisation), warm-started from it."""
    from .._solve import solve

    i, truth, settings = job["set_index"], job["truth"], job["settings"]
    traj = simulate(truth, T=settings["T"], horizon=settings["horizon"])
    options = {**IPOPT_OPTIONS, **(settings["ipopt_options"] or {})}

    def run(noise_std, realisation, warm):
        # one stream per (seed, set, noise level, realisation): results do not depend on the process layout
        level = settings["noise_levels"].index(noise_std) + 1 if noise_std > 0 else 0
        rng = np.random.default_rng([settings["seed"], i, level, realisation + 1])
        problem = CartPoleSoftWallsEstimation(traj.times, observe(traj, noise_std, rng), traj.u,
                                              guess=settings["guess"], truth=truth)
        start = time.perf_counter()
        sol = solve(problem, settings["scheme"], ipopt_options=options, initial_guess=warm)
        return problem, sol, time.perf_counter() - start

    problem, base, wall = run(0.0, -1, None)
    clean = _record(i, 0.0, -1, truth, problem, base, wall)
    warm = base if (settings["warm_start"] and base.success) else None
    out = []
    for s in settings["noise_levels"]:
        for r in range(settings["n_realisations"]):
            problem, sol, wall = run(s, r, warm)
            out.append(_record(i, s, r, truth, problem, sol, wall))
            log.debug("set %d, noise std %g, realisation %d: %s, %d iterations, errors %s", i, s, r,
                      sol.status.name, sol.iterations, out[-1].rel_error)
    return clean, out


def estimation_study(n_realisations: int = 10, noise_levels: Sequence[float] = NOISE_LEVELS, *,
                     n_sets: int = 4, params: np.ndarray | None = None, seed: int = 0, T: int = 200,
                     horizon: float = HORIZON, guess: Sequence[float] = (0.125, 12.5, 12.5), warm_start: bool = True,
                     workers: int | None = 2, scheme=None, ipopt_options: dict | None = None) -> EstimationStudy:
    """The paper's Monte Carlo: ``n_sets`` parameter sets (m_p, k1, k2) sampled uniformly from ``SAMPLING_RANGES``
    (or the given ``params``, (n_sets, 3)), each simulated once; for every noise std in ``noise_levels``,
    ``n_realisations`` independent Gaussian noise draws on the observed states, each estimated from ``guess``.
    The paper used N = 50; the default is 10.

    ``warm_start``: start every noisy solve from the set's noise-free solution (primal and dual); otherwise from
    the noisy data and ``guess``. ``workers``: processes, one parameter set per task (``1`` = this process).
    Noise draws are seeded by (seed, set, noise level, realisation), so results do not depend on ``workers``.
    """
    start = time.perf_counter()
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
    settings = {"T": int(T), "horizon": float(horizon), "guess": tuple(guess), "warm_start": bool(warm_start),
                "scheme": scheme if scheme is not None else Radau(1), "ipopt_options": ipopt_options,
                "noise_levels": noise_levels, "n_realisations": int(n_realisations), "seed": int(seed)}
    jobs = [{"set_index": i, "truth": tuple(map(float, p)), "settings": settings} for i, p in enumerate(params)]
    workers = min(int(workers or os.cpu_count() or 1), len(jobs))
    if workers > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(_study_set, jobs))
    else:
        results = [_study_set(job) for job in jobs]
    clean = tuple(r[0] for r in results)
    records = tuple(rec for r in results for rec in r[1])
    public = {k: v for k, v in settings.items() if k != "scheme"} | {"scheme": repr(settings["scheme"])}
    return EstimationStudy(params, noise_levels, int(n_realisations), records, clean,
                           time.perf_counter() - start, workers, public)
