"""Every bundled example solves on its coarse grid and reports success."""

import pytest

from pyrobocop.examples.registry import all_examples

from .coarse import available, solved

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

    example = available(name)
    spec = read_problem(example.factory(**dict(example.coarse)))
    for key in ("x", "y", "u", "p"):
        unnamed = [n for i, n in enumerate(spec.naming.names[key]) if n == f"{key}[{i}]"]
        assert not unnamed, f"{name}: {key} has unnamed variables {unnamed}"


def test_the_panda_example_is_available_exactly_when_example_robot_data_is():
    from pyrobocop.robots.urdf import example_robot_data

    try:
        example_robot_data("panda_description/urdf/panda.urdf")  # how the factory finds the URDF
        installed = True
    except ImportError:
        installed = False
    example = EXAMPLES["arm_reach_panda"]
    assert example.requires == ("example-robot-data",)
    assert example.missing() == (() if installed else ("example-robot-data",))
    assert (example.unavailable() == "") == installed
    if not installed:
        assert "pip install '.[robot-data]'" in example.unavailable()


def test_requires_is_a_tuple_of_names():
    from pyrobocop.examples.registry import Example

    with pytest.raises(TypeError, match=r"Example 'x': requires must be a tuple of distribution names; got 'mujoco'"):
        Example(name="x", description="x", factory=object, requires="mujoco")  # type: ignore[arg-type]
    assert Example(name="x", description="x", factory=object, requires=("pyrobocop-no-such-dist", "pip")).missing() \
        == ("pyrobocop-no-such-dist",)
