"""Compiled estimation: one NLP re-solved with other measured data gives what a fresh build gives, in the user's
API and in the Monte Carlo study, whatever a worker ran before; the per-worker cache; bad data for a re-solve."""

from __future__ import annotations

import threading

import numpy as np
import pytest

import pyrobocop
from pyrobocop.batch import Store, run_batch, worker_cache
from pyrobocop.batch.cache import cached_keys, clear_worker_cache
from pyrobocop.estimation import EstimationProblem, Measurements, compile_estimation, estimate
from pyrobocop.examples import cartpole_softwalls_study as mc
from pyrobocop.examples import pendulum_estimation as pe
from pyrobocop.nlp.ipopt import IpoptSolver
from pyrobocop.nlp.solver import _evaluations

OPTIONS = {"tol": 1e-10}


def _noisy(problem: EstimationProblem, std: float, seed: int) -> Measurements:
    m = problem.measurements
    values = m.values + std * np.random.default_rng(seed).normal(size=m.values.shape)
    return Measurements(m.times, values, outputs=m.outputs, names=m.names)


def test_a_compiled_estimate_from_new_data_equals_a_fresh_build_for_those_data():
    base = pe.make_problem(30)
    compiled = compile_estimation(base, pyrobocop.Radau(2), ipopt_options=OPTIONS)
    own = compiled.estimate()
    np.testing.assert_allclose(own.estimate, estimate(base, pyrobocop.Radau(2), ipopt_options=OPTIONS).estimate,
                               rtol=1e-8)
    for seed in (1, 2):
        data = _noisy(base, 0.02, seed)
        again = compiled.estimate(data)
        # the same model object: the same initial point as the compiled problem's
        fresh = estimate(EstimationProblem(base.model, data, base.parameters), pyrobocop.Radau(2),
                         ipopt_options=OPTIONS)
        assert again.success and fresh.success
        np.testing.assert_allclose(again.estimate, fresh.estimate, rtol=1e-8)
        np.testing.assert_allclose(again.nrmse, fresh.nrmse, rtol=1e-6)
        assert not np.allclose(again.estimate, own.estimate, rtol=1e-4)  # the data did change the estimate
        assert again.solution.report["estimate"] == again.named
    assert compiled.compiled.solver_builds == 1  # every estimate re-used the one IPOPT solver


def test_a_compiled_estimation_refuses_data_of_other_times_or_outputs():
    base = pe.make_problem(20)
    compiled = compile_estimation(base)
    m = base.measurements
    with pytest.raises(pyrobocop.ProblemDefinitionError, match="sample times differ"):
        compiled.estimate(Measurements(m.times[:-1], m.values[:-1], outputs=m.outputs))
    with pytest.raises(pyrobocop.ProblemDefinitionError, match="other outputs"):
        compiled.estimate(Measurements(m.times, m.values, outputs=[1]))
    with pytest.raises(TypeError, match="Measurements"):
        compiled.estimate(m.values)
    with pytest.raises(TypeError, match="EstimationProblem"):
        compile_estimation(base.model)


def _values(study: mc.EstimationStudy) -> list[tuple]:
    return [(r.set_index, r.noise_std, r.realisation, r.estimate, r.iterations, r.objective)
            for r in study.noise_free + study.records]


def test_the_study_re_solving_one_compiled_problem_per_set_equals_building_every_estimate():
    kw = {"n_sets": 2, "T": 50, "workers": 1, "quiet": True}
    clear_worker_cache()
    reused = mc.estimation_study(2, (1e-3, 2e-2), **kw)
    assert len(cached_keys()) == 2  # one compiled set per parameter set
    built = mc.estimation_study(2, (1e-3, 2e-2), compiled=False, **kw)
    assert all(r.success for r in reused.records + built.records)
    for a, b in zip(reused.noise_free + reused.records, built.noise_free + built.records, strict=True):
        assert (a.set_index, a.noise_std, a.realisation) == (b.set_index, b.noise_std, b.realisation)
        np.testing.assert_allclose(a.estimate, b.estimate, rtol=1e-8)


def test_an_estimate_does_not_depend_on_what_its_worker_solved_before(tmp_path):
    """The cached compiled problem carries nothing from one re-solve to the next: a task run last in a warm worker
    and first in a fresh one gives the same bits (what makes resumed stores equal to uninterrupted ones)."""
    tasks, identity = mc.study_tasks(2, (1e-3, 2e-2), n_sets=1, T=50)
    clear_worker_cache()
    forward = run_batch(tasks, workers=0, quiet=True, store=tmp_path / "forward.sqlite", study=identity)
    clear_worker_cache()
    backward = run_batch(tasks[::-1], workers=0, quiet=True)
    assert [r.key for r in forward] == [r.key for r in backward][::-1]
    for a, b in zip(forward, reversed(backward.records), strict=True):
        assert (a.values["estimate"], a.iterations, a.objective) == (b.values["estimate"], b.iterations, b.objective)
    # resumed in fresh worker processes from a store holding half of the study
    with Store(tmp_path / "half.sqlite") as half:
        run_batch(tasks[:3], workers=0, quiet=True, store=half, study=identity)
    resumed = run_batch(tasks, workers=2, quiet=True, store=tmp_path / "half.sqlite", study=identity)
    assert resumed.ran == len(tasks) - 3
    assert [(r.values["estimate"], r.objective) for r in resumed] == [(r.values["estimate"], r.objective)
                                                                     for r in forward]


