"""The homotopy's warm stages: the options they pass (MUMPS' scaling off) and the stick-slip block's fixed grid,
whose warm stages stalled in MUMPS with the automatic scaling (BENCHMARKS.md §18), solved without a stall."""

from __future__ import annotations

from typing import Any

import pyrobocop as P
from pyrobocop import pipeline
from pyrobocop.complementarity.options import HOMOTOPY_WARM_OPTIONS, SOLVE_OPTIONS, WARM_OPTIONS
from pyrobocop.nlp.ipopt import IpoptSolver

#: p' = v, v' = a - mu g sign(v) with a = 0.5, mu g = 1, v(0) = 2 on [0, 6]: the block slides to p = 4 at t = 4 and
#: sticks there (a sliding mode on v = 0), so p(6) = 4 exactly.
BLOCK = P.FilippovSystem(modes=lambda x, u: [[x[1], -0.5 + 0 * x[0]], [x[1], 1.5 + 0 * x[0]]],
                         switching=lambda x: [x[1]], n_x=2, signs=[[1], [-1]])


def block_fixed(N: int) -> P.FilippovProblem:
    return P.FilippovProblem(BLOCK, x0=[0.0, 2.0], horizon=6.0, elements=N)


def run_recording(homotopy: P.Homotopy, N: int, user: dict[str, Any] | None = None):
    """``homotopy.run`` on the block with real IPOPT solvers, recording each solver's merged options (as ``solve``
    merges them: a strategy's defaults < the user's ``ipopt_options`` < a strategy's overrides)."""
    built = pipeline.build(block_fixed(N), P.Radau(3), complementarity=homotopy)
    made: list[dict[str, Any]] = []

    def make_solver(overrides=None, defaults=None, **kwargs) -> IpoptSolver:
        solver = IpoptSolver(built.nlp, {**(defaults or {}), **(user or {}), **(overrides or {})}, **kwargs)
        made.append(solver.options)
        return solver

    results, _ = built.strategy.run(built.nlp, make_solver, tol=1e-8)
    return results, made


def test_the_warm_stages_pass_the_documented_options_and_the_cold_ones_keep_ipopts():
    results, made = run_recording(P.Homotopy(), 16)
    assert all(r.status.success for r in results)
    cold, warm = made[0], made[1]
    assert dict(HOMOTOPY_WARM_OPTIONS) == {**WARM_OPTIONS, "mumps_scaling": 0}
    assert all(warm[k] == v for k, v in HOMOTOPY_WARM_OPTIONS.items())
    assert all(cold[k] == v for k, v in SOLVE_OPTIONS.items())
    assert "mumps_scaling" not in cold and "warm_start_init_point" not in cold
    # a homotopy's warm_options and then the user's ipopt_options override the default set
    _, made = run_recording(P.Homotopy(warm_options={"mumps_scaling": 77, "mu_init": 1e-5}), 16)
    assert made[1]["mumps_scaling"] == 77 and made[1]["mu_init"] == 1e-5 and made[1]["warm_start_bound_push"] == 1e-9
    _, made = run_recording(P.Homotopy(warm_options={"mumps_scaling": 77}), 16, user={"mumps_scaling": 8})
    assert made[0]["mumps_scaling"] == 8 and made[1]["mumps_scaling"] == 8
    # FESD's homotopy (primal-only warm starts) merges its own warm options over the same set, MUMPS' scaling on
    from pyrobocop.complementarity import fesd_default

    _, made = run_recording(fesd_default(), 16)
    assert made[1]["mumps_scaling"] == 77 and made[1]["warm_start_init_point"] == "no" and made[1]["mu_init"] == 0.1


def check_block(sol: P.Solution, error: float) -> None:
    """Solved, p(6) within ``error`` of the exact 4, no stage stalled, and no warm stage failed before the last: each
    of those deltas was solved once (a failed warm stage is retried cold at the same delta, a second solve of it;
    the last delta may have two, its stage and the polish)."""
    assert sol.success, sol.status
    assert abs(sol.x[-1, 0] - 4.0) <= error, abs(sol.x[-1, 0] - 4.0)
    assert "homotopy_stalls" not in sol.report
    solves_of: dict[float, set[float]] = {}
    for delta, solve in zip(sol.stats.history["delta"], sol.stats.history["solve"], strict=True):
        solves_of.setdefault(float(delta), set()).add(float(solve))
    last = min(solves_of)
    assert len(solves_of) >= 2 and len(solves_of[last]) <= 2, solves_of
    assert all(len(solves) == 1 for delta, solves in solves_of.items() if delta != last), solves_of


def test_the_block_on_256_elements_solves_every_warm_stage_at_once():
    """N = 256, where with MUMPS' automatic scaling two warm stages ended in a failed restoration (one iteration of
    1.5-6 s) and were retried cold (BENCHMARKS.md §18): now each delta is one converged warm solve. The fixed grid
    is first order: 4.6e-6 at this N."""
    check_block(P.solve(block_fixed(256), P.Radau(3), complementarity=P.Homotopy(), complementarity_tol=1e-8), 1e-5)


def test_the_block_on_512_elements_solves_to_1e6_of_the_exact_solution_without_a_stall():
    """N = 512 (15,000 variables), where with MUMPS' automatic scaling the first iteration of the warm delta = 1e-4
    stage took 65-124 s, the guard stopped the stage, and the solve ended COMPLEMENTARITY_VIOLATED (1.3e-8 > 1e-8)
    after a failed polish: now it succeeds, within 1e-6 of p(6) = 4, with no stall and no retried stage."""
    check_block(P.solve(block_fixed(512), P.Radau(3), complementarity_tol=1e-8, complementarity=P.Homotopy()), 1e-6)
