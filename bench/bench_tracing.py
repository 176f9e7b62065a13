"""Tracing and build time of the bundled examples, two package versions side by side.

    python bench/bench_tracing.py --before /path/to/old/checkout --repeat 3

For every bundled example solved by one plain ``solve`` (default size and scheme), a fresh Python process times
``pyrobocop._solve.build`` (read the class, trace ``constraint``/``objective``, transcribe, reformulate): no IPOPT.
The two versions run back to back for each repeat, alternating which goes first; the table gives medians and the
ratio (this checkout / before). ``OMP_NUM_THREADS`` / ``OPENBLAS_NUM_THREADS`` are 1.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

WORKER = """
import json, sys, time
from pyrobocop._solve import build
from pyrobocop.examples.registry import get_example
ex = get_example(sys.argv[1])
problem = ex.factory()
start = time.perf_counter()
built = build(problem, ex.scheme, complementarity=ex.solve_kwargs.get("complementarity"),
              collision=ex.solve_kwargs.get("collision"))
print(json.dumps({"build_s": time.perf_counter() - start, "fast_path": built.nlp.transcription.symbolic_time}))
"""


def _names() -> list[str]:
    sys.path.insert(0, str(ROOT))
    from pyrobocop.examples.registry import all_examples

    return [name for name, ex in all_examples().items() if ex.run is None and not ex.unavailable()]


def _run(path: Path, name: str) -> dict:
    env = {**os.environ, "PYTHONPATH": str(path), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, "-c", WORKER, name], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", type=Path, required=True, help="checkout of the version to compare with")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--examples", nargs="*", help="example names (default: every plain-solve example)")
    args = parser.parse_args()
    names = args.examples or _names()
    print("| example | fast path | build s (before) | build s (this) | this / before |")
    print("|---|---|---|---|---|")
    ratios = []
    for name in names:
        times: dict[str, list[float]] = {"before": [], "this": []}
        fast = None
        for r in range(args.repeat):
            order = [("before", args.before), ("this", ROOT)]
            for label, path in order if r % 2 == 0 else order[::-1]:
                result = _run(path, name)
                times[label].append(result["build_s"])
                fast = result["fast_path"] if label == "this" else fast
        before, this = statistics.median(times["before"]), statistics.median(times["this"])
        ratios.append(this / before)
        print(f"| {name} | {'yes' if fast else 'no'} | {before:.3f} | {this:.3f} | {this / before:.2f} |", flush=True)
    print(f"\nmedian ratio this / before over {len(ratios)} examples: {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
