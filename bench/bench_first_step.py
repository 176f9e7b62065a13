"""The first controller steps against the later ones: with the solvers built when the controller is made
(``MPCOptions(prepare_solvers=True)``, the default) and built by the steps that first ask for them (``False``).

    python bench/bench_first_step.py [--repeat 5]

The cart-pole with soft walls (the example's controller: T = 20, penalty, budget) from rest, for each solver
(IPOPT, FATROP, the real-time iteration with qpOASES and HPIPM), one fresh compiled problem per repeat: the wall time
of the controller's construction and of steps 1-3 (step 1 is the cold solve, with IPOPT for the real-time
iteration, which needs a plan; step 2 is the first warm one), medians over the repeats, and the solver builds
counted during the steps. Markdown to stdout.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import pyrobocop as P  # noqa: E402
from pyrobocop.examples import mpc_cartpole  # noqa: E402
from pyrobocop.mpc import MPCController, MPCOptions  # noqa: E402

SOLVERS = {"IPOPT": None, "FATROP": P.Fatrop(), "RTI qpOASES": P.RTI(qpsol="qpoases"),
           "RTI HPIPM": P.RTI(qpsol="hpipm")}


def run(solver, prepare: bool) -> tuple[float, list[float], int]:
    example = mpc_cartpole.CartPoleMPC(solver=solver)
    compiled = P.CompiledProblem(mpc_cartpole.CartPoleWallsMPC(example.horizon, example.sampling_time), P.Radau(1),
                                 complementarity=example.complementarity,
                                 complementarity_tol=example.complementarity_tol)
    start = time.perf_counter()
    controller = MPCController(compiled, MPCOptions(max_iter=example.max_iter, solver=solver,
                                                    prepare_solvers=prepare))
    made = time.perf_counter() - start
    builds = compiled.solver_builds
    plant, x, steps = example.plant(), np.zeros(4), []
    for k in range(3):
        step = controller.step(x, k * example.sampling_time)
        steps.append(step.wall_s)
        x = plant.step(x, step.control, k * example.sampling_time).x
    return made, steps, compiled.solver_builds - builds


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    print(f"{platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load {os.getloadavg()[0]:.1f}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; medians of "
          f"{args.repeat} repeats, each on a fresh compiled problem\n")
    print("| solver | solvers built | construction (ms) | step 1 (ms) | step 2 (ms) | step 3 (ms) | "
          "builds during the steps |")
    print("|---|---|---|---|---|---|---|")
    for name, solver in SOLVERS.items():
        for prepare in (False, True):
            rows = [run(solver, prepare) for _ in range(args.repeat)]  # alternated per solver, side by side
            made = np.median([r[0] for r in rows])
            steps = np.median([r[1] for r in rows], axis=0)
            builds = max(r[2] for r in rows)
            print(f"| {name} | {'with the controller' if prepare else 'by the steps'} | {1e3 * made:.1f} | "
                  + " | ".join(f"{1e3 * s:.1f}" for s in steps) + f" | {builds} |")


if __name__ == "__main__":
    main()