def test_worker_cache_builds_once_per_key_thread_and_capacity():
    clear_worker_cache()
    built = []

    def make(tag):
        built.append(tag)
        return object()

    first = worker_cache("a", lambda: make("a"))
    assert worker_cache("a", lambda: make("again")) is first and built == ["a"]
    with pytest.raises(RuntimeError):
        worker_cache("b", lambda: (_ for _ in ()).throw(RuntimeError("no")))
    assert cached_keys() == ["a"]  # a failed build caches nothing
    other = []
    thread = threading.Thread(target=lambda: other.append(worker_cache("a", lambda: make("thread"))))
    thread.start()
    thread.join()
    assert other[0] is not first and built == ["a", "thread"]  # each thread its own objects
    for k in range(3):
        worker_cache(k, lambda: make("n"), capacity=3)
    assert cached_keys() == [0, 1, 2]  # "a", the least recently used, was dropped
    clear_worker_cache()


def test_store_arrays_round_trip_and_damaged_or_object_arrays_are_refused(tmp_path):
    from pyrobocop.batch.store import _pack, _unpack

    arrays = {"x": np.arange(6.0).reshape(2, 3), "n": np.array([1, 2], dtype=np.int32), "e": np.zeros((0, 4)),
              "s": np.float64(2.5)}
    back = _unpack(_pack(arrays))
    assert list(back) == list(arrays)
    for k, v in arrays.items():
        assert back[k].dtype == np.asarray(v).dtype and back[k].shape == np.shape(v)
        np.testing.assert_array_equal(back[k], v)
    back["x"][0, 0] = 9.0  # writable copies
    import io

    old = io.BytesIO()
    np.savez(old, x=arrays["x"])  # rows written as .npz by earlier versions
    np.testing.assert_array_equal(_unpack(old.getvalue())["x"], arrays["x"])
    with pytest.raises(TypeError, match="numeric or string"):
        _pack({"o": np.array([object()])})
    blob = _pack({"x": arrays["x"]})
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match="damaged"):
        _unpack(blob[:-8])
    forged = blob.replace(b'"<f8"', b'"|O8"')
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match="damaged"):
        _unpack(forged)


def test_a_study_from_records_skips_tasks_that_raised_or_crashed():
    from pyrobocop.batch import ERROR, TaskRecord

    tasks, identity = mc.study_tasks(1, (1e-3,), n_sets=1, T=50)
    rows = list(run_batch(tasks, workers=0, quiet=True))
    crashed = TaskRecord(key="k", label="crashed", inputs={}, status=ERROR, solver_status="", objective=float("nan"),
                         iterations=0, wall_s=0.0, error="boom")
    study = mc.EstimationStudy.from_records(identity, rows + [crashed], wall_s=1.0, workers=1)
    assert len(study.records) == 1 and len(study.noise_free) == 1


def test_the_short_warm_homotopy_finds_the_full_homotopys_estimates():
    """WARM_COMPLEMENTARITY (1e-6 → 1e-8, tol 1e-10) against the study's earlier warm solve (the full homotopy
    1e-2 → 1e-8 at tol 1e-8, built anew): the same optimum, to the earlier solve's own tolerance (measured on the
    full study: 4.4e-5 at most)."""
    from pyrobocop import solve
    from pyrobocop.examples import cartpole_softwalls as cs
    from pyrobocop.examples.lcs_cartpole import observe

    settings = mc.study_tasks(1, n_sets=1, T=50)[0][0].args["settings"]
    s = mc.set_solver(tuple(map(float, mc.sample_parameter_sets(1, 0)[0])), settings)
    iterations = {"now": 0, "before": 0}
    for level, std in enumerate(mc.NOISE_LEVELS):
        observed = observe(s.trajectory, std, np.random.default_rng([3, level]))
        now = mc.warm_estimate(s, observed, settings)
        before = solve(cs.CartPoleSoftWallsEstimation(s.trajectory.times, observed, s.trajectory.u), settings["scheme"],
                       ipopt_options=dict(cs.IPOPT_OPTIONS), initial_guess=s.noise_free)
        assert now.success and before.success
        iterations["now"] += now.iterations
        iterations["before"] += before.iterations
        np.testing.assert_allclose(s.problem.physical(now.p), s.problem.physical(before.p), rtol=2e-4)
    assert iterations["now"] < iterations["before"] / 3  # measured 77 against 357


def test_a_re_used_ipopt_solver_reports_the_evaluation_time_of_its_own_run():
    """CasADi's evaluation timers of a solver add up over its runs; each result counts only its own."""
    compiled = compile_estimation(pe.make_problem(30), pyrobocop.Radau(2), ipopt_options=OPTIONS)
    sols = [compiled.estimate(_noisy(compiled.problem, 0.02, seed)).solution for seed in range(10)]
    for sol in sols:
        assert 0.0 < sol.stats.ipopt_eval_s <= sol.stats.wall_solve_s and sol.stats.ipopt_internal_s > 0.0
    # exactly, on one solver run five times: its runs' evaluation times add up to its timers' totals (a result
    # reporting the sum over the runs before would add up to far more)
    solver = IpoptSolver(pyrobocop.compile(pe.make_problem(30), pyrobocop.Radau(2)).nlp, OPTIONS)
    runs = [solver.solve() for _ in range(5)]
    assert all(0.0 < r.eval_s <= r.wall_s for r in runs)
    assert sum(r.eval_s for r in runs) == pytest.approx(_evaluations(runs[-1].stats), rel=1e-9)
