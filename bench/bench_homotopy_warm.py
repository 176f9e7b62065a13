"""The homotopy's warm stages on the fixed grid: stalls in MUMPS and the warm-start options, one variant at a time.

    python bench/bench_homotopy_warm.py --part stall --elements 256 512 --variants default "scaling 77"
    python bench/bench_homotopy_warm.py --part examples [--compare spral] [--examples pushing vbp1 ...]

* ``--part stall``: the stick-slip block (``bench_fesd.CASES``) on a *fixed* grid of N Radau(3) elements with the
  homotopy (complementarity_tol 1e-8), one run of each variant (``STALL_VARIANTS``: the stall guard on or off, the
  linear solver of all or of the warm stages, warm-start options) in the order given: the whole solve's wall time,
  the iterations, the slowest warm iteration, each IPOPT call (wall, iterations, linear solver, status), and each
  stall's slow iteration against the median of the stage's earlier ones. The unguarded variants can take over 10
  minutes at N = 512.
* ``--part examples``: the bundled contact examples with the default homotopy whose warm stages keep MUMPS'
  automatic scaling or turn it off (``--compare scaling``), or the default solve with MUMPS or SPRAL
  (``--compare spral``), alternating; medians of ``--repeats``.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np
from bench_fesd import CASES

import pyrobocop


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("stall", "examples"), required=True)
    parser.add_argument("--repeats", type=int, default=3, help="of --part examples")
    parser.add_argument("--examples", nargs="+", default=list(CONTACT_EXAMPLES), help="names of --part examples")
    parser.add_argument("--compare", choices=("scaling", "spral"), default="scaling", help="of --part examples")
    parser.add_argument("--elements", type=int, nargs="+", default=[128, 256], help="N of --part stall")
    parser.add_argument("--variants", nargs="+", default=["default", "scaling 77"], choices=STALL_VARIANTS,
                        metavar="VARIANT", help=f"--part stall, in this order: {', '.join(STALL_VARIANTS)}")
    args = parser.parse_args()
    print(f"machine: {platform.node()} {platform.machine()}, python {platform.python_version()}; "
          f"load {os.getloadavg()[0]:.2f}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
    if args.part == "stall":
        stall(args.elements, args.variants)
    else:
        examples(args.repeats, tuple(args.examples), args.compare)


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


if __name__ == "__main__":
    main()
