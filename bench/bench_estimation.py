"""Benchmark: cart-pole with soft walls, LCS parameter estimation (docs/examples/estimation.md) and the paper's
Monte Carlo.

Usage: ``python bench/bench_estimation.py [--realisations 10] [--workers 2] [--T 200] [--repeats 3]
[--out bench/results_estimation.md] [--figure pyrobocop-out/estimation/estimation_errors.png]``.

1. single estimates of the nominal set (noise-free) per grid and parametrisation: the median wall time of
   ``--repeats`` runs of the whole ``solve`` call (simulation excluded);
2. warm against cold starts of noisy solves (the same noise draws);
3. one noisy estimate of the study, three ways on the same draws (``--profile-n`` per noise level and set):
   built anew with the full homotopy (the study before compiled re-solves), re-solving the set's compiled problem
   with the full homotopy, and the study's warm re-solve now (``warm_estimate``); build and IPOPT time,
   iterations, time per iteration, the share of IPOPT's time in function evaluations, and the largest difference
   of the estimates from the first way's;
4. ``estimation_study``: 4 sets sampled from ``SAMPLING_RANGES``, noise std (1e-4, 1e-3, 1e-2, 5e-2),
   ``--realisations`` draws each, in ``--workers`` processes; the error table and the box plot figure.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import casadi
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pyrobocop.examples import cartpole_softwalls as cs
from pyrobocop.examples import cartpole_softwalls_study as mc
from pyrobocop.examples import lcs_cartpole as lcs  # noqa: E402
from pyrobocop.viz.figure import save_figure  # noqa: E402


def single_rows(repeats):
    rows = []
    for T in (200, 100):
        for compliance in (True, False):
            problem = cs.make_problem(T, compliance=compliance)
            walls, sol = [], None
            for _ in range(repeats):
                start = time.perf_counter()
                sol = cs.estimate(problem)
                walls.append(time.perf_counter() - start)
            s = sol.stats
            rows.append((T, "[m_p, 1/k1, 1/k2]" if compliance else "[m_p, k1, k2]", sol.status.name,
                         sol.iterations, sol.report["estimate"], sol.report["relative error |p̂ − p|/p"],
                         statistics.median(walls), s.wall_build_s, s.wall_solve_s, s.n_variables, s.n_constraints))
    return rows


def warm_rows(T, noise_std, n):
    """Warm (from the noise-free solution) against cold (data and guess) starts on the same noise draws."""
    traj = lcs.simulate(cs.NOMINAL, T=T)
    base = cs.estimate(cs.CartPoleSoftWallsEstimation(traj.times, traj.x, traj.u, truth=cs.NOMINAL))
    out = {"cold": [], "warm": []}
    for r in range(n):
        observed = lcs.observe(traj, noise_std, np.random.default_rng([99, r]))
        problem = cs.CartPoleSoftWallsEstimation(traj.times, observed, traj.u, truth=cs.NOMINAL)
        for kind, guess in (("cold", None), ("warm", base)):
            start = time.perf_counter()
            sol = cs.estimate(problem, initial_guess=guess)
            out[kind].append((sol.success, sol.iterations, time.perf_counter() - start,
                              max(sol.report["relative error |p̂ − p|/p"]), sol.objective))
    return out


def profile_rows(n):
    """Per way of solving (see the module doc): medians over the draws, and the largest relative difference of the
    estimates from those built anew with the full homotopy."""
    from pyrobocop import solve
    from pyrobocop.estimation import Measurements

    settings = mc.study_tasks(1)[0][0].args["settings"]
    params = mc.sample_parameter_sets(4, 0)
    ways = {"built anew, full homotopy (before)": [], "compiled re-solve, full homotopy": [],
            "compiled re-solve, homotopy 1e-6 → 1e-8, tol 1e-10 (now)": []}
    for i, truth in enumerate(map(tuple, params)):
        s = mc.set_solver(truth, settings)
        warmup = Measurements(s.trajectory.times, lcs.observe(s.trajectory, 1e-3, 7), names=lcs.STATE_NAMES)
        s.full.estimate(warmup, initial_guess=s.noise_free)  # the IPOPT solvers are built by the first re-solve
        mc.warm_estimate(s, warmup.values, settings)
        for level, std in enumerate(mc.NOISE_LEVELS):
            for r in range(n):
                observed = lcs.observe(s.trajectory, std, np.random.default_rng([0, i, level + 1, r + 1]))
                data = Measurements(s.trajectory.times, observed, names=lcs.STATE_NAMES)
                start = time.perf_counter()
                problem = cs.CartPoleSoftWallsEstimation(s.trajectory.times, observed, s.trajectory.u)
                sols = [solve(problem, settings["scheme"], ipopt_options=dict(cs.IPOPT_OPTIONS),
                              initial_guess=s.noise_free)]
                walls = [time.perf_counter() - start]
                start = time.perf_counter()
                sols.append(s.full.estimate(data, initial_guess=s.noise_free).solution)
                walls.append(time.perf_counter() - start)
                start = time.perf_counter()
                sols.append(mc.warm_estimate(s, observed, settings))
                walls.append(time.perf_counter() - start)
                before = s.problem.physical(sols[0].p)
                for rows, sol, wall in zip(ways.values(), sols, walls, strict=True):
                    st = sol.stats
                    diff = np.max(np.abs(s.problem.physical(sol.p) - before) / before)
                    rows.append((wall, st.wall_build_s, st.wall_solve_s, sol.iterations, st.ipopt_eval_s,
                                 st.ipopt_eval_s + st.ipopt_internal_s, diff, sol.success))
    out = []
    for way, rows in ways.items():
        a = np.array(rows, dtype=float)
        out.append((way, len(a), int(a[:, 7].sum()), np.median(a[:, 0]), np.median(a[:, 1]), np.median(a[:, 2]),
                    np.median(a[:, 3]), 1e3 * a[:, 2].sum() / a[:, 3].sum(), 100 * a[:, 4].sum() / a[:, 5].sum(),
                    a[:, 6].max()))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--realisations", type=int, default=10)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--T", type=int, default=200)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--warm-n", type=int, default=10, help="noisy solves in the warm/cold comparison")
    parser.add_argument("--profile-n", type=int, default=3, help="draws per set and noise level in the profile")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--figure", type=Path, default=Path("pyrobocop-out/estimation/estimation_errors.png"))
    args = parser.parse_args()

    lines = [f"Produced by `python bench/bench_estimation.py {' '.join(sys.argv[1:])}`.", "",
             (f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}, CasADi {casadi.__version__} (bundled IPOPT, MUMPS); load average at "
             f"start {os.getloadavg()[0]:.1f}."), ""]
    lines += ["### Single estimates, nominal set (m_p, k1, k2) = (0.1, 10, 10), noise-free, guess (0.125, 12.5, 12.5)",
              "", f"Wall = the whole `solve` call, median of {args.repeats}.", "",
              ("| T | NLP parameters | status | iterations | estimate m_p, k1, k2 | rel. error | wall [s] | "
              "build [s] | solve [s] | variables / rows |"), "|---|---|---|---|---|---|---|---|---|---|"]
    for r in single_rows(args.repeats):
        lines.append(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]} | {', '.join(f'{v:.6g}' for v in r[4])} | "
                     f"{max(r[5]):.1e} | {r[6]:.2f} | {r[7]:.2f} | {r[8]:.2f} | {r[9]} / {r[10]} |")

    warm = warm_rows(args.T, 0.01, args.warm_n)
    lines += ["", f"### Warm against cold start, nominal set, noise std 0.01, {args.warm_n} draws, T = {args.T}", "",
              "| start | solved | median iterations | median wall [s] | median max rel. error [%] |",
              "|---|---|---|---|---|"]
    for kind, rows in warm.items():
        lines.append(f"| {kind} | {sum(r[0] for r in rows)}/{len(rows)} | {np.median([r[1] for r in rows]):.0f} | "
                     f"{np.median([r[2] for r in rows]):.2f} | {100 * np.median([r[3] for r in rows]):.3g} |")
    same = np.allclose([r[4] for r in warm["cold"]], [r[4] for r in warm["warm"]], rtol=1e-6)
    lines.append("")
    lines.append(f"Same objectives from both starts (rtol 1e-6): {same}.")

    profile = profile_rows(args.profile_n)
    base = profile[0][3]
    lines += ["", (f"### One noisy estimate of the study, three ways, the same {profile[0][1]} draws ({args.profile_n} "
                   "per set and noise level), T = 200, warm-started from the set's noise-free solution"), "",
              "Medians per estimate; time per iteration and evaluation share over all draws.", "",
              ("| way | solved | wall [s] | build [s] | IPOPT [s] | iterations | ms / iteration | evaluations "
               "[% of IPOPT] | speed-up | max rel. diff of the estimates |"),
              "|---|---|---|---|---|---|---|---|---|---|"]
    for way, n, ok, wall, build, ipopt, it, per_it, evals, diff in profile:
        lines.append(f"| {way} | {ok}/{n} | {wall:.3f} | {build:.3f} | {ipopt:.3f} | {it:.0f} | {per_it:.2f} | "
                     f"{evals:.0f} | {base / wall:.1f}x | {diff:.1e} |")

    c0, start = os.times(), time.perf_counter()
    study = mc.estimation_study(args.realisations, T=args.T, workers=args.workers)
    wall, c1 = time.perf_counter() - start, os.times()
    cpu = c1.user + c1.system + c1.children_user + c1.children_system - c0.user - c0.system \
        - c0.children_user - c0.children_system
    n = len(study.records) + len(study.noise_free)
    lines += ["", (f"### Monte Carlo: 4 sets, noise std {list(study.noise_levels)}, {args.realisations} "
                  f"realisations each, T = {args.T}, warm-started from each set's noise-free solution"), "",
              (f"{n} solves in {wall:.1f} s wall with {study.workers} worker processes ({cpu:.1f} s CPU, "
              f"{wall / n:.2f} s wall per solve; load average {os.getloadavg()[0]:.1f} at the end)."), "",
              "Noise-free estimates of the four sets:", "",
              "| set | true m_p, k1, k2 | estimate | max rel. error | iterations |", "|---|---|---|---|---|"]
    for r in study.noise_free:
        lines.append(f"| {r.set_index + 1} | {', '.join(f'{v:.4g}' for v in r.truth)} | "
                     f"{', '.join(f'{v:.4g}' for v in r.estimate)} | {max(r.rel_error):.1e} | {r.iterations} |")
    lines += ["", "Relative errors |p̂ − p|/p per set and noise level:", "", study.table(), "",
              "All sets pooled:", "", study.pooled_table()]
    path = save_figure(study.figure(title=f"cart-pole with soft walls: relative estimation errors, "
                                   f"{args.realisations} noise realisations per box"), args.figure)
    lines += ["", "Correlation of the signed errors (p̂ − p)/p over all sets:", "",
              "| noise std | corr(m_p, k1) | corr(m_p, k2) | corr(k1, k2) |", "|---|---|---|---|"]
    for s in study.noise_levels:
        c = np.corrcoef(study.signed_errors(s).T)
        lines.append(f"| {s:g} | {c[0, 1]:.2f} | {c[0, 2]:.2f} | {c[1, 2]:.2f} |")
    lines += ["", f"Figure: `{path}` (box plots per parameter, set and noise level)."]
    text = "\n".join(lines)
    print(text)  # noqa: T201 - a benchmark script reports on stdout
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
