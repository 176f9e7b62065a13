"""Core benchmark: pyrobocop against the same NLP written by hand in CasADi, on the cart-pole swing-up.

    python bench/bench_core.py --T 100 1000 --repeat 3          # core table, printed as markdown
    python bench/bench_core.py --T 4000 --repeat 1 --raw /tmp/r.jsonl   # append raw runs to a JSON-lines file
    python bench/bench_core.py --examples --repeat 3             # the four core examples beside the original
    python bench/bench_core.py --report --raw /tmp/r.jsonl       # tables from saved runs, no new runs

Every run is a fresh Python process (``--worker``), so nothing is cached between runs; for each repeat the two
implementations run back to back, alternating which goes first. Timings are taken inside the worker after the
imports: ``build`` = problem in -> solver object ready (pyrobocop: ``Stats.wall_build_s``, i.e. reading the problem,
transcription, initial-point check and ``nlpsol``; hand-written: SX graph, bounds and ``nlpsol``), ``solve`` = the
IPOPT call, ``total`` = the whole ``pyrobocop.solve`` call (or build + solve + unpacking for the hand-written one).
IPOPT's own time is the solver call's wall time minus the function evaluations (``t_wall_nlp_*``); ``eval %`` is
the evaluation share of IPOPT's wall time. Medians over the repeats. CPU times (``process_time``) are recorded too.

Shared machines: ``--threads`` (default 1) sets OMP_NUM_THREADS / OPENBLAS_NUM_THREADS for the runs, and
``--wait-quiet SECONDS`` waits before each run until other processes keep fewer than ``--quiet-cores`` cores busy;
each run records the load it saw. ``PYTHONPATH=<copy of pyrobocop>`` benchmarks another version of the package
(every run records the package's path and a hash of its sources).

Targets (issue 2): build <= 1 s at T = 1000; evaluations <= 15 % of IPOPT's time; pyrobocop total <= 1.2x the
hand-written formulation.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CORE_EXAMPLES = ("pendulum", "cartpole", "acrobot", "quadrotor")
#: The original PyRoboCOP's wall times and IPOPT CPU split (docs/reference/baselines.md).
ORIGINAL = {
    "pendulum": {"wall": 1.8, "ipopt": "0.15 + 0.08", "size": "1050 / 900 / 0"},
    "cartpole": {"wall": 6.3, "ipopt": "2.03 + 1.76", "size": "3096 / 2800 / 0"},
    "acrobot": {"wall": 7.3, "ipopt": "3.20 + 2.15", "size": "1296 / 1200 / 0"},
    "quadrotor": {"wall": 3.0, "ipopt": "1.06 + 0.40", "size": "7988 / 7200 / 0"},
}
TARGET_BUILD_S, TARGET_EVAL_SHARE, TARGET_RATIO = 1.0, 0.15, 1.2


# ---- workers (one run each, in a fresh process) --------------------------------------------------------------
def _peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _fingerprint() -> dict:
    """Which pyrobocop ran: its location and a hash of its sources (the code changes while benchmarks run)."""
    import hashlib

    import pyrobocop

    pkg = Path(pyrobocop.__file__).resolve().parent
    digest = hashlib.sha256()
    for f in sorted(pkg.rglob("*.py")):
        digest.update(f.read_bytes())
    return {"pyrobocop_path": str(pkg), "pyrobocop_sha": digest.hexdigest()[:12]}


_EVAL_KEYS = ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


def _record_ipopt_cpu() -> list[dict]:
    """CPU time of every IPOPT run pyrobocop makes and of its evaluations (``Stats`` carries wall times only)."""
    from pyrobocop.nlp import ipopt

    seen: list[dict] = []
    original = ipopt.IpoptSolver.solve

    def solve(self, *args, **kwargs):
        cpu = time.process_time()
        result = original(self, *args, **kwargs)
        cpu = time.process_time() - cpu
        st = self.solver.stats()
        seen.append({"solve_cpu_s": cpu,
                     "eval_cpu_s": sum(float(st.get(f"t_proc_{k}", 0.0)) for k in _EVAL_KEYS)})
        return result

    ipopt.IpoptSolver.solve = solve
    return seen


def worker_pyrobocop(T: int) -> dict:
    t = time.perf_counter()
    import pyrobocop
    from pyrobocop.examples.registry import get_example

    import_s = time.perf_counter() - t
    seen = _record_ipopt_cpu()
    ex = get_example("cartpole")
    start, cpu = time.perf_counter(), time.process_time()
    sol = pyrobocop.solve(ex.factory(T=T), ex.scheme, ipopt_options=dict(ex.ipopt_options), **ex.solve_kwargs)
    total, total_cpu = time.perf_counter() - start, time.process_time() - cpu
    s = sol.stats
    return {"impl": "pyrobocop", "T": T, "success": bool(sol.success), "objective": float(sol.objective),
            "iterations": int(sol.iterations), "build_s": s.wall_build_s, "solve_s": s.wall_solve_s,
            "internal_s": s.ipopt_internal_s, "eval_s": s.ipopt_eval_s, "total_s": total, "import_s": import_s,
            "n_variables": s.n_variables, "n_constraints": s.n_constraints, "rss_mb": _peak_rss_mb(),
            "total_cpu_s": total_cpu, "solve_cpu_s": sum(x["solve_cpu_s"] for x in seen),
            "eval_cpu_s": sum(x["eval_cpu_s"] for x in seen), **_fingerprint()}


def worker_handwritten(T: int) -> dict:
    t = time.perf_counter()
    sys.path.insert(0, str(HERE))
    import handwritten_cartpole

    import_s = time.perf_counter() - t
    start, cpu = time.perf_counter(), time.process_time()
    r = handwritten_cartpole.solve(T)
    total, total_cpu = time.perf_counter() - start, time.process_time() - cpu
    return {"impl": "handwritten", "T": T, "success": r["success"], "objective": r["objective"],
            "iterations": r["iterations"], "build_s": r["build_s"], "solve_s": r["solve_s"],
            "internal_s": r["internal_s"], "eval_s": r["eval_s"], "total_s": total, "import_s": import_s,
            "n_variables": r["n_variables"], "n_constraints": r["n_constraints"], "rss_mb": _peak_rss_mb(),
            "total_cpu_s": total_cpu, "solve_cpu_s": r["solve_cpu_s"], "eval_cpu_s": r["eval_cpu_s"]}


def worker_example(name: str) -> dict:
    t = time.perf_counter()
    import pyrobocop
    from pyrobocop.examples.registry import get_example

    import_s = time.perf_counter() - t
    ex = get_example(name)
    start = time.perf_counter()
    if ex.run is not None:
        sol = ex.run()
    else:
        sol = pyrobocop.solve(ex.factory(), ex.scheme, ipopt_options=dict(ex.ipopt_options), **ex.solve_kwargs)
    total = time.perf_counter() - start
    s = sol.stats
    return {"impl": "example", "name": name, "scheme": repr(ex.scheme), "T": int(len(sol.times) - 1),
            "success": bool(sol.success), "objective": float(sol.objective), "iterations": int(sol.iterations),
            "build_s": s.wall_build_s, "solve_s": s.wall_solve_s, "internal_s": s.ipopt_internal_s,
            "eval_s": s.ipopt_eval_s, "total_s": total, "import_s": import_s, "n_variables": s.n_variables,
            "n_constraints": s.n_constraints, "rss_mb": _peak_rss_mb(), **_fingerprint()}


# ---- driver --------------------------------------------------------------------------------------------------
def _busy_cores(interval: float = 0.5) -> float:
    """Cores kept busy by anything on the machine over ``interval`` seconds (from /proc/stat; nan elsewhere)."""
    def sample():
        with open("/proc/stat") as fh:
            v = [float(x) for x in fh.readline().split()[1:]]
        return sum(v), v[3] + v[4]  # total, idle + iowait

    try:
        t0, i0 = sample()
        time.sleep(interval)
        t1, i1 = sample()
    except OSError:
        return float("nan")
    return (os.cpu_count() or 1) * (1.0 - (i1 - i0) / max(t1 - t0, 1e-9))


QUIET_CORES = 0.8  # wait for fewer busy cores than this (set from --quiet-cores)
WORKER_ENV: dict[str, str] = {}  # set from --threads


def _wait_quiet(max_wait: float, threshold: float | None = None) -> float:
    """Wait (at most ``max_wait`` s) until other processes keep fewer than ``threshold`` cores busy."""
    threshold = QUIET_CORES if threshold is None else threshold
    deadline = time.monotonic() + max_wait
    busy = _busy_cores()
    while busy > threshold and time.monotonic() < deadline:
        time.sleep(2.0)
        busy = _busy_cores()
    return busy


def run_worker(*args: str, max_wait: float = 0.0) -> dict:
    """One run in a fresh interpreter; ``process_s`` is its wall time including start-up and imports,
    ``cpu_s`` its user + system CPU time and ``busy_before`` the cores other processes used just before."""
    busy = _wait_quiet(max_wait) if max_wait > 0 else _busy_cores()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", *args], cwd=ROOT,
                         capture_output=True, text=True, check=False, env={**os.environ, **WORKER_ENV})
    process_s = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise RuntimeError(f"worker {args} failed:\n{out.stderr[-3000:]}")
    result = json.loads(out.stdout.strip().splitlines()[-1])
    result["process_s"] = process_s
    result["cpu_s"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    result["busy_before"] = busy
    result["loadavg"] = os.getloadavg()[0]
    result["threads"] = WORKER_ENV.get("OMP_NUM_THREADS", "default")
    return result


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_core(Ts: list[int], repeat: int, raw: Path | None, max_wait: float = 0.0) -> list[dict]:
    runs = []
    for T in Ts:
        for r in range(repeat):
            order = ("pyrobocop", "handwritten") if r % 2 == 0 else ("handwritten", "pyrobocop")
            for impl in order:
                res = run_worker(impl, str(T), max_wait=max_wait)
                res["repeat"] = r
                _log(f"T={T} #{r} {impl:11s} build {res['build_s']:.3f} s  solve {res['solve_s']:.3f} s  "
                     f"total {res['total_s']:.3f} s  iters {res['iterations']}  f {res['objective']:.10f}  "
                     f"(cpu/process {res['cpu_s'] / res['process_s']:.2f}, busy before {res['busy_before']:.2f})")
                runs.append(res)
                _save(raw, res)
    return runs


def run_examples(repeat: int, raw: Path | None, max_wait: float = 0.0) -> list[dict]:
    runs = []
    for r in range(repeat):
        for name in CORE_EXAMPLES:
            res = run_worker("example", name, max_wait=max_wait)
            res["repeat"] = r
            _log(f"{name:10s} #{r} total {res['total_s']:.3f} s  process {res['process_s']:.3f} s  "
                 f"iters {res['iterations']}  f {res['objective']:.8f}  success {res['success']}")
            runs.append(res)
            _save(raw, res)
    return runs


def _save(raw: Path | None, res: dict) -> None:
    if raw is not None:
        with raw.open("a") as fh:
            fh.write(json.dumps(res) + "\n")


# ---- tables --------------------------------------------------------------------------------------------------
def _med(runs: list[dict], key: str) -> float:
    return statistics.median(r[key] for r in runs)


def _share(runs: list[dict]) -> float:
    return statistics.median(r["eval_s"] / max(r["eval_s"] + r["internal_s"], 1e-12) for r in runs)


def _yes(ok: bool) -> str:
    return "**met**" if ok else "**missed**"


def _nan_med(runs: list[dict], key: str) -> float:
    vals = [r[key] for r in runs if key in r]
    return statistics.median(vals) if vals else float("nan")


def _group(runs: list[dict], T: int, impl: str) -> dict | None:
    """Medians of one (T, implementation) cell."""
    rs = [r for r in runs if r["T"] == T and r["impl"] == impl]
    if not rs:
        return None
    m = {k: _nan_med(rs, k) for k in ("build_s", "solve_s", "internal_s", "eval_s", "total_s", "total_cpu_s",
                                      "solve_cpu_s", "objective", "rss_mb", "busy_before")}
    its = statistics.median(r["iterations"] for r in rs)
    m.update(runs=len(rs), its="/".join(map(str, sorted({r["iterations"] for r in rs}))), share=_share(rs),
             ms_it=1e3 * m["solve_s"] / max(its, 1), ok=all(r["success"] for r in rs),
             size=f"{rs[0]['n_variables']} / {rs[0]['n_constraints']}")
    return m


def core_table(runs: list[dict]) -> str:
    Ts = sorted({r["T"] for r in runs if r["impl"] in ("pyrobocop", "handwritten")})
    lines = [
        ("| T | impl | n vars / rows | runs | iters | build s | solve s | IPOPT internal s | evals s | eval % | "
         "total s | total CPU s | ms / iter | objective | peak RSS MB | other load (cores) |"),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    ratio_lines = [
        "| T | build | solve | total (target <= 1.2) | total, CPU time | ms / iter | Δ objective (rel.) |",
        "|---|---|---|---|---|---|---|",
    ]
    target_lines = ["| target | T | pyrobocop | hand-written | verdict |", "|---|---|---|---|---|"]
    totals = []
    for T in Ts:
        med = {impl: _group(runs, T, impl) for impl in ("pyrobocop", "handwritten")}
        for impl, m in med.items():
            if m is None:
                continue
            lines.append(
                f"| {T} | {impl} | {m['size']} | {m['runs']} | {m['its']} | {m['build_s']:.3f} | {m['solve_s']:.3f} | "
                f"{m['internal_s']:.3f} | {m['eval_s']:.3f} | {100 * m['share']:.1f} | {m['total_s']:.3f} | "
                f"{m['total_cpu_s']:.3f} | {m['ms_it']:.2f} | {m['objective']:.10f}{'' if m['ok'] else ' (FAILED)'} | "
                f"{m['rss_mb']:.0f} | {m['busy_before']:.2f} |")
        p, h = med["pyrobocop"], med["handwritten"]
        if p is None:
            continue
        if T == 1000:
            hb = f"{h['build_s']:.3f} s" if h else "—"
            target_lines.append(f"| build <= 1 s | {T} | {p['build_s']:.3f} s | {hb} | "
                                f"{_yes(p['build_s'] <= TARGET_BUILD_S)} |")
        hs = f"{100 * h['share']:.1f} %" if h else "—"
        target_lines.append(f"| evals <= 15 % of IPOPT | {T} | {100 * p['share']:.1f} % | {hs} | "
                            f"{_yes(p['share'] <= TARGET_EVAL_SHARE)} |")
        if h is None:
            continue
        ratio = p["total_s"] / h["total_s"]
        dobj = abs(p["objective"] - h["objective"]) / abs(h["objective"])
        ratio_lines.append(
            f"| {T} | {p['build_s'] / h['build_s']:.2f} | {p['solve_s'] / h['solve_s']:.2f} | "
            f"{ratio:.2f} {_yes(ratio <= TARGET_RATIO)} | {p['total_cpu_s'] / h['total_cpu_s']:.2f} | "
            f"{p['ms_it'] / h['ms_it']:.2f} | {dobj:.1e} |")
        totals.append(f"| total <= 1.2x hand-written | {T} | {p['total_s']:.3f} s | {h['total_s']:.3f} s | "
                      f"{ratio:.2f}x {_yes(ratio <= TARGET_RATIO)} |")
    return "\n".join(lines) + "\n\nRatios pyrobocop / hand-written (of the medians):\n\n" + "\n".join(ratio_lines) + \
        "\n\nTargets:\n\n" + "\n".join(target_lines + totals) + "\n"


def examples_table(runs: list[dict]) -> str:
    lines = [
        ("| example | scheme, T | n vars / rows (ours) | vars / eq / ineq (original) | runs | iters | objective | "
         "build s | IPOPT internal + evals s | solve() wall s | process wall s | original IPOPT CPU s | "
         "original wall s | original / ours (solve()) |"),
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for name in CORE_EXAMPLES:
        rs = [r for r in runs if r["impl"] == "example" and r["name"] == name]
        if not rs:
            continue
        o = ORIGINAL[name]
        its = "/".join(map(str, sorted({r["iterations"] for r in rs})))
        tot = _med(rs, "total_s")
        ok = all(r["success"] for r in rs)
        lines.append(
            f"| {name} | {rs[0]['scheme']}, {rs[0]['T']} | {rs[0]['n_variables']} / {rs[0]['n_constraints']} | "
            f"{o['size']} | {len(rs)} | {its} | {_med(rs, 'objective'):.6f}{'' if ok else ' (FAILED)'} | "
            f"{_med(rs, 'build_s'):.3f} | {_med(rs, 'internal_s'):.3f} + {_med(rs, 'eval_s'):.3f} | {tot:.3f} | "
            f"{_med(rs, 'process_s'):.2f} | {o['ipopt']} | {o['wall']} | {o['wall'] / tot:.0f}x |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--T", type=int, nargs="*", default=None, help="cart-pole grid sizes (default 100 1000)")
    ap.add_argument("--repeat", type=int, default=3, help="fresh-process runs per implementation and T")
    ap.add_argument("--examples", action="store_true", help="run the four core examples (pendulum, cartpole, "
                    "acrobot, quadrotor) beside the original's wall times; alone, skips the core table")
    ap.add_argument("--raw", type=Path, default=None, help="JSON-lines file: new runs are appended to it and "
                    "the tables are made from all runs in it")
    ap.add_argument("--wait-quiet", type=float, default=0.0, metavar="SECONDS", help="before each run wait up to "
                    "SECONDS until other processes keep fewer than --quiet-cores cores busy (shared machines)")
    ap.add_argument("--quiet-cores", type=float, default=0.8, help="see --wait-quiet (default 0.8)")
    ap.add_argument("--threads", type=int, default=1, help="OMP_NUM_THREADS / OPENBLAS_NUM_THREADS for the runs "
                    "(default 1: on a shared 2-core machine the bundled OpenBLAS/OpenMP threads make IPOPT up to 2x "
                    "slower when another process holds a core); 0 leaves the environment alone")
    ap.add_argument("--report", action="store_true", help="no new runs: print the tables from --raw")
    ap.add_argument("--worker", nargs=2, metavar=("KIND", "ARG"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)

    if a.worker:
        kind, arg = a.worker
        fn = {"pyrobocop": lambda: worker_pyrobocop(int(arg)), "handwritten": lambda: worker_handwritten(int(arg)),
              "example": lambda: worker_example(arg)}[kind]
        print(json.dumps(fn()))
        return 0

    globals()["QUIET_CORES"] = a.quiet_cores
    if a.threads > 0:
        WORKER_ENV.update({"OMP_NUM_THREADS": str(a.threads), "OPENBLAS_NUM_THREADS": str(a.threads)})
    runs: list[dict] = []
    if a.report:
        if a.raw is None:
            ap.error("--report needs --raw")
    else:
        Ts = a.T if a.T is not None else ([] if a.examples else [100, 1000])
        if Ts:
            runs += run_core(Ts, a.repeat, a.raw, a.wait_quiet)
        if a.examples:
            runs += run_examples(a.repeat, a.raw, a.wait_quiet)
    if a.raw is not None and a.raw.exists():
        runs = [json.loads(line) for line in a.raw.read_text().splitlines() if line.strip()]
    core = [r for r in runs if r["impl"] != "example"]
    ex = [r for r in runs if r["impl"] == "example"]
    if core:
        print("## Cart-pole swing-up (Radau-3), pyrobocop vs hand-written CasADi\n")
        print(core_table(core))
    if ex:
        print("## Core examples beside the original PyRoboCOP (docs/reference/baselines.md)\n")
        print(examples_table(ex))
    return 0


if __name__ == "__main__":
    sys.exit(main())
