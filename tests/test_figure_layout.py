"""Every figure and animation the command line writes for every bundled example, checked for what a reviewer would
flag and a test can see: text outside the canvas, texts over each other, axes without labels, and that the examples
with a mechanism animate it."""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import pytest

import pyrobocop
import pyrobocop.examples
import pyrobocop.viz
from pyrobocop.cli.examples import has_animation
from pyrobocop.examples.registry import all_examples

from .coarse import solved
from .figure_checks import layout_problems, unlabelled_axes

EXAMPLES = all_examples()
#: every example with a mechanism to show moving
MECHANICAL = {"pendulum", "cartpole", "acrobot", "quadrotor", "pushing", "pushing_goal_0_0.5_pi",
              "pushing_goal_0_0_pi", "pendulum_softwalls", "car_obstacle", "car_two_obstacles", "pushing_obstacles",
              "pushing_obstacles_mintime", "pushing_obstacles_paper_b", "pushing_obstacles_paper_b_text",
              "mode_sequence", "mode_sequence_original", "mode_enumeration", "bdu_hook", "bdu_stretch",
              "cartpole_softwalls_estimation", "cartpole_softwalls_estimation_noisy", "cartpole_dymos",
              "learned_swingup", "pendulum_estimation"}


def test_every_mechanical_example_has_an_animation():
    assert MECHANICAL <= set(EXAMPLES)
    assert {name for name, ex in EXAMPLES.items() if has_animation(ex)} == MECHANICAL


@pytest.fixture
def recorded(monkeypatch):
    """The figures every module of the package saves, recorded as they are saved (and still saved)."""
    from pyrobocop.viz import figure as figure_module

    saved = []
    real = figure_module.save_figure

    def save_and_record(fig, path, *args, **kwargs):
        saved.append((Path(path).name, fig))
        return real(fig, path, *args, **kwargs)

    for package in (pyrobocop.viz, pyrobocop.examples):
        for info in pkgutil.iter_modules(package.__path__):
            module = importlib.import_module(f"{package.__name__}.{info.name}")
            if getattr(module, "save_figure", None) is real:
                monkeypatch.setattr(module, "save_figure", save_and_record)
    monkeypatch.setattr(figure_module, "save_figure", save_and_record)
    return saved


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in EXAMPLES if n != "vbp7"])  # vbp7: 10,000 elements even when coarse
def test_figures_have_labels_and_no_clipped_or_overlapping_text(name, tmp_path, recorded):
    from pyrobocop.cli.output import write_plots

    example = EXAMPLES[name]
    problem, solution = solved(name)
    written = write_plots(solution, example, problem, tmp_path, gif=has_animation(example))
    assert all(p.is_file() and p.stat().st_size > 1000 for p in written)
    if has_animation(example):
        assert any(p.suffix == ".gif" for p in written), written
    assert recorded, "no figure was recorded"
    problems = []
    for file, fig in recorded:
        problems += [f"{file}: {p}" for p in layout_problems(fig) + unlabelled_axes(fig, need_units=False)]
    assert not problems, "\n".join(problems)


def test_generic_figures_draw_units_bounds_and_targets(tmp_path, recorded):
    problem, solution = solved("cartpole")
    paths = pyrobocop.plot(solution, problem, out=tmp_path)
    assert [p.name for p in paths] == ["states.png", "controls.png"]
    for file, fig in recorded:
        assert not unlabelled_axes(fig, need_units=True), file
        assert not layout_problems(fig), file
    figures = dict(recorded)

    def legend(name):
        return {t.get_text() for legend in figures[name].legends for t in legend.get_texts()}

    # the final state is pinned (upright, parked): a star at t_f on every state; the force saturates at ±20 N
    assert "final target" in legend("states.png") and "bounds" in legend("controls.png")
    force = figures["controls.png"].axes[0]
    drawn = {round(float(v), 9) for line in force.patches for v in getattr(line, "get_data", lambda: ((),))()[0]}
    assert drawn >= {-20.0, 20.0}
