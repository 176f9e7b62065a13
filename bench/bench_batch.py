"""Benchmark: the paper's Monte Carlo estimation study through the batch runner.

Usage: ``python bench/bench_batch.py [--realisations 50] [--old LABEL=DIR ...] [--old-realisations 5]
[--out FILE]``.

The study (4 parameter sets x 4 noise levels x ``--realisations`` + 4 noise-free solves) is run

1. in this process (``workers=0``): the runner's and the store's own overhead is the study's wall time minus the
   sum of the tasks' wall times (exact: nothing runs in parallel);
2. on 1 and 2 local worker processes and on a 2-worker ``dask.distributed.LocalCluster``, each with a fresh store;
3. with ``pyrobocop batch run estimation`` killed (SIGKILL) at about half-way and resumed: the time to finish and
   whether the resumed store's estimates equal the uninterrupted run's bit for bit;
4. with ``--old LABEL=DIR`` (an earlier version of the package, e.g. ``git archive 1e2cf25 | tar -x -C DIR``, the
   commit before the batch runner; repeatable), that version's study
   and this one's on 2 processes, alternated on a fraction of the study (``--old-realisations``), ``--repeats``
   times: wall time, wall x workers per estimate and the median estimate's solve time, with the ratios.

The speed-up against the issue's baseline is per estimate: 371 s for the 804 estimates on 2 processes
(``BASELINE_S``, bench/results_estimation.md, the study before the batch runner and compiled re-solves).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import casadi
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pyrobocop.batch import Store  # noqa: E402
from pyrobocop.examples import cartpole_softwalls_study as mc  # noqa: E402

#: the full study (804 estimates) on 2 processes before the batch runner and compiled re-solves [s]
BASELINE_S = 371.3


def run(label, realisations, store, **kw):
    start = time.perf_counter()
    study = mc.estimation_study(realisations, store=store, quiet=True, **kw)
    wall = time.perf_counter() - start
    with Store(store) as s:
        rows = s.records()
    return {"label": label, "wall": wall, "rows": rows, "study": study}


def estimates(store):
    with Store(store) as s:
        return {r.key: (r.values["estimate"], r.iterations, r.objective) for r in s.records()}


def kill_and_resume(realisations, store, workers):
    cmd = [sys.executable, "-m", "pyrobocop.cli.main", "batch", "run", "estimation", "--realisations",
           str(realisations), "--store", str(store), "--workers", str(workers), "--quiet",
           "--out", str(store.parent / "figs")]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    total = 4 * (1 + 4 * realisations)
    start = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    while True:
        time.sleep(0.2)
        try:
            with sqlite3.connect(store, timeout=5) as db:
                n = db.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
        except sqlite3.OperationalError:
            n = 0
        if n >= total // 2:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = time.perf_counter() - start
    with sqlite3.connect(store) as db:
        kept = db.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
        ok = db.execute("PRAGMA integrity_check").fetchone()[0]
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return {"killed_after": before, "kept": kept, "integrity": ok, "resume": time.perf_counter() - start,
            "total": total}


def study_in(root, realisations):
    """The study on 2 processes with the package in ``root``, in a fresh interpreter: (wall [s], estimates,
    median solve time of an estimate [s], {(set, noise std, realisation): estimate})."""
    code = ("import inspect, json, time, statistics; from pyrobocop.examples import cartpole_softwalls_study as mc; "
            "kw = {'quiet': True} if 'quiet' in inspect.signature(mc.estimation_study).parameters else {}; "
            f"t = time.perf_counter(); s = mc.estimation_study({realisations}, workers=2, **kw); "
            "w = time.perf_counter() - t; rows = s.records + s.noise_free; "
            "print(json.dumps([w, len(rows), statistics.median(r.wall_s for r in rows), "
            "[[r.set_index, r.noise_std, r.realisation, list(r.estimate)] for r in rows]]))")
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(root)},
                         capture_output=True, text=True, check=True, cwd=root)
    wall, n, median, rows = json.loads(out.stdout.splitlines()[-1])
    return float(wall), int(n), float(median), {(i, s, r): np.array(e) for i, s, r, e in rows}


def side_by_side(olds, realisations, repeats):
    """This version and each old one alternated ``repeats`` times: medians of (wall, estimates, median estimate),
    and each version's estimates."""
    runs = {"this version": []} | {label: [] for label in olds}
    for _ in range(repeats):
        runs["this version"].append(study_in(ROOT, realisations))
        for label, root in olds.items():
            runs[label].append(study_in(root, realisations))
    return {label: (*(statistics.median(v[k] for v in rows) for k in range(3)), rows[0][3])
            for label, rows in runs.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--realisations", type=int, default=50)
    parser.add_argument("--old", action="append", default=[], metavar="LABEL=DIR",
                        help="a checkout of an earlier version of the package (repeatable)")
    parser.add_argument("--old-realisations", type=int, default=5, help="the fraction run side by side")
    parser.add_argument("--repeats", type=int, default=3, help="alternations of the side-by-side runs")
    parser.add_argument("--skip", default="", help="comma list of parts to skip: inprocess,1,2,dask,kill,old")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    skip = set(filter(None, args.skip.split(",")))
    r = args.realisations
    n = 4 * (1 + 4 * r)
    tmp = Path(tempfile.mkdtemp(prefix="bench-batch-"))
    lines = [f"Produced by `python bench/bench_batch.py {' '.join(sys.argv[1:])}`.", "",
             (f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, CasADi "
              f"{casadi.__version__}; OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}; load average at "
              f"start {os.getloadavg()[0]:.1f} (shared machine, other jobs running)."), "",
             f"Study: 4 sets x 4 noise levels x {r} realisations + 4 noise-free = {n} estimates, T = 200.", "",
             "| run | wall [s] | per estimate [s] (wall x workers / n) | median task [s] | median solve [s] "
             "| sum of tasks [s] | runner + store overhead | speed-up per estimate vs 371 s on 2 processes |",
             "|---|---|---|---|---|---|---|---|"]
    results = {}
    stores = {key: tmp / f"{key}.sqlite" for key in ("inprocess", "1", "2", "dask")}
    configs = [("inprocess", "this process (workers=0)", {"workers": 1}, 1),
               ("1", "1 local worker process", {}, 1),
               ("2", "2 local worker processes", {"workers": 2}, 2)]
    for key, label, kw, w in configs:
        if key in skip:
            continue
        if key == "1":  # estimation_study maps workers=1 to this process; the runner's own 1-process pool:
            from pyrobocop.batch import run_batch

            tasks, identity = mc.study_tasks(r)
            start = time.perf_counter()
            batch = run_batch(tasks, store=stores["1"], workers=1, study=identity, quiet=True)
            res = {"label": label, "wall": time.perf_counter() - start, "rows": list(batch.records)}
        else:
            res = run(label, r, stores[key], **kw)
        results[key] = res
        _row(lines, res, w, n, key == "inprocess")
    if "dask" not in skip:
        import distributed

        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                      host="127.0.0.1") as cluster:
            res = run("2-worker Dask LocalCluster", r, stores["dask"], scheduler=cluster.scheduler_address)
        results["dask"] = res
        _row(lines, res, 2, n, False)
    reference = results.get("2")
    same = []
    for key in ("inprocess", "1", "dask"):
        if key in results and reference is not None:
            same.append(f"{results[key]['label']}: {estimates(stores[key]) == estimates(stores['2'])}")
    lines += ["", "Estimates, iterations and objectives equal to the 2-process run's, bit for bit: "
              + ("; ".join(same) or "-") + "."]
    if "kill" not in skip:
        k = kill_and_resume(r, tmp / "killed.sqlite", 2)
        equal = reference is not None and estimates(tmp / "killed.sqlite") == estimates(stores["2"])
        lines += ["", (f"Kill and resume (`pyrobocop batch run estimation --workers 2`): SIGKILL after "
                       f"{k['killed_after']:.1f} s with {k['kept']} of {k['total']} estimates in the store "
                       f"(integrity check: {k['integrity']}); resumed and finished in {k['resume']:.1f} s "
                       f"(including the CLI's start-up and the figure); estimates equal to the uninterrupted "
                       f"2-process run: {equal}.")]
    if "old" not in skip and args.old:
        olds = dict(item.split("=", 1) for item in args.old)
        rows = side_by_side({k: Path(v) for k, v in olds.items()}, args.old_realisations, args.repeats)
        w, m, med, ours = rows["this version"]
        lines += ["", (f"Side by side on a fraction: N = {args.old_realisations} ({m} estimates), 2 processes each, "
                       f"alternated {args.repeats} times, medians (load average now {os.getloadavg()[0]:.1f})."), "",
                  "| version | wall [s] | per estimate [s] (wall x 2 / n) | median estimate [s] | this version's "
                  "speed-up: per estimate | median estimate | max / median rel. difference of the estimates from "
                  "this version's |", "|---|---|---|---|---|---|---|"]
        for label, (wall, count, median, theirs) in rows.items():
            diff = [np.max(np.abs(ours[k] - theirs[k]) / np.abs(theirs[k])) for k in theirs]
            lines.append(f"| {label} | {wall:.1f} | {2 * wall / count:.3f} | {median:.3f} | "
                         f"{(2 * wall / count) / (2 * w / m):.1f}x | {median / med:.1f}x | "
                         f"{max(diff):.1e} / {statistics.median(diff):.1e} |")
    text = "\n".join(lines)
    print(text)  # noqa: T201 - a benchmark script reports on stdout
    if args.out:
        args.out.write_text(text + "\n")


def _row(lines, res, workers, n, exact_overhead):
    rows = res["rows"]
    task_sum = sum(r.wall_s for r in rows)
    solve = statistics.median(r.values["solve_wall_s"] for r in rows)
    if exact_overhead:
        overhead = f"{res['wall'] - task_sum:.2f} s = {100 * (res['wall'] - task_sum) / res['wall']:.2f} %"
    else:
        overhead = f"utilisation {100 * task_sum / (workers * res['wall']):.1f} %"
    per = workers * res["wall"] / n
    lines.append(f"| {res['label']} | {res['wall']:.1f} | {per:.3f} | "
                 f"{statistics.median(r.wall_s for r in rows):.3f} | {solve:.3f} | {task_sum:.1f} | {overhead} | "
                 f"{2 * BASELINE_S / 804 / per:.1f}x |")


if __name__ == "__main__":
    main()
