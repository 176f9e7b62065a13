"""The batch runner under adverse inputs: results the store cannot hold, tasks that never return, task keys across
processes, files that are not stores, damaged rows, and a user's own factory module imported from where the
command runs."""

from __future__ import annotations

import io
import os
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import pyrobocop
from pyrobocop.batch import ERROR, SOLVED, TIMEOUT, Store, Task, run_batch
from pyrobocop.batch.store import APPLICATION_ID
from pyrobocop.batch.task import canonical, execute
from pyrobocop.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
LQR = "tests.batch_tasks:lqr"
ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _lqr_objective(x0: float) -> float:
    from tests.batch_tasks import lqr

    return pyrobocop.solve(lqr(x0=x0)).objective


# ---- item 5: an outcome the store cannot hold is that task's error -------------------------------------------
def test_results_the_store_cannot_hold_are_the_tasks_errors_and_the_study_goes_on(tmp_path):
    kinds = ("json", "status", "object array", "number", "big")
    tasks = ([Task.problem(LQR, {"x0": 1.0})] + [Task.call("tests.batch_tasks:unstorable", {"kind": k}) for k in kinds]
             + [Task.problem(LQR, {"x0": 2.0})])
    path = tmp_path / "s.sqlite"
    with Store(path, max_row_bytes=100_000) as store:  # "big" is 400 kB of arrays: above this limit
        result = run_batch(tasks, store=store, workers=2, quiet=True)
    assert [r.status for r in result] == [SOLVED] + [ERROR] * 5 + [SOLVED]
    errors = [r.error for r in result.records[1:6]]
    assert all(e.startswith("the task's result cannot be stored: ") for e in errors), errors
    assert "values cannot be written as JSON" in errors[0] and "object" in errors[0]
    assert "unknown status 'mostly solved'" in errors[1]
    assert "has dtype object" in errors[2]
    assert "objective, iterations and wall time must be numbers" in errors[3]
    assert "exceeds SQLite's size limit" in errors[4]
    # the solved tasks are the optima of fresh solves, and a resume finds everything done
    assert result.records[0].objective == pytest.approx(_lqr_objective(1.0), rel=1e-12)
    assert result.records[6].objective == pytest.approx(_lqr_objective(2.0), rel=1e-12)
    with Store(path, max_row_bytes=100_000) as store:
        again = run_batch(tasks, store=store, workers=2, quiet=True)
    assert again.ran == 0 and [r.status for r in again] == [r.status for r in result]
    assert [r.error for r in again] == [r.error for r in result]
    # without a store the same records: what a store cannot hold is refused the same way
    bare = run_batch(tasks[1:5], workers=0, quiet=True)
    assert [r.status for r in bare] == [ERROR] * 4


# ---- item 6: time limits --------------------------------------------------------------------------------------
def test_a_task_past_its_time_limit_is_recorded_and_its_worker_replaced(tmp_path):
    psutil = pytest.importorskip("psutil")
    tasks = [Task.call("tests.batch_tasks:hangs", {"seconds": 120.0}, timeout_s=1.0),
             Task.problem(LQR, {"x0": 1.0}), Task.problem(LQR, {"x0": 2.0}),
             Task.call("tests.batch_tasks:hangs", {"seconds": 0.1})]  # the study-wide limit of 30 s: in time
    children_before = {p.pid for p in psutil.Process().children(recursive=True)}
    start = time.monotonic()
    result = run_batch(tasks, store=tmp_path / "t.sqlite", workers=2, quiet=True, task_timeout_s=30.0)
    took = time.monotonic() - start
    assert [r.status for r in result] == [TIMEOUT, SOLVED, SOLVED, ERROR]  # hangs returns None: not an Outcome
    assert "time limit of 1 s" in result.records[0].error and "killed and replaced" in result.records[0].error
    assert 1.0 <= result.records[0].wall_s < 5.0 and took < 30.0
    assert "returned a NoneType" in result.records[3].error  # the short one ran to its end
    assert result.records[1].objective == pytest.approx(_lqr_objective(1.0), rel=1e-12)
    assert result.count(TIMEOUT) == 1 and "1 timeout" in result.summary()
    leftover = {p.pid for p in psutil.Process().children(recursive=True)} - children_before
    assert not leftover  # the killed worker and the others are gone
    again = run_batch(tasks, store=tmp_path / "t.sqlite", workers=2, quiet=True)
    assert again.ran == 0 and again.records[0].status == TIMEOUT  # kept; --retry-failed runs it again
    with pytest.raises(ValueError, match="timeout_s must be a finite number of seconds > 0"):
        Task.call("tests.batch_tasks:hangs", timeout_s=-1)
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match="workers=0 .* cannot be stopped"):
        run_batch(tasks[:1], workers=0)
    assert Task.call("tests.batch_tasks:hangs", timeout_s=5).key == Task.call("tests.batch_tasks:hangs").key


