"""Every bundled example solves on its coarse grid and reports success."""

import pytest

from pyrobocop.examples.registry import all_examples

from .coarse import solved

EXAMPLES = all_examples()


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_solves_on_a_coarse_grid(name):
    _, solution = solved(name)
    assert solution.success, f"{name}: {solution.status}"


def test_registry_lists_the_core_examples():
    assert {"pendulum", "cartpole", "acrobot", "quadrotor"} <= set(EXAMPLES)
    for example in EXAMPLES.values():
        assert example.description and example.coarse


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_names_its_variables(name):
    """Every bundled example declares names for all its variables (plots and reports never show ``x[0]``)."""
    from pyrobocop.protocol.adapter import read_problem

    example = EXAMPLES[name]
    spec = read_problem(example.factory(**dict(example.coarse)))
    for key in ("x", "y", "u", "p"):
        unnamed = [n for i, n in enumerate(spec.naming.names[key]) if n == f"{key}[{i}]"]
        assert not unnamed, f"{name}: {key} has unnamed variables {unnamed}"
