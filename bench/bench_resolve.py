"""Re-solve overhead outside IPOPT: ``CompiledProblem.solve`` (full Solution) beside ``resolve`` (LeanSolution).

    python bench/bench_resolve.py                 # pushing T = 30, cart-pole T = 20 and 30, markdown to stdout
    python bench/bench_resolve.py --passes 1

For each case the example's closed loop runs once (controller and plant, as ``pyrobocop mpc`` does) to record the
measured states; the re-solves are then replayed on the same compiled problem, the two paths alternating step by
step (which one goes first alternates too), each warm-started from its own previous plan shifted by one sample,
with the example's references and per-step IPOPT budget. Both paths hand IPOPT the same numbers, so they run the
same iterations (the script checks the objectives agree).

Measured per re-solve: the wall time of the call (``perf_counter`` around ``solve`` / ``resolve``), the wall time
of the IPOPT call inside it (``IpoptResult.wall_s``: the solver's buffer evaluation, nothing else), and the
overhead = the difference (the staleness check, checking and setting x0, bounds and runtime values, the warm
start, selecting the solver, writing IPOPT's inputs, reading IPOPT's statistics and outputs, the
complementarity residual and status, building the result), as a share of the call's wall time. Also the overhead of
a whole controller step (``MPCStep.wall_s - MPCStep.solve_s``: adds the shift of the previous plan and evaluating
the references) from the recording loop, which uses the lean path. The statistics read (``IpoptResult.stats_s``:
CasADi's ``stats()`` after the run, the only source of IPOPT's status and iteration count) is also shown alone, and
the overhead less it. Medians over all replayed steps.

``floor``: the least a warm re-solve can do in Python, written by hand on the controller's own warm IPOPT solver
and alternating with the two paths on the warm steps: write x0, the bounds, the warm start and the references into
IPOPT's input buffers, run it, read IPOPT's statistics (the only source of the status),
copy z and the multipliers out, compute the complementarity residual. No checks, no solver lookup, no result
object: what no implementation of a re-solve in Python can avoid.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import dataclasses  # noqa: E402

import numpy as np  # noqa: E402

from pyrobocop.examples import mpc_cartpole, mpc_pushing  # noqa: E402
from pyrobocop.mpc.loop import run_closed_loop  # noqa: E402

CASES = (("pushing", 30), ("cartpole_softwalls", 20), ("cartpole_softwalls", 30))


def _settings(name: str, horizon: int):
    settings = mpc_pushing.PushingMPC() if name == "pushing" else mpc_cartpole.CartPoleMPC()
    return dataclasses.replace(settings, horizon=horizon)


@dataclasses.dataclass
class _Floored:
    """What ``Floor`` keeps of a run: the next warm start, the objective, success and the IPOPT call's time."""

    z: np.ndarray
    lam_z: np.ndarray
    lam_g: np.ndarray
    objective: float
    success: bool
    wall_solve_s: float
    stats_s: float


class Floor:
    """The hand-written minimal warm re-solve (see the module docstring) on ``solver``, an ``IpoptSolver`` of
    ``compiled`` (a problem without runtime parameters and with at most one reference)."""

    def __init__(self, compiled, solver) -> None:
        assert compiled.runtime.n_parameters == 0 and len(compiled.runtime.references) <= 1
        self.compiled, self.solver = compiled, solver
        self.n_d, self.n_own = compiled.spec.n_d, compiled.nlp.n_strategy_q

    def __call__(self, x0, references, initial_guess, ipopt_options) -> _Floored:
        nlp, solver, n_d = self.compiled.nlp, self.solver, self.n_d
        a, out = solver._in, solver._out
        a["lbx"][:], a["ubx"][:] = nlp.lbz, nlp.ubz
        a["lbx"][:n_d] = a["ubx"][:n_d] = x0
        a["x0"][:] = initial_guess.z
        a["x0"][:n_d] = x0
        a["lam_x0"][:], a["lam_g0"][:] = initial_guess.lam_z, initial_guess.lam_g
        for value in references.values():
            a["p"][self.n_own:] = value.reshape(-1)
        start = time.perf_counter()
        solver._run()
        end = time.perf_counter()
        stats = solver.stats()
        stats_s, wall = time.perf_counter() - end, end - start
        z, lam_z, lam_g = out["x"].copy(), out["lam_x"].copy(), out["lam_g"].copy()
        residual = self.compiled.gap_index.residual(z)
        return _Floored(z, lam_z, lam_g, float(out["f"][0]),
                        bool(stats["success"]) and residual <= self.compiled.complementarity_tol, wall, stats_s)