def test_the_command_line_task_timeout(tmp_path):
    cmd = [sys.executable, "-m", "pyrobocop.cli.main", "batch", "run", "tests.batch_tasks:slow_lqr", "--arg",
           "pause=0.0,60.0", "--task-timeout", "1.5", "--workers", "2", "--store", str(tmp_path / "c.sqlite"),
           "--quiet"]
    done = subprocess.run(cmd, cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1, done.stderr
    assert "1 solved, 0 failed, 0 error, 0 crashed, 1 timeout" in done.stdout
    assert "1 of 2 tasks did not succeed (1 timeout)" in done.stdout
    assert "time limit of 1.5 s" in done.stdout


@pytest.mark.slow
def test_a_time_limit_on_a_dask_local_cluster_restarts_the_worker():
    distributed = pytest.importorskip("distributed")
    tasks = [Task.call("tests.batch_tasks:hangs", {"seconds": 120.0}, timeout_s=2.0),
             Task.problem(LQR, {"x0": 1.0}), Task.problem(LQR, {"x0": 2.0})]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  host="127.0.0.1") as cluster:
        start = time.monotonic()
        result = run_batch(tasks, scheduler=cluster.scheduler_address, quiet=True)
        assert time.monotonic() - start < 60
        assert [r.status for r in result] == [TIMEOUT, SOLVED, SOLVED]
        assert "Dask worker" in result.records[0].error and "restarted" in result.records[0].error
        assert result.records[2].objective == pytest.approx(_lqr_objective(2.0), rel=1e-12)
        # the cluster still serves (the restarted worker is back)
        after = run_batch([Task.problem(LQR, {"x0": 3.0})], scheduler=cluster.scheduler_address, quiet=True)
        assert after.records[0].status == SOLVED


# ---- item 8: keys across processes ----------------------------------------------------------------------------
def test_task_keys_are_the_same_in_every_process_and_differ_for_different_inputs():
    code = ("from pyrobocop.batch import Task; "
            "print(Task.problem('tests.batch_tasks:lqr', {'x0': 1.0, 'tags': {'alpha', 'beta', 'gamma', 'delta'}, "
            "'names': frozenset({'a', 'b'}), 'table': {1: 'a', 'b': (2, 3)}}).key)")
    keys = set()
    for seed in ("1", "12345"):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True,
                             env={**ENV, "PYTHONHASHSEED": seed})
        keys.add(out.stdout.strip())
    here = Task.problem(LQR, {"x0": 1.0, "tags": {"delta", "gamma", "beta", "alpha"}, "names": frozenset("ba"),
                              "table": {"b": (2, 3), 1: "a"}}).key
    assert keys == {here}
    # distinct inputs, distinct keys: keys of other types, a set against a list, a dunder key against an array
    distinct = [{1: "a"}, {"1": "a"}, {1.0: "a"}, {True: "a"}, {(1, 2): "a"}, {"x": [1, 2]}, {"x": {1, 2}},
                {"__array__": "<f8", "shape": [1], "data": [1.0]}, np.array([1.0])]
    assert len({Task.problem(LQR, {"v": v}).key for v in distinct}) == len(distinct)
    assert canonical({1: "a"}) == {"__dict__": [[1, "a"]]} and canonical({"b": 1, "a": 2}) == {"a": 2, "b": 1}


