"""Starting-guess strategies on the bundled examples with the class guesses replaced (docs/guesses.md).

    OMP_NUM_THREADS=1 python bench/bench_guesses.py --raw /tmp/guesses.jsonl     # run every example (coarse grids)
    python bench/bench_guesses.py --report --raw /tmp/guesses.jsonl               # the tables from saved runs

For every example solved by one ``solve`` call (its ``coarse`` grid, its scheme, options and reformulation), the
class's ``initialpoint`` is replaced by zeros and by the bounds' midpoints (``search.guesses.replaced_guess``) and
each strategy of ``search.guesses.GUESSES`` is run: ``class`` is today's ``pyrobocop.solve`` (the default), the
others start from the line to the final bounds, the rollout, the coarse-to-fine continuation. ``auto`` is the chain
``solve_guessed`` runs (class, then rollout, then continuation until one succeeds), computed from those rows: its
iterations are the sum over the attempts it makes. The class's own guess with the default is the first column; a
cell shows the objective when it differs from that column's (another local optimum).
Each example runs in a fresh process (a solve longer than ``--timeout`` seconds ends that example's process).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
SKIPPED = ("pushing_goal_0_0_pi",)  # the same problem as pushing
SOURCES = ("zeros", "midpoints")
CHAIN = ("class", "linear", "rollout", "continuation")


def examples() -> list[str]:
    from pyrobocop.examples.registry import all_examples

    return [n for n, ex in all_examples().items() if ex.run is None and n not in SKIPPED and not ex.unavailable()]


def worker(name: str) -> None:
    from pyrobocop.examples.registry import get_example
    from pyrobocop.search.guesses import GUESSES, replaced_guess, solve_from

    ex = get_example(name)
    runs = [("own", "class")] + [(s, g) for s in SOURCES for g in GUESSES]
    for source, guess in runs:
        problem = ex.factory(**ex.coarse)
        if source != "own":
            problem = replaced_guess(problem, source)
        start = time.perf_counter()
        try:
            sol = solve_from(problem, guess, ex.scheme, ipopt_options=dict(ex.ipopt_options), **ex.solve_kwargs)
            row = {"success": bool(sol.success), "status": sol.status.name, "iterations": int(sol.iterations),
                   "objective": float(sol.objective)}
        except Exception as exc:  # noqa: BLE001 - a strategy that cannot start is a row of the table, not the end of the run
            row = {"success": False, "status": f"{type(exc).__name__}: {str(exc)[:80]}", "iterations": 0,
                   "objective": None}
        row.update(example=name, source=source, guess=guess, wall_s=time.perf_counter() - start)
        print(json.dumps(row), flush=True)


def run(raw: Path, timeout: float, only: list[str] | None) -> None:
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MPLBACKEND": "Agg",
           "PYTHONPATH": str(ROOT)}
    for name in only or examples():
        try:
            out = subprocess.run([sys.executable, __file__, "--worker", name], capture_output=True, text=True,
                                 cwd=ROOT, env=env, timeout=timeout, check=False).stdout
        except subprocess.TimeoutExpired as exc:
            out = (exc.stdout or b"").decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
            out += json.dumps({"example": name, "timeout": timeout}) + "\n"
        with raw.open("a") as handle:
            handle.write("".join(line + "\n" for line in out.splitlines() if line.startswith("{")))


def report(raw: Path) -> str:
    rows = [json.loads(line) for line in raw.read_text().splitlines() if line.strip()]
    by = {(r["example"], r.get("source"), r.get("guess")): r for r in rows if "guess" in r}
    timed_out = {r["example"] for r in rows if "timeout" in r}
    names = list(dict.fromkeys(r["example"] for r in rows))

    def cell(r, name=None):
        if r is None:
            return "timeout"
        if not r["success"]:
            return f"✗ ({r['status'][:24]})"
        ref = by.get((name, "own", "class"))
        other = ref is not None and ref["success"] and r["objective"] is not None and \
            abs(r["objective"] - ref["objective"]) > 1e-4 * (1 + abs(ref["objective"]))
        return f"{r['iterations']}" + (f" (J = {r['objective']:.5g})" if other else "")

    def chain(name, source):
        total = 0
        for g in CHAIN:
            r = by.get((name, source, g))
            if r is None:
                return None
            total += r["iterations"]
            if r["success"]:
                return {"success": True, "iterations": total, "guess": g}
        return {"success": False, "iterations": total, "guess": "-"}

    lines = []
    for source in SOURCES:
        lines += [f"### class guesses replaced by {source}", "",
                  "| example | own guess, default | class (default) | linear | rollout | continuation | auto (chain) |",
                  "|---|---|---|---|---|---|---|"]
        for name in names:
            own = cell(by.get((name, "own", "class")))
            cells = [cell(by.get((name, source, g)), name) for g in ("class", "linear", "rollout", "continuation")]
            c = chain(name, source)
            auto = "timeout" if c is None else (f"{c['iterations']} ({c['guess']})" if c["success"] else "✗")
            mark = " (timeout)" if name in timed_out else ""
            lines.append(f"| {name}{mark} | {own} | " + " | ".join(cells) + f" | {auto} |")
        ok = {g: sum(bool(by.get((n, source, g), {}).get("success")) for n in names)
              for g in ("class", "linear", "rollout", "continuation")}
        some = sum(any(by.get((n, source, g), {}).get("success") for g in ok) for n in names)
        auto_ok = sum(bool((chain(n, source) or {}).get("success")) for n in names)
        lines += ["", f"solved ({len(names)} examples): " + ", ".join(f"{g} {k}" for g, k in ok.items())
                  + f", auto {auto_ok}; by some strategy {some}", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--worker")
    parser.add_argument("--raw", type=Path, default=Path("/tmp/guesses.jsonl"))
    parser.add_argument("--report", action="store_true")
    parser.add_argument("--timeout", type=float, default=300.0)
    parser.add_argument("--examples", nargs="*")
    args = parser.parse_args()
    if args.worker:
        worker(args.worker)
        return
    if not args.report:
        run(args.raw, args.timeout, args.examples)
    print(f"{platform.processor() or platform.machine()}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
          f"load {os.getloadavg()[0]:.1f}\n")
    print(report(args.raw))


if __name__ == "__main__":
    main()
