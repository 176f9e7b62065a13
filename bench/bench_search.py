"""How many solves and how long a diagnosis and a 16-start search take on the bundled examples (docs/diagnose.md,
docs/multistart.md).

    OMP_NUM_THREADS=1 python bench/bench_search.py [diagnosis] [multistart]

* diagnosis: every example below on its coarse grid, as registered (feasible: one elastic solve) and made
  infeasible by scaling its control bounds by ``SCALE`` (``Scaled``), which leaves a swing-up or a manoeuvre in the
  horizon out of reach; the table gives the solves, the wall time, whether the set is proven minimal and its
  groups.
* multistart: ``pyrobocop.multistart(problem, n=16)`` in this process and on 2 local workers; the optima found and
  the wall time (compile included).
"""

from __future__ import annotations

import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

EXAMPLES = ("pendulum", "cartpole", "acrobot", "quadrotor", "car_obstacle", "pushing")
SCALE = 0.05


class Scaled:
    """``problem`` with the finite control bounds scaled by ``scale``."""

    def __init__(self, problem, scale):
        self._problem, self._scale = problem, scale
        self._n_u = problem.get_info()[2]

    def __getattr__(self, name):
        return getattr(self._problem, name)

    def bounds(self, t):
        lb, ub = (np.array(v, dtype=float) for v in self._problem.bounds(t))
        lb[-self._n_u:] *= self._scale
        ub[-self._n_u:] *= self._scale
        return lb, ub


def diagnosis_rows():
    import pyrobocop
    from pyrobocop.examples.registry import get_example

    rows = ["| example | variant | workers | solves | wall s | result |", "|---|---|---|---|---|---|"]
    runs = [(v, w) for v in ("as registered", f"controls x {SCALE}") for w in (0, 2)
            if not (v == "as registered" and w == 2)]
    for name in EXAMPLES:
        ex = get_example(name)
        for variant, workers in runs:
            problem = ex.factory(**ex.coarse)
            if variant != "as registered":
                problem = Scaled(problem, SCALE)
            start = time.perf_counter()
            d = pyrobocop.diagnose(problem, ex.scheme, collision=ex.solve_kwargs.get("collision"), workers=workers)
            wall = time.perf_counter() - start
            if d.feasible:
                result = "feasible"
            else:
                kind = "minimal" if d.minimal else "not proven minimal"
                result = f"{kind}: " + "; ".join(d.conflicting_names)
            if d.feasible and workers:
                continue
            rows.append(f"| {name} | {variant} | {workers or 'in-process'} | {d.solves} | {wall:.2f} | {result} |")
            print(rows[-1], flush=True)
    return rows


def multistart_rows():
    import pyrobocop
    from pyrobocop.examples.registry import get_example

    rows = ["| example | workers | starts converged | optima (objective × count) | class guess's optimum | wall s |",
            "|---|---|---|---|---|---|"]
    for name in EXAMPLES:
        ex = get_example(name)
        for workers in (0, 2):
            start = time.perf_counter()
            r = pyrobocop.multistart(ex.factory(**ex.coarse), ex.scheme, n=16, workers=workers,
                                     ipopt_options=dict(ex.ipopt_options), **ex.solve_kwargs)
            wall = time.perf_counter() - start
            optima = ", ".join(f"{o.objective:.6g} × {o.count}" for o in r.optima[:5])
            optima += " ..." if len(r.optima) > 5 else ""
            rows.append(f"| {name} | {workers or 'in-process'} | {sum(s.success for s in r.starts)}/16 | {optima} | "
                        f"{r.starts[0].optimum} | {wall:.2f} |")
            print(rows[-1], flush=True)
    return rows


if __name__ == "__main__":
    import logging

    logging.disable(logging.WARNING)
    print(f"{platform.machine()}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
          f"load {os.getloadavg()[0]:.1f}, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS')}\n")
    parts = sys.argv[1:] or ["diagnosis", "multistart"]
    if "diagnosis" in parts:
        print("\n".join(diagnosis_rows()) + "\n")
    if "multistart" in parts:
        print("\n".join(multistart_rows()))
    print(f"\nload at the end {os.getloadavg()[0]:.1f}")