# ---- item 9: a file that is not a store -----------------------------------------------------------------------
def _foreign(path: Path) -> bytes:
    with sqlite3.connect(path) as db:
        db.execute("CREATE TABLE users (name TEXT)")
        db.execute("INSERT INTO users VALUES ('ada')")
    return path.read_bytes()


def test_the_store_marks_its_files_and_refuses_other_sqlite_files(tmp_path):
    foreign = tmp_path / "app.sqlite"
    before = _foreign(foreign)
    with pytest.raises(pyrobocop.IncompatibleOptionsError,
                       match=r"app.sqlite is a SQLite database but not a pyrobocop study store .*tables: users"):
        run_batch([Task.problem(LQR)], store=foreign, workers=0, quiet=True)
    assert foreign.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["app.sqlite"]
    assert main(["batch", "show", str(foreign)]) == 2
    # a store made here is marked
    run_batch([Task.problem(LQR)], store=tmp_path / "own.sqlite", workers=0, quiet=True)
    with sqlite3.connect(tmp_path / "own.sqlite") as db:
        assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
        assert db.execute("PRAGMA user_version").fetchone()[0] == 1
    # an unmarked file with exactly a store's tables (an earlier version's store) is marked and used
    from pyrobocop.batch.store import _SCHEMA

    old = tmp_path / "old.sqlite"
    with sqlite3.connect(old) as db:
        db.executescript(_SCHEMA)
    assert run_batch([Task.problem(LQR)], store=old, workers=0, quiet=True).succeeded
    with sqlite3.connect(old) as db:
        assert db.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID


def test_batch_show_never_modifies_the_store(tmp_path, capsys):
    store = tmp_path / "s.sqlite"
    run_batch([Task.problem(LQR, {"x0": x}) for x in (1.0, 2.0)], store=store, workers=0, quiet=True,
              study={"study": "lqr"})
    files = sorted(p.name for p in tmp_path.iterdir())
    data, stat = store.read_bytes(), store.stat()
    time.sleep(0.05)
    assert main(["batch", "show", str(store)]) == 0
    assert "2 tasks stored (2 solved" in capsys.readouterr().out
    assert store.read_bytes() == data and store.stat().st_mtime_ns == stat.st_mtime_ns
    assert sorted(p.name for p in tmp_path.iterdir()) == files  # no -wal or -shm left behind
    with Store(store, readonly=True) as s:
        with pytest.raises(sqlite3.OperationalError, match="readonly"):
            s.put(s.records()[0])


# ---- item 11: damaged rows -------------------------------------------------------------------------------------
def _damage(store: Path, sql: str, *args) -> None:
    with sqlite3.connect(store) as db:
        db.execute(sql, args)


