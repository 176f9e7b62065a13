"""Fixed mode sequence pushing (docs/examples/mode-sequence.md): the original's recipe, the Mode API, published
durations, plots."""

from __future__ import annotations

import numpy as np
import pytest

import pyrobocop
from pyrobocop.examples.mode_sequence import HybridPlanarPusher, mode_report, plots, pushing_sequence
from pyrobocop.examples.registry import get_example

PUBLISHED = (12.36, 0.56)  # s in mode 1 (left face) and mode 2 (top face), the paper


@pytest.fixture(scope="module")
def original_solution():
    return pyrobocop.solve(HybridPlanarPusher(T=200, original=True)).raise_for_status()


def test_original_recipe_reproduces_the_published_durations(original_solution):
    # Full grid T = 200 (100 elements per mode), as the original: about half a second.
    sol = original_solution
    assert not sol.stats.symbolic_time  # `if t <= 1.0` in constraint: traced per point with the float time
    r = mode_report(sol)
    assert abs(r["t1_s"] - PUBLISHED[0]) < 0.1
    assert abs(r["t2_s"] - PUBLISHED[1]) < 0.05
    # the original's own re-run (docs/reference/baselines.md): objective 12.8835519, t1 = 12.3262, t2 = 0.55736
    assert sol.objective == pytest.approx(12.8835519, abs=1e-5)
    np.testing.assert_allclose(sol.x[-1], [0.0, 0.0, np.pi], atol=1e-9)


def test_mode_api_builds_the_same_nlp_as_the_protocol_class(original_solution):
    msol = pyrobocop.solve_mode_sequence(pushing_sequence(("left", "top"), original=True, elements=100))
    assert msol.success
    np.testing.assert_allclose(msol.solution.z, original_solution.z, atol=1e-8)
    assert msol.iterations == original_solution.iterations
    np.testing.assert_allclose(msol.durations, original_solution.p, atol=1e-8)
    assert msol.mode_names == ("left", "top")
    assert msol.modes[1].end == pytest.approx(msol.total_time)


def test_both_original_quirks_are_needed_for_the_published_numbers():
    # body-axis forces without the duration-dependent rate bound: much faster than published
    fast = pyrobocop.solve(HybridPlanarPusher(T=100, original=True, normalized_rate_bound=np.inf))
    assert fast.success and fast.objective < 9.0
    # physical face forces: left-then-top degenerates to (almost) only the top face, far from 12.36 s
    physical = pyrobocop.solve(HybridPlanarPusher(T=100, goal=(0.0, 0.0, np.pi)))
    assert physical.success and abs(physical.p[0] - PUBLISHED[0]) > 5.0


def test_plots_write_frames_and_inputs(tmp_path):
    ex = get_example("mode_sequence_original")
    problem = ex.factory(**ex.coarse)
    sol = pyrobocop.solve(problem, ex.scheme)
    paths = ex.plots(sol, problem, tmp_path)
    assert [p.name for p in paths] == ["mode_frames.png", "mode_inputs.png"]
    assert all(p.stat().st_size > 1000 for p in paths)


def test_registry_entries():
    for name in ("mode_sequence", "mode_sequence_original", "mode_enumeration"):
        ex = get_example(name)
        assert ex.plots is plots
    with pytest.raises(ValueError, match="unknown face 'front'"):
        HybridPlanarPusher(faces=("left", "front"))


@pytest.mark.parametrize("T", [40, 200])
def test_the_showcase_needs_both_modes(T):
    """The physical model's default goal is reached with both faces, each for a duration away from its bounds."""
    problem = HybridPlanarPusher(T=T)
    sol = pyrobocop.solve(problem).raise_for_status()
    lower, upper = problem.bounds_params()
    assert np.all(sol.p > lower + 0.5) and np.all(sol.p < upper / 2), sol.p
    np.testing.assert_allclose(sol.x[-1], problem.goal, atol=1e-6)
