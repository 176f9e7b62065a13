"""Benchmark: the cart-pole with soft walls estimation with finite elements with switch detection (FESD).

Usage: ``python bench/bench_fesd_estimation.py [--T 200] [--seeds 5] [--first-seed 0] [--noise 1e-3] [--substeps 1 400]
[--sets nominal|study] [--ways ...] [--out bench/results_fesd_estimation.md]``.

For each parameter set (``--sets``: the nominal one, or the estimation study's four sampled sets), each data
source (``--substeps``: implicit Euler steps per sample interval of the simulation; 1 is the study's own data,
simulated on the estimator's grid; many approach the continuous-time system) and each noise draw, the set is
estimated on the same data (``--ways``): the fixed grid with Radau(1) (the study's estimator) or Radau(3), Radau(1)
restated on two elements per sample (``MovingGridEstimation``, clock state, fixed grid: FESD's first stage), FESD
with Radau(1) and FESD with Radau(3) (two elements per sample, ``estimate(..., fesd=FESD())``: the three stages of
``estimation/solve.py``; ``"FESD R3, one stage"``: FESD from the class's guess). The table gives the median
over the sets and draws of the largest relative parameter error, the median objective and wall time.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pyrobocop as P  # noqa: E402
from pyrobocop.estimation import MovingGridEstimation  # noqa: E402
from pyrobocop.examples import cartpole_softwalls as cs  # noqa: E402
from pyrobocop.examples.cartpole_softwalls_study import sample_parameter_sets  # noqa: E402


def one(problem, way: str) -> tuple[float, float, float, str]:
    """(largest relative error, objective, wall s, status) of one estimate of ``problem``."""
    opts = {**cs.IPOPT_OPTIONS, "max_wall_time": 600.0}
    start = time.perf_counter()
    if way in ("fixed R1", "fixed R3"):
        sol = P.solve(problem, P.Radau(int(way[-1])), ipopt_options=opts)
    elif way == "FESD R3, one stage":  # FESD's homotopy from the class's guess, without the stages
        sol = P.solve(MovingGridEstimation(problem, 2), P.Radau(3), ipopt_options=opts,
                      fesd=P.FESD(elements_per_interval=2))
    elif way == "fixed R1, 2 per sample":
        sol = P.solve(MovingGridEstimation(problem, 2), P.Radau(1), ipopt_options=opts)
    else:
        scheme = P.Radau(1) if way == "FESD R1" else P.Radau(3)
        sol = P.estimation.estimate(problem, scheme, ipopt_options=opts, fesd=P.FESD()).solution
    wall = time.perf_counter() - start
    error = float(np.max(cs.relative_error(problem.physical(sol.p), problem.truth)))
    return error, float(sol.objective), wall, sol.status.name


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--T", type=int, default=200)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--first-seed", type=int, default=0, help="draws first-seed .. first-seed + seeds - 1")
    ap.add_argument("--noise", type=float, default=1e-3)
    ap.add_argument("--substeps", type=int, nargs="+", default=[1, 400])
    ap.add_argument("--sets", choices=["nominal", "study"], default="nominal")
    ap.add_argument("--ways", nargs="+", default=["fixed R1", "fixed R1, 2 per sample", "FESD R1", "fixed R3",
                                                  "FESD R3"])
    ap.add_argument("--out", default=None)
    args = ap.parse_args()
    sets = np.array([cs.NOMINAL]) if args.sets == "nominal" else sample_parameter_sets(4, 0)
    lines = [f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; "
             f"load average at start {os.getloadavg()[0]:.1f}; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}",
             f"sets {sets.round(4).tolist()}, T = {args.T}, noise std {args.noise}, "
             f"seeds {args.first_seed}..{args.first_seed + args.seeds - 1}", "",
             "| data (substeps) | estimator | median max rel. error | median objective | median wall s | statuses |",
             "|---|---|---|---|---|---|"]
    for k in args.substeps:
        problems = [cs.make_problem(args.T, params=tuple(p), noise_std=args.noise, seed=s, substeps=k)
                    for p in sets for s in range(args.first_seed, args.first_seed + args.seeds)]
        for way in args.ways:
            rows = [one(p, way) for p in problems]
            print(f"  {way}: largest relative error and objective per problem",
                  [f"{r[0]:.3g} {r[1]:.4g}" for r in rows], flush=True)
            statuses = sorted({r[3] for r in rows})
            line = (f"| {k} | {way} | {statistics.median(r[0] for r in rows):.3g} | "
                    f"{statistics.median(r[1] for r in rows):.3g} | {statistics.median(r[2] for r in rows):.2f} | "
                    f"{', '.join(statuses)} |")
            print(line, flush=True)
            lines.append(line)
    lines.append(f"\nload average at the end {os.getloadavg()[0]:.1f}")
    if args.out:
        Path(args.out).write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
