"""The batch runner: outcomes of raising, failing and crashing tasks, the store, resume after SIGKILL, Ctrl-C, Dask."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import pyrobocop
from pyrobocop.batch import CRASHED, ERROR, FAILED, SOLVED, BatchInterrupted, Store, Task, run_batch
from pyrobocop.batch.task import canonical, execute

ROOT = Path(__file__).resolve().parents[1]
LQR = "tests.batch_tasks:lqr"


def lqr_tasks(n=4):
    return [Task.problem(LQR, {"x0": float(x)}, seed=s) for x in range(1, n // 2 + 1) for s in (0, 1)]


def test_raising_failing_and_crashing_tasks_are_recorded_and_the_rest_carry_on():
    tasks = lqr_tasks(4) + [
        Task.call("tests.batch_tasks:raises", {"message": "bad model"}),
        Task.call("tests.batch_tasks:exits", {"code": 3}),
        Task.call("tests.batch_tasks:segfaults"),
        Task.example("pendulum", {"T": 20}, ipopt_options={"max_iter": 2}),
    ]
    result = run_batch(tasks, workers=2, quiet=True)
    status = [r.status for r in result]
    assert status == [SOLVED] * 4 + [ERROR, CRASHED, CRASHED, FAILED]
    assert "RuntimeError: bad model" in result.records[4].error
    assert "exited with code 3" in result.records[5].error
    assert "SIGSEGV" in result.records[6].error
    assert result.records[7].solver_status == "MAXIMUM_ITERATIONS_EXCEEDED"
    assert (result.count(SOLVED), result.count(FAILED), result.count(ERROR), result.count(CRASHED)) == (4, 1, 1, 2)
    assert "4 solved, 1 failed, 1 error, 2 crashed" in result.summary()
    # the solved ones are the same optima as solving here (the LQR's value is x0' P x0 for the Riccati P)
    for task, record in zip(tasks[:4], result.records[:4], strict=True):
        here = pyrobocop.solve(
            __import__("tests.batch_tasks", fromlist=["lqr"]).lqr(**task.args, seed=task.seed))
        assert record.objective == pytest.approx(here.objective, rel=1e-12)
        np.testing.assert_allclose(record.arrays["x"], here.x, rtol=1e-12, atol=1e-14)


def test_keys_hash_the_inputs_and_duplicates_are_refused():
    a, b = Task.problem(LQR, {"x0": 1.0}, seed=0), Task.problem(LQR, {"x0": 1.0}, seed=0)
    assert a.key == b.key and a.key != Task.problem(LQR, {"x0": 1.0}, seed=1).key
    assert a.key != Task.problem(LQR, {"x0": 1.0}, seed=0, scheme=pyrobocop.Radau(3)).key
    from tests.batch_tasks import lqr

    assert Task.problem(lqr, {"x0": 1.0}, seed=0).key == a.key  # the callable or its import path: same task
    # the same key in another process (hash of the inputs, not of object ids)
    code = ("from pyrobocop.batch import Task; "
            "print(Task.problem('tests.batch_tasks:lqr', {'x0': 1.0}, seed=0).key)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert out.stdout.strip() == a.key
    with pytest.raises(ValueError, match="same inputs"):
        run_batch([a, b], workers=0)
    with pytest.raises(TypeError, match="seed must be an integer"):
        Task.problem(LQR, seed=1.5)
    with pytest.raises(KeyError, match="unknown example 'pendulm'"):
        Task.example("pendulm")
    with pytest.raises(ValueError, match="workers must be an integer >= 0"):
        run_batch([a], workers=-1)
    with pytest.raises(TypeError, match="cannot identify"):
        canonical(i for i in range(2))  # a generator: not data, cannot be pickled
    assert canonical(np.arange(2.0)) == {"__array__": "<f8", "shape": [2], "data": [0.0, 1.0]}


def test_store_resume_skips_finished_tasks_and_matches_an_uninterrupted_run(tmp_path):
    tasks = lqr_tasks(6) + [Task.call("tests.batch_tasks:raises")]
    full = run_batch(tasks, store=tmp_path / "full.sqlite", workers=2, quiet=True)
    part = run_batch(tasks[:3], store=tmp_path / "resumed.sqlite", workers=2, quiet=True)
    assert part.ran == 3
    resumed = run_batch(tasks, store=tmp_path / "resumed.sqlite", workers=2, quiet=True)
    assert resumed.ran == 4 and [r.stored for r in resumed] == [True] * 3 + [False] * 4
    for a, b in zip(full, resumed, strict=True):
        assert (a.key, a.status, a.iterations) == (b.key, b.status, b.iterations)
        np.testing.assert_array_equal(a.objective, b.objective)  # nan for the raising task
        assert a.arrays.keys() == b.arrays.keys()
        for k in a.arrays:
            np.testing.assert_array_equal(a.arrays[k], b.arrays[k])
    again = run_batch(tasks, store=tmp_path / "resumed.sqlite", workers=2, quiet=True)
    assert again.ran == 0 and again.records[-1].status == ERROR
    retried = run_batch(tasks, store=tmp_path / "resumed.sqlite", workers=2, quiet=True, retry_failed=True)
    assert retried.ran == 1 and retried.records[-1].status == ERROR and not retried.records[-1].stored
    table = retried.table()
    rows = table.to_dict("records") if hasattr(table, "to_dict") else table
    assert len(rows) == 7 and rows[0]["status"] == SOLVED and rows[0]["objective"] == full.records[0].objective


def test_a_store_of_another_study_is_refused_and_bad_files_are_named(tmp_path):
    run_batch(lqr_tasks(2), store=tmp_path / "s.sqlite", study={"study": "a"}, workers=0, quiet=True)
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match="holds another study"):
        run_batch(lqr_tasks(2), store=tmp_path / "s.sqlite", study={"study": "b"}, workers=0, quiet=True)
    (tmp_path / "junk.sqlite").write_bytes(b"not a database at all" * 100)
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match="not a pyrobocop study store"):
        Store(tmp_path / "junk.sqlite")


def test_warnings_from_workers_name_their_task(caplog):
    record = execute(Task.problem("tests.batch_tasks:warns", {"text": "stiff data"}, label="my task"))
    assert record.status == SOLVED
    assert record.warnings == ("my task: RuntimeWarning: stiff data",)
    with caplog.at_level("WARNING", logger="pyrobocop"):
        run_batch([Task.problem("tests.batch_tasks:warns", {"text": "in a worker"}, label="task 7")], workers=1,
                  quiet=True)
    assert "task 7: RuntimeWarning: in a worker" in caplog.text


def _study_script(store: Path, n: int, pause: float) -> list[str]:
    code = (f"from pyrobocop.batch import Task, run_batch\n"
            f"tasks = [Task.problem('tests.batch_tasks:slow_lqr', {{'x0': 1.0 + i, 'pause': {pause}}}) "
            f"for i in range({n})]\n"
            f"run_batch(tasks, store={str(store)!r}, workers=2, quiet=True)\n")
    return [sys.executable, "-c", code]


def _rows(store: Path) -> int:
    if not store.exists():
        return 0
    try:
        with sqlite3.connect(store, timeout=5) as db:
            return db.execute("SELECT COUNT(*) FROM tasks").fetchone()[0]
    except sqlite3.OperationalError:  # the table is not created yet
        return 0


def _wait_rows(store: Path, n: int, proc: subprocess.Popen, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while _rows(store) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the study did not progress"
        time.sleep(0.05)


def test_sigkill_of_a_running_study_loses_only_tasks_in_flight_and_resume_completes_it(tmp_path):
    psutil = pytest.importorskip("psutil")
    store, n = tmp_path / "killed.sqlite", 12
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(_study_script(store, n, 0.25), cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    _wait_rows(store, 4, proc)
    workers = psutil.Process(proc.pid).children(recursive=True)
    proc.kill()  # SIGKILL: no clean-up at all
    proc.wait(10)
    assert len(workers) == 2 and not psutil.wait_procs(workers, timeout=10)[1]  # the orphans end themselves
    with sqlite3.connect(store) as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    kept = _rows(store)
    assert 4 <= kept < n
    from tests.batch_tasks import slow_lqr  # noqa: F401 - the tasks import it by name

    tasks = [Task.problem("tests.batch_tasks:slow_lqr", {"x0": 1.0 + i, "pause": 0.25}) for i in range(n)]
    resumed = run_batch(tasks, store=store, workers=2, quiet=True)
    assert resumed.ran == n - kept and resumed.count(SOLVED) == n
    fresh = run_batch(tasks, store=tmp_path / "fresh.sqlite", workers=2, quiet=True)
    assert [r.objective for r in resumed] == [r.objective for r in fresh]
    for a, b in zip(resumed, fresh, strict=True):
        np.testing.assert_array_equal(a.arrays["u"], b.arrays["u"])


def test_ctrl_c_stops_the_command_cleanly_and_says_how_to_resume(tmp_path):
    psutil = pytest.importorskip("psutil")
    store = tmp_path / "int.sqlite"
    cmd = [sys.executable, "-m", "pyrobocop.cli.main", "batch", "run", "tests.batch_tasks:slow_lqr",
           "--arg", "x0=1,2,3,4,5,6,7,8,9,10", "--arg", "pause=0.4", "--store", str(store), "--workers", "2"]
    proc = subprocess.Popen(cmd, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    _wait_rows(store, 2, proc)
    workers = psutil.Process(proc.pid).children(recursive=True)
    assert len(workers) == 2
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, (out, err)
    assert "tasks finished in" in out and "resume with: pyrobocop batch run tests.batch_tasks:slow_lqr" in out
    assert "Traceback" not in err
    gone, alive = psutil.wait_procs(workers, timeout=5)
    assert not alive
    done = _rows(store)
    assert 2 <= done < 10
    rerun = subprocess.run(cmd + ["--quiet"], cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                           capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"{10 - done} ran" in rerun.stdout and _rows(store) == 10


def test_interrupt_in_the_api_raises_batch_interrupted(tmp_path, monkeypatch):
    from pyrobocop.batch import runner

    calls = []

    def interrupted(tasks, indices, on_done):
        on_done(indices[0], execute(tasks[indices[0]]))
        calls.append(1)
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "run_in_process", interrupted)
    with pytest.raises(BatchInterrupted, match=r"interrupted: 1 of 2 tasks finished in .*s\.sqlite") as info:
        run_batch(lqr_tasks(2), store=tmp_path / "s.sqlite", workers=0, quiet=True)
    assert info.value.done == 1 and isinstance(info.value, KeyboardInterrupt)
    assert _rows(tmp_path / "s.sqlite") == 1


def test_dask_without_distributed_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match=r"pip install 'pyrobocop\[dask\]'"):
        run_batch(lqr_tasks(2), scheduler="tcp://127.0.0.1:1")


@pytest.mark.slow
def test_a_study_on_a_two_worker_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    tasks = lqr_tasks(4) + [Task.call("tests.batch_tasks:raises")]
    local = run_batch(tasks, workers=2, quiet=True)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  host="127.0.0.1") as cluster:
        remote = run_batch(tasks, scheduler=cluster.scheduler_address, store=tmp_path / "dask.sqlite", quiet=True)
        assert remote.backend == "dask" and remote.workers == 2
        assert [r.status for r in remote] == [SOLVED] * 4 + [ERROR]
        assert [r.objective for r in remote.records[:4]] == [r.objective for r in local.records[:4]]
        again = run_batch(tasks, scheduler=cluster.scheduler_address, store=tmp_path / "dask.sqlite", quiet=True)
        assert again.ran == 0
        crashed = run_batch([Task.call("tests.batch_tasks:exits")], scheduler=cluster.scheduler_address,
                            quiet=True)
        assert crashed.records[0].status == CRASHED
        # the command line's --scheduler
        from pyrobocop.cli.main import main

        assert main(["batch", "run", LQR, "--arg", "x0=1.0,2.0", "--scheduler", cluster.scheduler_address,
                     "--store", str(tmp_path / "cli.sqlite"), "--quiet"]) == 0
        here = run_batch([Task.problem(LQR, {"x0": x}) for x in (1.0, 2.0)], workers=0, quiet=True)
        with Store(tmp_path / "cli.sqlite") as store:
            assert sorted(r.objective for r in store.records()) == sorted(r.objective for r in here)
        # the estimation study: each Dask worker compiles a set once (worker_cache) and re-solves it per draw
        from pyrobocop.examples import cartpole_softwalls_study as mc

        kw = {"n_sets": 1, "T": 50, "quiet": True}
        on_dask = mc.estimation_study(3, (1e-3,), scheduler=cluster.scheduler_address, **kw)
        in_process = mc.estimation_study(3, (1e-3,), workers=1, **kw)
        assert [r.estimate for r in on_dask.records] == [r.estimate for r in in_process.records]


def test_a_store_that_is_a_link_is_refused(tmp_path):
    (tmp_path / "real.sqlite").write_bytes(b"")
    (tmp_path / "link.sqlite").symlink_to(tmp_path / "real.sqlite")
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match="symbolic link"):
        Store(tmp_path / "link.sqlite")


def test_progress_bar_and_log_lines(capsys, caplog, monkeypatch):
    from pyrobocop.batch.progress import Progress
    from pyrobocop.batch.store import TaskRecord

    monkeypatch.setitem(sys.modules, "tqdm", None)  # our own bar (tqdm draws its own when installed)
    ok = TaskRecord("k1", "task a", {}, SOLVED, "SOLVE_SUCCEEDED", 1.5, 7, 0.1, "")
    bad = TaskRecord("k2", "task b", {}, CRASHED, "", float("nan"), 0, 0.0, "worker process killed by SIGSEGV")
    bar = Progress(4, 1, bar=True)
    bar.update(ok)
    bar.update(bad)
    bar.close()
    err = capsys.readouterr().err
    assert "\r[" in err and "3/4 done, 1 failed, 1 remaining, ETA" in err
    with caplog.at_level("INFO", logger="pyrobocop.batch"):
        lines = Progress(2, 0, bar=False)
        lines.update(ok)
        lines.update(bad)
    assert "[1/2] task a: objective 1.5, 7 iterations" in caplog.text
    assert "[2/2] task b: crashed: worker process killed by SIGSEGV" in caplog.text
    with caplog.at_level("INFO", logger="pyrobocop.batch"):
        caplog.clear()
        Progress(2, 0, quiet=True).update(ok)
    # quiet: no bar and no per-task line, but the study says it started (and beats, tests/test_batch_progress.py)
    assert [r.getMessage() for r in caplog.records] == ["running 2 task(s)"]
