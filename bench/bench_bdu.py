"""Benchmark: the belt drive unit (docs/examples/bdu.md) at the full grids, beside the original's numbers
(docs/reference/baselines.md).

Usage: ``python bench/bench_bdu.py [--repeats 3] [--out FILE]``.
Each row is one ``pyrobocop.solve`` call; wall time is the whole call (reading the class, tracing, building, IPOPT),
the median and the minimum of ``--repeats`` runs (the machine's cores are shared; the 1-minute load average after
each row is listed). "cost" is the Lagrange objective of the problem
without any penalty term, recomputed from the solution, so rows of different reformulations compare directly.
The original (2-core machine, Ipopt 3.11.9, ADOL-C): BDU-1 199 iterations, 78.0304091, 70.8 s wall; BDU-2 (L-BFGS)
2514 iterations, 107.189534, 454 s wall.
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

import pyrobocop as P  # noqa: E402
from pyrobocop.examples.bdu import BDUHook, BDUStretch  # noqa: E402
from pyrobocop.examples.registry import get_example  # noqa: E402

ORIGINAL = {  # docs/reference/baselines.md
    "bdu_hook": {"iterations": 199, "objective": 78.0304091, "wall": 70.8, "cpu": "14.7 + 33.2", "size": "8800 / 7800"},
    "bdu_stretch": {"iterations": 2514, "objective": 107.189534, "wall": 454.0, "cpu": "124.1 + 161.6",
                    "size": "3100 / 2800"},
}
ORIGINAL_OPTIONS = {"mu_strategy": "monotone", "tol": 1e-5}
LBFGS = {"hessian_approximation": "limited-memory", "max_iter": 3000}


def cost(problem, sol) -> float:
    """∫ L dt with the Radau-1 quadrature (one point per element, weight 1), the problem's own integrand."""
    h = np.diff(sol.times)
    total = 0.0
    for t in range(len(h)):
        total += h[t] * float(problem.objective(sol.collocation_times[t, 0], sol.x_points[t, 0], sol.xdot[t, 0],
                                                sol.y[t, 0], sol.u[t, 0], []))
    return total


def final_errors(problem, sol) -> str:
    p1 = np.linalg.norm(sol.x[-1, 0:3] - problem.p1_target)
    if isinstance(problem, BDUHook):
        return f"{1e3 * p1:.2f} / {1e3 * np.linalg.norm(sol.x[-1, 3:6] - problem.p2_target):.2f}"
    return f"{1e3 * p1:.2f}"


def run(name, label, problem_kwargs, complementarity, options, repeats):
    example = get_example(name)
    walls, sol, problem = [], None, None
    for _ in range(repeats):
        problem = example.factory(**problem_kwargs)
        start = time.perf_counter()
        sol = P.solve(problem, example.scheme, complementarity=complementarity, ipopt_options=options)
        walls.append(time.perf_counter() - start)
    s = sol.stats
    wall, best = statistics.median(walls), min(walls)
    return {
        "label": label, "status": sol.status.name, "iterations": sol.iterations, "objective": sol.objective,
        "cost": cost(problem, sol), "residual": sol.complementarity_residual, "violation": sol.max_violation,
        "final": final_errors(problem, sol), "wall": wall, "best": best, "build": s.wall_build_s,
        "ipopt": f"{s.ipopt_internal_s:.2f} + {s.ipopt_eval_s:.2f}", "size": f"{s.n_variables} / {s.n_constraints}",
        "speedup": ORIGINAL[name]["wall"] / wall, "load": os.getloadavg()[0],
    }


