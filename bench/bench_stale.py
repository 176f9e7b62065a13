"""The staleness check per re-solve (``Fingerprint.check``), this tree against another, side by side.

    python bench/bench_stale.py --against /tmp/old          # the other tree: e.g. `git worktree add /tmp/old REV`
    python bench/bench_stale.py --against /tmp/old --runs 3

Each run is one process per tree, the trees alternating (old, new, old, new, ...). In each process: the example's
closed loop (pushing, T = 30, the examples' controller and plant) runs once to record the measured states; the
controller's re-solves are then replayed (``CompiledProblem.resolve`` warm-started from the previous plan shifted
by one sample, the example's references and per-step budget), and right after each IPOPT run the staleness check
is timed alone (``perf_counter`` around ``compiled._fingerprint.check(problem)``: with the caches as cold as a
re-solve finds them), as is the re-solve's overhead outside IPOPT (its wall time minus ``IpoptResult.wall_s``).
Also the check in a tight loop (median of 7 × 2,000 calls) and the size of what it compares. Medians.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

CASES = (("pushing", 30), ("cartpole_softwalls", 30))


def measure(name: str, horizon: int, passes: int) -> dict:
    """In this process (whose ``pyrobocop`` is the tree under test)."""
    import dataclasses
    import timeit

    import numpy as np

    from pyrobocop.examples import mpc_cartpole, mpc_pushing
    from pyrobocop.mpc.loop import run_closed_loop

    settings = mpc_pushing.PushingMPC() if name == "pushing" else mpc_cartpole.CartPoleMPC()
    settings = dataclasses.replace(settings, horizon=horizon)
    controller = settings.controller()
    loop = run_closed_loop(controller, settings.plant(), np.zeros(4), settings.duration)
    compiled = controller.compiled
    check, problem = compiled._fingerprint.check, compiled.problem
    options = controller.options.ipopt_options()
    offsets = compiled.collocation_times - compiled.times[0]
    checks, overheads = [], []
    for _ in range(passes):
        plan = None
        for k in range(len(loop.steps)):
            t, x = float(loop.times[k]), loop.states[k]
            references = {ref: fn(t + offsets) for ref, fn in controller.references.items()}
            guess = None if plan is None else compiled.shift(plan)
            start = time.perf_counter()
            sol = compiled.resolve(x0=x, references=references, initial_guess=guess, ipopt_options=options)
            wall = time.perf_counter() - start
            a = time.perf_counter()
            check(problem)
            checks.append(time.perf_counter() - a)
            overheads.append(wall - sol.wall_solve_s)
            plan = sol if sol.success else None
    tight = min(timeit.repeat(lambda: check(problem), number=2000, repeat=7)) / 2000
    size = getattr(compiled._fingerprint, "size", None)
    return {"check_loop_us": 1e6 * float(np.median(checks)), "check_tight_us": 1e6 * tight,
            "overhead_us": 1e6 * float(np.median(overheads)), "resolves": len(checks), "size": size}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", help="the other tree's root (its pyrobocop is imported from there)")
    parser.add_argument("--runs", type=int, default=3, help="processes per tree")
    parser.add_argument("--passes", type=int, default=2, help="replays of the recorded loop per process")
    parser.add_argument("--child", nargs=2, metavar=("NAME", "T"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(measure(args.child[0], int(args.child[1]), args.passes)))
        return
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    trees = {"before": os.path.abspath(args.against), "after": here} if args.against else {"after": here}
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{v:.1f}' for v in os.getloadavg())} at start; OMP/OPENBLAS threads 1; "
          f"date {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
    print("| example | T | tree | objects compared | check in the loop µs (per run) | check, tight loop µs "
          "| resolve overhead outside IPOPT µs (per run) |")
    print("|---|---|---|---|---|---|---|")
    for name, horizon in CASES:
        rows: dict[str, list[dict]] = {k: [] for k in trees}
        for _ in range(args.runs):
            for label, root in trees.items():
                out = subprocess.run([sys.executable, os.path.abspath(__file__), "--child", name, str(horizon),
                                      "--passes", str(args.passes)], cwd=root, capture_output=True, text=True,
                                     check=True, env={**os.environ, "PYTHONPATH": root})
                rows[label].append(json.loads(out.stdout.strip().splitlines()[-1]))
        for label, runs in rows.items():
            cells = [" / ".join(f"{r[key]:.1f}" for r in runs) for key in ("check_loop_us", "check_tight_us",
                                                                               "overhead_us")]
            print(f"| {name} | {horizon} | {label} | {runs[0]['size'] or '–'} | " + " | ".join(cells) + " |",
                  flush=True)
    print(f"\nload average at the end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
