"""`pyrobocop batch run` / `batch show`: the estimation study and a sweep from the command line, from the store."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pyrobocop.batch import Store
from pyrobocop.cli.main import main
from pyrobocop.examples import cartpole_softwalls_study as mc

ROOT = Path(__file__).resolve().parents[1]


def test_estimation_study_from_the_cli_then_show_redraws_it_from_the_store(tmp_path, capsys):
    store, out = tmp_path / "study.sqlite", tmp_path / "figs"
    argv = ["batch", "run", "estimation", "--sets", "1", "--realisations", "2", "--noise", "0.01", "--T", "50",
            "--store", str(store), "--out", str(out), "--workers", "2", "--quiet"]
    assert main(argv) == 0
    ran = capsys.readouterr().out
    assert "| 1 | " in ran and "| 0.01 | 2/2 |" in ran and (out / "estimation_errors.png").stat().st_size > 1000
    with Store(store) as s:
        assert len(s.records()) == 3 and s.get_meta("study")["study"] == mc.STUDY_NAME
    # the same numbers as the Python API in this process
    api = mc.estimation_study(2, (0.01,), n_sets=1, T=50, workers=1)
    stored = mc.EstimationStudy.from_store(store)
    np.testing.assert_array_equal([r.estimate for r in stored.records], [r.estimate for r in api.records])
    assert without_wall(stored.table()) == without_wall(api.table())  # every column but the wall time
    # show: no solving, the table and the figure again, into a directory of its own
    assert main(["batch", "show", str(store), "--out", str(tmp_path / "shown")]) == 0
    shown = capsys.readouterr().out
    assert "3 of 3 estimates stored" in shown and "| 0.01 | 2/2 |" in shown and "All sets pooled" in shown
    assert (tmp_path / "shown" / "estimation_errors.png").is_file()
    # running it again solves nothing
    assert main(argv) == 0
    assert "2/2" in capsys.readouterr().out


def without_wall(table: str) -> str:
    """The markdown table with its last column (median wall time, which differs from run to run) blanked."""
    return re.sub(r"\| [0-9.]+ \|$", "| |", table, flags=re.MULTILINE)


def test_default_outputs_go_to_pyrobocop_out_never_into_tracked_files(tmp_path):
    tracked = (ROOT / "bench" / "results_estimation.md").read_bytes()
    cmd = [sys.executable, "-m", "pyrobocop.cli.main", "batch", "run", "estimation", "--sets", "1", "--realisations",
           "1", "--noise", "0.01", "--T", "30", "--workers", "1", "--quiet"]
    done = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={"PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "pyrobocop-out" / "batch" / "estimation.sqlite").is_file()
    assert (tmp_path / "pyrobocop-out" / "batch" / "estimation" / "estimation_errors.png").is_file()
    assert (ROOT / "bench" / "results_estimation.md").read_bytes() == tracked


def test_a_sweep_over_an_example_and_usage_errors(tmp_path, capsys):
    store = tmp_path / "sweep.sqlite"
    assert main(["batch", "run", "pendulum", "--arg", "T=10,20", "--store", str(store), "--workers", "1",
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "pendulum(T=10)" in out and "pendulum(T=20)" in out and "2 solved" in out
    assert main(["batch", "show", str(store)]) == 0
    assert "2 tasks stored (2 solved" in capsys.readouterr().out
    assert main(["batch", "run", "pendlum", "--store", str(store)]) == 2
    assert "unknown study 'pendlum'" in capsys.readouterr().err
    assert main(["batch", "run", "pendulum", "--arg", "T"]) == 2
    assert "expected KEY=V1,V2" in capsys.readouterr().err
    assert main(["batch", "show", str(tmp_path / "missing.sqlite")]) == 2
    assert "no such store" in capsys.readouterr().err
    assert main(["batch", "run", "pendulum", "--arg", "T=10", "--store", str(store), "--quiet"]) == 0
    assert "all 1 tasks were in the store" in capsys.readouterr().out  # a subset of the study: nothing to solve


def test_a_study_whose_tasks_all_failed_exits_1_says_why_and_how_to_run_them_again(tmp_path, capsys):
    """T = 1: the measured outputs are constant, so every estimate raises. It used to exit 0 with "0/0 solved"."""
    store = tmp_path / "failed.sqlite"
    argv = ["batch", "run", "estimation", "--sets", "1", "--realisations", "1", "--noise", "0.01", "--T", "1",
            "--store", str(store), "--out", str(tmp_path / "figs"), "--workers", "1", "--quiet"]
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "2 of 2 tasks did not succeed (2 error):" in out
    assert "set 1, noise-free: error: pyrobocop.errors.ProblemDefinitionError: NormalisedRMSE" in out
    assert "--retry-failed" not in out  # they ran now
    assert main(argv) == 1
    out = capsys.readouterr().out
    assert "2 of 2 tasks did not succeed" in out
    assert "all of them were in the store from an earlier run and not run again: --retry-failed runs them" in out
    assert main(argv + ["--retry-failed"]) == 1
    assert "--retry-failed runs them" not in capsys.readouterr().out
    assert main(["batch", "show", str(store), "--out", str(tmp_path / "shown")]) == 0
    shown = capsys.readouterr().out
    assert "0 of 2 estimates stored (2 tasks stored)" in shown and "2 of 2 tasks did not succeed" in shown


@pytest.mark.parametrize(("args", "message"), [
    (["--workers", "-1"], "argument --workers: '-1': expected an integer >= 0"),
    (["--realisations", "0"], "argument --realisations: '0': expected an integer >= 1"),
    (["--sets", "0"], "argument --sets: '0': expected an integer >= 1"),
    (["--T", "zero"], "argument --T: 'zero': expected an integer >= 1"),
    (["--seed", "-1"], "argument --seed: '-1': expected an integer >= 0"),
    (["--noise", "nan"], "argument --noise: 'nan': expected finite numbers > 0"),
    (["--noise", "0.01,-1"], "argument --noise: '0.01,-1': expected finite numbers > 0"),
    (["--scheduler", "not a url"], "argument --scheduler: 'not a url': expected a Dask scheduler address"),
    (["--scheduler", "http://scheduler-host:8786"], "expected a Dask scheduler address"),
    (["--scheduler", "tcp://scheduler-host"], "expected a Dask scheduler address"),
    (["--task-timeout", "0"], "argument --task-timeout: '0': expected a number of seconds > 0"),
    (["--task-timeout", "inf"], "expected a number of seconds > 0"),
])
def test_bad_batch_arguments_give_one_error_line_and_exit_2(capsys, args, message):
    assert main(["batch", "run", "estimation", *args]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and message in err
    assert [line for line in err.splitlines() if "error:" in line] == [err.strip().splitlines()[-1]]


def test_good_scheduler_addresses_are_accepted():
    from pyrobocop.cli.batch import _scheduler

    for address in ("tcp://scheduler-host:8786", "scheduler-host:8786", "tls://127.0.0.1:8786", "inproc://x/1/2",
                    "tcp://[::1]:8786"):
        assert _scheduler(address) == address


def test_batch_help_names_no_routable_address(capsys):
    assert main(["batch", "run", "--help"]) == 0
    text = capsys.readouterr().out
    assert "tcp://scheduler-host:8786" in text and "--task-timeout" in text and "--retry-failed" in text
    assert not re.search(r"\b(?:10|192\.168|172\.(?:1[6-9]|2\d|3[01]))\.\d+\.\d+", text)
    docs = (ROOT / "docs" / "studies.md").read_text()
    assert not re.search(r"tcp://(?!scheduler-host)", docs)
