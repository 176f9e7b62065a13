"""The problem language's examples and control grids, timed beside the paper's core examples.

    python bench/bench_language.py --repeat 3

Table 1: the four peer-gallery examples written with the optional methods (brachistochrone, Goddard rocket,
dymos cart-pole, nosnoc-style switching OCP) and the paper's pendulum / cart-pole, each solved at its default size
with the example's scheme in a fresh process: build (``Stats.wall_build_s``), solve (IPOPT), iterations, the
objective. Table 2: piecewise-constant controls on a coarser grid (36 intervals of 10 elements, T = 360): the native
``ControlGrid`` against the protocol-only workaround (one parameter per interval, chosen by a branch on the float
time t, which forces a trace per point). Medians over the repeats; OMP_NUM_THREADS=1.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

import numpy as np

EXAMPLES = ("pendulum", "cartpole", "brachistochrone", "goddard", "cartpole_dymos", "switching")


def _run_example(name: str) -> dict:
    import pyrobocop
    from pyrobocop.examples.registry import get_example

    ex = get_example(name)
    if ex.run is not None:
        sol = ex.run()
    else:
        sol = pyrobocop.solve(ex.factory(), ex.scheme, ipopt_options=dict(ex.ipopt_options), **ex.solve_kwargs)
    return {"build": sol.stats.wall_build_s, "solve": sol.stats.wall_solve_s, "iterations": sol.iterations,
            "objective": sol.objective, "success": sol.success, "n": sol.stats.n_variables}


class Tracking:
    """θ̈ = u − sin θ on [0, 36] s tracking θ_ref = sin(t/3); u constant over 36 intervals of 10 elements."""

    T, L = 360, 10

    def __init__(self, native: bool) -> None:
        self.native = native

    def get_info(self):
        n_p = 0 if self.native else self.T // self.L
        return 2, 0, 1 if self.native else 0, n_p, 0, self.T, np.linspace(0, 36, self.T + 1), 0, 0

    def bounds(self, t):
        n = 5 if self.native else 4
        return np.full(n, -10.0), np.full(n, 10.0)

    def bounds_params(self):
        return np.full(self.T // self.L, -10.0), np.full(self.T // self.L, 10.0)

    def initialpoint_params(self):
        return np.zeros(self.T // self.L)

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), [], np.zeros(1 if self.native else 0)

    def initialcondition(self):
        return np.zeros(2)

    def _u(self, t, u, params):
        if self.native:
            return u[0]
        # the branch on t; a Radau end point at t = 1.0 s still belongs to the first interval
        return params[min(max(int((float(t) - 1e-9) // 1.0), 0), self.T // self.L - 1)][0]

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - np.sin(t / 3)) ** 2 + 0.01 * self._u(t, u, params) ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + self._u(t, u, params) - np.sin(x[0])



class NativeTracking(Tracking):
    """The same problem with a control u held constant by ``ControlGrid`` rows."""

    def __init__(self) -> None:
        super().__init__(native=True)

    def get_control_parameterisation(self):
        import pyrobocop

        return pyrobocop.ControlGrid(piecewise_constant=[0], elements_per_interval=self.L)


def _run_grid(native: bool) -> dict:
    import pyrobocop

    problem = NativeTracking() if native else Tracking(native=False)
    sol = pyrobocop.solve(problem, pyrobocop.Radau(1))
    return {"build": sol.stats.wall_build_s, "solve": sol.stats.wall_solve_s, "iterations": sol.iterations,
            "objective": sol.objective, "success": sol.success, "n": sol.stats.n_variables}


def _worker(kind: str, name: str) -> None:
    out = _run_example(name) if kind == "example" else _run_grid(name == "native")
    print(json.dumps(out))


def _spawn(kind: str, name: str) -> dict:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    res = subprocess.run([sys.executable, __file__, "--worker", kind, name], capture_output=True, text=True, env=env,
                         check=True)
    return json.loads(res.stdout.strip().splitlines()[-1])


def _median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--worker", nargs=2)
    args = parser.parse_args()
    if args.worker:
        _worker(*args.worker)
        return
    print("| example | variables | build [s] | solve [s] | iterations | objective |")
    print("|---|---|---|---|---|---|")
    for name in EXAMPLES:
        runs = [_spawn("example", name) for _ in range(args.repeat)]
        print(f"| {name} | {runs[0]['n']} | {_median(runs, 'build'):.3f} | {_median(runs, 'solve'):.3f} | "
              f"{runs[0]['iterations']} | {runs[0]['objective']:.6g} |")
    print()
    print("| piecewise-constant control, T = 360 | variables | build [s] | solve [s] | iterations | objective |")
    print("|---|---|---|---|---|---|")
    results = {}
    for mode in ("native", "branch"):
        runs = []
        for _ in range(args.repeat):
            runs.append(_spawn("grid", mode))
        results[mode] = runs
        label = "ControlGrid (native rows)" if mode == "native" else "parameters + branch on t"
        print(f"| {label} | {runs[0]['n']} | {_median(runs, 'build'):.3f} | {_median(runs, 'solve'):.3f} | "
              f"{runs[0]['iterations']} | {runs[0]['objective']:.8g} |")
    ratio = _median(results["branch"], "build") / _median(results["native"], "build")
    print(f"\nbuild ratio branch / native: {ratio:.1f}x")


if __name__ == "__main__":
    main()
