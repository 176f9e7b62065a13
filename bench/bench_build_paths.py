"""Benchmark: build paths (issue 12). Branches on t and look-ups by time, the learned model, the examples before/after.

Usage: ``python bench/bench_build_paths.py [--repeats 3] [--before SRC] [--sections branch learned examples]
[--out bench/results_build_paths.md]``. ``--before`` is a source tree of an earlier pyrobocop (e.g. made with
``git archive <commit> | tar -x -C SRC``) for the examples' before/after table.

* branch: build time (``Stats.wall_build_s``: reading, transcription, derivative assembly, ``nlpsol``) of classes
  that branch on t or look data up by time, on the automatic path (grouped, float-time calls recorded on tapes),
  grouped from SX traces (``Tracing(symbolic_time=False, recording=False)``, the automatic path before tapes),
  forced per-point (``Tracing(symbolic_time=False, grouping=False)``), and the same problem written without the
  branch (``casadi.if_else`` on the symbolic time, or the reference as a formula of t): medians of ``--repeats``
  solves in one process, alternating.
* learned: the GP swing-up at T = 100 with 5,000 training points, each configuration in a fresh process (peak RSS
  of that process, training included): build, solve, evaluation share, iterations, agreement with the true model.
* examples: build time of every bundled example's default problem with ``--before`` and with this tree, each in a
  fresh process, alternating, medians.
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

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
# a worker of the examples' before/after table imports the tree it is given (PYROBOCOP_SRC), not this one
sys.path.insert(0, os.environ.get("PYROBOCOP_SRC", str(ROOT)))

import pyrobocop  # noqa: E402
from pyrobocop import Radau, Tracing  # noqa: E402
from pyrobocop.examples.mode_sequence import HybridPlanarPusher, cone_rows, world_rates  # noqa: E402


class PusherWithoutBranch(HybridPlanarPusher):
    """The mode-sequence pusher with the mode chosen by ``casadi.if_else`` on the symbolic time (no Python branch)."""

    def constraint(self, c, t, x, xdot, y, u, params):
        first = world_rates(self.faces[0], x, u, self.original)
        second = world_rates(self.faces[1], x, u, self.original)
        for i in range(3):
            c[i] = -xdot[i] + ca.if_else(t <= 1.0, params[0] * first[i], params[1] * second[i])
        c[3], c[4] = cone_rows(y, u)


class Switching:
    """x' = u + d(t), d = +1 for t <= 1 and -1 after; ``branch``: a Python branch on t, else ``casadi.if_else``."""

    def __init__(self, T=360, branch=True):
        self.T, self.branch = T, branch

    def get_info(self):
        return 2, 0, 1, 0, 0, self.T, np.linspace(0.0, 2.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-9.0, -9.0, -np.inf, -np.inf, -9.0]), np.array([9.0, 9.0, np.inf, np.inf, 9.0])

    def initialpoint(self, t):
        return np.zeros(2), np.zeros(2), [], np.zeros(1)

    def initialcondition(self):
        return np.zeros(2)

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - 1.0) ** 2 + 0.1 * x[1] ** 2 + u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        d = (1.0 if t <= 1.0 else -1.0) if self.branch else ca.if_else(t <= 1.0, 1.0, -1.0)
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + u[0] - 0.5 * np.sin(x[0]) + d


class Tracking(Switching):
    """Track r(t) = sin(2t) + 0.3 cos(5t); ``branch``: looked up in a table by the float time (np.interp), else the
    formula of the (symbolic) time."""

    def __init__(self, T=1000, branch=True):
        super().__init__(T, branch)
        self.table_t = np.linspace(0.0, 2.0, 2001)
        self.table = self.reference(self.table_t)

    @staticmethod
    def reference(t):
        return np.sin(2.0 * t) + 0.3 * np.cos(5.0 * t)

    def objective(self, t, x, xdot, y, u, params):
        r = np.interp(float(t), self.table_t, self.table) if self.branch else self.reference(t)
        return (x[0] - r) ** 2 + 0.01 * u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] + x[1]
        c[1] = -xdot[1] + u[0] - 0.5 * np.sin(x[0])