def cases():
    hook_chosen = dict(get_example("bdu_hook").solve_kwargs)["complementarity"]
    hook_opts = dict(get_example("bdu_hook").ipopt_options)
    st_chosen = dict(get_example("bdu_stretch").solve_kwargs)["complementarity"]
    st_opts = dict(get_example("bdu_stretch").ipopt_options)
    pen = P.Penalty(weight=1e4)  # the original's compl = 2 with compladapt 0: weight 1/compleps, frozen (quirk 6)
    homotopy = P.Homotopy(per_element=True)
    perpair = P.PerPair(delta=1e-8)
    hook = [
        ("**chosen**: Homotopy(per_element) + monotone", {}, hook_chosen, hook_opts),
        ("Homotopy(per_element), IPOPT defaults (warm solves adaptive)", {}, homotopy, {}),
        ("Homotopy(per_element) + original's options (monotone, tol 1e-5)", {}, homotopy, ORIGINAL_OPTIONS),
        ("Homotopy(per pair) + monotone", {}, P.Homotopy(), hook_opts),
        ("Penalty(1e4) + original's options = the original's formulation", {}, pen, ORIGINAL_OPTIONS),
        ("Penalty(1e4), tol 1e-6", {}, pen, {}),
        ("Penalty(1e5) + original's options", {}, P.Penalty(weight=1e5), ORIGINAL_OPTIONS),
        ("PerPair(1e-8) + monotone", {}, perpair, hook_opts),
        ("PerElement(1e-8) + monotone", {}, P.PerElement(delta=1e-8), hook_opts),
        ("chosen, scenario 4", {"scenario": "4"}, hook_chosen, hook_opts),
        ("Penalty(1e4) + original's options, scenario 4", {"scenario": "4"}, pen, ORIGINAL_OPTIONS),
    ]
    stretch = [
        ("**chosen**: Penalty(1e4), exact Hessian", {}, st_chosen, st_opts),
        ("Penalty(1e4) + original's options + L-BFGS, max_iter 3000 = the original's run", {}, pen,
         {**ORIGINAL_OPTIONS, **LBFGS}),
        ("Penalty(1e4) + original's options, exact Hessian", {}, pen, ORIGINAL_OPTIONS),
        ("Penalty(1e3), exact Hessian", {}, P.Penalty(weight=1e3), st_opts),
        ("Homotopy(per_element), exact Hessian", {}, homotopy, st_opts),
        ("Homotopy(per_element) + L-BFGS", {}, homotopy, {**st_opts, **LBFGS}),
        ("PerPair(1e-8), exact Hessian", {}, perpair, st_opts),
        ("PerPair(1e-8) + L-BFGS", {}, perpair, {**st_opts, **LBFGS}),
        *[(f"chosen, scenario {s}", {"scenario": s}, st_chosen, st_opts) for s in ("2", "3", "4")],
    ]
    return {"bdu_hook": hook, "bdu_stretch": stretch}


def table(name, rows):
    o = ORIGINAL[name]
    head = ("| run | status | iterations | objective | cost | residual | max violation | final ‖p − p*‖ [mm] | "
            "wall [s] median / min | build [s] | IPOPT internal + evals [s] | variables / rows | original's wall / "
            "median wall | load |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = [
        f"| {r['label']} | {r['status']} | {r['iterations']} | {r['objective']:.7f} | {r['cost']:.7f} | "
        f"{r['residual']:.1e} | {r['violation']:.1e} | {r['final']} | {r['wall']:.2f} / {r['best']:.2f} | "
        f"{r['build']:.2f} | {r['ipopt']} | {r['size']} | {r['speedup']:.0f}× | {r['load']:.1f} |"
        for r in rows
    ]
    lines.append(f"| original (docs/reference/baselines.md) | Solve_Succeeded | {o['iterations']} | {o['objective']} "
                 f"| | | | | {o['wall']} | | {o['cpu']} CPU | {o['size']} (IPOPT's counts) | 1× | |")
    return head + "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--lbfgs-repeats", type=int, default=1, help="repeats of the slow L-BFGS rows")
    parser.add_argument("--out", type=Path, default=None, help="write the tables to this markdown file")
    args = parser.parse_args()
    load = os.getloadavg()[0]
    out = [(f"Produced by `python bench/bench_bdu.py --repeats {args.repeats} --lbfgs-repeats {args.lbfgs_repeats}` "
           f"on {platform.processor() or platform.machine()}, {os.cpu_count()} cores (load average {load:.1f} at "
           f"the start), Python {platform.python_version()}, CasADi {casadi.__version__} (IPOPT + MUMPS).\n")]
    for name, grid in (("bdu_hook", "T = 200, dt = 0.03"), ("bdu_stretch", "T = 50, dt = 0.02")):
        rows = []
        for label, kwargs, form, options in cases()[name]:
            repeats = args.lbfgs_repeats if "limited-memory" in options.values() else args.repeats
            rows.append(run(name, label, kwargs, form, dict(options), repeats))
            r = rows[-1]
            sys.stderr.write(f"{name}: {label}: {r['status']} {r['iterations']} it {r['wall']:.2f} s\n")
        title = "BDU-1, hook on pulley 1" if name == "bdu_hook" else "BDU-2, stretch over pulley 2"
        out.append(f"### {title} (`{name}`), {grid}, Radau-1, scenario "
                   f"{BDUHook().scenario if name == 'bdu_hook' else BDUStretch().scenario} unless stated\n")
        out.append(table(name, rows))
    text = "\n".join(out)
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)


if __name__ == "__main__":
    main()