def _warm_solver(compiled, options):
    """The controller's warm-start IPOPT solver (built by the recording loop)."""
    return next(s for s, _ in compiled._solvers.values()
                if s.options.get("warm_start_init_point") == "yes" and s.options.get("max_iter") == options["max_iter"])


def _stats_s(sol) -> float:
    """The statistics read of a lean re-solve's IPOPT runs (the step's one run for a penalty) or of the floor."""
    return sol.stats_s if isinstance(sol, _Floored) else sum(r.stats_s for r in sol._results)


def run(name: str, horizon: int, passes: int) -> str:
    settings = _settings(name, horizon)
    controller = settings.controller()
    loop = run_closed_loop(controller, settings.plant(), np.zeros(4), settings.duration)
    step_overhead = np.array([s.wall_s - s.solve_s for s in loop.steps])
    step_share = np.median(step_overhead / loop.wall_s)
    compiled = controller.compiled
    options = controller.options.ipopt_options()
    offsets = compiled.collocation_times - compiled.times[0]
    paths = {"solve": lambda **kw: compiled.solve(diagnostics=False, **kw), "resolve": compiled.resolve,
             "floor": Floor(compiled, _warm_solver(compiled, options))}
    records: dict[str, list[tuple[float, float, float]]] = {k: [] for k in paths}
    plans: dict[str, object] = {k: None for k in paths}
    worst = 0.0
    for n in range(passes * len(loop.steps)):
        k = n % len(loop.steps)
        if k == 0:
            plans = {p: None for p in paths}
        t, x = float(loop.times[k]), loop.states[k]
        references = {ref: fn(t + offsets) for ref, fn in controller.references.items()}
        warm = all(plans[p] is not None for p in paths)
        order = [p for p in paths if warm or p != "floor"]
        order = order if n % 2 == 0 else order[::-1]
        objectives = []
        for path in order:
            guess = None if plans[path] is None else compiled.shift(plans[path])
            start = time.perf_counter()
            sol = paths[path](x0=x, references=references, initial_guess=guess, ipopt_options=options)
            wall = time.perf_counter() - start
            records[path].append((wall, sol.stats.wall_solve_s, np.nan) if path == "solve" else
                                 (wall, sol.wall_solve_s, _stats_s(sol)))
            plans[path] = sol if sol.success else None
            objectives.append(sol.objective)
        if "floor" not in order:  # a cold step: the floor starts again from the lean path's plan
            plans["floor"] = plans["resolve"]
        worst = max(worst, max(abs(o - objectives[0]) for o in objectives) / max(1.0, abs(objectives[0])))
    cells = []
    for path in paths:
        rec = np.array(records[path])
        over = rec[:, 0] - rec[:, 1]
        cells.append(f"{1e3 * np.median(rec[:, 0]):.2f} / {1e3 * np.median(rec[:, 1]):.2f} | "
                     f"{1e6 * np.median(over):.0f} µs, {100 * np.median(over / rec[:, 0]):.1f} %")
        if path != "solve":
            less = over - rec[:, 2]
            cells.append(f"{1e6 * np.median(rec[:, 2]):.0f} µs | {1e6 * np.median(less):.0f} µs, "
                         f"{100 * np.median(less / rec[:, 0]):.1f} %")
    return (f"| {name} | {horizon} | {len(records['solve'])} / {len(records['floor'])} | " + " | ".join(cells)
            + f" | {1e6 * np.median(step_overhead):.0f} µs, {100 * step_share:.1f} % | {worst:.1e} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--passes", type=int, default=2, help="replays of each recorded closed loop")
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{v:.1f}' for v in os.getloadavg())} at start; OMP/OPENBLAS threads 1; "
          f"date {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
    print("| example | T | re-solves (all / warm) | solve: wall / IPOPT ms | solve: overhead "
          "| resolve: wall / IPOPT ms | resolve: overhead | resolve: statistics read | resolve: overhead less it "
          "| floor: wall / IPOPT ms | floor: overhead | floor: statistics read | floor: overhead less it "
          "| controller step overhead (lean) | max rel. objective difference |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, horizon in CASES:
        print(run(name, horizon, args.passes), flush=True)
    print(f"\nload average at the end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
