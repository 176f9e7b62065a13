"""The hand-written CasADi cart-pole of bench/ is the same NLP as pyrobocop's transcription of the example.

The benchmark compares the two, so they must reach the same optimum (same discretisation, bounds, objective,
quadrature and final-state pin; the variable and row orderings differ).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import pyrobocop

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import handwritten_cartpole

T = 30


@pytest.fixture(scope="module")
def both():
    from pyrobocop.examples.registry import get_example

    ex = get_example("cartpole")
    sol = pyrobocop.solve(ex.factory(T=T), ex.scheme, ipopt_options=dict(ex.ipopt_options), **ex.solve_kwargs)
    return sol, handwritten_cartpole.solve(T, dict(ex.ipopt_options))


def test_same_size(both):
    sol, hand = both
    assert hand["n_variables"] == sol.stats.n_variables
    assert hand["n_constraints"] == sol.stats.n_constraints


def test_same_optimum(both):
    sol, hand = both
    assert sol.success and hand["success"]
    assert abs(hand["objective"] - sol.objective) <= 1e-6 * abs(sol.objective)
    np.testing.assert_allclose(hand["x"], sol.x, atol=1e-5)
    np.testing.assert_allclose(hand["u"], sol.u, atol=1e-4)
