"""What the command line says about names, schemes and ``--original``, and what reports say about published
numbers."""

from __future__ import annotations

import json

import pytest

from pyrobocop.cli import main as cli
from pyrobocop.results.solution import Solution

from .test_cli_files import toys  # noqa: F401  (a fixture)


def test_typo_in_example_name_suggests_the_closest(capsys):
    assert cli.main(["solve", "pendulm"]) == 2
    assert "did you mean 'pendulum'?" in capsys.readouterr().err


def test_scheme_with_a_bad_degree_says_what_is_expected(capsys):
    assert cli.main(["solve", "pendulum", "--scheme", "radau:x"]) == 2
    err = capsys.readouterr().err
    assert "expected radau[:K], legendre[:K] (K = 1..5 collocation points" in err and "invalid literal" not in err


def test_fixed_scheme_examples_refuse_other_schemes(toys, tmp_path, capsys):
    assert cli.main(["solve", "fixed", "--scheme", "radau:3", "--out", str(tmp_path / "o")]) == 2
    assert "works with Radau(1) only (data from Euler)" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
    assert cli.main(["solve", "fixed", "--quiet", "--no-plots", "--scheme", "radau", "--out", str(tmp_path)]) == 0
    assert cli.main(["examples"]) == 0
    listing = capsys.readouterr().out
    assert "One scheme only. [Radau(1) only: data from Euler]" in listing
    assert "Decay toy. [--original]" not in listing


def test_estimation_example_refuses_another_scheme_and_says_so_in_the_list(capsys):
    assert cli.main(["solve", "cartpole_softwalls_estimation", "--scheme", "radau:3"]) == 2
    assert "simulated with implicit Euler" in capsys.readouterr().err
    assert cli.main(["examples"]) == 0
    listed = [line for line in capsys.readouterr().out.splitlines() if line.startswith("cartpole_softwalls_est")]
    assert len(listed) == 2 and all("Radau(1) only" in line for line in listed)


def test_original_reaches_the_original_variant(tmp_path, capsys):
    out = tmp_path / "car"
    assert cli.main(["solve", "car_obstacle", "--coarse", "--original", "--quiet", "--no-plots",
                     "--out", str(out)]) == 0
    meta = json.loads((out / "summary.json").read_text())
    assert meta["example"] == {"name": "car_obstacle", "arguments": {"T": 25, "dt": 0.2, "original": True}}
    # the original's compass heading convention: the car starts heading along +y with θ = 0 (standard: π/2)
    assert Solution.load(out / "solution.npz").x[0, 2] == pytest.approx(0.0)
    assert cli.main(["solve", "cartpole", "--original"]) == 2
    err = capsys.readouterr().err
    assert "no original=True variant" in err and "car_obstacle" in err and "acrobot" in err
    assert "vbp1" not in err and "pushing_goal_0_0.5_pi" in err
    assert cli.main(["examples"]) == 0
    listing = capsys.readouterr().out.splitlines()
    having = err.split("examples with one: ")[1].strip().split(", ")
    assert [line.split()[0] for line in listing if line.endswith("[--original]")] == having


def test_mode_sequence_report_says_the_published_durations_are_another_model():
    from pyrobocop.examples.mode_sequence import run_fixed

    physical = run_fixed(T=40).report
    assert any("original" in key and "published" in key for key in physical), physical
    assert "published [s]" not in physical
    text = " ".join(f"{k} {v}" for k, v in physical.items())
    assert "not this model" in text


