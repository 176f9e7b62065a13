"""Defaults against the original's settings: every bundled example and every original-model class, with the
original PyRoboCOP's numbers beside them (docs/reference/baselines.md).

    python bench/bench_defaults.py --repeat 3 --raw /tmp/defaults.jsonl      # every case, raw runs appended
    python bench/bench_defaults.py --cases pushing:original:defaults         # selected cases
    python bench/bench_defaults.py --report --raw /tmp/defaults.jsonl         # tables from saved runs only

A case is ``example:model:settings``. ``model``: ``physical`` (the class as bundled) or ``original`` (the class with
the original's model quirks, ``original=True``; for examples without quirks the class is the same). ``settings``:

* ``defaults``: the example as registered, i.e. what ``pyrobocop solve NAME`` does: the package's defaults
  (``InitialPoint()``, ``Homotopy(per_element=True)``, ``SeparatingHyperplane`` with closest-point guesses) plus the
  options the example registers;
* ``class-guess``: the same, but started from the class's own state guess (``InitialPoint(states="user")``): the
  previous default, to show what the initial-point choice changes;
* ``original``: the original's settings: the class's guess, its driver's complementarity reformulation
  (``complementarity.from_original``), the KKT collision formulation with zero-initialised variables and its
  driver's IPOPT options (``DRIVER_IPOPT``; not the example's own, and none from the start rules:
  ``InitialPoint(adapt_options=False)``).

Every run is a fresh Python process; wall = the whole ``solve`` call after the imports; medians over the repeats
(cases slower than ``--slow`` seconds run once). Iterations and objectives are deterministic, wall times are not.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

#: The original's numbers (docs/reference/baselines.md): iterations, objective, wall s; None where not published.
ORIGINAL = {
    "pushing": (163, 10.6046837, 5.7), "pushing_goal_0_0_pi": (163, 10.6046837, 5.7),
    "pushing_obstacles": (489, 4.96127681, 51.9), "pushing_obstacles_mintime": (2692, None, 964.0),
    "mode_sequence": (86, 12.8835519, 4.4), "bdu_hook": (199, 78.0304091, 70.8),
    "bdu_stretch": (2514, 107.189534, 454.0), "pendulum": (None, None, 1.8), "pendulum_softwalls": (None, None, 4.0),
    "cartpole": (None, None, 6.3), "acrobot": (None, None, 7.3), "quadrotor": (None, None, 3.0),
    "car_obstacle": (None, None, 5.5), "car_two_obstacles": (None, None, 14.7), "vbp1": (None, None, None),
    "vbp2": (62, 0.816085672, 12.7), "vbp3": (54, 2.56523389, 14.2), "vbp4": (244, 0.514249104, 52.7),
    "vbp6": (61, 0.458342054, 13.1), "vbp7": (None, None, None),
}
NOTES = {
    "pushing_obstacles": "original: products up to 3.2e-4, not complementary",
    "pushing_obstacles_mintime": "original: Restoration Failed",
    "bdu_hook": "original: the unhooked local solution",
    "vbp1": "original: no convergence in 420 s", "vbp7": "original: out of memory",
    "car_obstacle": "original: 16.2183 / 35.2541 reported", "car_two_obstacles": "original: 16.2183 reported",
}
#: The original's driver per example: (compl, compladapt) for ``from_original``, extra IPOPT options.
DRIVER = {
    "pushing": (1, 1), "pushing_goal_0_0.5_pi": (1, 1), "pushing_goal_0_0_pi": (1, 1), "pendulum_softwalls": (2, 1),
    "vbp1": (0, 1), "vbp2": (0, 1), "vbp3": (0, 1), "vbp4": (0, 1), "vbp6": (0, 0), "vbp7": (0, 0),
    "car_obstacle": (0, 1), "car_two_obstacles": (0, 1), "pushing_obstacles": (1, 1),
    "pushing_obstacles_mintime": (1, 1), "bdu_hook": (2, 0), "bdu_stretch": (2, 0),
}
#: The original's drivers' IPOPT options (all of them: the ``original`` settings do not inherit an example's own).
DRIVER_IPOPT = {"acrobot": {"mu_strategy": "monotone", "max_iter": 1000}, "quadrotor": {"mu_strategy": "monotone"},
                "bdu_hook": {"mu_strategy": "monotone", "tol": 1e-5},
                "bdu_stretch": {"mu_strategy": "monotone", "tol": 1e-5, "hessian_approximation": "limited-memory",
                                "max_iter": 3000}}
#: Examples whose class has an ``original=True`` switch (model quirks); the others are the original's model.
QUIRKS = ("pendulum", "acrobot", "quadrotor", "pushing", "pushing_goal_0_0.5_pi", "pushing_goal_0_0_pi",
          "pendulum_softwalls", "car_obstacle", "car_two_obstacles", "pushing_obstacles", "pushing_obstacles_mintime",
          "mode_sequence")
SKIPPED = ("mode_sequence_original", "mode_enumeration", "cartpole_softwalls_estimation",
           "cartpole_softwalls_estimation_noisy", "pushing_goal_0_0_pi")  # other entry points or duplicates
SETTINGS = ("defaults", "class-guess", "original")
#: Long runs whose original-settings rows are in BENCHMARKS.md §2 / §3 already (3000 iterations, not converged).
EXCLUDED = ("vbp7:physical:class-guess", "vbp7:physical:original", "pushing_obstacles_mintime:original:original")


def all_cases() -> list[str]:
    from pyrobocop.examples.registry import all_examples

    cases = []
    for name, example in all_examples().items():
        if name in SKIPPED or name.startswith("pushing_obstacles_paper") or example.unavailable():
            continue
        for model in ("physical", "original") if name in QUIRKS else ("physical",):
            for settings in SETTINGS:
                if settings != "defaults" and model == "physical" and name in QUIRKS:
                    continue  # the original's settings belong with the original's model
                if f"{name}:{model}:{settings}" not in EXCLUDED:
                    cases.append(f"{name}:{model}:{settings}")
    return cases


def _setup(name: str, model: str, settings: str):
    import pyrobocop
    from pyrobocop.complementarity import from_original
    from pyrobocop.examples.registry import get_example

    ex = get_example(name)
    factory_kwargs = {"original": True} if model == "original" else {}
    solve_kwargs, ipopt = dict(ex.solve_kwargs), dict(ex.ipopt_options)
    if settings in ("class-guess", "original"):
        solve_kwargs["initial_point"] = pyrobocop.InitialPoint(states="user", adapt_options=settings != "original")
    if settings == "original":
        if name in DRIVER:
            solve_kwargs["complementarity"] = from_original(*DRIVER[name])
        if "collision" in solve_kwargs or name.startswith("car_"):
            margin = solve_kwargs["collision"].margin if "collision" in solve_kwargs else 0.02
            solve_kwargs["collision"] = pyrobocop.CollisionOptions(
                margin=margin, formulation=pyrobocop.MinimumDistance(), guess="zero")
        ipopt = dict(DRIVER_IPOPT.get(name, {}))
    return ex, factory_kwargs, solve_kwargs, ipopt


def worker(case: str) -> dict:
    import pyrobocop

    name, model, settings = case.split(":")
    ex, factory_kwargs, solve_kwargs, ipopt = _setup(name, model, settings)
    problem = ex.factory(**factory_kwargs)
    start = time.perf_counter()
    sol = pyrobocop.solve(problem, ex.scheme, ipopt_options=ipopt, **solve_kwargs)
    wall = time.perf_counter() - start
    coll = sol.report.get("collision")
    return {"case": case, "status": sol.status.name, "success": bool(sol.success), "iterations": int(sol.iterations),
            "objective": float(sol.objective), "wall_s": wall, "residual": float(sol.complementarity_residual),
            "min_distance": None if coll is None else float(coll["min_distance"]),
            "margin": None if coll is None else float(coll["margin"]),
            "start": sol.report.get("initial_point", {}).get("states", "user")}


def run_case(case: str) -> dict:
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", case], capture_output=True,
                         text=True, cwd=ROOT, check=False)
    if out.returncode != 0:
        raise RuntimeError(f"{case} failed:\n{out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _fmt(v, spec: str = "") -> str:
    return "—" if v is None else format(v, spec)


def report(runs: list[dict]) -> str:
    by_case: dict[str, list[dict]] = {}
    for r in runs:
        by_case.setdefault(r["case"], []).append(r)
    lines = ["| example | model | settings | start | status | iters | objective | wall s (median) | compl. residual "
             "| min distance (margin) | original: iters, objective, wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for case in [c for c in all_cases() if c in by_case] + [c for c in by_case if c not in all_cases()]:
        rs = by_case[case]
        r = rs[-1]
        name, model, settings = case.split(":")
        wall = statistics.median(x["wall_s"] for x in rs)
        dist = "—" if r["min_distance"] is None else f"{r['min_distance']:.5f} ({r['margin']:g})"
        orig = ORIGINAL.get(name, (None, None, None))
        ref = f"{_fmt(orig[0])}, {_fmt(orig[1], '.7g')}, {_fmt(orig[2])}" if model == "original" or \
            name not in QUIRKS else ""
        if ref and name in NOTES:
            ref += f"; {NOTES[name]}"
        lines.append(f"| {name} | {model} | {settings} | {r['start']} | {r['status']} | {r['iterations']} | "
                     f"{r['objective']:.7g} | {wall:.2f} ({len(rs)}) | {r['residual']:.1e} | {dist} | {ref} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--cases", nargs="*", help="example:model:settings (default: every case)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--slow", type=float, default=5.0, help="cases slower than this (s) run once")
    ap.add_argument("--raw", type=Path, help="JSON lines of every run (appended)")
    ap.add_argument("--report", action="store_true", help="only print the table from --raw")
    ap.add_argument("--resume", action="store_true", help="skip cases --raw already holds")
    ap.add_argument("--out", type=Path, help="write the markdown here too")
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker)))  # noqa: T201
        return
    runs = []
    if args.raw and args.raw.exists():
        runs = [json.loads(line) for line in args.raw.read_text().splitlines() if line.strip()]
    if not args.report:
        done = {r["case"] for r in runs} if args.resume else set()
        for case in [c for c in args.cases or all_cases() if c not in done]:
            for k in range(args.repeat):
                r = run_case(case)
                runs.append(r)
                print(f"{case}: {r['status']} {r['iterations']} it {r['objective']:.7g} {r['wall_s']:.2f} s",
                      file=sys.stderr, flush=True)
                if args.raw:
                    with args.raw.open("a") as f:
                        f.write(json.dumps(r) + "\n")
                if r["wall_s"] > args.slow or k + 1 == args.repeat:
                    break
    text = (f"Machine: {platform.machine()}, Python {platform.python_version()}; "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.\n\n" + report(runs) + "\n")
    print(text)  # noqa: T201
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
