"""The ``pyrobocop`` command: listing, solving (files and exit codes), re-plotting, and Solution.save/load."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

import pyrobocop
from pyrobocop.cli import examples as cli_examples
from pyrobocop.cli import main as cli
from pyrobocop.examples.registry import Example
from pyrobocop.results.solution import Solution

OUTPUTS = ("solution.npz", "summary.json", "states.png", "controls.png")


class Decay(pyrobocop.Problem):
    """``ẋ = −x + u`` from x(0) = 1, minimise ``∫ x² + u² dt`` over 1 s: a test-local example."""

    def __init__(self, T: int = 20) -> None:
        self.T = T

    def get_info(self):
        return 1, 0, 1, 0, 0, self.T, np.linspace(0.0, 1.0, self.T + 1), 0, 0

    def bounds(self, t):
        return np.array([-5.0, -np.inf, -1.0]), np.array([5.0, np.inf, 1.0])

    def initialcondition(self):
        return np.array([1.0])

    def objective(self, t, x, xdot, y, u, params):
        return x[0] ** 2 + u[0] ** 2

    def constraint(self, c, t, x, xdot, y, u, params):
        c[0] = -xdot[0] - x[0] + u[0]


def _run(T: int = 20, verbose: bool = False) -> Solution:
    sol = pyrobocop.solve(Decay(T), verbose=verbose)
    return dataclasses.replace(sol, report={"final x": float(sol.x[-1, 0]), "grid": {"T": T, "tf": 1.0}})


def _extra_plot(solution, problem, out_dir):
    assert isinstance(problem, Decay)
    path = Path(out_dir) / "extra.png"
    path.write_bytes(b"")
    return [path]


TOY_EXAMPLES = {
    "decay": Example(name="decay", description="Decay toy.\nSecond line not listed.", factory=Decay,
                     coarse={"T": 5}),
    "decay-fail": Example(name="decay-fail", description="Stops after one iteration.", factory=Decay,
                          ipopt_options={"max_iter": 1}),
    "decay-run": Example(name="decay-run", description="Custom run with a report and its own plot.",
                         factory=Decay, run=_run, plots=_extra_plot, coarse={"T": 4}),
}


@pytest.fixture
def toys(monkeypatch):
    for module in (cli, cli_examples):  # the listing and the example lookup
        monkeypatch.setattr(module, "all_examples", lambda: dict(TOY_EXAMPLES))


def test_examples_lists_bundled_pendulum(capsys):
    assert cli.main(["examples"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = [line.split()[0] for line in lines]
    assert "pendulum" in names
    starts = {line.index(line.split(maxsplit=1)[1]) for line in lines}
    assert len(starts) == 1  # descriptions aligned in one column


def test_examples_prints_first_description_line(toys, capsys):
    assert cli.main(["examples"]) == 0
    out = capsys.readouterr().out
    assert "decay       Decay toy." in out and "Second line" not in out


def test_solve_pendulum_coarse_writes_everything(tmp_path, capsys):
    out = tmp_path / "pendulum"
    assert cli.main(["solve", "pendulum", "--coarse", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "iter    objective" in printed  # IPOPT's iteration log (verbose by default)
    assert "SOLVE_SUCCEEDED" in printed and "objective" in printed
    for name in OUTPUTS:
        assert (out / name).is_file(), name
    meta = json.loads((out / "summary.json").read_text())
    sol = Solution.load(out / "solution.npz")
    assert sol.success and meta["success"] and meta["status"] == sol.status.name == "SOLVE_SUCCEEDED"
    assert meta["objective"] == sol.objective
    assert sol.x.shape == (31, 2)  # coarse grid T = 30


def test_quiet_hides_ipopt_log(toys, tmp_path, capsys):
    assert cli.main(["solve", "decay", "--coarse", "--quiet", "--no-plots", "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "iter    objective" not in printed and "Decay [Radau(1)]: SOLVE_SUCCEEDED" in printed
    assert sorted(p.name for p in tmp_path.iterdir()) == ["solution.npz", "summary.json"]


def test_default_out_dir(toys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["solve", "decay", "--coarse", "--quiet"]) == 0
    assert all((tmp_path / "pyrobocop-out" / "decay" / name).is_file() for name in OUTPUTS)


def test_scheme_option(toys, tmp_path):
    assert cli.main(["solve", "decay", "--coarse", "--quiet", "--no-plots", "--scheme", "legendre:2",
                     "--out", str(tmp_path)]) == 0
    sol = Solution.load(tmp_path / "solution.npz")
    assert sol.scheme == repr(pyrobocop.Legendre(2)) and sol.x_points.shape == (5, 2, 1)


@pytest.mark.parametrize(("text", "scheme"), [("radau", pyrobocop.Radau(1)), ("Radau:3", pyrobocop.Radau(3)),
                                              ("legendre:2", pyrobocop.Legendre(2)),
                                              ("explicit", pyrobocop.ExplicitEuler())])
def test_parse_scheme(text, scheme):
    assert cli.parse_scheme(text) == scheme


@pytest.mark.parametrize("text", ["radau:0", "radau:x", "trapezoid", "explicit:2"])
def test_bad_scheme_is_a_usage_error(text, capsys):
    assert cli.main(["solve", "pendulum", "--scheme", text]) == 2
    assert "--scheme" in capsys.readouterr().err


def test_unknown_example_exits_2_and_lists_known_names(capsys, tmp_path):
    assert cli.main(["solve", "no-such-example", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "unknown example 'no-such-example'" in err and "pendulum" in err
    assert not (tmp_path / "x").exists()


def test_missing_command_is_a_usage_error(capsys):
    assert cli.main([]) == 2
    assert "usage: pyrobocop" in capsys.readouterr().err


def test_failed_solve_exits_1_and_still_writes(toys, tmp_path, capsys):
    assert cli.main(["solve", "decay-fail", "--quiet", "--out", str(tmp_path)]) == 1
    assert "MAXIMUM_ITERATIONS_EXCEEDED (FAILED)" in capsys.readouterr().out
    for name in OUTPUTS:
        assert (tmp_path / name).is_file(), name
    assert json.loads((tmp_path / "summary.json").read_text())["success"] is False


def test_run_report_and_example_plots(toys, tmp_path, capsys):
    assert cli.main(["solve", "decay-run", "--coarse", "--quiet", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "report:\n  final x: " in out and "  grid:\n    T: 4\n    tf: 1" in out
    assert "extra.png" in out and (tmp_path / "extra.png").is_file()
    assert json.loads((tmp_path / "summary.json").read_text())["report"]["grid"] == {"T": 4, "tf": 1.0}


def test_run_without_scheme_keyword_rejects_scheme(toys, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli.main(["solve", "decay-run", "--scheme", "radau:2"]) == 2
    assert "does not take --scheme" in capsys.readouterr().err
    assert not (tmp_path / "pyrobocop-out").exists()  # refused before the output folder is made


def test_show_replots_a_saved_solution(toys, tmp_path, capsys):
    assert cli.main(["solve", "decay", "--coarse", "--quiet", "--no-plots", "--out", str(tmp_path)]) == 0
    assert cli.main(["show", str(tmp_path)]) == 0
    assert (tmp_path / "show" / "states.png").is_file() and (tmp_path / "show" / "controls.png").is_file()
    assert not (tmp_path / "states.png").exists()  # never into the solve's own directory by default
    assert cli.main(["plot", str(tmp_path / "solution.npz"), "--out", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again" / "states.png").is_file()
    assert "SOLVE_SUCCEEDED" in capsys.readouterr().out
    assert cli.main(["show", str(tmp_path / "nothing-here")]) == 2


def test_solution_save_load_round_trip(tmp_path):
    sol = _run(T=6)
    path = sol.save(tmp_path / "s.npz")
    back = Solution.load(path)
    for name in ("times", "x", "x_points", "xdot", "y", "u", "collocation_times", "p", "z", "lam_z", "lam_g"):
        np.testing.assert_array_equal(getattr(back, name), getattr(sol, name), err_msg=name)
    assert back.status is sol.status and back.success == sol.success
    assert (back.objective, back.iterations, back.problem, back.scheme) == (sol.objective, sol.iterations,
                                                                             sol.problem, sol.scheme)
    assert back.report == sol.report and back.violations == sol.violations
    assert back.metadata() == sol.metadata()
    assert set(back.stats.history) == set(sol.stats.history)
    for key, values in sol.stats.history.items():
        np.testing.assert_array_equal(back.stats.history[key], values)