@pytest.mark.parametrize(("sql", "args", "message"), [
    ("UPDATE tasks SET objective = 'low'", (), r"objective: TypeError: expected a number; got str 'low'"),
    ("UPDATE tasks SET iterations = 'many'", (), r"iterations: TypeError: expected an integer"),
    ("UPDATE tasks SET \"values\" = '{not json'", (), r"values: JSONDecodeError"),
    ("UPDATE tasks SET \"values\" = '[1, 2]'", (), r"values: TypeError: expected a JSON object"),
    ("UPDATE tasks SET arrays = ?", (b"PK\x03\x04 not a zip",), r"arrays: .*damaged .*not a pyrobocop"),
    ("UPDATE tasks SET arrays = ?", (b"PYRBARR1\x05\x00\x00\x00[1,2]",), r"arrays: .*damaged"),
    ("UPDATE tasks SET status = 'great'", (), r"unknown status 'great'"),
    ("UPDATE meta SET value = '{oops'", (), r"study identity .* is damaged"),
])
def test_batch_show_on_damaged_rows_gives_one_line_and_exit_2(tmp_path, capsys, sql, args, message):
    store = tmp_path / "d.sqlite"
    run_batch([Task.problem(LQR)], store=store, workers=0, quiet=True, study={"study": "lqr"})
    _damage(store, sql, *args)
    assert main(["batch", "show", str(store)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("pyrobocop: IncompatibleOptionsError: ")
    import re

    assert re.search(message, err), err


def test_reading_a_row_is_bounded_in_memory(tmp_path):
    """An .npz blob (what earlier versions wrote) declaring more than the bound is refused from its headers."""
    store = tmp_path / "b.sqlite"
    run_batch([Task.problem(LQR)], store=store, workers=0, quiet=True)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, x=np.zeros(2_000_000))  # 16 MB of zeros: a 16 kB blob
    assert len(buffer.getvalue()) < 100_000
    _damage(store, "UPDATE tasks SET arrays = ?", buffer.getvalue())
    with Store(store, readonly=True) as s, pytest.raises(pyrobocop.IncompatibleOptionsError,
                                                        match=r"arrays would take 15.3 MiB, above the bound"):
        s.records(max_bytes=2**20)
    with Store(store, readonly=True) as s:
        assert s.records()[0].arrays["x"].shape == (2_000_000,)  # within the default bound: read


# ---- item 13: the user's own factory module --------------------------------------------------------------------
def test_a_factory_module_in_the_working_directory_is_found_by_the_workers(tmp_path):
    """The console script's directory, not the working directory, is sys.path[0]: a launcher in another folder
    stands for it. Before, every worker failed with ModuleNotFoundError: No module named 'mymodels'."""
    project, bin_dir = tmp_path / "project", tmp_path / "bin"
    project.mkdir()
    bin_dir.mkdir()
    (project / "mymodels.py").write_text("from tests.toys import DoubleIntegratorLQR\n\n\n"
                                         "def make(x0=1.0):\n    return DoubleIntegratorLQR(T=20, x0=(x0, 0.0))\n")
    launcher = bin_dir / "pyrobocop"
    launcher.write_text("import sys\nfrom pyrobocop.cli.main import main\nsys.exit(main())\n")
    cmd = [sys.executable, str(launcher), "batch", "run", "mymodels:make", "--arg", "x0=1.0,2.0", "--workers", "2",
           "--store", "s.sqlite", "--quiet"]
    done = subprocess.run(cmd, cwd=project, env=ENV, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 solved" in done.stdout
    missing = subprocess.run(cmd[:4] + ["nomodels:make"] + cmd[5:], cwd=project, env=ENV, capture_output=True,
                             text=True, timeout=120)
    assert missing.returncode == 2 and "Traceback" not in missing.stderr
    assert "cannot import the factory 'nomodels:make'" in missing.stderr
    # where the module is missing on a worker (a Dask worker's own process), the error says what to do
    outcome = execute(Task.problem("nomodels_anywhere:make"))
    assert outcome.status == ERROR and "Client.upload_file('nomodels_anywhere.py')" in outcome.error


def test_an_estimation_store_with_damaged_values_gives_one_line(tmp_path, capsys):
    """Rows that decode but lack what the estimation study stores (here an LQR row under the study's name)."""
    from pyrobocop.examples import cartpole_softwalls_study as mc

    store = tmp_path / "e.sqlite"
    run_batch([Task.problem(LQR)], store=store, workers=0, quiet=True,
              study={"study": mc.STUDY_NAME, "params": [[0.1, 10.0, 10.0]]})
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match=r"estimation study is damaged \(KeyError"):
        mc.EstimationStudy.from_store(store)
    assert main(["batch", "show", str(store)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and "damaged" in err
