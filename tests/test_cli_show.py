"""``pyrobocop show``: it never damages what ``solve`` wrote, redraws the recorded example's figures (only from
arguments ``solve`` writes) and says which files it expects."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pyrobocop.cli import main as cli

from .test_cli_files import _metadata, _rewrite, _solve, saved, toys  # noqa: F401  (fixtures)


def test_show_never_overwrites_what_solve_wrote(toys, tmp_path, capsys):
    assert _solve(tmp_path) == 0
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()}
    assert cli.main(["show", str(tmp_path)]) == 0
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before
    assert (tmp_path / "show" / "states.png").is_file()
    capsys.readouterr()
    assert cli.main(["show", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "--force" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir() if p.is_file()} == before
    assert cli.main(["show", str(tmp_path), "--out", str(tmp_path), "--force"]) == 0


def test_show_redraws_the_example_figures_from_the_recorded_example(toys, tmp_path, capsys):
    assert _solve(tmp_path, name="recorded") == 0
    assert _metadata(tmp_path / "solution.npz")["example"] == {"name": "recorded", "arguments": {"T": 4}}
    assert json.loads((tmp_path / "summary.json").read_text())["example"]["arguments"] == {"T": 4}
    assert cli.main(["show", str(tmp_path)]) == 0
    assert sorted(p.name for p in (tmp_path / "show").iterdir()) == ["controls.png", "extra.png", "states.png"]


def test_show_of_a_solution_without_example_draws_the_generic_figures(saved, tmp_path, caplog):
    assert cli.main(["show", str(saved), "--out", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["controls.png", "states.png"]
    assert "records no bundled example" in caplog.text


def test_show_does_not_pass_unrecorded_arguments_to_the_factory(toys, tmp_path, caplog):
    """A tampered file asking for a huge grid gets the generic figures, not a factory call with T = 10^9."""
    assert _solve(tmp_path, name="recorded") == 0
    meta = {**_metadata(tmp_path / "solution.npz"), "example": {"name": "recorded", "arguments": {"T": 10**9}}}
    _rewrite(tmp_path / "solution.npz", tmp_path / "tampered.npz", metadata=np.array(json.dumps(meta)))
    assert cli.main(["show", str(tmp_path / "tampered.npz"), "--out", str(tmp_path / "figs")]) == 0
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == ["controls.png", "states.png"]
    assert "which `pyrobocop solve` does not write" in caplog.text


@pytest.mark.parametrize(("name", "expected"), [("summary.json", "JSON summary, which holds no trajectories"),
                                                ("states.png", "not a .npz file"),
                                                ("nothing", "holds no solution.npz")])
def test_show_says_which_files_it_expects(toys, tmp_path, capsys, name, expected):
    assert _solve(tmp_path, "--no-plots") == 0
    (tmp_path / "states.png").write_bytes(b"png")
    (tmp_path / "nothing").mkdir()
    capsys.readouterr()
    assert cli.main(["show", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert expected in err and "directory written by `pyrobocop solve` or the solution.npz" in err


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pushing", "car_obstacle", "mode_enumeration", "bdu_stretch",
                                  "cartpole_softwalls_estimation"])
def test_show_redraws_every_figure_solve_drew_for_bundled_examples(tmp_path, name):
    assert cli.main(["solve", name, "--coarse", "--quiet", "--out", str(tmp_path)]) == 0
    drawn = {p.name for p in tmp_path.iterdir() if p.is_file()} - {"solution.npz", "summary.json"}
    assert len(drawn) > 2  # the example's own figures besides the generic ones
    assert cli.main(["show", str(tmp_path)]) == 0
    assert {p.name for p in (tmp_path / "show").iterdir()} == drawn
