"""Benchmark: fixed mode sequence pushing (docs/examples/mode-sequence.md) and the enumeration of face sequences.

Usage: ``python bench/bench_modes.py [--repeats 3] [--enum-T 50] [--enum-repeats 3] [--out FILE]``.
Wall times are of the whole ``solve`` call (tracing, building, IPOPT), the median of ``--repeats`` runs.
The original's numbers (docs/reference/baselines.md): 86 iterations, 4.4 s wall
(1.31 + 0.91 s IPOPT CPU), 2599 variables.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import casadi
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pyrobocop  # noqa: E402
from pyrobocop.examples.mode_sequence import HybridPlanarPusher, enumerate_faces, pushing_sequence  # noqa: E402


def timed(fn, repeats):
    walls, out = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - start)
    return out, statistics.median(walls)


def fixed_rows(repeats):
    rows = []
    cases = [
        ("protocol class, original=True", lambda: pyrobocop.solve(HybridPlanarPusher(T=200, original=True))),
        ("Mode API, original=True", lambda: pyrobocop.solve_mode_sequence(
            pushing_sequence(original=True, elements=100)).solution),
        ("protocol class, physical", lambda: pyrobocop.solve(HybridPlanarPusher(T=200))),
    ]
    for label, fn in cases:
        sol, wall = timed(fn, repeats)
        s = sol.stats
        rows.append((label, sol.status.name, sol.iterations, sol.objective, sol.p[0], sol.p[1], wall,
                     s.wall_build_s, s.wall_solve_s, s.n_variables, s.n_constraints))
    return rows


def enumeration_rows(T, original, repeats):
    """Wall time per worker count: the minimum over ``repeats`` runs (the machine is shared; the minimum is the
    least disturbed run), with the CPU seconds (this process + worker processes) of that run."""
    rows, results = [], {}
    for workers in (1, 2):
        best = None
        for _ in range(repeats):
            c0, start = os.times(), time.perf_counter()
            result = enumerate_faces(T=T, max_length=2, original=original, workers=workers)
            wall, c1 = time.perf_counter() - start, os.times()
            cpu = (c1.user + c1.system + c1.children_user + c1.children_system
                   - c0.user - c0.system - c0.children_user - c0.children_system)
            if best is None or wall < best[1]:
                best = (workers, wall, cpu, len(result.solved), len(result), os.getloadavg()[0])
                results[workers] = result
        rows.append(best)
    same = all(
        np.isclose(results[1].get(*r.sequence).objective, r.objective, rtol=1e-8) for r in results[2]
    )
    return rows, results[2], same


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--enum-T", type=int, default=50, help="elements per mode in the enumeration")
    parser.add_argument("--enum-repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()

    lines = [f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}, CasADi {casadi.__version__} (bundled IPOPT, MUMPS).", ""]
    lines += ["### Fixed sequence left → top, T = 200 (100 elements per mode), Radau-1", "",
              "| run | status | iterations | objective | t1 [s] | t2 [s] | wall [s] | build [s] | solve [s] | "
              "variables / rows |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in fixed_rows(args.repeats):
        lines.append(f"| {r[0]} | {r[1]} | {r[2]} | {r[3]:.7f} | {r[4]:.4f} | {r[5]:.5f} | {r[6]:.2f} | "
                     f"{r[7]:.2f} | {r[8]:.2f} | {r[9]} / {r[10]} |")
    lines.append("| original (docs/reference/baselines.md) | Solve_Succeeded | 86 | 12.8835519 | 12.3262 | 0.55736 "
                 "| 4.4 | | 1.31 + 0.91 CPU | 2599 / 2200 (IPOPT's counts) |")
    lines.append("| published (paper) | | | | 12.36 | 0.56 | | | | |")
    for original in (False, True):
        rows, result, same = enumeration_rows(args.enum_T, original, args.enum_repeats)
        lines += ["", f"### Enumeration, 4 faces, lengths 1-2 (20 sequences), {args.enum_T} elements per mode, "
                      f"{'original' if original else 'physical'} model", "",
                  f"| workers | wall [s] (min of {args.enum_repeats}) | CPU [s] | solved | load average |",
                  "|---|---|---|---|---|"]
        lines += [f"| {w} | {wall:.2f} | {cpu:.2f} | {ok} / {n} | {load:.1f} |" for w, wall, cpu, ok, n, load in rows]
        lines += ["", f"Same objectives with 1 and 2 workers: {same}.", "", "```", result.table(), "```"]
    text = "\n".join(lines)
    print(text)  # noqa: T201 - a benchmark script reports on stdout
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
