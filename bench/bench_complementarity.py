"""Benchmark the complementarity formulations on the contact examples; write bench/results_complementarity.md.

    python bench/bench_complementarity.py                 # full table (about 10 minutes on 2 cores)
    python bench/bench_complementarity.py --quick         # coarse grids only, no VBP-7 at T = 10,000
    python bench/bench_complementarity.py --only vbp7     # some examples

Every (example, formulation) runs in a fresh process (clean peak RSS, no caches shared between runs); the wall
time is the ``pyrobocop.solve`` call (transcription + IPOPT), as the original's wall times include its taping.
The sweep (``--sweep``) counts successes of each formulation over schemes Radau-1, Radau-3, Legendre-2 on the
coarse grids.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

# ruff: noqa: T201 - a benchmark script reports progress on stdout

FORMULATIONS = {
    "(i) PerPair(1e-4)": "P.PerPair(delta=1e-4)",
    "(ii) PerElement(1e-4)": "P.PerElement(delta=1e-4)",
    "(iii) PerPair(BarrierLinked())": "P.PerPair(delta=P.BarrierLinked())",
    "(iv) PerElement(BarrierLinked())": "P.PerElement(delta=P.BarrierLinked())",
    "(v) Penalty(1e3)": "P.Penalty(weight=1e3)",
    "Homotopy()": "P.Homotopy()",
    "Homotopy(per_element=True) [default]": "None",
}
ORIGINAL_DRIVER = {  # the original's own options for each example (docs/reference/baselines.md), via compat
    "pushing": "from_original(1, 1)", "pushing_goal_0_0.5_pi": "from_original(1, 1)",
    "pushing_goal_0_0_pi": "from_original(1, 1)", "pendulum_softwalls": "from_original(2, 1)",
    "vbp1": "from_original(0, 1)", "vbp2": "from_original(0, 1)", "vbp3": "from_original(0, 1)",
    "vbp4": "from_original(0, 1)", "vbp6": "from_original(0, 0)", "vbp7": "from_original(0, 0)",
}
#: The original's wall times in seconds (docs/reference/baselines.md); None: not measured / did not finish.
ORIGINAL_WALL = {
    "pushing": 5.7, "pushing_goal_0_0.5_pi": None, "pushing_goal_0_0_pi": 5.7, "pendulum_softwalls": 4.0,
    "vbp1": "> 420 (killed, no convergence)", "vbp2": 12.7, "vbp3": 14.2, "vbp4": 52.7, "vbp6": 13.1,
    "vbp7": "out of memory (24 GB) before iteration 1",
}
EXAMPLES = list(ORIGINAL_DRIVER)

NOTES = """
### Reading

* **Default: `Homotopy(per_element=True)`** (delta 1e-2 -> 1e-4 -> 1e-6 -> 1e-8 on the per-element sum, warm-started
  primal-dual on a second solver object, adaptive mu in the warm solves). The two homotopies are the only
  formulations that solved every example, at full size and in the scheme sweep, with residuals <= 1e-7; the
  per-element one needs 205-226 iterations on pushing against 348-362 per pair (338-372 for the barrier link per
  pair) and finds the lower objectives there, and ties elsewhere (VBP with one pair: identical rows). Per-element
  rows are fewer and less degenerate (one row per element instead of one per pair and point). Each product stays
  below K*n_cc*1e-8 (2e-8 here).
* The barrier link (iii, iv) works (delta follows mu inside one run, see the tests) but failed on VBP-3 per pair
  (Restoration_Failed) and converged to a worse local solution per element (2.908 against 2.565), and per iteration
  it pays for an MX wrapper and Python callbacks. The penalty (v) succeeds but needs up to 5x the iterations
  (VBP-6: 517) and its weight is problem-dependent; fixed delta = 1e-4 (i, ii) ends relaxed (residual 5e-5 to 2e-4:
  reported as COMPLEMENTARITY_VIOLATED), and a fixed delta of 1e-8 from the start took 910 iterations on pushing.
* The original's drivers (via `complementarity.from_original`, with its floor 1e-6 and its n_cc^2 scaling) end
  with residuals of 1e-6 to 8e-5 here, as they did in the original.
* VBP-7 (T = 10,000, 60,003 variables): peak RSS 347 MB with the default (the original ran out of 24 GB before its
  first iteration). VBP-1 solves in 0.3 s (the original did not converge in 420 s).
* pushing with the original's model (`PlanarPushing(original=True)`, look-ahead contact point) and the original's
  driver: objective 10.738 (298 iterations); the default reaches 10.574 on that model; the original reports 10.6047
  (163 iterations) - a non-convex MPCC: local solutions differ with the NLP layout.
