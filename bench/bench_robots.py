"""Robots benchmark: build and solve times of the URDF examples (docs/examples/arm.md), the MuJoCo closed loop's
step times, and the 3-D replay's writing time.

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 python bench/bench_robots.py --repeat 3

Every case runs ``--repeat`` times in a fresh Python process (after the imports); the table gives medians.
``build`` is ``Stats.wall_build_s`` (reading the problem, collision wrapping, transcription, derivatives), ``solve``
is ``Stats.wall_solve_s`` (IPOPT with its evaluations), ``total`` the whole call including the problem's
construction (its inverse kinematics). CPU seconds of the process beside wall seconds: on the shared machine the
load inflates wall time.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASES = ("arm_reach:50", "arm_reach:16", "arm_payload:100", "arm_payload:25", "arm_reach_panda:50", "arm_mujoco",
         "replay")


def worker(case: str) -> dict:
    import pyrobocop
    from pyrobocop.examples.registry import get_example

    name, _, size = case.partition(":")
    wall0, cpu0 = time.perf_counter(), time.process_time()
    if name in ("arm_reach", "arm_reach_panda"):
        example = get_example(name)
        problem = example.factory(T=int(size))
        sol = pyrobocop.solve(problem, example.scheme, ipopt_options=dict(example.ipopt_options),
                              **example.solve_kwargs)
        out = {"t_f [s]": float(sol.p[0])}
        # the same build and solve split in CPU seconds of this process (the load inflates wall seconds)
        c0 = time.process_time()
        compiled = pyrobocop.compile(problem, example.scheme, ipopt_options=dict(example.ipopt_options),
                                     **example.solve_kwargs)
        c1 = time.process_time()
        again = compiled.solve()
        c2 = time.process_time()
        out.update({"build cpu": c1 - c0, "solve cpu": c2 - c1, "compiled iterations": again.iterations,
                    "compiled success": bool(again.success)})
    elif name == "arm_payload":
        example = get_example("arm_payload")
        sol = example.run(T=int(size))
        out = {"estimate [kg]": sol.report["estimate"]["payload mass [kg]"],
               "rel. error": sol.report["relative error |m̂ − m|/m"]}
    elif name == "arm_mujoco":
        from pyrobocop.examples.mpc_arm import ArmMPC

        loop = ArmMPC().run()
        timing = loop.timing()
        return {"case": case, "success": loop.fallbacks == 0, "steps": len(loop.steps),
                "median step [ms]": 1e3 * timing["median_s"], "p95 step [ms]": 1e3 * timing["p95_s"],
                "median iterations": timing["median_iterations"], "total": time.perf_counter() - wall0,
                "cpu": time.process_time() - cpu0}
    elif name == "replay":
        import tempfile

        from pyrobocop.examples.arm_reach import make_problem
        from pyrobocop.robots.replay import arm_scene, render_strip
        from pyrobocop.viz.replay3d import write_replay_html

        example = get_example("arm_reach")
        problem = make_problem(T=16)
        sol = pyrobocop.solve(problem, example.scheme, ipopt_options=dict(example.ipopt_options),
                              **example.solve_kwargs)
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            page = write_replay_html(Path(tmp) / "replay.html", arm_scene(sol, problem))
            t1 = time.perf_counter()
            strip = render_strip(sol, problem, Path(tmp) / "strip.png")
            t2 = time.perf_counter()
            return {"case": case, "success": strip is not None, "html [s]": t1 - t0,
                    "html [kB]": page.stat().st_size / 1e3, "strip [s]": t2 - t1}
    else:
        raise SystemExit(f"unknown case {case}")
    return {"case": case, "success": bool(sol.success), "iterations": sol.iterations,
            "build": sol.stats.wall_build_s, "solve": sol.stats.wall_solve_s, "total": time.perf_counter() - wall0,
            "cpu": time.process_time() - cpu0, **out}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cases", nargs="*", default=list(CASES))
    parser.add_argument("--worker")
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker)))
        return
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg",
           "PYTHONPATH": str(ROOT)}
    rows = []
    for case in args.cases:
        runs = []
        for _ in range(args.repeat):
            run = subprocess.run([sys.executable, __file__, "--worker", case], env=env, capture_output=True,
                                 text=True, cwd=ROOT)
            if run.returncode != 0:
                runs.append({"case": case, "error": (run.stderr.strip().splitlines() or ["?"])[-1]})
                break
            runs.append(json.loads(run.stdout.strip().splitlines()[-1]))
        rows.append(runs)
    print(f"load before/after: see uptime; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    for runs in rows:
        if "error" in runs[-1]:
            print(f"| {runs[-1]['case']} | error: {runs[-1]['error']} |")
            continue
        keys = [k for k in runs[0] if k != "case"]
        cells = []
        for k in keys:
            values = [r[k] for r in runs]
            if isinstance(values[0], bool):
                cells.append(f"{k} {all(values)}")
            elif isinstance(values[0], (int, float)):
                cells.append(f"{k} {statistics.median(values):.4g}")
        print(f"| {runs[0]['case']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
