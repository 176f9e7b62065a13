"""Examples that register IPOPT options of their own (BDU subtask 1: zero initial multipliers and the warm solves'
barrier; VBP example 6: bound_push 1e-3): on their full grids they reach the best known optimum in no more
iterations than the original PyRoboCOP (199 on BDU subtask 1, 61 on VBP example 6; docs/reference/baselines.md),
and with the package's plain defaults the optimum is the same (the options change the path, not the answer)."""

from __future__ import annotations

import pytest

import pyrobocop as P
from pyrobocop.examples.registry import get_example


@pytest.mark.slow
@pytest.mark.parametrize("name, objective, iterations", [
    ("bdu_hook", 74.44284, 199),  # the original: 199 iterations to 78.03 (p2 left 2.2 cm above the pulley bottom)
    ("vbp6", 0.4581903, 61),  # the original: 61 iterations to 0.4583421 (its relaxation delta 1e-4)
])
def test_full_grid_optimum_within_the_original_iterations(name, objective, iterations):
    example = get_example(name)
    sol = P.solve(example.factory(), example.scheme, ipopt_options=dict(example.ipopt_options),
                  **dict(example.solve_kwargs))
    sol.raise_for_status()
    assert sol.complementarity_residual <= 1e-6
    assert sol.objective == pytest.approx(objective, rel=1e-6)
    assert sol.iterations <= iterations
    plain = P.solve(example.factory(), example.scheme)
    plain.raise_for_status()
    assert plain.objective == pytest.approx(sol.objective, rel=1e-6)
    assert plain.iterations > sol.iterations