class TrackingSymbolic(Tracking):
    """The same look-up by ``np.interp(t, ...)`` without ``float``: on the symbolic t, a CasADi interpolant."""

    def objective(self, t, x, xdot, y, u, params):
        return (x[0] - np.interp(t, self.table_t, self.table)) ** 2 + 0.01 * u[0] ** 2


def branch_rows(repeats):
    from pyrobocop.examples.cartpole_softwalls import EXAMPLES as softwalls

    estimation = softwalls[0]
    cases = [
        ("mode sequence (pushing), T = 200", lambda: HybridPlanarPusher(T=200, original=True),
         lambda: PusherWithoutBranch(T=200, original=True), Radau(1)),
        ("switching OCP, T = 360", lambda: Switching(360), lambda: Switching(360, branch=False), Radau(1)),
        ("switching OCP, T = 360, Radau-3", lambda: Switching(360), lambda: Switching(360, branch=False), Radau(3)),
        ("look-up by time (tracking), T = 1000", lambda: Tracking(1000), lambda: Tracking(1000, branch=False),
         Radau(1)),
        ("look-up by `np.interp(t)` on the symbolic t (tracking), T = 1000", lambda: TrackingSymbolic(1000),
         lambda: Tracking(1000, branch=False), Radau(1)),
        ("estimation example (look-up of the observations), T = 200", lambda: estimation.factory(), None,
         estimation.scheme),
    ]
    per_point, sx_traces = Tracing(symbolic_time=False, grouping=False), Tracing(symbolic_time=False, recording=False)
    rows = []
    for label, make, make_plain, scheme in cases:
        runs: dict[str, list] = {"auto": [], "SX traces": [], "per-point": [], "no branch": []}
        sols = {}
        for r in range(repeats):
            order = [("auto", make, Tracing()), ("SX traces", make, sx_traces), ("per-point", make, per_point)]
            if make_plain is not None:
                order.append(("no branch", make_plain, Tracing()))
            for name, factory, tracing in (order if r % 2 == 0 else order[::-1]):
                kwargs = dict(estimation.solve_kwargs) if make_plain is None else {}
                sol = pyrobocop.solve(factory(), scheme, tracing=tracing,
                                      ipopt_options=dict(estimation.ipopt_options) if make_plain is None else None,
                                      **kwargs)
                runs[name].append(sol.stats.wall_build_s)
                sols[name] = sol
        med = {k: statistics.median(v) for k, v in runs.items() if v}
        a, b = sols["auto"], sols["per-point"]
        rows.append((label, a.stats.build_path, med["auto"], med["SX traces"], med["per-point"], med.get("no branch"),
                     a.iterations, b.iterations, abs(a.objective - b.objective) / max(1.0, abs(b.objective)),
                     a.stats.wall_solve_s, b.stats.wall_solve_s))
    return rows


