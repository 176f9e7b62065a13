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
* warm-stage stalls (``--part stall --elements 256 512 --variants ...``): the stick-slip block on a *fixed* grid
  of N Radau(3) elements with the homotopy (complementarity_tol 1e-8), one run of each variant (``STALL_VARIANTS``:
  the stall guard on or off, the linear solver of all or of the warm stages, warm-start options) in the order
  given: the whole solve's wall time, the iterations, the slowest warm iteration, each IPOPT call (wall,
  iterations, linear solver, status), and each stall's slow iteration against the median of the stage's earlier
  ones. The unguarded variants can take over 10 minutes at N = 512.
* the FESD homotopy's own variants, pyrobocop only (``--part fesd-scaling``: the warm stages with MUMPS' scaling
  or without; ``--part fesd-polish``: the polish only after the last delta, or from ``FESD_POLISH_FROM`` on) on the
  switch and sliding rows, alternating.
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
    parser.add_argument("--part", choices=("all", "switch", "sliding", "stall", "examples", "fesd-scaling",
                                           "fesd-polish"),
                        default="all")
    parser.add_argument("--examples", nargs="+", default=list(CONTACT_EXAMPLES), help="names of --part examples")
    parser.add_argument("--compare", choices=("scaling", "spral"), default="scaling", help="of --part examples")
    parser.add_argument("--elements", type=int, nargs="+", default=[128, 256], help="N of --part stall")
    parser.add_argument("--variants", nargs="+", default=["default", "scaling 77"], choices=STALL_VARIANTS,
                        metavar="VARIANT", help=f"--part stall, in this order: {', '.join(STALL_VARIANTS)}")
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
    if args.part == "stall":
        stall(args.elements, args.variants)
    if args.part == "examples":
        examples(args.repeats, tuple(args.examples), args.compare)
    if args.part in ("fesd-scaling", "fesd-polish"):
        fesd_homotopies(args.repeats, args.part.removeprefix("fesd-"))


_NEVER = pyrobocop.complementarity.StallGuard(floor_s=1e12)
_OLD = {"mumps_scaling": 77}  # the warm stages' MUMPS scaling before it was turned off (IPOPT's default)
#: ``--part stall --variants``: (homotopy keyword arguments, ``solve``'s ``ipopt_options``) of each variant. The
#: variants tried against the stall sit on top of the earlier warm set (MUMPS' automatic scaling, ``_OLD``).
STALL_VARIANTS: dict[str, tuple[dict, dict]] = {
    "default": ({}, {}),  # the guarded homotopy with today's warm options (MUMPS' scaling off)
    "default, unguarded": ({"stall_guard": _NEVER}, {}),
    "scaling 77": ({"warm_options": _OLD}, {}),  # the guarded homotopy as before
    # solve's default reformulation (the per-element homotopy), today's and before
    "per element": ({"per_element": True}, {}),
    "per element, scaling 77": ({"per_element": True, "warm_options": _OLD}, {}),
    # a guard that never stops a stage (as ``stall_guard=None``) but times the warm iterations
    "scaling 77, unguarded": ({"warm_options": _OLD, "stall_guard": _NEVER}, {}),
    # SPRAL (SSIDS, bundled with CasADi's IPOPT, built without OpenMP: serial) instead of MUMPS
    "spral": ({}, {"linear_solver": "spral"}),
    "spral warm": ({"warm_options": {**_OLD, "linear_solver": "spral"}}, {}),
    "spral warm, unguarded": ({"warm_options": {**_OLD, "linear_solver": "spral"}, "stall_guard": _NEVER}, {}),
    # warm starts less close to the bounds, so the barrier diagonal spans fewer orders
    "warm mu 1e-4": ({"warm_options": {**_OLD, "mu_init": 1e-4}}, {}),
    "warm push 1e-5": ({"warm_options": {**_OLD, **{k: 1e-5 for k in (
        "warm_start_bound_push", "warm_start_bound_frac", "warm_start_slack_bound_push",
        "warm_start_slack_bound_frac", "warm_start_mult_bound_push")}}}, {}),
    "warm primal only": ({"warm_options": {**_OLD, "warm_start_init_point": "no"}}, {}),
    "warm mumps_scaling 0": ({"warm_options": {"mumps_scaling": 0}}, {}),
    "warm mumps_permuting_scaling 0": ({"warm_options": {**_OLD, "mumps_permuting_scaling": 0}}, {}),
}


