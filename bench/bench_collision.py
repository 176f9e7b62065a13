"""Collision benchmark: iterations, wall time and true minimum distance per example and formulation, beside the
original PyRoboCOP's numbers (docs/reference/baselines.md).

    python bench/bench_collision.py --repeat 3 --raw /tmp/coll.jsonl         # every case, raw runs appended
    python bench/bench_collision.py --cases car_obstacle:default --repeat 1   # selected cases
    python bench/bench_collision.py --report --raw /tmp/coll.jsonl             # tables from saved runs only

Every run is a fresh Python process (``--worker``). ``wall`` is the whole ``pyrobocop.solve`` call (reading the
problem, collision wrapping, transcription, IPOPT, diagnostics), after the imports; medians over the repeats.
``min distance`` is the smallest true distance between two polytopes over all collocation points, from the
vertices at the solution (``pyrobocop.collision_distances``), not from the NLP's own variables.

Variants (formulation, complementarity, model):
* ``default``   the example as registered (``SeparatingHyperplane``; for the user's pairs of the pushing examples
  ``Homotopy()`` on the fixed-horizon scenario, ``PerPair(BarrierLinked())`` on the minimum-time ones).
* ``hyperplane-barrier`` / ``hyperplane-homotopy``: ``SeparatingHyperplane`` with ``PerPair(BarrierLinked())`` /
  ``Homotopy()`` for the user's pairs (pushing only).
* ``kkt``       ``MinimumDistance`` (the original's formulation), closest-point guess, ``PerPair(BarrierLinked())``.
* ``kkt-homotopy`` ``MinimumDistance`` with ``Homotopy()``.
* ``default@0.02`` the default at the original's margin (only meaningful for the guide's scenario, whose goal
  lies 0.005 from an obstacle).
* ``original``  the original's set-up (margin 0.02): ``MinimumDistance``, zero guess, ``original=True`` model
  quirks, and its driver (car: compl 0 + adapt 1 = ``PerPair(BarrierLinked(original=True))``; pushing:
  compl 1 + adapt 1 = ``PerElement(BarrierLinked(original=True), original=True)``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

#: docs/reference/baselines.md (wall s, iterations, outcome) and sizes.
ORIGINAL = {
    "car_obstacle": {"wall": 5.5, "iters": None, "note": "1646 / 1150 / 400"},
    "car_two_obstacles": {"wall": 14.7, "iters": None, "note": "3116 / 2040 / 960"},
    "pushing_obstacles": {"wall": 51.9, "iters": 489, "note": "objective 4.96127681"},
    "pushing_obstacles_mintime": {"wall": 964.0, "iters": 2692, "failed": True,
                                  "note": "Restoration Failed (t_f 34.2444 not certified)"},
    "pushing_obstacles_paper_b": {"wall": None, "iters": None, "note": "not run by the original's repo"},
    "pushing_obstacles_paper_b_text": {"wall": None, "iters": None, "note": "not run by the original's repo"},
}
EXAMPLES = tuple(ORIGINAL)
VARIANTS = ("default", "hyperplane-barrier", "hyperplane-homotopy", "default@0.02", "kkt", "kkt-homotopy",
            "original")


def _options(name: str, variant: str) -> tuple[dict, dict]:
    """(factory kwargs, solve kwargs) of one case."""
    import pyrobocop
    from pyrobocop.examples.registry import get_example

    ex = get_example(name)
    solve_kwargs = dict(ex.solve_kwargs)
    margin = solve_kwargs["collision"].margin if "collision" in solve_kwargs else 0.02
    has_user_pairs = name.startswith("pushing")
    factory_kwargs: dict = {}
    if variant == "default":
        return factory_kwargs, solve_kwargs
    if variant in ("hyperplane-barrier", "hyperplane-homotopy"):
        if has_user_pairs:
            solve_kwargs.update(complementarity=pyrobocop.Homotopy() if variant == "hyperplane-homotopy"
                                else pyrobocop.PerPair(delta=pyrobocop.BarrierLinked()))
        solve_kwargs.update(collision=pyrobocop.CollisionOptions(margin=margin))
        return factory_kwargs, solve_kwargs
    if variant == "default@0.02":  # the guide's scenario at the original's margin: geometrically infeasible
        solve_kwargs.update(collision=pyrobocop.CollisionOptions(margin=0.02))
        return factory_kwargs, solve_kwargs
    if variant == "kkt":
        kkt = pyrobocop.CollisionOptions(margin=margin, formulation=pyrobocop.MinimumDistance())
        solve_kwargs.update(collision=kkt, complementarity=pyrobocop.PerPair(delta=pyrobocop.BarrierLinked()))
    elif variant == "kkt-homotopy":
        kkt = pyrobocop.CollisionOptions(margin=margin, formulation=pyrobocop.MinimumDistance())
        solve_kwargs.update(collision=kkt, complementarity=pyrobocop.Homotopy())
    elif variant == "original":
        factory_kwargs["original"] = True
        margin = 0.02
        cc = (pyrobocop.PerElement(delta=pyrobocop.BarrierLinked(original=True), original=True) if has_user_pairs
              else pyrobocop.PerPair(delta=pyrobocop.BarrierLinked(original=True)))
        kkt = pyrobocop.CollisionOptions(margin=margin, formulation=pyrobocop.MinimumDistance(), guess="zero")
        solve_kwargs.update(collision=kkt, complementarity=cc)
    else:
        raise ValueError(f"unknown variant {variant!r}; known: {VARIANTS}")
    return factory_kwargs, solve_kwargs


def worker(name: str, variant: str, max_iter: int) -> dict:
    import numpy as np

    import pyrobocop
    from pyrobocop.examples.registry import get_example

    ex = get_example(name)
    factory_kwargs, solve_kwargs = _options(name, variant)
    problem = ex.factory(**factory_kwargs)
    options = {**dict(ex.ipopt_options), "max_iter": max_iter}
    start = time.perf_counter()
    sol = pyrobocop.solve(problem, ex.scheme, ipopt_options=options, **solve_kwargs)
    wall = time.perf_counter() - start
    d = pyrobocop.collision_distances(sol, problem)
    rep = sol.report["collision"]
    return {"example": name, "variant": variant, "success": bool(sol.success), "status": sol.status.name,
            "iterations": int(sol.iterations), "wall_s": wall, "objective": float(sol.objective),
            "p": sol.p.tolist(), "min_distance": d.min_distance, "margin": rep["margin"],
            "formulation": rep["formulation"], "complementarity_residual": float(sol.complementarity_residual),
            "max_violation": float(sol.max_violation), "n_variables": sol.stats.n_variables,
            "n_constraints": sol.stats.n_constraints, "final_state": np.asarray(sol.x[-1]).tolist()}


def run_case(name: str, variant: str, max_iter: int) -> dict:
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", name, variant, str(max_iter)],
                         capture_output=True, text=True, cwd=ROOT, check=False)
    if out.returncode != 0:
        return {"example": name, "variant": variant, "success": False, "status": "CRASHED",
                "error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "?"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def table(runs: list[dict]) -> str:
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in runs:
        groups.setdefault((r["example"], r["variant"]), []).append(r)
    lines = ["| example | variant | status | iters | wall s | min distance (margin) | objective / t_f | "
             "compl. residual | original: iters, wall s | speed-up |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name in EXAMPLES:
        for variant in VARIANTS:
            rs = groups.get((name, variant))
            if not rs:
                continue
            r = rs[-1]
            if r.get("status") == "CRASHED":
                lines.append(f"| {name} | {variant} | crashed: {r.get('error', '')} | | | | | | | |")
                continue
            wall = statistics.median(x["wall_s"] for x in rs)
            orig = ORIGINAL[name]
            solved_by_both = orig["wall"] and not orig.get("failed") and r["success"]
            speed = f"{orig['wall'] / wall:.0f}x" if solved_by_both else "—"
            o_it = orig["iters"] if orig["iters"] is not None else "—"
            o_wall = orig["wall"] if orig["wall"] is not None else "—"
            obj = f"t_f = {r['p'][0]:.4f}" if r["p"] else f"{r['objective']:.8g}"
            lines.append(f"| {name} | {variant} | {r['status']} | {r['iterations']} | {wall:.2f} | "
                         f"{r['min_distance']:.5f} ({r['margin']:g}) | {obj} | {r['complementarity_residual']:.1e} | "
                         f"{o_it}, {o_wall} | {speed} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--worker", nargs=3, metavar=("EXAMPLE", "VARIANT", "MAX_ITER"), help=argparse.SUPPRESS)
    parser.add_argument("--cases", nargs="*", help="EXAMPLE:VARIANT pairs (default: every example, every variant)")
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--max-iter", type=int, default=3000)
    parser.add_argument("--raw", type=Path, help="JSON-lines file: runs are appended; --report reads it")
    parser.add_argument("--report", action="store_true", help="print the table of the runs in --raw, run nothing")
    args = parser.parse_args(argv)
    if args.worker:
        name, variant, max_iter = args.worker
        print(json.dumps(worker(name, variant, int(max_iter))))
        return 0
    runs: list[dict] = []
    if args.raw is not None and args.raw.exists():
        runs = [json.loads(line) for line in args.raw.read_text().splitlines() if line.strip()]
    if not args.report:
        cases = ([c.split(":") for c in args.cases] if args.cases else
                 [(e, v) for e in EXAMPLES for v in VARIANTS
                  if (v != "default@0.02" or e == "pushing_obstacles_mintime")
                  and (not v.startswith("hyperplane") or e.startswith("pushing"))])
        for _ in range(args.repeat):
            for name, variant in cases:
                r = run_case(name, variant, args.max_iter)
                runs.append(r)
                print(json.dumps(r), file=sys.stderr, flush=True)
                if args.raw is not None:
                    with args.raw.open("a") as fh:
                        fh.write(json.dumps(r) + "\n")
    print(table(runs))
    return 0


if __name__ == "__main__":
    sys.exit(main())