def test_a_reader_that_stops_early_gets_no_traceback():
    """``pyrobocop examples | head -1``: the reader closes the pipe before the listing is written."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    child = subprocess.Popen([sys.executable, "-m", "pyrobocop.cli.main", "examples"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, env=env)
    child.stdout.close()  # before the child writes anything: its first flush meets a closed pipe
    err = child.stderr.read().decode()
    assert child.wait(timeout=120) == cli.EXIT_BROKEN_PIPE, err
    assert "Traceback" not in err and "BrokenPipeError" not in err, err


def test_an_mpc_example_whose_extra_is_missing_says_what_to_install(tmp_path, capsys, monkeypatch):
    """Without MuJoCo (simulated: ``import mujoco`` fails), ``pyrobocop mpc arm_mujoco`` names the extra, exits 2,
    prints no traceback and writes no result."""
    import sys

    monkeypatch.setitem(sys.modules, "mujoco", None)  # an import of a None entry raises ImportError
    assert cli.main(["mpc", "arm_mujoco", "--coarse", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "the MPC example 'arm_mujoco' cannot run here: MuJoCoPlant needs MuJoCo" in err
    assert "pip install 'pyrobocop[robotics]'" in err and "Traceback" not in err
    assert not list((tmp_path / "o").glob("*"))


ABSENT = "pyrobocop-test-absent-distribution"


@pytest.fixture
def absent_in_an_extra(monkeypatch):
    """The toy ``absent`` example's distribution (which no machine has) listed as belonging to the robot-data
    extra, as example-robot-data is: what the messages say is then what they say for arm_reach_panda."""
    from importlib import metadata

    from pyrobocop.examples import registry

    with pytest.raises(metadata.PackageNotFoundError):
        metadata.distribution(ABSENT)
    monkeypatch.setattr(registry, "EXTRAS", {**registry.EXTRAS, ABSENT: "robot-data"})


def test_an_example_whose_extra_is_missing_is_listed_with_it_and_refused_in_one_line(toys, absent_in_an_extra,
                                                                                        tmp_path, capsys):
    assert cli.main(["examples"]) == 0
    listed = [line for line in capsys.readouterr().out.splitlines() if line.split()[0] in ("absent", "decay")]
    assert listed[0].endswith("Decay toy.")  # an example needing nothing gets no note
    assert listed[1].endswith(f"Needs what is not installed. [needs {ABSENT}: pip install '.[robot-data]']")
    assert cli.main(["solve", "absent", "--coarse", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err == (f"pyrobocop: error: example 'absent' needs {ABSENT}, which is not installed: "
                   "pip install '.[robot-data]'\n")
    assert not (tmp_path / "o").exists()  # refused before anything is written


def test_a_distribution_in_no_extra_is_named_itself(toys, capsys):
    assert cli.main(["solve", "absent"]) == 2
    assert capsys.readouterr().err.endswith(f"which is not installed: pip install {ABSENT}\n")


def test_show_of_a_solution_whose_example_cannot_run_here_draws_the_generic_figures(toys, tmp_path, caplog,
                                                                                      monkeypatch):
    """Solved where the example could run, shown where its distribution is missing: no factory call, a warning
    naming what to install."""
    import dataclasses

    from pyrobocop.cli import examples as cli_examples

    from .test_cli_files import EXAMPLES, _solve

    assert _solve(tmp_path, name="recorded") == 0
    lacking = {**EXAMPLES, "recorded": dataclasses.replace(EXAMPLES["recorded"], requires=(ABSENT,))}
    monkeypatch.setattr(cli_examples, "all_examples", lambda: lacking)
    assert cli.main(["show", str(tmp_path), "--out", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["controls.png", "states.png"]
    assert f"example 'recorded' needs {ABSENT}, which is not installed" in caplog.text
    assert "drawing the generic figures only" in caplog.text


def test_a_local_batch_sweep_over_an_example_that_cannot_run_here_is_refused(absent_in_an_extra, tmp_path, capsys,
                                                                              monkeypatch):
    from pyrobocop.examples import registry

    from .test_cli_files import EXAMPLES

    monkeypatch.setattr(registry, "all_examples", lambda: dict(EXAMPLES))
    store = tmp_path / "sweep.sqlite"
    assert cli.main(["batch", "run", "absent", "--arg", "T=4,5", "--store", str(store), "--quiet"]) == 2
    assert f"example 'absent' needs {ABSENT}, which is not installed: pip install '.[robot-data]'" in \
        capsys.readouterr().err
    assert not store.exists()
