"""A scheme written as the command line writes it (``"radau:3"``) is accepted by ``solve`` and ``compile``."""

import pytest

import pyrobocop
from pyrobocop.examples.pendulum import PendulumSwingUp
from pyrobocop.transcription.schemes import ExplicitEuler, Legendre, Radau, parse_scheme


@pytest.mark.parametrize("text, scheme", [("radau", Radau(1)), ("Radau:3", Radau(3)), ("legendre:2", Legendre(2)),
                                          ("explicit", ExplicitEuler())])
def test_parse(text, scheme):
    assert parse_scheme(text) == scheme


@pytest.mark.parametrize("text", ["radau:0", "radau:9", "gauss:2", "explicit:2", "radau:x"])
def test_bad_text_is_named(text):
    with pytest.raises(ValueError, match="expected radau"):
        parse_scheme(text)
    with pytest.raises(pyrobocop.IncompatibleOptionsError, match=f"scheme '{text}'"):
        pyrobocop.solve(PendulumSwingUp(T=10), text)


def test_solve_and_compile_take_the_text():
    problem = PendulumSwingUp(T=20)
    by_text = pyrobocop.solve(problem, "radau:2")
    by_object = pyrobocop.solve(problem, Radau(2))
    assert by_text.scheme == by_object.scheme == "Radau(2)"
    assert by_text.objective == pytest.approx(by_object.objective, rel=1e-12)
    compiled = pyrobocop.compile(problem, "radau:2")
    assert compiled.solve().objective == pytest.approx(by_object.objective, rel=1e-8)
