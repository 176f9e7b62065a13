"""Obstacles as runtime parameters: what declaring them costs when compiling, and what a re-solve with moved
obstacles costs beside a fresh ``solve`` of the problem with the obstacles there.

    python bench/bench_obstacles.py               # car_obstacle (T = 50), car_two_obstacles (T = 60)
    python bench/bench_obstacles.py --repeats 3

Build: ``pyrobocop.compile(car)`` beside ``pyrobocop.compile(car, parameters={"obstacles": ...})``, alternating
(which goes first alternates too), wall time of the call. Re-solves: for each moved obstacle set (the centres
shifted by a few centimetres to a few decimetres), alternating in one process: a fresh ``pyrobocop.solve`` of a car
built with the obstacles there; the compiled problem's cold ``solve(parameters=...)`` (no initial guess: the compiled
state guess with the collision variables recomputed for the moved obstacles); and its warm ``solve`` from the
solution of the unmoved obstacles. Each is checked against the fresh solve (objective to 1e-6 for the cold
re-solve, which starts where the fresh solve does). Medians over all moves and repeats. (The gap of the two
obstacles is widened, never narrowed: it holds the goal.)
"""

from __future__ import annotations

import argparse
import os
import platform
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

import pyrobocop  # noqa: E402
from pyrobocop.examples.car import car_one_obstacle, car_two_obstacles  # noqa: E402

CASES = (("car_obstacle", car_one_obstacle), ("car_two_obstacles", car_two_obstacles))
MOVES = ((0.05, 0.0), (0.0, -0.1), (0.15, 0.1), (-0.2, 0.05), (0.1, -0.25))


def _timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def _shifts(n_obstacles: int, move: tuple[float, float]) -> np.ndarray:
    """One obstacle: moved by ``move``; two (a gap the goal sits in): both moved along x, the gap widened by the
    size of the y shift (narrowing it would close it on the goal)."""
    dx, dy = move
    return np.array([[dx, dy]]) if n_obstacles == 1 else np.array([[dx, -abs(dy)], [dx, abs(dy)]])


def _moved(factory, centres):
    car = factory()
    car.obstacles = np.array(centres)
    return car


def run(name: str, factory, repeats: int) -> str:
    build = {"plain": [], "runtime": []}
    for r in range(2 * repeats):
        order = ("plain", "runtime") if r % 2 == 0 else ("runtime", "plain")
        for kind in order:
            car = factory()
            declared = {"obstacles": car.obstacles} if kind == "runtime" else None
            build[kind].append(_timed(lambda c=car, d=declared: pyrobocop.compile(c, parameters=d))[0])
    car = factory()
    compiled = pyrobocop.compile(car, parameters={"obstacles": car.obstacles})
    base = compiled.solve()
    times = {"fresh": [], "cold": [], "warm": []}
    iterations = {"fresh": [], "cold": [], "warm": []}
    worst = {"cold": 0.0, "warm": 0.0}
    for r in range(repeats):
        for i, move in enumerate(MOVES):
            moved = car.obstacles + _shifts(len(car.obstacles), move)
            runs = {"fresh": lambda m=moved: pyrobocop.solve(_moved(factory, m)),
                    "cold": lambda m=moved: compiled.solve(parameters={"obstacles": m}),
                    "warm": lambda m=moved: compiled.solve(parameters={"obstacles": m}, initial_guess=base)}
            order = list(runs) if (r + i) % 2 == 0 else list(runs)[::-1]
            sols = {}
            for kind in order:
                wall, sols[kind] = _timed(runs[kind])
                times[kind].append(wall)
                iterations[kind].append(sols[kind].iterations)
            assert all(s.success for s in sols.values()), {k: s.status for k, s in sols.items()}
            for kind in ("cold", "warm"):
                worst[kind] = max(worst[kind], abs(sols[kind].objective - sols["fresh"].objective))
    assert worst["cold"] < 1e-6, worst
    med = {k: 1e3 * float(np.median(v)) for k, v in {**build, **times}.items()}
    it = {k: float(np.median(v)) for k, v in iterations.items()}
    return (f"| {name} | {factory().T} | {med['plain']:.0f} / {med['runtime']:.0f} "
            f"({med['runtime'] / med['plain']:.2f}x) | {med['fresh']:.0f} ({it['fresh']:.0f}) | "
            f"{med['cold']:.0f} ({it['cold']:.0f}) | {med['warm']:.0f} ({it['warm']:.0f}) | "
            f"{med['fresh'] / med['cold']:.2f}x / {med['fresh'] / med['warm']:.2f}x"
            f" | {worst['cold']:.1e} / {worst['warm']:.1e} | {compiled.solver_builds} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{v:.1f}' for v in os.getloadavg())} at start; OMP/OPENBLAS threads 1; "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n")
    print("| example | T | compile ms: plain / obstacles runtime | fresh solve ms (iterations) | compiled cold "
          "re-solve ms (it.) | compiled warm re-solve ms (it.) | fresh / cold, fresh / warm | objective vs fresh: "
          "cold / warm | solvers built |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, factory in CASES:
        print(run(name, factory, args.repeats), flush=True)
    print(f"\nload average at the end: {' '.join(f'{v:.1f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
