"""Benchmark: user code recorded on tapes and built in bulk (issue 25), two package versions side by side.

    python bench/bench_tape.py --before /tmp/tape-old [--repeats 3] [--sections gp perop lookup examples
                                                                                examples-build] [--out FILE]

Every measurement runs in a fresh Python process with ``PYTHONPATH`` set to the tree it measures (this checkout, or
``--before``); the two trees alternate which goes first in each repeat; tables give medians and ratios.
``OMP_NUM_THREADS`` / ``OPENBLAS_NUM_THREADS`` are 1.

* gp: ``examples/elementwise_gp.ElementwiseGPMasses`` (N = 5,000 training points, D = 9, T = 90, Radau(1)), a
  learned model written elementwise with numpy object arrays: build (read, trace, transcribe, derivatives,
  ``nlpsol``: ``_solve.build`` + the initial-point check + ``IpoptSolver``) and the process's peak RSS; then one
  solve in each tree, the optimum compared (objective and states).
* gp-casadi: the same model with its mean written by hand as one CasADi expression of SX matrices against the
  elementwise one, in each tree.
* perop: the tracing cost per scalar operation of user code (``transcription.plan.plan``: the trace with its checks
  and the element functions) on a synthetic class of ~10^5 operations (a two-layer tanh network written with object
  arrays) and on the GP model; operations counted on the tape; and the recording alone (``Recorder``, one call).
* lookup: a look-up by ``np.interp(float(t), ...)`` at T = 1000 (``bench_build_paths.Tracking``) against the same
  problem written with the reference as a formula of t: build ratio in each tree.
* examples: ``plan`` (the traces and their checks) of every bundled plain-solve example; examples-build: their whole
  build (``_solve.build``, the initial-point check, ``IpoptSolver``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, os.environ.get("PYROBOCOP_SRC", str(ROOT)))


class TanhNetwork:
    """Three masses driven by u with a learned disturbance d = W3 tanh(W2 tanh(W1 (x, u) + b1) + b2), written with
    numpy object arrays (``@`` on object arrays: one scalar operation per product and per sum)."""

    def __init__(self, width: int = 210, T: int = 20, seed: int = 0) -> None:
        rng = np.random.default_rng(seed)
        self.T = T
        self.W1, self.b1 = rng.normal(0, 0.3, (width, 9)), rng.normal(0, 0.1, width)
        self.W2, self.b2 = rng.normal(0, 0.3 / np.sqrt(width), (width, width)), rng.normal(0, 0.1, width)
        self.W3 = rng.normal(0, 0.1 / np.sqrt(width), (3, width))

    def get_info(self):
        return 6, 0, 3, 0, 0, self.T, np.linspace(0, 3.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.r_[np.full(6, -5.0), np.full(6, -np.inf), np.full(3, -5.0)], np.r_[np.full(6, 5.0),
                                                                                       np.full(6, np.inf),
                                                                                       np.full(3, 5.0)]

    def initialpoint(self, t):
        return np.zeros(6), np.zeros(6), np.zeros(0), np.zeros(3)

    def initialcondition(self):
        return np.zeros(6)

    def objective(self, t, x, xdot, y, u, params):
        return u[0] ** 2 + u[1] ** 2 + u[2] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        s = np.concatenate([x, u])
        h = np.tanh(self.W2 @ np.tanh(self.W1 @ s + self.b1) + self.b2)
        d = self.W3 @ h
        for i in range(3):
            c[i] = -xdot[i] + x[3 + i]
            c[3 + i] = -xdot[3 + i] + u[i] - 0.2 * x[3 + i] + d[i]


def _gp():
    """The model from this checkout's file (the tree measured may predate it; it needs numpy only)."""
    import importlib.util

    path = ROOT / "pyrobocop" / "examples" / "elementwise_gp.py"
    spec = importlib.util.spec_from_file_location("elementwise_gp", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ElementwiseGPMasses(n_train=5000, T=90)


def _casadi_gp():
    """The same model with ``m(z)`` written by hand as one CasADi expression of SX matrices (``casadi.Function``
    called on the arrays): the graph built in C++, the reference for "the speed of the graph"."""
    import casadi as ca

    problem = _gp()
    n, dim = problem.Z.shape
    z = ca.SX.sym("z", dim)
    d = (ca.repmat(z.T, n, 1) - ca.DM(problem.Z)) / ca.repmat(ca.DM(problem.ell).T, n, 1)
    mean = ca.Function("mean", [z], [ca.dot(ca.exp(-0.5 * ca.sum2(d * d)), ca.DM(problem.alpha))])

    def constraint(c, t, x, xdot, y, u, params):
        m = mean(np.concatenate([x, u]))
        for i in range(3):
            c[i] = -xdot[i] + x[3 + i]
            c[3 + i] = -xdot[3 + i] + u[i] - 0.2 * x[3 + i] + float(problem.gain[i]) * m

    problem.constraint = constraint
    return problem


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def worker_gp_build(hand_written: bool = False) -> dict:
    from pyrobocop import Radau
    from pyrobocop._solve import build, check_initial_point
    from pyrobocop.nlp.ipopt import IpoptSolver

    problem = _casadi_gp() if hand_written else _gp()
    rss_model = _rss_mb()
    t = time.perf_counter()
    built = build(problem, Radau(1))
    check_initial_point(built.nlp)
    IpoptSolver(built.nlp, {})
    return {"build_s": time.perf_counter() - t, "rss_mb": _rss_mb(), "rss_model_mb": rss_model,
            "path": str(built.nlp.transcription.build_path)}


def worker_gp_solve() -> dict:
    import pyrobocop
    from pyrobocop import Radau

    sol = pyrobocop.solve(_gp(), Radau(1), ipopt_options={"tol": 1e-10})
    return {"build_s": sol.stats.wall_build_s, "solve_s": sol.stats.wall_solve_s, "objective": sol.objective,
            "eval_s": sol.stats.ipopt_eval_s,
            "iterations": sol.iterations, "success": bool(sol.success), "x": np.asarray(sol.x).tolist(),
            "u": np.asarray(sol.u).tolist(), "rss_mb": _rss_mb()}


def worker_perop(which: str) -> dict:
    from pyrobocop import Radau, Tracing
    from pyrobocop.protocol.adapter import read_problem
    from pyrobocop.transcription.plan import plan
    from pyrobocop.transcription.runtime import empty

    problem = TanhNetwork() if which == "network" else _gp()
    spec = read_problem(problem)
    scheme = Radau(1)
    t0, h = np.asarray(spec.times[:-1], dtype=float), np.diff(np.asarray(spec.times, dtype=float))
    runtime = empty(spec.user, spec.T, scheme.degree)
    start = time.perf_counter()
    path, _, _ = plan(spec, runtime, scheme, Tracing(), t0, h)
    return {"trace_s": time.perf_counter() - start, "path": str(path)}


def worker_record(which: str) -> dict:
    """The recording alone: one float-time call of user code on a tape (``Recorder``), best of 5, and its
    operations (both trees have ``Recorder``)."""
    from pyrobocop.protocol.tape import Recorder

    problem = TanhNetwork() if which == "network" else _gp()
    record = Recorder(problem, (6, 6, 0, 3, 0), 6)
    times = []
    for _ in range(5):
        start = time.perf_counter()
        point = record(0.0)
        times.append(time.perf_counter() - start)
    return {"record_s": min(times), "ops": len(point.tape.ops)}


def count_ops(which: str) -> int:
    """Scalar operations of one call of user code (recorded on a tape of this tree)."""
    from pyrobocop.protocol.tape import Recorder

    problem = TanhNetwork() if which == "network" else _gp()
    return len(Recorder(problem, (6, 6, 0, 3, 0), 6)(0.0).tape.ops)


def worker_lookup(branch: str) -> dict:
    import pyrobocop
    from pyrobocop import Radau

    sys.path.insert(0, str(ROOT / "bench"))
    from bench_build_paths import Tracking

    sol = pyrobocop.solve(Tracking(1000, branch=branch == "lookup"), Radau(1), ipopt_options={"max_iter": 0})
    return {"build_s": sol.stats.wall_build_s, "path": sol.stats.build_path}


def worker_examples_plan() -> dict:
    """Median time of ``plan`` (the trace and its checks) over 15 calls for every bundled plain-solve example."""
    from pyrobocop import Tracing
    from pyrobocop.examples.registry import all_examples
    from pyrobocop.protocol.adapter import read_problem
    from pyrobocop.transcription.plan import plan
    from pyrobocop.transcription.runtime import empty

    out = {}
    for name, example in all_examples().items():
        if example.run is not None or name == "learned_swingup" or example.unavailable():
            continue
        spec = read_problem(example.factory())
        scheme = example.scheme
        t0, h = np.asarray(spec.times[:-1], dtype=float), np.diff(np.asarray(spec.times, dtype=float))
        runtime = empty(spec.user, spec.T, scheme.degree)
        times = []
        for _ in range(15):
            start = time.perf_counter()
            plan(spec, runtime, scheme, Tracing(), t0, h)
            times.append(time.perf_counter() - start)
        out[name] = statistics.median(times)
    return out


def worker_examples_build() -> dict:
    """Best of 7 builds after a warm-up one (``_solve.build`` + the initial-point check + ``IpoptSolver``: what
    ``solve`` counts as build) for every bundled plain-solve example, with the example's own solve options: the
    minimum, because the load of a shared machine only ever adds to a build of tens of milliseconds."""
    from pyrobocop._solve import build, check_initial_point
    from pyrobocop.examples.registry import all_examples
    from pyrobocop.nlp.ipopt import IpoptSolver

    out = {}
    for name, example in all_examples().items():
        if example.run is not None or name == "learned_swingup":
            continue
        kwargs = {k: v for k, v in example.solve_kwargs.items() if k in ("complementarity", "collision")}
        times = []
        for _ in range(8):
            problem = example.factory()
            start = time.perf_counter()
            built = build(problem, example.scheme, **kwargs)
            check_initial_point(built.nlp)
            IpoptSolver(built.nlp, {})
            times.append(time.perf_counter() - start)
        out[name] = min(times[1:])
    return out


WORKERS = {"examples-plan": worker_examples_plan, "examples-build": worker_examples_build,
           "gp-build": worker_gp_build,
           "gp-casadi-build": lambda: worker_gp_build(hand_written=True), "gp-solve": worker_gp_solve,
           "perop-network": lambda: worker_perop("network"), "perop-gp": lambda: worker_perop("gp"),
           "record-network": lambda: worker_record("network"), "record-gp": lambda: worker_record("gp"),
           "lookup-lookup": lambda: worker_lookup("lookup"), "lookup-formula": lambda: worker_lookup("formula")}


def _run(tree: Path, name: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), PYROBOCOP_SRC=str(tree), OMP_NUM_THREADS="1",
               OPENBLAS_NUM_THREADS="1", MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_tape.py"), "--worker", name], env=env,
                         capture_output=True, text=True, timeout=3600, check=False)
    if out.returncode:
        raise RuntimeError(f"{name} in {tree}: {out.stderr.strip().splitlines()[-1:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def _side_by_side(before: Path, name: str, repeats: int) -> dict[str, list[dict]]:
    runs: dict[str, list[dict]] = {"before": [], "this": []}
    for r in range(repeats):
        order = [("before", before), ("this", ROOT)]
        for label, tree in order if r % 2 == 0 else order[::-1]:
            runs[label].append(_run(tree, name))
    return runs


def _median(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def machine() -> str:
    load = os.getloadavg()
    return (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}; load average "
            f"{load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} (1/5/15 min) at the end; "
            f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")


def _ratio_table(runs: dict, unit: str, scale: float, fmt: str) -> list[str]:
    """Per example the medians over the processes of both trees and their ratio, then the median and largest
    ratio; ``runs`` as ``_side_by_side`` returns them (seconds, shown times ``scale`` in ``unit``)."""
    lines = [f"| example | before {unit} | this {unit} | this / before |", "|---|---|---|---|"]
    ratios = []
    for name in runs["this"][0]:
        b = statistics.median(r[name] for r in runs["before"])
        a = statistics.median(r[name] for r in runs["this"])
        ratios.append(a / b)
        lines.append(f"| {name} | {scale * b:{fmt}} | {scale * a:{fmt}} | {a / b:.2f} |")
    return lines + ["", (f"median this / before over {len(ratios)} examples: {statistics.median(ratios):.2f}; "
                         f"largest {max(ratios):.2f}"), ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--before", type=Path)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sections", nargs="+", default=["gp", "perop", "lookup", "examples",
                                                                  "examples-build"])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--worker")
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(WORKERS[args.worker]()))
        return
    if args.before is None:
        parser.error("--before is required")
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    load = os.getloadavg()[0]
    lines = ["## Tapes and bulk emission (issue 25)", "", f"Started {started}, load average {load:.1f}.", ""]
    if "gp" in args.sections:
        runs = _side_by_side(args.before, "gp-build", args.repeats)
        b, a = _median(runs["before"], "build_s"), _median(runs["this"], "build_s")
        lines += [("### Elementwise GP model (N = 5,000, D = 9, T = 90, Radau(1)): build, fresh processes, medians of "
                  f"{args.repeats}"), "", "| tree | build s (each run) | median s | peak RSS MB (model alone) | path |",
                  "|---|---|---|---|---|"]
        for label, tree_runs in (("before", runs["before"]), ("this", runs["this"])):
            each = ", ".join(f"{r['build_s']:.2f}" for r in tree_runs)
            lines.append(f"| {label} | {each} | "
                         f"{_median(tree_runs, 'build_s'):.2f} | {max(r['rss_mb'] for r in tree_runs):.0f} "
                         f"({tree_runs[0]['rss_model_mb']:.0f}) | {tree_runs[0]['path']} |")
        lines += ["", f"build this / before: {a / b:.3f} ({b / a:.1f}x faster)", ""]
        solves = {label: _run(tree, "gp-solve") for label, tree in (("before", args.before), ("this", ROOT))}
        sb, sa = solves["before"], solves["this"]
        dx = float(np.max(np.abs(np.asarray(sa["x"]) - np.asarray(sb["x"]))))
        du = float(np.max(np.abs(np.asarray(sa["u"]) - np.asarray(sb["u"]))))
        lines += ["| tree | success | iterations | objective | build s | solve s | IPOPT eval s | peak RSS MB |",
                  "|---|---|---|---|---|---|---|---|"]
        for label, s in solves.items():
            lines.append(f"| {label} | {s['success']} | {s['iterations']} | {s['objective']!r} | {s['build_s']:.2f} | "
                         f"{s['solve_s']:.1f} | {s.get('eval_s', float('nan')):.2f} | {s['rss_mb']:.0f} |")
        lines += ["", (f"|Δ objective| = {abs(sa['objective'] - sb['objective']):.3e}; max |Δx| = {dx:.3e}; "
                  f"max |Δu| = {du:.3e}"), ""]
    if "gp-casadi" in args.sections:
        lines += [("### The GP model's mean written by hand as one CasADi expression (`casadi.Function` of SX "
                   f"matrices, called on the arrays) vs elementwise with object arrays: build, fresh processes, "
                   f"medians of {args.repeats}"), "",
                  "| tree | hand-written CasADi s | elementwise s | elementwise / hand-written | path (elementwise) |",
                  "|---|---|---|---|---|"]
        for label, tree in (("before", args.before), ("this", ROOT)):
            hand, elem = [], []
            for _ in range(args.repeats):
                hand.append(_run(tree, "gp-casadi-build"))
                elem.append(_run(tree, "gp-build"))
            hb, eb = _median(hand, "build_s"), _median(elem, "build_s")
            lines.append(f"| {label} | {hb:.2f} | {eb:.2f} | {eb / hb:.2f} | {elem[0]['path']} |")
        lines.append("")
    if "perop" in args.sections:
        lines += [("### Tracing cost per scalar operation of user code (`plan`), fresh processes, medians of "
                  f"{args.repeats}"), "",
                  "| class | operations per call | before µs/op | this µs/op | this / before | path (this) |",
                  "|---|---|---|---|---|---|"]
        recorded = []
        for which, label in (("network", "tanh network, object arrays"), ("gp", "elementwise GP, N = 5,000")):
            n = count_ops(which)
            runs = _side_by_side(args.before, f"perop-{which}", args.repeats)
            b, a = _median(runs["before"], "trace_s"), _median(runs["this"], "trace_s")
            lines.append(f"| {label} | {n} | {1e6 * b / n:.2f} | {1e6 * a / n:.2f} | {a / b:.3f} | "
                         f"{runs['this'][0]['path']} |")
            runs = _side_by_side(args.before, f"record-{which}", args.repeats)
            b, a = _median(runs["before"], "record_s"), _median(runs["this"], "record_s")
            recorded.append(f"| {label} | {runs['this'][0]['ops']} | {1e6 * b / runs['before'][0]['ops']:.2f} | "
                            f"{1e6 * a / runs['this'][0]['ops']:.2f} | {a / b:.2f} |")
        lines += ["", ("Recording alone (one float-time call of user code on a tape, `Recorder`, best of 5 in a "
                  f"process; medians over {args.repeats} processes):"), "",
                  "| class | operations | before µs/op | this µs/op | this / before |", "|---|---|---|---|---|",
                  *recorded, ""]
    if "lookup" in args.sections:
        lines += [("### Look-up by `np.interp(float(t))` at T = 1000 vs the reference as a formula of t: build s, "
                  f"fresh processes, medians of {args.repeats}"), "",
                  "| tree | with the look-up s | without s | with / without | path with the look-up |",
                  "|---|---|---|---|---|"]
        for label, tree in (("before", args.before), ("this", ROOT)):
            look = [_run(tree, "lookup-lookup") for _ in range(args.repeats)]
            plain = [_run(tree, "lookup-formula") for _ in range(args.repeats)]
            lb, pb = _median(look, "build_s"), _median(plain, "build_s")
            lines.append(f"| {label} | {lb:.3f} | {pb:.3f} | {lb / pb:.2f} | {look[0]['path']} |")
        lines.append("")
    if "examples" in args.sections:
        runs = _side_by_side(args.before, "examples-plan", args.repeats)
        lines += [("### Bundled examples: tracing (`plan`, the user's methods of the class as `solve` reads it; no "
                  f"collision wrapper), medians of 15 calls in one process, medians over {args.repeats} processes"),
                  ""] + _ratio_table(runs, "ms", 1e3, ".2f")
    if "examples-build" in args.sections:
        runs = _side_by_side(args.before, "examples-build", args.repeats)
        lines += [("### Bundled examples: build (`_solve.build`, the initial-point check and `IpoptSolver`: what "
                  f"`solve` counts as build), best of 7 builds after a warm-up in one process, medians over "
                   f"{args.repeats} processes"),
                  ""] + _ratio_table(runs, "s", 1.0, ".3f")
    lines += [f"Machine: {machine()}.", ""]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