class _StageTimes:
    """Bench-only instrumentation: every IPOPT call's wall time, iterations and linear solver, and every iteration
    time the stall guard measured (the warm stages' iterations; the cold stages are not watched)."""

    def __init__(self) -> None:
        from pyrobocop.complementarity import stall as stall_module
        from pyrobocop.nlp import ipopt as ipopt_module

        self.calls: list[tuple[float, int, str, str]] = []
        self.warm_iterations: list[float] = []
        solve, after = ipopt_module.IpoptSolver.solve, stall_module.Watch.after_iteration
        times = self

        def timed_solve(solver, *args, **kwargs):
            result = solve(solver, *args, **kwargs)
            times.calls.append((result.wall_s, result.iterations, str(solver.options.get("linear_solver", "mumps")),
                                result.status.name))
            return result

        def timed_after(watch):
            before = watch.last
            stop = after(watch)
            if before is not None:
                times.warm_iterations.append(watch.last - before)
            return stop

        ipopt_module.IpoptSolver.solve = timed_solve
        stall_module.Watch.after_iteration = timed_after

    def reset(self) -> None:
        self.calls.clear()
        self.warm_iterations.clear()


def stall(elements: list[int], variants: list[str]) -> None:
    """The stick-slip block on a fixed grid, default homotopy, each variant once per N, in the order given."""
    times = _StageTimes()
    print("| N | variant | status | iterations | error x(6) | wall s | slowest warm iteration s | stages (s/iterations/"
          "solver/status) | stalls (delta: slow iteration s / median s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    system, x0, horizon, exact = CASES["stick-slip block"]
    for N in elements:
        for label in variants:
            homotopy_kw, ipopt_options = STALL_VARIANTS[label]
            times.reset()
            load = os.getloadavg()[0]
            start = time.perf_counter()
            sol = pyrobocop.solve(pyrobocop.FilippovProblem(system, x0=x0, horizon=horizon, elements=N),
                                  pyrobocop.Radau(3), complementarity=pyrobocop.Homotopy(**homotopy_kw),
                                  complementarity_tol=1e-8, ipopt_options=ipopt_options or None)
            wall = time.perf_counter() - start
            stalls = "; ".join(
                f"{s['delta']:g}: {s['iteration_s']:.3g} / "
                + ("-" if s["median_earlier_s"] is None else f"{s['median_earlier_s']:.3g}")
                for s in sol.report.get("homotopy_stalls", [])) or "none"
            stages = ", ".join(f"{w:.2f}/{i}/{ls}/{st[:8]}" for w, i, ls, st in times.calls)
            slowest = f"{max(times.warm_iterations):.3g}" if times.warm_iterations else "-"
            print(f"| {N} | {label} | {sol.status.name} | {sol.iterations} | {abs(sol.x[-1, 0] - exact):.1e} | "
                  f"{wall:.2f} | {slowest} | {stages} | {stalls} | (load {load:.2f})", flush=True)


#: ``--part examples``: the bundled contact examples (full size, their own scheme and IPOPT options) solved with
#: the default homotopy whose warm stages keep MUMPS' automatic scaling (77) or turn it off (0), alternating.
CONTACT_EXAMPLES = ("pushing", "pushing_goal_0_0.5_pi", "pendulum_softwalls", "vbp1", "vbp2", "vbp3", "vbp4", "vbp6",
                    "pushing_obstacles", "bdu_hook", "bdu_stretch", "cartpole_softwalls_estimation")


def examples(repeats: int, names: tuple[str, ...] = CONTACT_EXAMPLES, compare: str = "scaling") -> None:
    """``compare`` "scaling": the default homotopy (per element) with its warm stages' ``mumps_scaling`` 77 / 0;
    "spral": the default solve with MUMPS / SPRAL (``linear_solver``) in every IPOPT run."""
    from pyrobocop.examples.registry import get_example

    sides: dict[str, tuple[str, str]] = {"scaling": ("scaling 77", "scaling 0"), "spral": ("mumps", "spral")}
    a, b = sides[compare]
    print(f"bundled examples, {a} / {b}; s = median wall of the solve call")
    print(f"| example | {a}: status, iterations, objective, s | {b}: status, iterations, objective, s | "
          f"s ratio {b} / {a} |")
    print("|---|---|---|---|")
    for name in names:
        ex = get_example(name)
        cells, walls = {}, {}
        for r in range(repeats):
            for side in ((a, b) if r % 2 == 0 else (b, a)):
                options, complementarity = dict(ex.ipopt_options), None
                if compare == "spral":
                    options["linear_solver"] = side
                else:
                    complementarity = pyrobocop.Homotopy(per_element=True, warm_options={
                        "mumps_scaling": 77 if side == a else 0})
                problem = ex.factory()
                start = time.perf_counter()
                sol = pyrobocop.solve(problem, ex.scheme, ipopt_options=options, complementarity=complementarity)
                walls.setdefault(side, []).append(time.perf_counter() - start)
                cells[side] = f"{sol.status.name[:16]}, {sol.iterations}, {sol.objective:.6g}"
        med = {k: float(np.median(v)) for k, v in walls.items()}
        print(f"| {name} | {cells[a]}, {med[a]:.2f} | {cells[b]}, {med[b]:.2f} | {med[b] / med[a]:.2f} |", flush=True)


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
