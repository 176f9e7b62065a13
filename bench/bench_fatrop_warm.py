"""The homotopy's warm stages under FATROP: the old warm ``mu_init`` (IPOPT's 1e-6) against the candidates and the
new default (``Fatrop.warm_stage_options``: 1e-4, bound pushes 1e-9 kept), the default with FATROP's own bound
pushes, and IPOPT on the same problems.

    PYTHONPATH=. python bench/bench_fatrop_warm.py [--repeat 3] [--examples 1 3 4] [--T 100 1000] [--out FILE]

VBP examples (Radau-1, the default ``Homotopy()``), one fresh compiled problem per run: the wall time of the first
solve (it builds the solvers) and of the second (the same solve again, the solvers built), the iterations of each
solve, the failed warm stages retried cold and the polishes (counted from the homotopy's log), the objective (and
its difference from IPOPT's) and the complementarity residual. The variants alternate within each round (old,
candidates, default, IPOPT, ...); medians over the rounds. The FATROP options each variant's warm stage was built
with are printed once, which shows that "old" is the previous default exactly. Markdown to stdout (and ``--out``).
"""

from __future__ import annotations

import argparse
import logging
import os
import platform
import statistics
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

import pyrobocop as P  # noqa: E402
from pyrobocop.examples.vbp import VBPExample  # noqa: E402
from pyrobocop.nlp.fatrop import WARM_STAGE_MU_INIT, FatropSolver  # noqa: E402

# ruff: noqa: T201 - a benchmark script reports on stdout

#: name -> (solver, the homotopy's warm_options); "old" is the warm mu_init FATROP got before (IPOPT's warm 1e-6)
VARIANTS: dict[str, tuple[P.Fatrop | None, dict | None]] = {
    "FATROP old (mu_init 1e-6)": (P.Fatrop(), {"mu_init": 1e-6}),
    "FATROP mu_init 1e-5": (P.Fatrop(), {"mu_init": 1e-5}),
    "FATROP mu_init 1e-3": (P.Fatrop(), {"mu_init": 1e-3}),
    f"FATROP default ({WARM_STAGE_MU_INIT:g})": (P.Fatrop(), None),
    "IPOPT default": (None, None),
    # the bound pushes: FATROP's own (1e-2) instead of the warm 1e-9 the default keeps
    "FATROP 1e-4, bound push 1e-2": (P.Fatrop(), {"warm_start_bound_push": 1e-2, "warm_start_bound_frac": 1e-2}),
}
OLD, NEW, IPOPT = list(VARIANTS)[0], list(VARIANTS)[3], list(VARIANTS)[4]


class Count(logging.Handler):
    """Counts the homotopy's cold retries of failed warm stages and its polishes (its log lines)."""

    def __init__(self) -> None:
        super().__init__(logging.DEBUG)
        self.retries = self.polishes = 0

    def emit(self, record: logging.LogRecord) -> None:
        message = record.getMessage()
        self.retries += "retrying it cold" in message
        self.polishes += message.startswith("homotopy polish")


def run(number: int, T: int, name: str) -> dict:
    solver, warm = VARIANTS[name]
    compiled = P.compile(VBPExample(number, T=T), P.Radau(1), complementarity=P.Homotopy(warm_options=warm),
                         solver=solver)
    walls, solutions = [], []
    logger = logging.getLogger("pyrobocop.complementarity.homotopy")
    logger.setLevel(logging.DEBUG)  # the stage lines are INFO (or lower): counted here, not printed
    logger.propagate = False
    for _ in range(2):
        count = Count()
        logger.addHandler(count)
        t = time.perf_counter()
        solutions.append(compiled.solve())
        walls.append(time.perf_counter() - t)
        logger.removeHandler(count)
    s = solutions[1]
    history = s.stats.history
    stages = [int(np.sum(history["solve"] == k)) - 1 for k in np.unique(history["solve"])]  # iterations per solve
    warm_options = [dict(v.fatrop_options) for v, _ in compiled._solvers.values()
                    if isinstance(v, FatropSolver) and "mu_init" in v.fatrop_options]
    return {"first_s": walls[0], "second_s": walls[1], "iterations": s.iterations, "stages": stages,
            "retried": count.retries, "polished": count.polishes, "objective": s.objective,
            "residual": s.complementarity_residual,
            "status": s.status.name, "same": solutions[0].iterations == s.iterations, "warm_options": warm_options}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--examples", type=int, nargs="+", default=[1, 3, 4])
    parser.add_argument("--T", type=int, nargs="+", default=[100, 1000])
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    load_before = os.getloadavg()
    lines = [f"{platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, CasADi {ca.__version__}; load before "
             f"{load_before[0]:.2f} {load_before[1]:.2f}; medians of {args.repeat} runs, variants alternating", ""]
    rows: dict[tuple[int, int, str], list[dict]] = {}
    for _ in range(args.repeat):
        for number in args.examples:
            for T in args.T:
                for name in VARIANTS:
                    rows.setdefault((number, T, name), []).append(run(number, T, name))
                    print(".", end="", flush=True)
    print()
    lines += ["| example | T | variant | iterations (per solve) | cold retries | polish | first solve s | "
              "second solve s | second vs old | second vs IPOPT | objective | rel. to IPOPT | residual | status |",
              "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    options_lines = []
    for number in args.examples:
        for T in args.T:
            med = {name: {k: statistics.median(r[k] for r in rows[(number, T, name)])
                          for k in ("first_s", "second_s")} for name in VARIANTS}
            ipopt_objective = rows[(number, T, IPOPT)][0]["objective"]
            for name in VARIANTS:
                r = rows[(number, T, name)][-1]  # iterations, objective, residual: the same in every run
                if not all(x["iterations"] == r["iterations"] and x["same"] for x in rows[(number, T, name)]):
                    options_lines.append(f"* VBP-{number}, T = {T}, {name}: the iterations differ between runs")
                lines.append(
                    f"| VBP-{number} | {T} | {name} | {r['iterations']} ({', '.join(map(str, r['stages']))}) | "
                    f"{r['retried']} | {r['polished']} | {med[name]['first_s']:.3f} | {med[name]['second_s']:.3f} | "
                    f"{med[name]['second_s'] / med[OLD]['second_s']:.3f} | "
                    f"{med[name]['second_s'] / med[IPOPT]['second_s']:.2f} | {r['objective']:.10g} | "
                    f"{(r['objective'] - ipopt_objective) / abs(ipopt_objective):.1e} | {r['residual']:.2e} | "
                    f"{r['status']} |")
                if number == args.examples[0] and T == args.T[0] and r["warm_options"]:
                    options_lines.append(f"* {name}: FATROP warm stage options {r['warm_options'][0]}")
    load_after = os.getloadavg()
    lines += ["", f"Load after {load_after[0]:.2f} {load_after[1]:.2f}.", "", *options_lines]
    text = "\n".join(lines)
    print(text)
    if args.out is not None:
        args.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