* Wall times on this shared 2-core machine vary by up to 2x between runs (other jobs); iterations are exact.
"""

CHILD = r"""
import json, resource, sys, time
import casadi as ca
import pyrobocop as P
from pyrobocop.complementarity import from_original
from pyrobocop.examples.registry import get_example
from pyrobocop.protocol.adapter import read_problem
from pyrobocop.transcription.assemble import transcribe
name, formulation, coarse, scheme = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4]
ex = get_example(name)
problem = ex.factory(**(ex.coarse if coarse else {}))
scheme = ex.scheme if scheme == "default" else eval(scheme)
cc = eval(formulation)
start = time.perf_counter()
sol = P.solve(problem, scheme, complementarity=cc, ipopt_options=dict(ex.ipopt_options))
wall = time.perf_counter() - start
tr = transcribe(read_problem(problem), scheme)
objective = float(ca.Function("J", [tr.z], [tr.objective])(sol.z))  # without a penalty term
print(json.dumps({"status": sol.status.name, "success": sol.success, "iterations": sol.iterations, "wall": wall,
                  "objective": objective, "residual": sol.complementarity_residual, "solves": sol.stats.solves,
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
                  "build": sol.stats.wall_build_s, "n": sol.stats.n_variables, "m": sol.stats.n_constraints}))
"""


def run(name: str, formulation: str, coarse: bool = False, scheme: str = "default", timeout: float = 900) -> dict:
    cmd = [sys.executable, "-c", CHILD, name, formulation, "1" if coarse else "0", scheme]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, check=False)
    except subprocess.TimeoutExpired:
        return {"status": "TIMEOUT", "success": False, "wall": timeout}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        return {"status": "CRASH: " + out.stderr.strip().splitlines()[-1][:80], "success": False}
    return json.loads(lines[-1])


def fmt(v, spec):
    return "—" if v is None else format(v, spec)


def table(examples: list[str], coarse: bool, repeat: int) -> list[str]:
    lines = ["| example | formulation | status | iterations | wall s | objective | residual | peak RSS MB | "
             "original wall s | speed-up |", "|---|---|---|---|---|---|---|---|---|---|"]
    for name in examples:
        forms = dict(FORMULATIONS)
        forms["original's driver (compat)"] = ORIGINAL_DRIVER[name]
        for label, expr in forms.items():
            runs = [run(name, expr, coarse) for _ in range(repeat if name != "vbp7" else 1)]
            r = runs[-1]
            wall = statistics.median(x.get("wall", float("nan")) for x in runs)
            orig = ORIGINAL_WALL[name]
            speed = f"{orig / wall:.0f}x" if isinstance(orig, float) and r.get("success") else "—"
            lines.append(
                f"| {name} | {label} | {r['status']} | {r.get('iterations', '—')} | {wall:.2f} | "
                f"{fmt(r.get('objective'), '.8g')} | {fmt(r.get('residual'), '.1e')} | {fmt(r.get('rss_mb'), '.0f')} | "
                f"{orig if orig is not None else '—'} | {speed} |")
            print(lines[-1], flush=True)
    return lines


def sweep(examples: list[str]) -> list[str]:
    schemes = ["P.Radau(1)", "P.Radau(3)", "P.Legendre(2)"]
    lines = ["| formulation | " + " | ".join(s.replace("P.", "") for s in schemes) + " | total | iterations |",
             "|---|" + "---|" * (len(schemes) + 2)]
    for label, expr in FORMULATIONS.items():
        ok, its, cells = 0, 0, []
        for scheme in schemes:
            good = 0
            for name in examples:
                r = run(name, expr, coarse=True, scheme=scheme)
                good += bool(r.get("success"))
                its += r.get("iterations", 0) or 0
            cells.append(f"{good}/{len(examples)}")
            ok += good
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {ok}/{len(examples) * len(schemes)} | {its} |")
        print(lines[-1], flush=True)
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarse grids, no VBP-7 at full size")
    parser.add_argument("--only", default="", help="comma-separated example names")
    parser.add_argument("--repeat", type=int, default=3, help="runs per cell (median wall; VBP-7 runs once)")
    parser.add_argument("--sweep", action="store_true", help="also the scheme sweep on coarse grids")
    parser.add_argument("--out", default=str(Path(__file__).with_name("results_complementarity.md")))
    args = parser.parse_args()
    examples = [e for e in (args.only.split(",") if args.only else EXAMPLES) if e]
    start = time.perf_counter()
    body = ["## Complementarity formulations on the contact examples", "",
            f"{'Coarse' if args.quick else 'Full'} grids, Radau-1 except pendulum_softwalls (explicit Euler); IPOPT "
            "tol 1e-6; wall = the `solve` call, median of "
            f"{args.repeat} fresh processes (VBP-7: one); residual = max product g1*g2 over pairs and points; "
            "objective without any penalty term. Machine: 2 shared cores.", ""]
    body += table(examples, args.quick, args.repeat)
    if args.sweep:
        body += ["", "### Robustness sweep (coarse grids, successes per scheme; iterations summed)", ""]
        body += sweep([e for e in examples if e != "vbp7"])
    body += [NOTES, f"(benchmark took {time.perf_counter() - start:.0f} s)"]
    Path(args.out).write_text("\n".join(body) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