def learned_worker(config: str) -> dict:
    """One learned-model configuration in this process: fit, solve, report (JSON)."""
    from pyrobocop.examples import gaussian_process as gp
    from pyrobocop.examples import learned_pendulum as lp

    n_train = 1000 if config.endswith("1000") else 5000
    t = time.perf_counter()
    model = gp.fit(*lp.training_data(n_train), lp.HYPERPARAMETERS)
    fit_s = time.perf_counter() - t
    rss_fit = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    tracing = {"call": Tracing(), "call, 2 threads": Tracing(map_threads=2),
               "inlined, N = 1000": Tracing(inline_limit=10**9), "call, N = 1000": Tracing()}[config]
    sol = pyrobocop.solve(lp.LearnedPendulumSwingUp(T=100, model=model), tracing=tracing)
    true = pyrobocop.solve(lp.PendulumFrictionSwingUp(T=100))
    s = sol.stats
    return {"config": config, "n_train": n_train, "fit_s": fit_s, "rss_fit_mb": rss_fit, "path": s.build_path,
            "build_s": s.wall_build_s, "solve_s": s.wall_solve_s, "eval_s": s.ipopt_eval_s,
            "iterations": sol.iterations, "success": sol.success, "objective": sol.objective,
            "true_objective": true.objective, "true_iterations": true.iterations,
            "dtheta": float(np.max(np.abs(sol.x[:, 0] - true.x[:, 0]))),
            "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def threads_rows(repeats: int, n_train: int = 5000):
    """Evaluation times of the learned model's g, Jacobian and Hessian with 1 and 2 map threads, side by side in
    one process (alternating, medians of ``repeats`` rounds of 3 evaluations each)."""
    from pyrobocop._solve import build
    from pyrobocop.examples import gaussian_process as gp
    from pyrobocop.examples import learned_pendulum as lp

    model = gp.fit(*lp.training_data(n_train), lp.HYPERPARAMETERS)
    fns = {}
    for k in (1, 2):
        nlp = build(lp.LearnedPendulumSwingUp(T=100, model=model), tracing=Tracing(map_threads=k)).nlp
        o = nlp.structure.options
        g = ca.Function("g", [nlp.z, nlp.q], [nlp.g])
        z = nlp.z0 + 0.1
        lam = np.ones(nlp.g.shape[0])
        fns[k] = {"g": lambda g=g, z=z, q=nlp.q_value: g(z, q),
                  "jac_g": lambda o=o, z=z, q=nlp.q_value: o["jac_g"](z, q),
                  "hess_l": lambda o=o, z=z, q=nlp.q_value, lam=lam: o["hess_lag"](z, q, 1.0, lam)}
    times = {(k, f): [] for k in (1, 2) for f in ("g", "jac_g", "hess_l")}
    for r in range(repeats):
        for k in ((1, 2) if r % 2 == 0 else (2, 1)):
            for f, fn in fns[k].items():
                t = time.perf_counter()
                for _ in range(3):
                    fn()
                times[(k, f)].append((time.perf_counter() - t) / 3)
    return [(f, statistics.median(times[(1, f)]), statistics.median(times[(2, f)])) for f in ("g", "jac_g", "hess_l")]


def example_worker(name: str) -> dict:
    """Build (read, transcribe, derivatives, nlpsol) of one example's default problem with the tree on sys.path."""
    from pyrobocop._solve import build, check_initial_point
    from pyrobocop.examples.registry import get_example
    from pyrobocop.nlp.ipopt import IpoptSolver

    example = get_example(name)
    problem = example.factory()
    t = time.perf_counter()
    built = build(problem, example.scheme, **{k: v for k, v in example.solve_kwargs.items()
                                             if k in ("complementarity", "collision")})
    check_initial_point(built.nlp)
    IpoptSolver(built.nlp, {})
    return {"name": name, "build_s": time.perf_counter() - t, "n": int(built.nlp.z.shape[0]), "src": pyrobocop.__file__,
            "path": str(getattr(built.nlp.transcription, "build_path", "symbolic-time"
                                if built.nlp.transcription.symbolic_time else "per-point"))}


def _subprocess(args: list[str], src: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), PYROBOCOP_SRC=str(src), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1",
               MPLBACKEND="Agg")
    out = subprocess.run([sys.executable, str(ROOT / "bench" / "bench_build_paths.py"), *args], env=env,
                         capture_output=True, text=True, timeout=3600)
    if out.returncode:
        return {"error": out.stderr.strip().splitlines()[-1] if out.stderr.strip() else "failed"}
    return json.loads(out.stdout.strip().splitlines()[-1])


def example_rows(before: Path, repeats: int):
    from pyrobocop.examples.registry import all_examples

    rows = []
    for name, example in all_examples().items():
        if example.run is not None or name == "learned_swingup" or example.unavailable():
            continue
        runs = {"before": [], "after": []}
        info = {}
        for r in range(repeats):
            order = (("before", before), ("after", ROOT)) if r % 2 == 0 else (("after", ROOT), ("before", before))
            for tag, src in order:
                res = _subprocess(["--worker-example", name], src)
                if "error" in res:
                    info[tag] = res
                    continue
                runs[tag].append(res["build_s"])
                info[tag] = res
        if runs["before"] and runs["after"]:
            b, a = statistics.median(runs["before"]), statistics.median(runs["after"])
            rows.append((name, info["after"]["n"], info["after"]["path"], b, a, a / b))
    return rows


