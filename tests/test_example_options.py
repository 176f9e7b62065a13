"""Examples that register IPOPT options of their own (bound_push 1e-3: the first homotopy solve starts nearer the
rows): on their full grids they reach the best known optimum in no more iterations than the original PyRoboCOP
(199 on BDU subtask 1, 61 on VBP example 6; docs/reference/baselines.md), and without those options the optimum
is the same (the options change the path, not the answer)."""

from __future__ import annotations

import pytest

import pyrobocop as P
from pyrobocop.examples.registry import get_example


def solve(name, drop=()):
    example = get_example(name)
    options = {k: v for k, v in example.ipopt_options.items() if k not in drop}
    return P.solve(example.factory(), example.scheme, ipopt_options=options, **dict(example.solve_kwargs))


@pytest.mark.slow
@pytest.mark.parametrize("name, objective, iterations", [
    ("bdu_hook", 74.44284, 199),  # the original: 199 iterations to 78.03 (p2 left 2.2 cm above the pulley bottom)
    ("vbp6", 0.4581903, 61),  # the original: 61 iterations to 0.4583421 (its relaxation delta 1e-4)
])
def test_full_grid_optimum_within_the_original_iterations(name, objective, iterations):
    sol = solve(name)
    sol.raise_for_status()
    assert sol.complementarity_residual <= 1e-6
    assert sol.objective == pytest.approx(objective, rel=1e-6)
    assert sol.iterations <= iterations
    without = solve(name, drop=("bound_push",))
    without.raise_for_status()
    assert without.objective == pytest.approx(sol.objective, rel=1e-6)
    assert without.iterations > sol.iterations
