"""Ctrl-C, sent for real as SIGINT: a solve whose complementarity runs Python callbacks inside IPOPT (the barrier
link's live delta) stops like every other solve, and the CLI exits 130 without a traceback, also while it imports."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import pyrobocop as P
from pyrobocop.examples.pushing_obstacles import GUIDE_MARGIN, MinimumTimePushingObstacles

from .test_failed_solves import ENDLESS, _interrupt_after

ROOT = Path(__file__).resolve().parents[1]


def test_ctrl_c_during_a_barrier_linked_solve_raises_solve_interrupted():
    """The minimum-time pushing example (T = 30) with delta linked to mu: IPOPT calls the live delta (Python) at
    every evaluation, where Python runs the SIGINT handler. Measured: about 220 iterations (1.1 s) to the end."""
    handler = signal.getsignal(signal.SIGINT)
    problem = MinimumTimePushingObstacles(T=30)
    with _interrupt_after(0.15):
        try:
            P.solve(problem, complementarity=P.PerPair(delta=P.BarrierLinked()),
                    collision=P.CollisionOptions(margin=GUIDE_MARGIN), ipopt_options=ENDLESS)
        except P.SolveInterrupted as stop:
            caught = stop
        else:
            raise AssertionError("the solve was not interrupted")
    assert signal.getsignal(signal.SIGINT) is handler  # restored
    sol = caught.solution
    assert sol.status is P.Status.INTERRUPTED and not sol.success and sol.iterations > 5
    assert isinstance(caught.__cause__, KeyboardInterrupt)
    assert np.abs(sol.x[1:]).max() > 1e-3  # the last iterate, not the guess


def _env() -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}


def interrupted_cli(*args: str) -> tuple[int, str, str]:
    """Run ``pyrobocop *args`` in a child process, send it SIGINT 0.3 s after IPOPT's log header, and return its exit
    code, stdout and stderr."""
    proc = subprocess.Popen([sys.executable, "-u", "-m", "pyrobocop.cli.main", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env())
    try:
        for line in proc.stdout:
            if line.startswith("iter    objective"):
                break
        time.sleep(0.3)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    return proc.returncode, stdout, stderr


def test_ctrl_c_during_a_barrier_linked_cli_solve_exits_130(tmp_path):
    out = tmp_path / "out"
    returncode, stdout, stderr = interrupted_cli("solve", "pushing_obstacles_mintime", "--no-plots", "--out", str(out))
    assert returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr and "RuntimeError" not in stderr
    assert "SOLVE_SUCCEEDED" not in stdout and list(out.iterdir()) == []


def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def test_ctrl_c_while_the_cli_imports_exits_130_without_a_traceback():
    """SIGINT once CasADi's library is mapped (the package is importing: ~1 s of imports follow, numpy, scipy and
    pyrobocop's own). Runs the console script's entry point (``[project.scripts]``)."""
    code = "import sys, _pyrobocop_entry; sys.exit(_pyrobocop_entry.main())"
    for _ in range(3):  # a run whose imports finished before the signal arrived says nothing: try again
        proc = subprocess.Popen([sys.executable, "-c", code, "examples"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, env=_env(), cwd=ROOT)
        try:
            deadline = time.monotonic() + 60
            while not _loaded(proc.pid, "libcasadi") and proc.poll() is None and time.monotonic() < deadline:
                time.sleep(0.002)
            proc.send_signal(signal.SIGINT)
            stdout, stderr = proc.communicate(timeout=60)
        finally:
            proc.kill()
        if proc.returncode == 0 and "pushing" in stdout:
            continue
        break
    assert proc.returncode == 130, stderr
    assert stderr.strip() == "pyrobocop: interrupted", stderr