def machine() -> str:
    load = os.getloadavg()
    return (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy "
            f"{np.__version__}, casadi {ca.__version__}; load average {load[0]:.1f} / {load[1]:.1f} / {load[2]:.1f} "
            f"(1/5/15 min) at the end; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--before", type=Path)
    parser.add_argument("--sections", nargs="+", default=["branch", "learned", "threads", "examples"])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--worker-learned")
    parser.add_argument("--worker-example")
    args = parser.parse_args()
    if args.worker_learned:
        print(json.dumps(learned_worker(args.worker_learned)))
        return
    if args.worker_example:
        print(json.dumps(example_worker(args.worker_example)))
        return
    lines = ["## Build paths (issue 12)", ""]
    if "branch" in args.sections:
        lines += [f"### Branches on t and look-ups by time: build s (medians of {args.repeats})", "",
                  "| problem | automatic path | build auto | build grouped, SX traces | build per-point | "
                  "build without the branch | auto / without | per-point / auto | iters auto / per-point | "
                  "Δ objective (rel.) | solve auto / per-point s |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for label, path, auto, sx, per, plain, ia, ib, dobj, sa, sb in branch_rows(args.repeats):
            without = f"{plain:.3f} | {auto / plain:.2f}" if plain else "— | —"
            lines.append(f"| {label} | {path} | {auto:.3f} | {sx:.3f} | {per:.3f} | {without} | {per / auto:.1f} | "
                         f"{ia} / {ib} | {dobj:.1e} | {sa:.2f} / {sb:.2f} |")
        lines.append("")
    if "learned" in args.sections:
        lines += ["### Learned model: GP swing-up, T = 100 (one fresh process each)", "",
                  "| configuration | N train | build path | fit s | build s | solve s | eval s (share) | iters | "
                  "objective (true model) | max Δθ vs true | peak RSS after fit / end MB |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for config in ("call", "call, 2 threads", "call, N = 1000", "inlined, N = 1000"):
            r = _subprocess(["--worker-learned", config], ROOT)
            if "error" in r:
                lines.append(f"| {config} | failed: {r['error']} |")
                continue
            lines.append(f"| {config} | {r['n_train']} | {r['path']} | {r['fit_s']:.1f} | {r['build_s']:.2f} | "
                         f"{r['solve_s']:.1f} | {r['eval_s']:.1f} ({100 * r['eval_s'] / r['solve_s']:.0f} %) | "
                         f"{r['iterations']} | {r['objective']:.4f} ({r['true_objective']:.4f}, "
                         f"{r['true_iterations']} it) | {r['dtheta']:.4f} | "
                         f"{r['rss_fit_mb']:.0f} / {r['rss_mb']:.0f} |")
        lines.append("")
    if "threads" in args.sections:
        lines += ["### Learned model (N = 5000, T = 100): one evaluation, 1 vs 2 map threads, side by side", "",
                  "| function | 1 thread ms | 2 threads ms | speed-up |", "|---|---|---|---|"]
        for f, one, two in threads_rows(max(args.repeats, 3)):
            lines.append(f"| {f} | {1e3 * one:.1f} | {1e3 * two:.1f} | {one / two:.2f} |")
        lines.append("")
    if "examples" in args.sections and args.before:
        lines += [f"### Bundled examples: build s before / after (fresh process each, medians of {args.repeats})",
                  "", "| example | n vars | path after | before s | after s | after / before |",
                  "|---|---|---|---|---|---|"]
        for name, n, path, b, a, ratio in example_rows(args.before, args.repeats):
            lines.append(f"| {name} | {n} | {path} | {b:.3f} | {a:.3f} | {ratio:.2f} |")
        lines.append("")
    lines += [f"Machine: {machine()}.", ""]
    text = "\n".join(lines)
    print(text)
    if args.out:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
