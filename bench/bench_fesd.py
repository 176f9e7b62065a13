"""Finite elements with switch detection: pyrobocop's FESD beside nosnoc's, alternating in one process.

    python bench/bench_fesd.py               # every case, 3 repeats
    python bench/bench_fesd.py --repeats 5

nosnoc (``pip install nosnoc``; only this script needs it) is run with its defaults (FESD, Stewart, Radau IIA,
its homotopy to its ``comp_tol``, here 1e-9), pyrobocop with ``FESD()`` and its default FESD homotopy with
``complementarity_tol=1e-9``. Each row times the whole call (build and solve) of each, alternating which goes
first, and reports the medians; the error is against the exact solution:

* simplest switch: xdot = 3 (x < 0), 1 (x > 0), x(0) = -1 on [0, pi/4]: switch at 1/3, x(pi/4) = pi/4 - 1/3;
  also pyrobocop's fixed grid (Radau(1), N = 2048) for the first-order reference.
* stick-slip block: p' = v, v' = a - mu g sign(v) with a = 0.5, mu g = 1, v(0) = 2 on [0, 6]: the block sticks at
  t = 4 at p = 4 and stays (a sliding mode on v = 0).
* sliding-mode OCP (``--part sliding``; nosnoc's example, ``pyrobocop.examples.sliding_mode``): 6 control
  intervals of N elements each, Radau(2) and (3); the options of nosnoc's example (its homotopy slope 0.1, step
  equilibration ``HEURISTIC_MEAN`` with rho_h = 10) and pyrobocop with ``FESD()`` (its default equilibration) and
  with ``FESD(equilibration="heuristic_mean")`` at nosnoc's weight. The accuracy is the *miss*: both tools'
  controls applied in the same accurate simulation (``sliding_mode.miss``), |(x1, x2)(4) - target|; its order is
  the slope of log(miss) over log(N).
* the FESD homotopy's own variants, pyrobocop only (``--part fesd-scaling``: the warm stages with MUMPS' scaling
  or without; ``--part fesd-polish``: the polish only after the last delta, or from ``FESD_POLISH_FROM`` on) on the
  switch and sliding rows, alternating.

The fixed grid's homotopy (its warm-stage stalls and warm options) is measured by ``bench_homotopy_warm.py``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import pyrobocop

SIMPLEST = pyrobocop.FilippovSystem(modes=lambda x, u: [[3.0 + 0 * x[0]], [1.0 + 0 * x[0]]],
                                    switching=lambda x: [x[0]], n_x=1)
BLOCK = pyrobocop.FilippovSystem(modes=lambda x, u: [[x[1], -0.5 + 0 * x[0]], [x[1], 1.5 + 0 * x[0]]],
                                 switching=lambda x: [x[1]], n_x=2, signs=[[1], [-1]])

CASES = {
    # name: (system, x0, horizon, exact x_final[0])
    "simplest switch": (SIMPLEST, [-1.0], np.pi / 4, np.pi / 4 - 1 / 3),
    "stick-slip block": (BLOCK, [0.0, 2.0], 6.0, 4.0),
}


def _nosnoc_model(name: str):
    import casadi as ca
    import nosnoc

    if name == "simplest switch":
        x = ca.SX.sym("x")
        return nosnoc.NosnocModel(x=x, x0=np.array([-1.0]), F=[ca.horzcat(3, 1)], c=[x], S=[np.array([[-1], [1]])])
    p, v = ca.SX.sym("p"), ca.SX.sym("v")
    x = ca.vertcat(p, v)
    F = [ca.horzcat(ca.vertcat(v, -0.5), ca.vertcat(v, 1.5))]
    return nosnoc.NosnocModel(x=x, x0=np.array([0.0, 2.0]), F=F, c=[v], S=[np.array([[1], [-1]])])


def run_nosnoc(name: str, K: int, N: int):
    import nosnoc

    horizon = CASES[name][2]
    opts = nosnoc.NosnocOpts()
    opts.terminal_time = horizon
    opts.N_finite_elements = N
    opts.N_stages = 1
    opts.n_s = K
    opts.print_level = 0
    opts.comp_tol = 1e-9
    opts.preprocess()
    start = time.perf_counter()
    res = nosnoc.NosnocSolver(opts, _nosnoc_model(name)).solve()
    wall = time.perf_counter() - start
    ok = str(res["status"]).endswith("SUCCESS")
    return wall, ok, float(np.asarray(res["x_out"]).ravel()[0])


def run_pyrobocop(name: str, K: int, N: int, fesd: bool = True):
    system, x0, horizon, _ = CASES[name]
    start = time.perf_counter()
    sol = pyrobocop.solve(pyrobocop.FilippovProblem(system, x0=x0, horizon=horizon, elements=N), pyrobocop.Radau(K),
                          fesd=pyrobocop.FESD() if fesd else None, complementarity_tol=1e-9)
    wall = time.perf_counter() - start
    return wall, sol.success, float(sol.x[-1, 0])


def run_nosnoc_sliding(K: int, N: int):
    import casadi as ca
    import nosnoc

    from pyrobocop.examples import sliding_mode as sm

    start = time.perf_counter()
    x1, x2, v1, v2, u1, u2 = (ca.SX.sym(n) for n in ("x1", "x2", "v1", "v2", "u1", "u2"))
    x, u = ca.vertcat(x1, x2, v1, v2), ca.vertcat(u1, u2)
    F1 = ca.horzcat(ca.vertcat(-1 + v1, 0, u1, u2), ca.vertcat(1 + v1, 0, u1, u2))
    F2 = ca.horzcat(ca.vertcat(0, -1 + v2, u1, u2), ca.vertcat(0, 1 + v2, u1, u2))
    c = [x1 + sm.A * x2 ** 2, x2 + sm.B * x1 ** 3]
    model = nosnoc.NosnocModel(x=x, F=[F1, F2], S=[np.array([[1], [-1]])] * 2, c=c, x0=sm.X0, u=u)
    ocp = nosnoc.NosnocOcp(lbu=-sm.U_MAX * np.ones(2), ubu=sm.U_MAX * np.ones(2), f_q=v1 ** 2 + v2 ** 2,
                           f_terminal=ca.SX.zeros(1), g_terminal=x[:2] - sm.TARGET)
    opts = nosnoc.NosnocOpts()
    opts.irk_representation = nosnoc.IrkRepresentation.DIFFERENTIAL
    opts.comp_tol = 1e-9
    opts.homotopy_update_slope = 0.1
    opts.n_s = K
    opts.step_equilibration = nosnoc.StepEquilibrationMode.HEURISTIC_MEAN
    opts.rho_h = 1e1
    opts.print_level = 0
    opts.N_stages = sm.INTERVALS
    opts.N_finite_elements = N
    opts.terminal_time = sm.HORIZON
    res = nosnoc.NosnocSolver(opts, model, ocp).solve()
    wall = time.perf_counter() - start
    ok = str(res["status"]).endswith("SUCCESS")
    return wall, ok, np.asarray(res["u_traj"], dtype=float).reshape(sm.INTERVALS, 2), float(res["cost_val"]), \
        int(np.sum([i for i in res["nlp_iter"] if i is not None]))


def run_pyrobocop_sliding(K: int, N: int, equilibration: str):
    from pyrobocop.examples import sliding_mode as sm

    if equilibration == "heuristic_mean":
        # nosnoc's rho_h (h - h_nom)^2 written as pyrobocop's rho ((h - h_nom) / h_nom)^2
        h_nom = sm.HORIZON / (sm.INTERVALS * N)
        fesd = pyrobocop.FESD(equilibration="heuristic_mean", rho=10.0 * h_nom ** 2)
    else:
        fesd = pyrobocop.FESD()
    start = time.perf_counter()
    sol = pyrobocop.solve(sm.sliding_mode_ocp(N), pyrobocop.Radau(K), fesd=fesd, complementarity_tol=1e-9)
    wall = time.perf_counter() - start
    return wall, sol.success, sm.interval_controls(sol), float(sol.objective), int(sol.stats.history["solve"].size)


def sliding(repeats: int, have_nosnoc: bool) -> None:
    from pyrobocop.examples import sliding_mode as sm

    who_all = (["nosnoc"] if have_nosnoc else []) + ["pyrobocop", "pyrobocop mean"]
    runners = {"nosnoc": run_nosnoc_sliding,
               "pyrobocop": lambda K, N: run_pyrobocop_sliding(K, N, "l2_relaxed_scaled"),
               "pyrobocop mean": lambda K, N: run_pyrobocop_sliding(K, N, "heuristic_mean")}
    print("\nsliding-mode OCP: miss of the controls in the accurate simulation; s = median wall of the whole call")
    print("(pyrobocop = FESD(), pyrobocop mean = FESD(equilibration='heuristic_mean') at nosnoc's weight)\n")
    print("| K | N | who | miss | s | objective | iterations |")
    print("|---|---|---|---|---|---|---|")
    Ns = (1, 2, 3, 4, 6)
    misses: dict[tuple[int, str], list[float]] = {}
    for K in (2, 3):
        for N in Ns:
            times: dict[str, list[float]] = {w: [] for w in who_all}
            last: dict[str, tuple] = {}
            for r in range(repeats):
                order = who_all if r % 2 == 0 else who_all[::-1]
                for who in order:
                    wall, ok, u, objective, iterations = runners[who](K, N)
                    times[who].append(wall)
                    last[who] = (ok, u, objective, iterations)
            for who in who_all:
                ok, u, objective, iterations = last[who]
                m = sm.miss(u) if ok else float("nan")
                misses.setdefault((K, who), []).append(m)
                print(f"| {K} | {N} | {who} | {m:.1e} | {np.median(times[who]):.3f} | {objective:.5f} | "
                      f"{iterations} |", flush=True)
    print()
    for (K, who), ms in misses.items():
        ms_ = np.array(ms)
        good = np.isfinite(ms_) & (ms_ > 0)
        slope = -np.polyfit(np.log(np.array(Ns)[good]), np.log(ms_[good]), 1)[0] if good.sum() >= 2 else float("nan")
        print(f"order of the miss, Radau({K}), {who}: {slope:.2f} over N = {[int(n) for n in np.array(Ns)[good]]}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--part", choices=("all", "switch", "sliding", "fesd-scaling", "fesd-polish"), default="all")
    args = parser.parse_args()
    try:
        import nosnoc  # noqa: F401
        have_nosnoc = True
    except ImportError:
        have_nosnoc = False
    print(f"machine: {platform.node()} {platform.machine()}, python {platform.python_version()}; "
          f"load {os.getloadavg()[0]:.2f}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    print(f"nosnoc: {'installed' if have_nosnoc else 'not installed: pyrobocop only'}\n")
    if args.part in ("all", "switch"):
        switches(args.repeats, have_nosnoc)
    if args.part in ("all", "sliding"):
        sliding(args.repeats, have_nosnoc)
    if args.part in ("fesd-scaling", "fesd-polish"):
        fesd_homotopies(args.repeats, args.part.removeprefix("fesd-"))


def fesd_homotopies(repeats: int, compare: str) -> None:
    """FESD's rows (switch and sliding parts, pyrobocop only) with two variants of the FESD homotopy, alternating
    which goes first; medians of the whole call. ``compare``: ``"scaling"`` (the warm stages keep MUMPS' automatic
    scaling, 77, or turn it off, 0) or ``"polish"`` (the polish only after the last delta, or from
    ``FESD_POLISH_FROM`` on: the default)."""
    from pyrobocop.complementarity import FESD_DELTAS, FESD_POLISH_FROM, FESD_WARM_OPTIONS
    from pyrobocop.examples import sliding_mode as sm

    if compare == "scaling":
        variants = {"scaling 77": {"warm_options": {**FESD_WARM_OPTIONS, "mumps_scaling": 77}},
                    "scaling 0": {"warm_options": {**FESD_WARM_OPTIONS, "mumps_scaling": 0}}}
    else:
        variants = {"polish at the end": {"warm_options": FESD_WARM_OPTIONS},
                    f"polish from {FESD_POLISH_FROM:g}": {"warm_options": FESD_WARM_OPTIONS,
                                                        "polish_from": FESD_POLISH_FROM}}
    (a, kw_a), (b, kw_b) = variants.items()
    homotopies = {a: pyrobocop.Homotopy(deltas=FESD_DELTAS, **kw_a), b: pyrobocop.Homotopy(deltas=FESD_DELTAS, **kw_b)}

    def switch_row(name: str, K: int, N: int, which: str):
        system, x0, horizon, exact = CASES[name]
        sol = pyrobocop.solve(pyrobocop.FilippovProblem(system, x0=x0, horizon=horizon, elements=N), pyrobocop.Radau(K),
                              fesd=pyrobocop.FESD(), complementarity=homotopies[which], complementarity_tol=1e-9)
        return sol, f"{abs(sol.x[-1, 0] - exact):.1e}" if sol.success else "failed"

    def sliding_row(K: int, N: int, which: str):
        sol = pyrobocop.solve(sm.sliding_mode_ocp(N), pyrobocop.Radau(K), fesd=pyrobocop.FESD(),
                              complementarity=homotopies[which], complementarity_tol=1e-9)
        return sol, f"miss {sm.miss(sm.interval_controls(sol)):.1e}" if sol.success else "failed"

    rows = [(f"{name}, Radau({K}), N = {N}", lambda w, r=(name, K, N): switch_row(*r, w))
            for name, K, N in (("simplest switch", 1, 2), ("simplest switch", 1, 4), ("simplest switch", 3, 2),
                               ("simplest switch", 3, 4), ("stick-slip block", 3, 16), ("stick-slip block", 2, 16))]
    rows += [(f"sliding mode, Radau({K}), N = {N}", lambda w, r=(K, N): sliding_row(*r, w))
             for K in (2, 3) for N in (1, 2, 3, 4, 6)]
    print(f"FESD rows, the FESD homotopy with {a} / {b}; s = median wall of the whole call")
    print(f"| row | {a}: accuracy, iterations, objective, s | {b}: accuracy, iterations, objective, s | "
          f"s ratio {b} / {a} |")
    print("|---|---|---|---|")
    for label, run in rows:
        cells, walls = {}, {}
        for r in range(repeats):
            for which in ((a, b) if r % 2 == 0 else (b, a)):
                start = time.perf_counter()
                sol, accuracy = run(which)
                walls.setdefault(which, []).append(time.perf_counter() - start)
                cells[which] = f"{accuracy}, {sol.iterations}, {sol.objective:.6g}"
        med = {k: float(np.median(v)) for k, v in walls.items()}
        print(f"| {label} | {cells[a]}, {med[a]:.3f} | {cells[b]}, {med[b]:.3f} | {med[b] / med[a]:.2f} |",
              flush=True)


def switches(repeats: int, have_nosnoc: bool) -> None:
    print("| problem | K | N | nosnoc error | nosnoc s | pyrobocop error | pyrobocop s | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    grid = [("simplest switch", 1, 2), ("simplest switch", 1, 4), ("simplest switch", 3, 2),
            ("simplest switch", 3, 4), ("stick-slip block", 3, 16), ("stick-slip block", 2, 16)]
    for name, K, N in grid:
        exact = CASES[name][3]
        times = {"nosnoc": [], "pyrobocop": []}
        errors: dict[str, float] = {}
        for r in range(repeats):
            order = ["nosnoc", "pyrobocop"] if r % 2 == 0 else ["pyrobocop", "nosnoc"]
            for who in order:
                if who == "nosnoc" and not have_nosnoc:
                    continue
                wall, ok, xf = (run_nosnoc if who == "nosnoc" else run_pyrobocop)(name, K, N)
                times[who].append(wall)
                errors[who] = abs(xf - exact) if ok else float("nan")
        med = {k: float(np.median(v)) if v else float("nan") for k, v in times.items()}
        print(f"| {name} | {K} | {N} | {errors.get('nosnoc', float('nan')):.1e} | {med['nosnoc']:.3f} | "
              f"{errors['pyrobocop']:.1e} | {med['pyrobocop']:.3f} | {med['pyrobocop'] / med['nosnoc']:.2f} |")
    wall, ok, xf = run_pyrobocop("simplest switch", 1, 2048, fesd=False)
    print(f"\nfixed grid, simplest switch, Radau(1), N = 2048: error {abs(xf - CASES['simplest switch'][3]):.1e} "
          f"in {wall:.2f} s ({'success' if ok else 'failed'})")


if __name__ == "__main__":
    main()
