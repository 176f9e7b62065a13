"""Issue 24 (the restructuring): build and solve times of the bundled examples, this tree against another one.

    python bench/bench_structure.py --before /tmp/struct-old --repeat 3

Every run is a fresh process (``--worker NAME`` with ``PYTHONPATH`` set to one tree); for each repeat the two
trees run back to back, alternating which goes first. Each run solves the registered example on its coarse grid
(``Example.coarse``, the test suite's) as ``pyrobocop solve`` does and reports ``Stats.wall_build_s`` and
``Stats.wall_solve_s``. Printed: the medians per example and tree, their ratios, and the median ratio over the
examples. Examples with their own ``run`` (several solves) are skipped.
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


def worker(name: str) -> dict:
    t0 = time.perf_counter()
    from pyrobocop import solve
    from pyrobocop.examples.registry import get_example

    example = get_example(name)
    problem = example.factory(**example.coarse)
    sol = solve(problem, example.scheme, ipopt_options=dict(example.ipopt_options), **example.solve_kwargs)
    return {"build": sol.stats.wall_build_s, "solve": sol.stats.wall_solve_s, "iterations": sol.iterations,
            "objective": sol.objective, "success": sol.success, "total": time.perf_counter() - t0}


def run(name: str, tree: Path) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, __file__, "--worker", name], env=env, capture_output=True, text=True,
                         timeout=900, cwd=tree)
    if out.returncode:
        raise RuntimeError(f"{name} in {tree}: {out.stderr[-2000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", type=Path)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--examples", nargs="*", default=None)
    ap.add_argument("--worker")
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker)))
        return
    sys.path.insert(0, str(ROOT))
    from pyrobocop.examples.registry import all_examples

    names = args.examples or [n for n, e in all_examples().items() if e.run is None and not e.unavailable()]
    trees = {"before": args.before.resolve(), "after": ROOT}
    rows, ratios = [], {"build": [], "solve": []}
    for name in names:
        runs: dict[str, list[dict]] = {"before": [], "after": []}
        for r in range(args.repeat):
            for tag in (("before", "after") if r % 2 == 0 else ("after", "before")):
                runs[tag].append(run(name, trees[tag]))
        med = {tag: {k: statistics.median(x[k] for x in v) for k in ("build", "solve")} for tag, v in runs.items()}
        same = all(abs(a["objective"] - b["objective"]) <= 1e-9 * max(1.0, abs(a["objective"]))
                   and a["iterations"] == b["iterations"] for a, b in zip(runs["before"], runs["after"]))
        ratio = {k: med["after"][k] / med["before"][k] for k in ("build", "solve")}
        for k in ratio:
            ratios[k].append(ratio[k])
        rows.append(f"| {name} | {med['before']['build']:.3f} | {med['after']['build']:.3f} | {ratio['build']:.2f} | "
                    f"{med['before']['solve']:.3f} | {med['after']['solve']:.3f} | {ratio['solve']:.2f} | "
                    f"{'yes' if same else 'NO'} |")
        print(rows[-1], file=sys.stderr, flush=True)
    print("| example | build before s | build after s | after / before | solve before s | solve after s | "
          "after / before | same iterations and objective |")
    print("|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    print(f"\nmedian ratio over {len(names)} examples: build {statistics.median(ratios['build']):.3f}, "
          f"solve {statistics.median(ratios['solve']):.3f} (medians of {args.repeat} fresh-process runs each)")


if __name__ == "__main__":
    main()
